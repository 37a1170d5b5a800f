#include "core/scene/loader.h"

#include "core/image/texture.h"
#include "core/scene/limits.h"
#include "core/scene/obj.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <tuple>

// Reads scenes/FORMAT.md version 1. Every key, default and range below is that document's;
// where it is silent, the choice made is written next to the code.
//
// Parameters of the format checked here:
//   format       int, required, 1
//   name         string, required, [a-z0-9][a-z0-9-]{0,63}
//   [image]      width, height 1..8192 (required), samples 1..65536 (1); at most
//                k_max_image_pixels pixels and k_max_pixel_samples pixel samples (limits.h)
//   [camera]     type perspective|orthographic (perspective), position, look_at (required),
//                up ([0,1,0]), fov (0,180) (required if perspective), height > 0 (required if
//                orthographic), near > 0 (0.01), far > near (100)
//   [world]      background, ambient: colours >= 0 ([0,0,0])
//   [ambient_occlusion] max_distance > 0 within the extent limit (infinite)
//   [[light]]    per type, every listed key required; shadows (true); name (optional)
//   [material.N] per type; keys with a default in the table are optional, the others required
//   [[object]]   type, material required; name, transform optional; per-type keys
//   [check]      methods, oracles, truth, [[check.probe]], [check.tolerance], [check.settings.M],
//                [[check.study]] (method | oracle, figure, quality, sweep, set, truth_set, why, ...)
// and the limits of core/scene/limits.h: extent, scale, radiometric values and powers,
// triangles, texture sizes (each reported at the value that crosses it).

namespace cl {

namespace {

namespace fs = std::filesystem;

// ---- limits of the format ---------------------------------------------------------------

constexpr int64_t k_format_version = 1;
constexpr int64_t k_max_image_side = 8192;
constexpr int64_t k_max_samples = 65536;
constexpr int64_t k_min_segments = 3;
constexpr int64_t k_max_segments = 4096;
constexpr size_t k_max_name_length = 64;
/// Smallest sine of the angle between the camera's up vector and its view direction.
/// camera_frame() normalises cross(forward, up), whose relative rounding error grows like
/// 2^-53 / sin(angle); at 1e-6 the right vector still has ~10 correct digits, and an up vector
/// closer to the view direction than that is a mistake in the scene, not a camera.
constexpr double k_min_up_sine = 1e-6;
/// A probe tolerance without a written one (scene.h's Probe::rel_tol default).
constexpr double k_default_probe_rel_tol = 1e-4;

using KeyList = std::vector<std::string_view>;

/// Unwinds the loader at the first error. The loader reports exactly one diagnostic (the
/// first), so stopping by exception is the simplest faithful control flow; it never leaves
/// this file: load_scene_from_string turns it into the Diagnostic of its Expected, as it does
/// with toml++'s own toml::parse_error.
struct LoadFailure {
    Diagnostic diagnostic;
};

std::string join(const KeyList& keys) {
    std::string out;
    for (const auto k : keys) {
        if (!out.empty()) out += ", ";
        out += k;
    }
    return out;
}

/// Optimal-string-alignment distance (Levenshtein plus adjacent transpositions): "widht" is
/// one edit from "width".
size_t edit_distance(std::string_view a, std::string_view b) {
    std::vector<std::vector<size_t>> d(a.size() + 1, std::vector<size_t>(b.size() + 1));
    for (size_t i = 0; i <= a.size(); ++i)
        d[i][0] = i;
    for (size_t j = 0; j <= b.size(); ++j)
        d[0][j] = j;
    for (size_t i = 1; i <= a.size(); ++i)
        for (size_t j = 1; j <= b.size(); ++j) {
            const size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
            d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
            if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
                d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
        }
    return d[a.size()][b.size()];
}

std::string lower(std::string_view s) {
    std::string out(s);
    for (char& c : out)
        if (c >= 'A' && c <= 'Z') c = char(c - 'A' + 'a');
    return out;
}

/// The candidate a typo most likely meant: same letters up to case, or within a third of
/// the word's length in edits (at least one), the closest first.
std::optional<std::string> nearest(std::string_view word,
                                   const std::vector<std::string>& candidates) {
    std::optional<std::string> best;
    size_t best_d = std::numeric_limits<size_t>::max();
    const std::string w = lower(word);
    for (const auto& c : candidates) {
        const size_t d = lower(c) == w ? 0 : edit_distance(w, lower(c));
        const size_t limit = std::max<size_t>(1, std::max(w.size(), c.size()) / 3);
        if (d <= limit && d < best_d) {
            best_d = d;
            best = c;
        }
    }
    return best;
}

std::optional<std::string> nearest(std::string_view word, const KeyList& candidates) {
    return nearest(word, std::vector<std::string>(candidates.begin(), candidates.end()));
}

std::string did_you_mean(std::string_view word, const KeyList& candidates) {
    const auto n = nearest(word, candidates);
    return n ? fmt::format("; did you mean '{}'?", *n) : std::string();
}

/// Names in the scene file. Scene names take [a-z0-9][a-z0-9-]{0,63}; material, light and
/// object names also allow '_' ([a-z0-9][a-z0-9_-]{0,63}). They are validated because they
/// cross into exporters (POV-Ray identifiers, Blender names, file names of references).
bool valid_name(std::string_view s, bool allow_underscore) {
    if (s.empty() || s.size() > k_max_name_length) return false;
    auto alnum = [](char c) { return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9'); };
    if (!alnum(s[0])) return false;
    return std::all_of(s.begin() + 1, s.end(), [&](char c) {
        return alnum(c) || c == '-' || (allow_underscore && c == '_');
    });
}

constexpr const char* scene_name_pattern = "[a-z0-9][a-z0-9-]{0,63}";
constexpr const char* element_name_pattern = "[a-z0-9][a-z0-9_-]{0,63}";

std::string type_name(const toml::node& n) {
    switch (n.type()) {
    case toml::node_type::string:
        return "a string";
    case toml::node_type::integer:
        return "an integer";
    case toml::node_type::floating_point:
        return "a float";
    case toml::node_type::boolean:
        return "a boolean";
    case toml::node_type::table:
        return "a table";
    case toml::node_type::array:
        return "an array";
    case toml::node_type::date:
        return "a date";
    case toml::node_type::time:
        return "a time";
    case toml::node_type::date_time:
        return "a date-time";
    case toml::node_type::none:
        break;
    }
    return "nothing";
}

/// Shortest text that reads back to the same double.
std::string number_text(double v) {
    std::array<char, 64> buf{};
    const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
    return std::string(buf.data(), r.ptr);
}

/// toml++ descriptions may carry the raw character they stopped at (a newline, say).
std::string printable(std::string_view s) {
    std::string out;
    for (const char c : s) {
        if (c == '\n')
            out += "\\n";
        else if (c == '\r')
            out += "\\r";
        else if (c == '\t')
            out += "\\t";
        else if (static_cast<unsigned char>(c) < 0x20)
            out += fmt::format("\\x{:02x}", int(c));
        else
            out += c;
    }
    return out;
}

const char* channel_name(int i) {
    return i == 0 ? "r" : i == 1 ? "g" : "b";
}

/// A closed set of types with their own keys (lights, materials, objects, CSG operands).
struct TypeKeys {
    std::string_view type;
    KeyList keys;
};

KeyList type_names(const std::vector<TypeKeys>& types) {
    KeyList out;
    for (const auto& t : types)
        out.push_back(t.type);
    return out;
}

const TypeKeys& keys_of(const std::vector<TypeKeys>& types, std::string_view type) {
    for (const auto& t : types)
        if (t.type == type) return t;
    return types.front(); // unreachable: the type was checked against type_names() first
}

const std::vector<TypeKeys> k_light_types = {
    {"point", {"position", "intensity"}},
    {"directional", {"direction", "irradiance"}},
    {"spot", {"position", "direction", "intensity", "cone", "blend"}},
    {"area", {"position", "u", "v", "radiance"}},
};
const KeyList k_light_common = {"type", "name", "shadows"};

const std::vector<TypeKeys> k_material_types = {
    {"lambert", {"albedo"}},
    {"phong", {"albedo", "specular", "exponent"}},
    {"blinn-phong", {"albedo", "specular", "exponent"}},
    {"cook-torrance", {"albedo", "specular", "roughness", "ior"}},
    {"oren-nayar", {"albedo", "roughness"}},
    {"mirror", {"reflectance"}},
    {"glass", {"ior", "tint"}},
};
const KeyList k_material_common = {"type", "emission", "texture", "filter", "wrap"};

const std::vector<TypeKeys> k_object_types = {
    {"sphere", {"center", "radius", "segments"}},
    {"quad", {"position", "u", "v"}},
    {"box", {"min", "max"}},
    {"mesh", {"file", "smooth"}},
    {"csg", {"op", "a", "b"}},
};
const KeyList k_object_common = {"type", "material", "name", "transform"};

const std::vector<TypeKeys> k_operand_types = {
    {"sphere", {"center", "radius", "segments"}},
    {"box", {"min", "max"}},
    {"csg", {"op", "a", "b"}},
};
const KeyList k_operand_common = {"type", "transform"};

const KeyList k_metrics = {
    "max_abs", "max_rel", "mean_abs", "mean_rel", "rmse", "rel_mse", "psnr", "ssim", "flip_ldr",
    "flip_hdr", "fraction_over",
    // Monte Carlo references with a second seed (reports/suite/statistics.h):
    "bias_z", "fdr_fraction"};
const KeyList k_higher_is_better = {"psnr", "ssim"};
const KeyList k_texture_extensions = {".png", ".exr", ".jpg", ".hdr", ".tif"};

bool contains(const KeyList& list, std::string_view s) {
    return std::find(list.begin(), list.end(), s) != list.end();
}

/// Entries of a table in file order (toml++ iterates in key order).
std::vector<std::pair<const toml::key*, const toml::node*>> in_file_order(const toml::table& t) {
    std::vector<std::pair<const toml::key*, const toml::node*>> out;
    for (const auto& [k, v] : t)
        out.emplace_back(&k, &v);
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
        const auto& pa = a.first->source().begin;
        const auto& pb = b.first->source().begin;
        return pa.line != pb.line ? pa.line < pb.line : pa.column < pb.column;
    });
    return out;
}

/// Line `line` (1-based) of a text file without its line end; empty when unreadable.
std::string source_line(const fs::path& file, int line) {
    std::ifstream in(file, std::ios::binary);
    std::string text;
    for (int i = 1; i <= line && std::getline(in, text); ++i)
        if (i == line) {
            if (!text.empty() && text.back() == '\r') text.pop_back();
            return text;
        }
    return {};
}

class Loader {
  public:
    Loader(std::string display, fs::path folder)
        : m_display(std::move(display)), m_folder(std::move(folder)) {}

    Scene load(const toml::table& root) {
        Scene scene;
        // The version first: a newer file may use keys this loader does not know.
        const toml::node& format = required(root, "format", "the scene file");
        const int64_t version = integer(format, "format");
        if (version != k_format_version)
            fail(format, fmt::format("unsupported scene format {}: this loader reads format {}",
                                     version, k_format_version));
        scene.format = int(version);
        check_keys(root,
                   {"format", "name", "description", "image", "camera", "world",
                    "ambient_occlusion", "light", "material", "object", "check"},
                   "the top level");

        const toml::node& name = required(root, "name", "the scene file");
        scene.name = string(name, "name");
        if (!valid_name(scene.name, false))
            fail(name,
                 fmt::format("scene name '{}' must match {}", scene.name, scene_name_pattern));
        if (const toml::node* d = root.get("description"))
            scene.description = string(*d, "description");

        scene.image = read_image(
            table(required(root, "image", "the scene file", "[image]"), "image", "[image]"));
        m_image = scene.image;
        scene.camera = read_camera(
            table(required(root, "camera", "the scene file", "[camera]"), "camera", "[camera]"));
        m_camera_reach = max_component(vabs(scene.camera.position));
        if (const toml::node* w = root.get("world"))
            scene.world = read_world(table(*w, "world", "[world]"));
        if (const toml::node* a = root.get("ambient_occlusion"))
            scene.ambient_occlusion =
                read_ambient_occlusion(table(*a, "ambient_occlusion", "[ambient_occlusion]"), *a);
        if (const toml::node* m = root.get("material")) read_materials(*m, scene);
        if (const toml::node* l = root.get("light")) read_lights(*l, scene);
        if (const toml::node* o = root.get("object")) read_objects(*o, scene);
        m_lights = int(scene.lights.size());
        m_scene = &scene;
        if (const toml::node* c = root.get("check"))
            scene.check = read_check(table(*c, "check", "[check]"));
        scene.warnings = std::move(m_warnings);
        return scene;
    }

  private:
    // ---- locations and failure --------------------------------------------------------

    SourceLoc loc(const toml::source_region& r) const {
        return SourceLoc{m_display, int(r.begin.line), int(r.begin.column)};
    }
    SourceLoc loc(const toml::node& n) const { return loc(n.source()); }
    static std::string where(const SourceLoc& l) {
        return fmt::format("{}:{}:{}", l.file, l.line, l.col);
    }

    [[noreturn]] void fail(const SourceLoc& at, std::string message,
                           std::vector<std::string> notes = {},
                           ErrorKind kind = ErrorKind::bad_input) const {
        Diagnostic d = make_error(at, std::move(message), kind);
        d.notes = std::move(notes);
        throw LoadFailure{std::move(d)};
    }
    [[noreturn]] void fail(const toml::node& at, std::string message,
                           std::vector<std::string> notes = {}) const {
        fail(loc(at), std::move(message), std::move(notes));
    }
    [[noreturn]] void fail(const toml::key& at, std::string message) const {
        fail(loc(at.source()), std::move(message));
    }

    // ---- tables -----------------------------------------------------------------------

    /// Unknown keys are errors at the key, naming the allowed ones and the likely intended one.
    /// `types`/`type` say which typed set the table belongs to, so that a key of another type
    /// (a phong key on a lambert material) is explained as such.
    void check_keys(const toml::table& t, const KeyList& allowed, std::string_view context,
                    const std::vector<TypeKeys>* types = nullptr,
                    std::string_view type = {}) const {
        for (const auto& [key, value] : in_file_order(t)) {
            const std::string_view k = key->str();
            if (contains(allowed, k)) continue;
            KeyList sorted = allowed;
            std::sort(sorted.begin(), sorted.end());
            std::string owners;
            if (types)
                for (const auto& tk : *types)
                    if (contains(tk.keys, k))
                        owners += std::string(owners.empty() ? "" : ", ") + std::string(tk.type);
            if (!owners.empty())
                fail(*key, fmt::format("unknown key '{}' in {}: '{}' is a key of type {}, not {}; "
                                       "allowed keys: {}",
                                       k, context, k, owners, type, join(sorted)));
            const std::string hint = did_you_mean(k, allowed);
            fail(*key, fmt::format("unknown key '{}' in {}{} allowed keys: {}", k, context,
                                   hint.empty() ? ";" : hint, join(sorted)));
        }
    }

    /// A key that must be present: its absence is an error at the table (its header).
    const toml::node& required(const toml::table& t, std::string_view key, std::string_view context,
                               std::string_view shown = {}) const {
        if (const toml::node* n = t.get(key)) return *n;
        const SourceLoc at = loc(t.source()).known() ? loc(t.source()) : SourceLoc{m_display, 1, 1};
        if (!shown.empty())
            fail(at, fmt::format("missing required table {} in {}", shown, context));
        fail(at, fmt::format("missing required key '{}' in {}", key, context));
    }

    const toml::table& table(const toml::node& n, std::string_view what,
                             std::string_view shown) const {
        if (const toml::table* t = n.as_table()) return *t;
        fail(n, fmt::format("'{}' must be a table ({}), got {}", what, shown, type_name(n)));
    }

    /// An array of tables ([[name]]); an empty inline array is allowed.
    const toml::array& table_array(const toml::node& n, std::string_view what) const {
        const toml::array* a = n.as_array();
        if (a && (a->empty() || a->is_array_of_tables())) return *a;
        fail(n, fmt::format("'{}' must be an array of tables ([[{}]]), got {}", what, what,
                            a ? "an array of other values" : type_name(n)));
    }

    // ---- scalars ----------------------------------------------------------------------

    double number(const toml::node& n, std::string_view what) const {
        double v = 0;
        if (const auto* i = n.as_integer())
            v = double(i->get());
        else if (const auto* f = n.as_floating_point())
            v = f->get();
        else
            fail(n, fmt::format("'{}' must be a number, got {}", what, type_name(n)));
        if (!std::isfinite(v))
            fail(n, fmt::format("'{}' is {}: numbers must be finite (no nan or inf)", what,
                                std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf")));
        return v;
    }

    int64_t integer(const toml::node& n, std::string_view what) const {
        if (const auto* i = n.as_integer()) return i->get();
        if (const auto* f = n.as_floating_point();
            f && std::isfinite(f->get()) && f->get() == std::floor(f->get()))
            fail(n, fmt::format("'{}' must be an integer, got a float (write {} without the "
                                "decimal point)",
                                what, number_text(f->get())));
        fail(n, fmt::format("'{}' must be an integer, got {}", what, type_name(n)));
    }

    int64_t integer_in(const toml::node& n, std::string_view what, int64_t lo, int64_t hi) const {
        const int64_t v = integer(n, what);
        if (v < lo || v > hi)
            fail(n, fmt::format("'{}' must be in {}..{}, got {}", what, lo, hi, v));
        return v;
    }

    std::string string(const toml::node& n, std::string_view what) const {
        if (const auto* s = n.as_string()) return s->get();
        fail(n, fmt::format("'{}' must be a string, got {}", what, type_name(n)));
    }

    bool boolean(const toml::node& n, std::string_view what) const {
        if (const auto* b = n.as_boolean()) return b->get();
        fail(n, fmt::format("'{}' must be a boolean (true or false), got {}", what, type_name(n)));
    }

    std::string choice(const toml::node& n, std::string_view what, const KeyList& choices) const {
        const std::string s = string(n, what);
        if (!contains(choices, s))
            fail(n, fmt::format("'{}' must be one of {}, got '{}'{}", what, join(choices), s,
                                did_you_mean(s, choices)));
        return s;
    }

    /// A reason: a non-blank string ("every tolerance has a reason").
    std::string reason(const toml::node& n, std::string_view what) const {
        std::string s = string(n, what);
        if (s.find_first_not_of(" \t") == std::string::npos)
            fail(n, fmt::format("'{}' must say why (it is empty)", what));
        return s;
    }

    /// The element node i of an array known to have it.
    static const toml::node& element(const toml::node& n, size_t i) {
        return *n.as_array()->get(i);
    }

    /// An array of exactly 3 numbers (integers are numbers).
    Vec3 vec3(const toml::node& n, std::string_view what) const {
        const toml::array* a = n.as_array();
        if (!a)
            fail(n, fmt::format("'{}' must be an array of 3 numbers, got {}", what, type_name(n)));
        if (a->size() != 3)
            fail(n, fmt::format("'{}' must have exactly 3 components, got {}", what, a->size()));
        Vec3 v;
        for (int i = 0; i < 3; ++i)
            v[i] = number(*a->get(size_t(i)), fmt::format("{}[{}]", what, i));
        return v;
    }

    /// A radiometric triple: finite, >= 0 and within the radiometric limit per channel.
    Rgb colour(const toml::node& n, std::string_view what) const {
        const Rgb c = vec3(n, what);
        for (int i = 0; i < 3; ++i) {
            if (c[i] < 0)
                fail(element(n, size_t(i)),
                     fmt::format("'{}' must be >= 0 in every channel, got {} in {}", what,
                                 number_text(c[i]), channel_name(i)));
            within_radiometric(element(n, size_t(i)), fmt::format("{}[{}]", what, i), c[i]);
        }
        return c;
    }

    static std::string radiometric_reason() {
        return fmt::format("the radiometric limit of {} (images are float32, FLT_MAX 3.4e38, "
                           "and renderers and exporters multiply it by 1/r^2 and unit factors)",
                           number_text(k_max_radiometric));
    }

    void within_radiometric(const toml::node& at, std::string_view what, double v) const {
        if (v > k_max_radiometric)
            fail(at,
                 fmt::format("'{}' is {}: over {}", what, number_text(v), radiometric_reason()));
    }

    /// A light's radiant power (or an emitter's), from its value and the geometry it covers.
    void within_power(const SourceLoc& at, std::string_view what, double watts) const {
        if (!(watts <= k_max_radiometric))
            fail(at, fmt::format("{} = {:.3g} W: over {}", what, watts, radiometric_reason()));
    }

    static std::string extent_reason() {
        return fmt::format("the extent limit of {} m (Embree and OpenGL compute in float32, where "
                           "products of three coordinates overflow beyond it)",
                           number_text(k_max_extent));
    }

    /// A coordinate or distance in metres within the extent limit.
    void within_extent(const toml::node& at, std::string_view what, double v) const {
        if (std::abs(v) > k_max_extent)
            fail(at, fmt::format("'{}' is {}: beyond {}", what, number_text(v), extent_reason()));
    }

    /// A position or an edge vector: every component within the extent limit.
    Vec3 point(const toml::node& n, std::string_view what) const {
        const Vec3 v = vec3(n, what);
        for (int i = 0; i < 3; ++i)
            within_extent(element(n, size_t(i)), fmt::format("{}[{}]", what, i), v[i]);
        return v;
    }

    /// A reflectance-like triple in [0, 1] per channel.
    Rgb unit_colour(const toml::node& n, std::string_view what) const {
        const Rgb c = vec3(n, what);
        for (int i = 0; i < 3; ++i)
            if (c[i] < 0 || c[i] > 1)
                fail(
                    element(n, size_t(i)),
                    fmt::format("'{}' must be in [0, 1] in every channel (energy conservation: a "
                                "surface cannot reflect more light than it receives), got {} in {}",
                                what, number_text(c[i]), channel_name(i)));
        return c;
    }

    /// A number broadcast to all channels, or a triple; >= 0.
    Rgb scalar_or_colour(const toml::node& n, std::string_view what) const {
        if (n.is_array()) return colour(n, what);
        if (!n.is_number())
            fail(n, fmt::format("'{}' must be a number or an array of 3 numbers, got {}", what,
                                type_name(n)));
        const double s = number(n, what);
        if (s < 0) fail(n, fmt::format("'{}' must be >= 0, got {}", what, number_text(s)));
        within_radiometric(n, what, s);
        return Rgb(s);
    }

    /// A nonzero vector, returned normalised. Its length may be any finite value: it is divided
    /// by its largest component first, so that squaring cannot overflow (or underflow).
    Vec3 direction(const toml::node& n, std::string_view what) const {
        const Vec3 d = unit(vec3(n, what));
        if (!(length(d) > 0)) fail(n, fmt::format("'{}' must be a nonzero vector", what));
        return d;
    }

    /// v / |v| for any finite v (zero stays zero).
    static Vec3 unit(const Vec3& v) {
        const double m = max_component(vabs(v));
        if (!(m > 0)) return Vec3(0);
        return normalize(v / m);
    }

    double positive(const toml::node& n, std::string_view what) const {
        const double v = number(n, what);
        if (!(v > 0)) fail(n, fmt::format("'{}' must be > 0, got {}", what, number_text(v)));
        return v;
    }

    // ---- paths ------------------------------------------------------------------------

    /// The scene's folder with symlinks resolved: the root every path must stay under.
    const fs::path& folder_root(const toml::node& at) {
        if (m_root.empty()) {
            std::error_code ec;
            m_root = fs::canonical(m_folder, ec);
            if (ec)
                fail(loc(at),
                     fmt::format("cannot resolve the scene's folder '{}': {}", m_folder.string(),
                                 ec.message()),
                     {}, ErrorKind::io);
        }
        return m_root;
    }

    struct ResolvedPath {
        std::string written; ///< as in the file
        fs::path relative;   ///< normalised, relative to the folder
        fs::path canonical;  ///< symlinks resolved, inside the folder
    };

    /// A file path of the scene: relative, inside the folder tree after normalisation and
    /// after resolving symlinks, existing and a regular file. Nothing is opened here.
    ResolvedPath resolve(const toml::node& n, std::string_view what, const KeyList* extensions) {
        ResolvedPath r;
        r.written = string(n, what);
        const std::string& text = r.written;
        if (text.empty()) fail(n, fmt::format("'{}' must not be empty", what));
        if (text.find('\\') != std::string::npos)
            fail(n, fmt::format("'{}' must use '/' as the path separator, got '{}'", what, text));
        if (text.find('\0') != std::string::npos)
            fail(n, fmt::format("'{}' contains a NUL character", what));
        const fs::path p(text);
        if (p.is_absolute() || p.has_root_directory() || p.has_root_name())
            fail(n, fmt::format(
                        "'{}' must be a relative path (relative to the scene's folder), got the "
                        "absolute path '{}'",
                        what, text));
        r.relative = p.lexically_normal();
        if (!r.relative.empty() && *r.relative.begin() == "..")
            fail(n, fmt::format("'{}' path '{}' escapes the scene's folder (it normalises to '{}')",
                                what, text, r.relative.generic_string()));
        if (r.relative.empty() || r.relative == "." || !r.relative.has_filename())
            fail(n, fmt::format("'{}' path '{}' does not name a file", what, text));
        if (extensions) {
            const std::string ext = lower(r.relative.extension().string());
            if (!contains(*extensions, ext))
                fail(n, fmt::format("'{}' must be a {} file, got '{}'", what, join(*extensions),
                                    text));
        }
        const fs::path& root = folder_root(n);
        const fs::path full = root / r.relative;
        std::error_code ec;
        const fs::file_status st = fs::status(full, ec);
        if (!fs::exists(st))
            fail(n, fmt::format("file not found: '{}' (looked for {})", text,
                                display_path(r.relative)));
        r.canonical = fs::canonical(full, ec);
        if (ec) fail(n, fmt::format("cannot resolve '{}': {}", text, ec.message()));
        const auto [root_end, ignored] =
            std::mismatch(root.begin(), root.end(), r.canonical.begin(), r.canonical.end());
        if (root_end != root.end())
            fail(n,
                 fmt::format("'{}' path '{}' resolves through a symbolic link to '{}', outside the "
                             "scene's folder '{}'",
                             what, text, r.canonical.string(), root.string()));
        if (!fs::is_regular_file(st))
            fail(n, fmt::format("'{}' path '{}' is not a regular file", what, text));
        return r;
    }

    /// The name diagnostics use for a file of the scene: the folder as given, then the path.
    std::string display_path(const fs::path& relative) const {
        return (m_folder / relative).lexically_normal().string();
    }

    // ---- names ------------------------------------------------------------------------

    void check_element_name(const toml::node& n, const std::string& name,
                            std::string_view what) const {
        if (!valid_name(name, true))
            fail(n, fmt::format("{} name '{}' must match {}", what, name, element_name_pattern));
    }

    /// Two lights (or two objects) may not share a name: an error at the second.
    void check_unique(std::map<std::string, SourceLoc>& seen, const toml::node& n,
                      const std::string& name, std::string_view what) const {
        const auto [it, inserted] = seen.emplace(name, loc(n));
        if (!inserted)
            fail(n, fmt::format("duplicate {} name '{}'", what, name),
                 {fmt::format("'{}' was first defined at {}", name, where(it->second))});
    }

    // ---- sections ---------------------------------------------------------------------

    ImageSpec read_image(const toml::table& t) {
        check_keys(t, {"width", "height", "samples"}, "[image]");
        ImageSpec im;
        im.width = int(integer_in(required(t, "width", "[image]"), "width", 1, k_max_image_side));
        const toml::node& height = required(t, "height", "[image]");
        im.height = int(integer_in(height, "height", 1, k_max_image_side));
        const int64_t pixels = int64_t(im.width) * im.height;
        if (pixels > k_max_image_pixels)
            fail(height, fmt::format("image is {} x {} = {} pixels: over the limit of {} (4096 x "
                                     "4096: a method holds the image and its AOVs in float, ~1 "
                                     "GiB at that size)",
                                     im.width, im.height, pixels, k_max_image_pixels));
        if (const toml::node* s = t.get("samples")) {
            im.samples = int(integer_in(*s, "samples", 1, k_max_samples));
            const int64_t work = pixels * im.samples;
            if (work > k_max_pixel_samples)
                fail(*s, fmt::format("{} x {} pixels x {} samples = {} pixel samples: over the "
                                     "work limit of {} (2^30, ~30 min of path tracing on 2 cores)",
                                     im.width, im.height, im.samples, work, k_max_pixel_samples));
        }
        return im;
    }

    Camera read_camera(const toml::table& t) {
        // fov and height are both accepted whatever the type (the format's example lists both
        // in one table); the one the type uses is required, and each is checked when given.
        check_keys(t, {"type", "position", "look_at", "up", "fov", "height", "near", "far"},
                   "[camera]");
        Camera c;
        c.loc = loc(t.source());
        if (const toml::node* ty = t.get("type"))
            c.type = choice(*ty, "type", {"perspective", "orthographic"}) == "perspective"
                         ? CameraType::perspective
                         : CameraType::orthographic;
        c.position = point(required(t, "position", "[camera]"), "position");
        const toml::node& look = required(t, "look_at", "[camera]");
        c.look_at = point(look, "look_at");
        const Vec3 view = c.look_at - c.position;
        if (!(length(view) > 0))
            fail(look, "'look_at' must differ from 'position' (the view direction is zero)");
        const toml::node* up = t.get("up");
        if (up)
            c.up = vec3(*up, "up");
        else
            c.up = Vec3(0, 1, 0);
        if (!(length(unit(c.up)) > 0)) fail(*up, "'up' must be a nonzero vector");
        const double sine = length(cross(unit(view), unit(c.up)));
        if (!(sine >= k_min_up_sine))
            fail(up ? *up : look, fmt::format("'up' {}is parallel to the view direction (look_at - "
                                              "position): the camera's roll is undefined",
                                              up ? "" : "(the default [0, 1, 0]) "));
        const toml::node* fov = t.get("fov");
        if (c.type == CameraType::perspective && !fov) required(t, "fov", "[camera] (perspective)");
        if (fov) {
            c.fov = number(*fov, "fov");
            if (!(c.fov > 0 && c.fov < 180))
                fail(*fov, fmt::format(
                               "'fov' (full vertical field of view, degrees) must be in (0, 180), "
                               "got {}",
                               number_text(c.fov)));
        }
        const toml::node* height = t.get("height");
        if (c.type == CameraType::orthographic && !height)
            required(t, "height", "[camera] (orthographic)");
        if (height) {
            c.height = positive(*height, "height");
            within_extent(*height, "height", c.height);
        }
        const toml::node* near = t.get("near");
        const toml::node* far = t.get("far");
        if (near) {
            c.near = positive(*near, "near");
            within_extent(*near, "near", c.near);
        }
        if (far) {
            c.far = number(*far, "far");
            within_extent(*far, "far", c.far);
        }
        if (!(c.far > c.near)) {
            if (far)
                fail(*far, fmt::format("'far' must be greater than 'near' ({}), got {}",
                                       number_text(c.near), number_text(c.far)));
            fail(*near, fmt::format("'near' must be less than 'far' ({}, the default), got {}",
                                    number_text(c.far), number_text(c.near)));
        }
        return c;
    }

    World read_world(const toml::table& t) {
        check_keys(t, {"background", "ambient"}, "[world]");
        World w;
        if (const toml::node* b = t.get("background")) w.background = colour(*b, "background");
        if (const toml::node* a = t.get("ambient")) w.ambient = colour(*a, "ambient");
        return w;
    }

    AmbientOcclusion read_ambient_occlusion(const toml::table& t, const toml::node& at) {
        check_keys(t, {"max_distance"}, "[ambient_occlusion]");
        AmbientOcclusion ao;
        ao.loc = loc(at.source());
        if (const toml::node* d = t.get("max_distance")) {
            ao.max_distance = positive(*d, "max_distance");
            within_extent(*d, "max_distance", ao.max_distance);
        }
        return ao;
    }

    /// The `type` of a typed table, then its keys checked against that type's.
    std::string typed(const toml::table& t, const std::vector<TypeKeys>& types,
                      const KeyList& common, std::string_view context) const {
        const std::string type = choice(required(t, "type", context), "type", type_names(types));
        KeyList allowed = common;
        for (const auto k : keys_of(types, type).keys)
            allowed.push_back(k);
        check_keys(t, allowed, fmt::format("{} ({})", context, type), &types, type);
        return type;
    }

    void read_lights(const toml::node& n, Scene& scene) {
        std::map<std::string, SourceLoc> names;
        const toml::array& lights = table_array(n, "light");
        for (size_t i = 0; i < lights.size(); ++i) {
            const toml::table& t = *lights.get(i)->as_table();
            const std::string context = fmt::format("[[light]] #{}", i + 1);
            const std::string type = typed(t, k_light_types, k_light_common, context);
            Light light;
            light.loc = loc(t.source());
            if (const toml::node* nm = t.get("name")) {
                light.name = string(*nm, "name");
                check_element_name(*nm, light.name, "light");
                check_unique(names, *nm, light.name, "light");
            }
            if (const toml::node* s = t.get("shadows")) light.shadows = boolean(*s, "shadows");
            auto need = [&](std::string_view key) -> const toml::node& {
                return required(t, key, context);
            };
            if (type == "point") {
                const toml::node& intensity = need("intensity");
                const PointLight p{point(need("position"), "position"),
                                   colour(intensity, "intensity")};
                within_power(loc(intensity), "radiant power 4 pi I",
                             4 * std::numbers::pi * max_component(p.intensity));
                light.shape = p;
            } else if (type == "directional") {
                light.shape = DirectionalLight{direction(need("direction"), "direction"),
                                               colour(need("irradiance"), "irradiance")};
            } else if (type == "spot") {
                SpotLight s;
                s.position = point(need("position"), "position");
                s.direction = direction(need("direction"), "direction");
                const toml::node& intensity = need("intensity");
                s.intensity = colour(intensity, "intensity");
                // 4 pi I bounds the power whatever the cone (and is what Blender is given).
                within_power(loc(intensity), "radiant power 4 pi I",
                             4 * std::numbers::pi * max_component(s.intensity));
                const toml::node& cone = need("cone");
                s.cone = number(cone, "cone");
                if (!(s.cone > 0 && s.cone <= 90))
                    fail(cone,
                         fmt::format("'cone' (half-angle, degrees) must be in (0, 90], got {}",
                                     number_text(s.cone)));
                const toml::node& blend = need("blend");
                s.blend = number(blend, "blend");
                if (!(s.blend > 0 && s.blend <= 1))
                    fail(blend,
                         fmt::format("'blend' must be in (0, 1], got {}", number_text(s.blend)));
                light.shape = s;
            } else {
                AreaLight a;
                a.position = point(need("position"), "position");
                const toml::node& u = need("u");
                const toml::node& v = need("v");
                a.u = point(u, "u");
                a.v = point(v, "v");
                check_parallelogram(u, a.u, v, a.v);
                const toml::node& radiance = need("radiance");
                a.radiance = colour(radiance, "radiance");
                within_power(loc(radiance), "radiant power pi L |u x v|",
                             std::numbers::pi * max_component(a.radiance) *
                                 length(cross(a.u, a.v)));
                light.shape = a;
            }
            scene.lights.push_back(std::move(light));
        }
    }

    /// u x v must be nonzero: the parallelogram has an area and a normal.
    void check_parallelogram(const toml::node& un, const Vec3& u, const toml::node& vn,
                             const Vec3& v) const {
        if (!(length(u) > 0))
            fail(un, "'u' must be a nonzero vector (the parallelogram has no area)");
        if (!(length(v) > 0))
            fail(vn, "'v' must be a nonzero vector (the parallelogram has no area)");
        if (!(length(cross(u, v)) > 0))
            fail(vn, "u x v is zero: 'u' and 'v' are parallel, so the parallelogram has no area or "
                     "normal");
    }

    void read_materials(const toml::node& n, Scene& scene) {
        const toml::table& all = table(n, "material", "[material.NAME] tables");
        for (const auto& [key, value] : in_file_order(all)) {
            const std::string name(key->str());
            if (!valid_name(name, true))
                fail(*key,
                     fmt::format("material name '{}' must match {}", name, element_name_pattern));
            const std::string context = fmt::format("[material.{}]", name);
            const toml::table& t = table(*value, fmt::format("material.{}", name), context);
            const std::string type = typed(t, k_material_types, k_material_common, context);
            Material m;
            m.name = name;
            m.loc = loc(t.source());
            m.model = material_model(t, type, context);
            SourceLoc emission_at;
            if (const toml::node* e = t.get("emission")) {
                m.emission = colour(*e, "emission");
                emission_at = loc(*e);
            }
            m_emission_locs.push_back(emission_at);
            read_texture_keys(t, m);
            scene.materials.push_back(std::move(m));
        }
    }

    /// The BRDF of a [material.NAME] of `type` (checked against k_material_types) from its keys.
    MaterialModel material_model(const toml::table& t, const std::string& type,
                                 const std::string& context) const {
        auto need = [&](std::string_view k) -> const toml::node& {
            return required(t, k, context);
        };
        auto optional_positive = [&](const char* k, double fallback) {
            const toml::node* e = t.get(k);
            return e ? positive(*e, k) : fallback;
        };
        if (type == "lambert") return Lambert{unit_colour(need("albedo"), "albedo")};
        if (type == "phong" || type == "blinn-phong") {
            const Rgb albedo = unit_colour(need("albedo"), "albedo");
            const toml::node* s = t.get("specular");
            const Rgb ks = s ? scalar_or_colour(*s, "specular") : Rgb(0);
            const double h = optional_positive("exponent", 32.0);
            if (type == "phong") return Phong{albedo, ks, h};
            return BlinnPhong{albedo, ks, h};
        }
        if (type == "cook-torrance") {
            CookTorrance ct;
            ct.albedo = unit_colour(need("albedo"), "albedo");
            ct.specular = scalar_or_colour(need("specular"), "specular");
            const toml::node& r = need("roughness");
            ct.roughness = number(r, "roughness");
            if (!(ct.roughness > 0 && ct.roughness <= 1))
                fail(r, fmt::format("'roughness' must be in (0, 1] (GGX alpha = roughness^2; a "
                                    "perfectly smooth surface is type = \"mirror\"), got {}",
                                    number_text(ct.roughness)));
            ct.ior = optional_positive("ior", 1.5);
            return ct;
        }
        if (type == "oren-nayar") {
            OrenNayar on;
            on.albedo = unit_colour(need("albedo"), "albedo");
            const toml::node& r = need("roughness");
            on.roughness = number(r, "roughness");
            if (!(on.roughness >= 0 && on.roughness <= std::numbers::pi / 2))
                fail(r, fmt::format("'roughness' (sigma, the facet slope deviation in radians) "
                                    "must be in [0, pi/2], got {}",
                                    number_text(on.roughness)));
            return on;
        }
        if (type == "mirror") return Mirror{unit_colour(need("reflectance"), "reflectance")};
        Glass g;
        g.ior = optional_positive("ior", 1.5);
        if (const toml::node* tint = t.get("tint")) g.tint = unit_colour(*tint, "tint");
        return g;
    }

    /// A material's texture, filter and wrap keys.
    void read_texture_keys(const toml::table& t, Material& m) {
        if (const toml::node* tx = t.get("texture")) {
            const ResolvedPath p = resolve(*tx, "texture", &k_texture_extensions);
            m.texture = TextureRef{p.written, p.canonical, loc(*tx), decode_texture(*tx, p)};
        }
        if (const toml::node* f = t.get("filter")) {
            const std::string s = choice(*f, "filter", {"nearest", "bilinear", "trilinear"});
            m.filter = s == "nearest"
                           ? TextureFilter::nearest
                           : (s == "bilinear" ? TextureFilter::bilinear : TextureFilter::trilinear);
        }
        if (const toml::node* w = t.get("wrap"))
            m.wrap = choice(*w, "wrap", {"repeat", "clamp"}) == "repeat" ? TextureWrap::repeat
                                                                         : TextureWrap::clamp;
    }

    /// Decodes a texture file once (materials naming the same file share it) within what is left
    /// of the scene's texture budget: its size is checked from the header before decoding, its
    /// texels after (non-finite ones are an error). Any failure is at the `texture` value.
    std::shared_ptr<const Texture> decode_texture(const toml::node& at, const ResolvedPath& p) {
        auto& cached = m_textures[p.canonical];
        if (cached) return cached;
        Expected<Texture> t =
            Texture::load(p.canonical, p.written, k_max_scene_texture_bytes - m_texture_bytes);
        if (!t) {
            std::vector<std::string> notes = t.error().notes;
            if (m_texture_bytes > 0)
                notes.push_back(fmt::format("a scene's textures may take {} MiB decoded in all; "
                                            "the ones before this one take {:.1f} MiB",
                                            k_max_scene_texture_bytes >> 20,
                                            double(m_texture_bytes) / double(1 << 20)));
            fail(loc(at), t.error().message, notes, t.error().kind);
        }
        m_texture_bytes += Texture::decoded_bytes(t->width(), t->height());
        cached = std::make_shared<const Texture>(std::move(*t));
        return cached;
    }

    Transform read_transform(const toml::node& n) const {
        const toml::table& t = table(n, "transform", "{ translate, rotate, scale }");
        check_keys(t, {"translate", "rotate", "scale"}, "transform");
        Transform tr;
        if (const toml::node* x = t.get("translate")) tr.translate = point(*x, "translate");
        if (const toml::node* x = t.get("rotate")) tr.rotate = vec3(*x, "rotate");
        if (const toml::node* s = t.get("scale")) {
            if (s->is_array()) {
                tr.scale = vec3(*s, "scale");
                for (int i = 0; i < 3; ++i) {
                    if (tr.scale[i] == 0)
                        fail(element(*s, size_t(i)),
                             fmt::format(
                                 "'scale' components must be nonzero (a zero scale flattens the "
                                 "object), got 0 in {}",
                                 "xyz"[i]));
                    within_scale(element(*s, size_t(i)), fmt::format("scale[{}]", i), tr.scale[i]);
                }
            } else if (s->is_number()) {
                const double k = number(*s, "scale");
                if (k == 0) fail(*s, "'scale' must be nonzero (a zero scale flattens the object)");
                within_scale(*s, "scale", k);
                tr.scale = Vec3(k);
            } else {
                fail(*s, fmt::format("'scale' must be a number or an array of 3 numbers, got {}",
                                     type_name(*s)));
            }
        }
        return tr;
    }

    void within_scale(const toml::node& at, std::string_view what, double k) const {
        if (std::abs(k) > k_max_scale)
            fail(at, fmt::format("'{}' is {}: beyond the scale limit of {} (the transform's "
                                 "entries and its determinant must stay finite in float32)",
                                 what, number_text(k), number_text(k_max_scale)));
        if (std::abs(k) < k_min_scale)
            fail(at, fmt::format("'{}' is {}: below the scale limit of {} (the normal matrix "
                                 "divides by it)",
                                 what, number_text(k), number_text(k_min_scale)));
    }

    Sphere read_sphere(const toml::table& t, std::string_view context) const {
        Sphere s;
        s.center = point(required(t, "center", context), "center");
        const toml::node& radius = required(t, "radius", context);
        s.radius = positive(radius, "radius");
        within_extent(radius, "radius", s.radius);
        if (const toml::node* seg = t.get("segments"))
            s.segments = int(integer_in(*seg, "segments", k_min_segments, k_max_segments));
        return s;
    }

    Box read_box(const toml::table& t, std::string_view context) const {
        Box b;
        b.min = point(required(t, "min", context), "min");
        const toml::node& mx = required(t, "max", context);
        b.max = point(mx, "max");
        for (int i = 0; i < 3; ++i)
            if (!(b.min[i] < b.max[i]))
                fail(element(mx, size_t(i)),
                     fmt::format(
                         "box 'max' must exceed 'min' in every component, got max.{} = {} <= "
                         "min.{} = {}",
                         "xyz"[i], number_text(b.max[i]), "xyz"[i], number_text(b.min[i])));
        return b;
    }

    Csg read_csg(const toml::table& t, std::string_view context) const {
        Csg c;
        const std::string op =
            choice(required(t, "op", context), "op", {"union", "intersection", "difference"});
        c.op = op == "union" ? CsgOp::union_
                             : (op == "intersection" ? CsgOp::intersection : CsgOp::difference);
        c.a = std::make_shared<const CsgNode>(
            read_operand(required(t, "a", context), fmt::format("{} operand a", context)));
        c.b = std::make_shared<const CsgNode>(
            read_operand(required(t, "b", context), fmt::format("{} operand b", context)));
        return c;
    }

    /// A CSG operand: a sphere, box or csg table with its own optional transform. The
    /// material is the csg object's.
    CsgNode read_operand(const toml::node& n, const std::string& context) const {
        const toml::table& t = table(n, "a/b", "an inline table of a sphere, box or csg");
        const std::string type = typed(t, k_operand_types, k_operand_common, context);
        CsgNode node;
        node.loc = loc(t.source());
        if (type == "sphere")
            node.shape = read_sphere(t, context);
        else if (type == "box")
            node.shape = read_box(t, context);
        else
            node.shape = read_csg(t, context);
        if (const toml::node* tr = t.get("transform")) node.transform = read_transform(*tr);
        return node;
    }

    void read_objects(const toml::node& n, Scene& scene) {
        std::map<std::string, SourceLoc> names;
        std::map<fs::path, std::shared_ptr<const TriangleMesh>> meshes; // one load per file
        const toml::array& objects = table_array(n, "object");
        for (size_t i = 0; i < objects.size(); ++i) {
            const toml::table& t = *objects.get(i)->as_table();
            const std::string context = fmt::format("[[object]] #{}", i + 1);
            const std::string type = typed(t, k_object_types, k_object_common, context);
            Object o;
            o.loc = loc(t.source());
            if (const toml::node* nm = t.get("name")) {
                o.name = string(*nm, "name");
                check_element_name(*nm, o.name, "object");
                check_unique(names, *nm, o.name, "object");
            }
            const toml::node& mat = required(t, "material", context);
            o.material = string(mat, "material");
            o.material_index = scene.find_material(o.material);
            if (o.material_index < 0) {
                std::vector<std::string> known;
                for (const auto& m : scene.materials)
                    known.push_back(m.name);
                if (known.empty())
                    fail(mat,
                         fmt::format("unknown material '{}': the scene defines no materials (add a "
                                     "[material.{}] table)",
                                     o.material, o.material));
                std::string known_list;
                for (const auto& k : known)
                    known_list += (known_list.empty() ? "" : ", ") + k;
                const auto near = nearest(o.material, known);
                fail(mat, fmt::format("unknown material '{}'{}; known materials: {}", o.material,
                                      near ? fmt::format(" (did you mean '{}'?)", *near) : "",
                                      known_list));
            }
            if (type == "sphere") {
                o.shape = read_sphere(t, context);
            } else if (type == "quad") {
                Quad q;
                q.position = point(required(t, "position", context), "position");
                const toml::node& u = required(t, "u", context);
                const toml::node& v = required(t, "v", context);
                q.u = point(u, "u");
                q.v = point(v, "v");
                check_parallelogram(u, q.u, v, q.v);
                o.shape = q;
            } else if (type == "box") {
                o.shape = read_box(t, context);
            } else if (type == "mesh") {
                Mesh m;
                const toml::node& file = required(t, "file", context);
                const ResolvedPath p = resolve(file, "file", nullptr);
                m.file = p.written;
                m.path = p.canonical;
                if (const toml::node* s = t.get("smooth")) m.smooth = boolean(*s, "smooth");
                auto& cached = meshes[p.canonical];
                if (!cached) cached = load_mesh(file, p);
                m.data = cached;
                o.shape = std::move(m);
            } else {
                o.shape = read_csg(t, context);
            }
            const toml::node* tr = t.get("transform");
            if (tr) o.transform = read_transform(*tr);
            check_object_limits(t, tr, o, scene, i);
            scene.objects.push_back(std::move(o));
        }
    }

    /// Where an object-wide limit is reported: its transform when it has one and it matters (the
    /// usual way out of bounds), else the value that carries its geometry (a mesh's file, a
    /// sphere's segments), else the object's table.
    SourceLoc object_at(const toml::table& t, const toml::node* transform,
                        std::string_view geometry_key) const {
        if (transform) return loc(*transform);
        if (const toml::node* g = t.get(geometry_key)) return loc(*g);
        return loc(t.source());
    }

    /// The limits an object meets only with its transform and the rest of the scene: its world
    /// extent, the scene's triangle count, the power it emits; and a warning when float32 cannot
    /// resolve it where it stands.
    void check_object_limits(const toml::table& t, const toml::node* transform, const Object& o,
                             const Scene& scene, size_t index) {
        const std::string name = o.name.empty() ? fmt::format("object #{}", index + 1)
                                                : fmt::format("object '{}'", o.name);
        const ObjectExtent e = object_extent(o);
        if (!(e.reach <= k_max_extent))
            fail(object_at(t, transform, "file"),
                 fmt::format("{} reaches {:.3g} m from the origin: beyond {}", name, e.reach,
                             extent_reason()));
        count_triangles(t, o, name);
        const double emitted = max_component(scene.materials[size_t(o.material_index)].emission);
        if (emitted > 0)
            within_power(m_emission_locs[size_t(o.material_index)],
                         fmt::format("emitted power pi L A of {} ({:.3g} m^2)", name, e.area),
                         std::numbers::pi * emitted * e.area);
        warn_if_unresolved(loc(t.source()), name, e);
    }

    void count_triangles(const toml::table& t, const Object& o, const std::string& name) {
        const int64_t own = tessellated_triangles(o);
        m_triangles += own;
        if (m_triangles > k_max_scene_triangles)
            fail(object_at(t, nullptr, std::holds_alternative<Mesh>(o.shape) ? "file" : "segments"),
                 fmt::format("{} ({} triangles) brings the scene to {} triangles: over the limit "
                             "of {} (2^24; the rasterizer needs ~140 bytes a triangle)",
                             name, own, m_triangles, k_max_scene_triangles));
    }

    /// The precision warning: fewer than k_min_float_steps float32 steps across the object at
    /// its distance from the origin, or the camera's if that is larger (rays start there).
    void warn_if_unresolved(const SourceLoc& at, const std::string& name, const ObjectExtent& e) {
        const double reach = std::max(e.reach, m_camera_reach);
        const double step = float_spacing(reach);
        const double steps = e.size / step;
        if (steps < k_min_float_steps)
            m_warnings.push_back(make_error(
                at,
                fmt::format("{} is {:.3g} m across at {:.3g} m from the origin (or the camera): "
                            "float32, as Embree and OpenGL use, resolves {:.3g} m there, {:.0f} "
                            "steps across it (fewer than {:.0f}); shapes, hit points and "
                            "shadow offsets will be quantised",
                            name, e.size, reach, step, steps, k_min_float_steps)));
    }

    /// An OBJ error is reported at the scene's `file` value, so that every scene error is
    /// FILE:LINE:COL of the scene file (the CLI contract); the message carries the OBJ file's own
    /// line and column, and a note shows that line of the OBJ file.
    std::shared_ptr<const TriangleMesh> load_mesh(const toml::node& file, const ResolvedPath& p) {
        const std::string display = display_path(p.relative);
        Expected<ObjMesh> obj = load_obj(p.canonical, display);
        if (!obj) {
            const Diagnostic& d = obj.error();
            if (!d.loc.known())
                fail(loc(file), fmt::format("in mesh {}: {}", display, d.message), d.notes, d.kind);
            std::vector<std::string> notes = d.notes;
            if (const std::string src = source_line(p.canonical, d.loc.line); !src.empty())
                notes.insert(notes.begin(),
                             fmt::format("{} line {}: {}", display, d.loc.line, src));
            fail(loc(file), fmt::format("in mesh {}: {}", where(d.loc), d.message), notes, d.kind);
        }
        for (auto& w : obj->warnings)
            m_warnings.push_back(std::move(w));
        return std::make_shared<const TriangleMesh>(std::move(obj->mesh));
    }

    // ---- [check] ----------------------------------------------------------------------

    std::vector<std::string> name_list(const toml::node& n, std::string_view what,
                                       std::vector<SourceLoc>& locs) const {
        const toml::array* a = n.as_array();
        if (!a)
            fail(n, fmt::format("'{}' must be an array of strings, got {}", what, type_name(n)));
        // An empty list is allowed and means "none" (a scene that only compares oracles, say);
        // leaving the key out means "every one that supports the scene".
        std::vector<std::string> out;
        for (size_t i = 0; i < a->size(); ++i) {
            const toml::node& e = *a->get(i);
            std::string s = string(e, fmt::format("{}[{}]", what, i));
            if (!valid_name(s, true))
                fail(e, fmt::format("'{}' entry '{}' is not a valid name ({})", what, s,
                                    element_name_pattern));
            if (std::find(out.begin(), out.end(), s) != out.end())
                fail(e, fmt::format("'{}' lists '{}' twice", what, s));
            out.push_back(std::move(s));
            locs.push_back(loc(e));
        }
        return out;
    }

    /// [check.settings.NAME]: each method's or oracle's knobs, in file order.
    void read_check_settings(const toml::node& n, Check& c) const {
        for (const auto& [key, value] :
             in_file_order(table(n, "settings", "[check.settings.NAME]"))) {
            const std::string method(key->str());
            if (!valid_name(method, true))
                fail(*key, fmt::format("method or oracle name '{}' must match {}", method,
                                       element_name_pattern));
            const std::string shown = fmt::format("[check.settings.{}]", method);
            auto& knobs = c.settings[method];
            for (const auto& [k, v] :
                 in_file_order(table(*value, fmt::format("settings.{}", method), shown)))
                knobs.emplace(std::string(k->str()), setting(*k, *v));
        }
    }

    /// [[check.study]]: every study, the later members of a figure without a truth of their own.
    void read_check_studies(const toml::node& n, Check& c) const {
        const toml::array& studies = table_array(n, "check.study");
        for (size_t i = 0; i < studies.size(); ++i) {
            const toml::table& st_table = *studies.get(i)->as_table();
            StudySpec spec = read_study(st_table, fmt::format("[[check.study]] #{}", i + 1));
            // One figure, one truth: its points are only comparable against the same image
            // (members of other qualities never run together, so they may have their own).
            const bool later_member =
                !spec.figure.empty() &&
                std::any_of(c.studies.begin(), c.studies.end(), [&](const StudySpec& o) {
                    const bool run_together =
                        o.quality.empty() || spec.quality.empty() || o.quality == spec.quality;
                    return o.figure == spec.figure && run_together;
                });
            if (later_member && !spec.truth_sets.empty())
                fail(*st_table.get("truth_set"),
                     fmt::format("'truth_set' of figure '{}' is its first study's: the studies "
                                 "of one figure "
                                 "are measured against one truth",
                                 spec.figure));
            c.studies.push_back(std::move(spec));
        }
    }

    Check read_check(const toml::table& t) {
        check_keys(t,
                   {"methods", "oracles", "truth", "probe", "tolerance", "settings", "study",
                    "metamorphic", "breakpoint"},
                   "[check]");
        Check c;
        c.loc = loc(t.source());
        if (const toml::node* m = t.get("methods"))
            c.methods = name_list(*m, "methods", c.method_locs);
        if (const toml::node* o = t.get("oracles"))
            c.oracles = name_list(*o, "oracles", c.oracle_locs);
        if (const toml::node* tr = t.get("truth")) {
            c.truth = string(*tr, "truth");
            if (!valid_name(*c.truth, true))
                fail(*tr, fmt::format("'truth' '{}' is not a valid name ({})", *c.truth,
                                      element_name_pattern));
            c.truth_loc = loc(*tr);
        }
        if (const toml::node* p = t.get("probe")) {
            const toml::array& probes = table_array(*p, "check.probe");
            for (size_t i = 0; i < probes.size(); ++i)
                c.probes.push_back(read_probe(*probes.get(i)->as_table(),
                                              fmt::format("[[check.probe]] #{}", i + 1)));
        }
        if (const toml::node* tol = t.get("tolerance"))
            for (const auto& [key, value] :
                 in_file_order(table(*tol, "tolerance", "[check.tolerance]")))
                c.tolerances.emplace(std::string(key->str()), read_tolerance(*key, *value));
        if (const toml::node* s = t.get("settings")) read_check_settings(*s, c);
        if (const toml::node* st = t.get("study")) read_check_studies(*st, c);
        if (const toml::node* mm = t.get("metamorphic")) {
            const toml::array& relations = table_array(*mm, "check.metamorphic");
            for (size_t i = 0; i < relations.size(); ++i)
                c.metamorphic.push_back(
                    read_metamorphic(*relations.get(i)->as_table(),
                                     fmt::format("[[check.metamorphic]] #{}", i + 1)));
        }
        if (const toml::node* bp = t.get("breakpoint")) {
            const toml::array& sweeps = table_array(*bp, "check.breakpoint");
            for (size_t i = 0; i < sweeps.size(); ++i) {
                const toml::table& st = *sweeps.get(i)->as_table();
                BreakpointSpec spec =
                    read_breakpoint(st, fmt::format("[[check.breakpoint]] #{}", i + 1));
                if (std::any_of(c.breakpoints.begin(), c.breakpoints.end(),
                                [&](const BreakpointSpec& o) { return o.name == spec.name; }))
                    fail(*st.get("name"),
                         fmt::format("two [[check.breakpoint]] sweeps are named '{}': the report "
                                     "and results.json key them by name",
                                     spec.name));
                c.breakpoints.push_back(std::move(spec));
            }
        }
        return c;
    }

    // ---- [[check.breakpoint]] ------------------------------------------------------------

    BreakpointSpec read_breakpoint(const toml::table& t, const std::string& context) const {
        check_keys(t,
                   {"name", "parameter", "values", "direction", "material", "light", "toward",
                    "axis", "probe", "methods", "oracles", "tolerance", "quality", "expect_break"},
                   context);
        BreakpointSpec b;
        b.loc = loc(t.source());
        const toml::node& name = required(t, "name", context);
        b.name = string(name, "name");
        if (!valid_name(b.name, true))
            fail(name, fmt::format("sweep name '{}' must match {}", b.name, element_name_pattern));
        static const KeyList parameters = {"translation", "uniform-scale",  "near-ratio",
                                           "albedo",      "light-distance", "light-angle"};
        b.parameter = choice(required(t, "parameter", context), "parameter", parameters);
        read_sweep_values(t, context, b);
        read_sweep_target(t, context, b);
        if (const toml::node* p = t.get("probe")) {
            if (b.invariance())
                fail(*p, fmt::format("'{}' is an invariance sweep (its truth is the scene's own "
                                     "image): it takes no probes",
                                     b.parameter));
            const toml::array& probes = table_array(*p, "check.breakpoint.probe");
            for (size_t i = 0; i < probes.size(); ++i)
                b.probes.push_back(read_sweep_probe(*probes.get(i)->as_table(), b.values.size(),
                                                    fmt::format("{} probe #{}", context, i + 1)));
        } else if (!b.invariance()) {
            fail(loc(t.source()),
                 fmt::format("'{}' is a closed-form sweep: give each probe's expected value at "
                             "every value in [[check.breakpoint.probe]] (values = [...])",
                             b.parameter));
        }
        std::vector<SourceLoc> locs;
        if (const toml::node* o = t.get("methods")) b.methods = name_list(*o, "methods", locs);
        if (const toml::node* o = t.get("oracles")) b.oracles = name_list(*o, "oracles", locs);
        b.tolerance = read_sweep_tolerance(t, context, b.invariance());
        if (const toml::node* q = t.get("quality"))
            b.quality = choice(*q, "quality", KeyList{"ci", "full"});
        if (const toml::node* e = t.get("expect_break"))
            for (const auto& [key, value] :
                 in_file_order(table(*e, "expect_break", "{ NAME = [lo, hi] or \"holds\" }")))
                b.expect_break.push_back(read_expected_break(*key, *value, b.values));
        return b;
    }

    /// `values`: numbers, strictly monotone (file order walks toward the limit), each within the
    /// range its parameter allows.
    void read_sweep_values(const toml::table& t, const std::string& context,
                           BreakpointSpec& b) const {
        const toml::node& vs = required(t, "values", context);
        const toml::array* a = vs.as_array();
        if (!a || a->empty())
            fail(vs, fmt::format("'values' must be a non-empty array of numbers, got {}",
                                 a ? std::string("an empty array") : type_name(vs)));
        for (size_t i = 0; i < a->size(); ++i) {
            const toml::node& e = *a->get(i);
            const double v = number(e, fmt::format("values[{}]", i));
            check_sweep_value(e, b.parameter, v);
            if (b.values.size() >= 2 && (v - b.values.back()) * (b.values[1] - b.values[0]) <= 0)
                fail(e, fmt::format("'values' must walk toward the limit, strictly increasing or "
                                    "strictly decreasing in file order: {} after {}",
                                    number_text(v), number_text(b.values.back())));
            if (b.values.size() == 1 && v == b.values[0])
                fail(e, fmt::format("'values' lists {} twice", number_text(v)));
            b.values.push_back(v);
        }
    }

    /// The range of one value: what a scene file could hold after the change.
    void check_sweep_value(const toml::node& at, const std::string& parameter, double v) const {
        auto within = [&](bool ok, const std::string& range) {
            if (!ok)
                fail(at, fmt::format("a {} value must be in {}, got {}", parameter, range,
                                     number_text(v)));
        };
        if (parameter == "translation")
            within(std::abs(v) <= k_max_extent / 2,
                   fmt::format("[-{0}, {0}] (half the extent limit: the scene itself takes the "
                               "rest)",
                               number_text(k_max_extent / 2)));
        else if (parameter == "uniform-scale")
            within(v >= k_min_scale && v <= k_max_scale,
                   fmt::format("[{}, {}] (the scale limits)", number_text(k_min_scale),
                               number_text(k_max_scale)));
        else if (parameter == "near-ratio")
            within(v > 0 && v < 1, "(0, 1) (the near plane stays in front of the far one)");
        else if (parameter == "albedo")
            within(v >= 0 && v <= 1, "[0, 1] (energy conservation)");
        else if (parameter == "light-distance")
            within(v > 0 && v <= k_max_extent / 2,
                   fmt::format("(0, {}]", number_text(k_max_extent / 2)));
        else // light-angle
            within(std::abs(v) <= 360, "[-360, 360] degrees");
    }

    /// The keys that say what a parameter changes: each only with its parameter.
    void read_sweep_target(const toml::table& t, const std::string& context,
                           BreakpointSpec& b) const {
        // clang-format off
        static const std::vector<std::pair<std::string, std::string>> owners = {
            {"direction", "translation"},
            {"material",  "albedo"},
            {"light",     "light-distance light-angle"},
            {"toward",    "light-distance"},
            {"axis",      "light-angle"},
        };
        // clang-format on
        for (const auto& [key, owner] : owners) {
            const toml::node* n = t.get(key);
            const bool mine =
                (" " + owner + " ").find(" " + b.parameter + " ") != std::string::npos;
            if (n && !mine)
                fail(*n, fmt::format("'{}' is for {}, not {}", key, owner, b.parameter));
            if (!n && mine) required(t, key, context);
        }
        if (b.parameter == "translation") b.direction = direction(*t.get("direction"), "direction");
        if (b.parameter == "light-angle") b.axis = direction(*t.get("axis"), "axis");
        if (b.parameter == "light-distance") b.toward = vec3(*t.get("toward"), "toward");
        if (b.parameter == "albedo") {
            const toml::node& m = *t.get("material");
            b.material = string(m, "material");
            const int i = m_scene->find_material(b.material);
            if (i < 0) fail(m, fmt::format("unknown material '{}'", b.material));
            if (std::holds_alternative<Mirror>(m_scene->materials[size_t(i)].model) ||
                std::holds_alternative<Glass>(m_scene->materials[size_t(i)].model))
                fail(m, fmt::format("material '{}' has no albedo (it is a mirror or glass)",
                                    b.material));
        }
        if (const toml::node* l = t.get("light")) read_sweep_light(*l, b);
    }

    void read_sweep_light(const toml::node& l, BreakpointSpec& b) const {
        b.light = string(l, "light");
        const auto it = std::find_if(m_scene->lights.begin(), m_scene->lights.end(),
                                     [&](const Light& x) { return x.name == b.light; });
        if (it == m_scene->lights.end())
            fail(l, fmt::format("no light is named '{}' (a swept light needs a name)", b.light));
        const bool positioned = std::holds_alternative<PointLight>(it->shape) ||
                                std::holds_alternative<SpotLight>(it->shape);
        const bool aimed = std::holds_alternative<DirectionalLight>(it->shape) ||
                           std::holds_alternative<SpotLight>(it->shape);
        if (b.parameter == "light-distance" && !positioned)
            fail(l, fmt::format("light '{}' has no position to move: light-distance sweeps a "
                                "point or spot light",
                                b.light));
        if (b.parameter == "light-angle" && !aimed)
            fail(l, fmt::format("light '{}' has no direction to turn: light-angle sweeps a "
                                "directional or spot light",
                                b.light));
    }

    BreakpointProbe read_sweep_probe(const toml::table& t, size_t count,
                                     const std::string& context) const {
        check_keys(t, {"pixel", "values", "why"}, context);
        BreakpointProbe p;
        p.loc = loc(t.source());
        std::tie(p.x, p.y) = probe_pixel(required(t, "pixel", context));
        const toml::node& vs = required(t, "values", context);
        const toml::array* a = vs.as_array();
        if (!a || a->size() != count)
            fail(vs, fmt::format("a sweep probe's 'values' gives one expected value per value of "
                                 "the sweep ({}), got {}",
                                 count, a ? fmt::format("{}", a->size()) : type_name(vs)));
        for (size_t i = 0; i < a->size(); ++i)
            p.values.push_back(scalar_or_colour(*a->get(i), fmt::format("values[{}]", i)));
        const toml::node* why = t.get("why");
        if (!why)
            fail(loc(t.source()),
                 fmt::format("missing required key 'why' in {}: the derivation of its values",
                             context));
        p.why = reason(*why, "why");
        return p;
    }

    /// invariance: an image metric as in [check.tolerance]; closed form: { metric = "probe_rel",
    /// max, why }.
    Tolerance read_sweep_tolerance(const toml::table& t, const std::string& context,
                                   bool invariance) const {
        const toml::node& tol = required(t, "tolerance", context);
        const toml::table& tt = table(tol, "tolerance", "{ metric, max, why }");
        const std::string shown = fmt::format("{} tolerance", context);
        const toml::node* metric = tt.get("metric");
        const bool probe_rel =
            metric && metric->as_string() && metric->as_string()->get() == "probe_rel";
        if (invariance && probe_rel)
            fail(*metric, "'probe_rel' is for closed-form sweeps: an invariance sweep compares "
                          "images (max_rel, fraction_over, ...)");
        if (!invariance && !probe_rel)
            fail(metric ? *metric : tol,
                 "a closed-form sweep is judged on its probes: tolerance metric must be "
                 "\"probe_rel\" (the worst relative error over probes and channels)");
        if (invariance) return read_tolerance_table(tt, shown);
        check_keys(tt, {"metric", "max", "why"}, shown);
        Tolerance out;
        out.loc = loc(tt.source());
        out.metric = "probe_rel";
        out.max = non_negative(required(tt, "max", shown), "max");
        const toml::node* why = tt.get("why");
        if (!why)
            fail(loc(tt.source()),
                 fmt::format("missing required key 'why' in {}: every tolerance needs a reason",
                             shown));
        out.why = reason(*why, "why");
        return out;
    }

    /// NAME = [lo, hi] (the break point lies in it) or NAME = "holds" (no break point).
    ExpectedBreak read_expected_break(const toml::key& key, const toml::node& v,
                                      const std::vector<double>& values) const {
        ExpectedBreak e;
        e.subject = std::string(key.str());
        e.loc = loc(v);
        if (!valid_name(e.subject, true))
            fail(key,
                 fmt::format("expect_break key '{}' must be a method or oracle name", e.subject));
        if (const auto* s = v.as_string()) {
            if (s->get() != "holds")
                fail(v, fmt::format("expect_break {} must be [lo, hi] or \"holds\", got '{}'",
                                    e.subject, s->get()));
            e.holds = true;
            return e;
        }
        const toml::array* a = v.as_array();
        if (!a || a->size() != 2)
            fail(v, fmt::format("expect_break {} must be [lo, hi] or \"holds\", got {}", e.subject,
                                type_name(v)));
        e.lo = number(*a->get(0), "lo");
        e.hi = number(*a->get(1), "hi");
        if (e.lo > e.hi) std::swap(e.lo, e.hi);
        if (std::none_of(values.begin(), values.end(),
                         [&](double x) { return x >= e.lo && x <= e.hi; }))
            fail(v, fmt::format("expect_break {} [{}, {}] holds none of the sweep's values: the "
                                "break point is one of them",
                                e.subject, number_text(e.lo), number_text(e.hi)));
        return e;
    }

    MetamorphicSpec read_metamorphic(const toml::table& t, const std::string& context) const {
        check_keys(t,
                   {"relation", "factor", "offset", "axis", "expect_weight", "flip", "methods",
                    "oracles", "tolerance"},
                   context);
        MetamorphicSpec m;
        m.loc = loc(t.source());
        const toml::node& r = required(t, "relation", context);
        static const KeyList relations = {"light-power", "superposition", "translation",
                                          "uniform-scale", "mirror"};
        m.relation = choice(r, "relation", relations);
        // With one light the relation still splits it from the other sources (emission,
        // background, ambient); without any it would compare the scene with itself.
        if (m.relation == "superposition" && m_lights < 1)
            fail(r, "'superposition' needs at least 1 light; the scene has none");
        if (const toml::node* f = t.get("factor")) {
            if (m.relation != "light-power" && m.relation != "uniform-scale")
                fail(*f, fmt::format("'factor' is for light-power and uniform-scale, not {}",
                                     m.relation));
            m.factor = number(*f, "factor");
            // A factor beyond the format's own scale limits would be refused by the loader in
            // a scene file; the same bounds hold for a derived scene.
            if (!(m.factor >= k_min_scale && m.factor <= k_max_scale))
                fail(*f, fmt::format("'factor' must be in [{}, {}], got {}", k_min_scale,
                                     k_max_scale, number_text(m.factor)));
        }
        if (m.relation == "translation") {
            const toml::node& o = required(t, "offset", context);
            m.offset = vec3(o, "offset");
            if (length(m.offset) > k_max_extent)
                fail(o, fmt::format("'offset' is longer than the format's extent limit {}",
                                    k_max_extent));
        } else if (const toml::node* o = t.get("offset")) {
            fail(*o, "'offset' is for translation");
        }
        read_mirror_keys(t, m);
        if (const toml::node* w = t.get("expect_weight")) {
            m.expect_weight = number(*w, "expect_weight");
            if (!std::isfinite(*m.expect_weight))
                fail(*w, "'expect_weight' must be a finite number");
        }
        std::vector<SourceLoc> locs;
        if (const toml::node* o = t.get("methods")) m.methods = name_list(*o, "methods", locs);
        if (const toml::node* o = t.get("oracles")) m.oracles = name_list(*o, "oracles", locs);
        const toml::node& tol = required(t, "tolerance", context);
        m.tolerance = read_tolerance_table(table(tol, "tolerance", "{ metric, max, why }"),
                                           fmt::format("{} tolerance", context));
        return m;
    }

    /// [[check.metamorphic]] `axis` (required for mirror) and `flip` (mirror only).
    void read_mirror_keys(const toml::table& t, MetamorphicSpec& m) const {
        const bool mirror = m.relation == "mirror";
        if (mirror) {
            static const KeyList axes = {"x", "y", "z"};
            m.axis = int(choice(required(t, "axis", "mirror"), "axis", axes)[0] - 'x');
        } else if (const toml::node* a = t.get("axis")) {
            fail(*a, "'axis' is for mirror");
        }
        if (const toml::node* f = t.get("flip")) {
            if (!mirror) fail(*f, "'flip' is for mirror");
            m.flip = boolean(*f, "flip");
        }
    }

    /// "knob=value" strings (sweep: "knob=v1,v2,..."); the planner checks the knob names and
    /// the method the values.
    std::vector<SettingValue> knob_strings(const toml::node& n, std::string_view what,
                                           bool sweep) const {
        const toml::array* a = n.as_array();
        if (!a)
            fail(n, fmt::format("'{}' must be an array of strings, got {}", what, type_name(n)));
        std::vector<SettingValue> out;
        for (size_t i = 0; i < a->size(); ++i) {
            const toml::node& e = *a->get(i);
            SettingValue v;
            v.text = string(e, fmt::format("{}[{}]", what, i));
            v.loc = loc(e);
            const size_t eq = v.text.find('=');
            const bool shaped = eq != std::string::npos && eq > 0 && eq + 1 < v.text.size() &&
                                valid_name(v.text.substr(0, eq), true);
            if (!shaped)
                fail(e, fmt::format("'{}' entry '{}' must be \"{}\"", what, v.text,
                                    sweep ? "knob=v1,v2,..." : "knob=value"));
            if (sweep) {
                const std::string values = v.text.substr(eq + 1);
                if (values.front() == ',' || values.back() == ',' ||
                    values.find(",,") != std::string::npos)
                    fail(e, fmt::format("'{}' entry '{}' has an empty value", what, v.text));
            }
            out.push_back(std::move(v));
        }
        return out;
    }

    StudySpec read_study(const toml::table& t, const std::string& context) const {
        check_keys(t,
                   {"method", "oracle", "figure", "quality", "sweep", "set", "truth_set", "why",
                    "repeat", "seeds", "expect_order", "expect_axis", "expect_against"},
                   context);
        StudySpec s;
        s.loc = loc(t.source());
        const toml::node* method = t.get("method");
        const toml::node* oracle = t.get("oracle");
        if (method && oracle)
            fail(*oracle,
                 fmt::format("{} names both 'method' and 'oracle': a study measures one of them",
                             context));
        if (!method && !oracle)
            fail(loc(t.source()),
                 fmt::format("missing required key 'method' (or 'oracle') in {}", context));
        const toml::node& m = method ? *method : *oracle;
        const char* what = method ? "method" : "oracle";
        s.is_oracle = oracle != nullptr;
        s.method = string(m, what);
        if (!valid_name(s.method, true))
            fail(m, fmt::format("'{}' '{}' is not a valid name ({})", what, s.method,
                                element_name_pattern));
        s.method_loc = loc(m);
        if (const toml::node* n = t.get("figure")) {
            s.figure = string(*n, "figure");
            if (!valid_name(s.figure, true))
                fail(*n, fmt::format("'figure' '{}' is not a valid name ({})", s.figure,
                                     element_name_pattern));
        }
        if (const toml::node* n = t.get("quality")) {
            s.quality = string(*n, "quality");
            if (s.quality != "ci" && s.quality != "full")
                fail(*n,
                     fmt::format("'quality' must be \"ci\" or \"full\", got \"{}\"", s.quality));
        }
        const toml::node& sw = required(t, "sweep", context);
        s.sweeps = knob_strings(sw, "sweep", true);
        if (s.sweeps.empty()) fail(sw, "'sweep' must name at least one knob=v1,v2,...");
        if (const toml::node* n = t.get("set")) s.sets = knob_strings(*n, "set", false);
        if (const toml::node* n = t.get("truth_set"))
            s.truth_sets = knob_strings(*n, "truth_set", false);
        if (const toml::node* w = t.get("why")) s.why = reason(*w, "why");
        // Each timed run costs a render: 1..100 covers "time it more than once" without letting
        // a typo make a nightly run take hours.
        if (const toml::node* n = t.get("repeat")) s.repeat = int(integer_in(*n, "repeat", 1, 100));
        if (const toml::node* n = t.get("seeds")) s.seeds = int(integer_in(*n, "seeds", 1, 100));
        if (const toml::node* n = t.get("expect_order")) {
            const toml::array* a = n->as_array();
            if (!a || a->size() != 2)
                fail(*n,
                     fmt::format("'expect_order' must be an array [lo, hi] of 2 numbers, got {}",
                                 a ? fmt::format("{} elements", a->size()) : type_name(*n)));
            const double lo = number(*a->get(0), "expect_order[0]");
            const double hi = number(*a->get(1), "expect_order[1]");
            if (!(lo <= hi))
                fail(*n, fmt::format("'expect_order' [{}, {}]: lo must be <= hi", lo, hi));
            s.expect_order = std::array<double, 2>{lo, hi};
            s.expect_loc = loc(*n);
            if (!t.get("why"))
                fail(*n, "'expect_order' needs 'why': every expected range needs its derivation");
        }
        if (const toml::node* n = t.get("expect_axis")) s.expect_axis = string(*n, "expect_axis");
        if (const toml::node* n = t.get("expect_against")) {
            s.expect_against = string(*n, "expect_against");
            if (s.expect_against != "knob" && s.expect_against != "time")
                fail(*n, fmt::format("'expect_against' must be \"knob\" or \"time\", got \"{}\"",
                                     s.expect_against));
        }
        if ((t.get("expect_axis") || t.get("expect_against")) && !s.expect_order)
            fail(loc(t.source()), "'expect_axis' and 'expect_against' go with 'expect_order'");
        return s;
    }

    Probe read_probe(const toml::table& t, const std::string& context) const {
        check_keys(t, {"pixel", "value", "rel_tol", "abs_tol", "why"}, context);
        Probe p;
        p.loc = loc(t.source());
        std::tie(p.x, p.y) = probe_pixel(required(t, "pixel", context));
        p.value = colour(required(t, "value", context), "value");
        p.rel_tol = k_default_probe_rel_tol;
        if (const toml::node* r = t.get("rel_tol")) p.rel_tol = non_negative(*r, "rel_tol");
        if (const toml::node* r = t.get("abs_tol")) p.abs_tol = non_negative(*r, "abs_tol");
        const toml::node* why = t.get("why");
        if (!why)
            fail(loc(t.source()),
                 fmt::format("missing required key 'why' in {}: every tolerance needs a reason",
                             context));
        p.why = reason(*why, "why");
        return p;
    }

    /// A probe's `pixel` [i, j], inside the image.
    std::pair<int, int> probe_pixel(const toml::node& px) const {
        const toml::array* a = px.as_array();
        if (!a || a->size() != 2)
            fail(px, fmt::format("'pixel' must be an array of 2 integers [i, j], got {}",
                                 a ? fmt::format("{} elements", a->size()) : type_name(px)));
        const int64_t x = integer(*a->get(0), "pixel[0]");
        const int64_t y = integer(*a->get(1), "pixel[1]");
        if (x < 0 || x >= m_image.width || y < 0 || y >= m_image.height)
            fail(px,
                 fmt::format(
                     "probe pixel [{}, {}] is outside the {}x{} image (i in 0..{}, j in 0..{})", x,
                     y, m_image.width, m_image.height, m_image.width - 1, m_image.height - 1));
        return {int(x), int(y)};
    }

    double non_negative(const toml::node& n, std::string_view what) const {
        const double v = number(n, what);
        if (v < 0) fail(n, fmt::format("'{}' must be >= 0, got {}", what, number_text(v)));
        return v;
    }

    Tolerance read_tolerance(const toml::key& key, const toml::node& value) const {
        const std::string pair(key.str());
        const size_t colon = pair.find(':');
        const bool shaped =
            colon != std::string::npos && pair.find(':', colon + 1) == std::string::npos &&
            valid_name(pair.substr(0, colon), true) && valid_name(pair.substr(colon + 1), true);
        if (!shaped)
            fail(key,
                 fmt::format("tolerance key '{}' must be \"method:oracle\" or \"method:golden\"",
                             pair));
        Tolerance tol = read_tolerance_table(table(value, pair, "{ metric, max, why }"),
                                             fmt::format("[check.tolerance] \"{}\"", pair));
        tol.key_loc = loc(key.source());
        return tol;
    }

    /// { metric, max | min, threshold, why }: one tolerance, wherever it is written.
    Tolerance read_tolerance_table(const toml::table& t, const std::string& context) const {
        Tolerance tol;
        tol.loc = loc(t.source());
        const toml::node& metric = required(t, "metric", context);
        tol.metric = choice(metric, "metric", k_metrics);
        const bool higher_better = contains(k_higher_is_better, tol.metric);
        KeyList allowed = {"metric", "why", higher_better ? "min" : "max"};
        if (tol.metric == "fraction_over") allowed.push_back("threshold");
        // A bound of the wrong direction is explained, not just listed as unknown: "psnr max 40"
        // would pass every image worse than 40 dB.
        if (const toml::node* mx = t.get("max"); mx && higher_better)
            fail(loc(t.find("max")->first.source()),
                 fmt::format(
                     "{} is higher-is-better: give 'min' (the lowest acceptable value), not 'max'",
                     tol.metric));
        if (const toml::node* mn = t.get("min"); mn && !higher_better)
            fail(loc(t.find("min")->first.source()),
                 fmt::format(
                     "'min' is only for higher-is-better metrics (psnr, ssim); {} takes 'max'",
                     tol.metric));
        check_keys(t, allowed, context);
        const std::string_view bound = higher_better ? "min" : "max";
        const toml::node* b = t.get(bound);
        if (!b)
            fail(loc(t.source()), fmt::format("missing required key '{}' in {}", bound, context));
        tol.max = number(*b, bound);
        tol.is_min = higher_better;
        if (tol.metric == "ssim" && !(tol.max >= -1 && tol.max <= 1))
            fail(*b, fmt::format("ssim 'min' must be in [-1, 1], got {}", number_text(tol.max)));
        if (!higher_better && tol.max < 0)
            fail(*b, fmt::format("'max' must be >= 0 (an error metric is never negative), got {}",
                                 number_text(tol.max)));
        if (tol.metric == "fraction_over") {
            if (tol.max > 1)
                fail(*b,
                     fmt::format("fraction_over 'max' is a fraction of pixels in [0, 1], got {}",
                                 number_text(tol.max)));
            const toml::node& th = required(t, "threshold", context);
            tol.threshold = non_negative(th, "threshold");
        }
        const toml::node* why = t.get("why");
        if (!why)
            fail(loc(t.source()),
                 fmt::format("missing required key 'why' in {}: every tolerance needs a reason",
                             context));
        tol.why = reason(*why, "why");
        return tol;
    }

    /// A knob value kept as text; the method that owns the knob parses and checks it.
    SettingValue setting(const toml::key& key, const toml::node& v) const {
        if (!valid_name(key.str(), true))
            fail(key,
                 fmt::format("setting name '{}' must match {}", key.str(), element_name_pattern));
        SettingValue s;
        s.loc = loc(v);
        if (const auto* str = v.as_string())
            s.text = str->get();
        else if (const auto* i = v.as_integer())
            s.text = std::to_string(i->get());
        else if (v.is_floating_point())
            s.text = number_text(number(v, key.str()));
        else if (const auto* b = v.as_boolean())
            s.text = b->get() ? "true" : "false";
        else
            fail(v, fmt::format("setting '{}' must be a string, integer, float or boolean, got {}",
                                key.str(), type_name(v)));
        return s;
    }

    std::string m_display; ///< the scene file as named in diagnostics
    fs::path m_folder;     ///< its folder as given
    fs::path m_root;       ///< the folder, canonical (computed when a path first needs it)
    ImageSpec m_image;
    int m_lights = 0; ///< the scene's light count, for [[check.metamorphic]] superposition
    const Scene* m_scene = nullptr; ///< the scene read so far, for [[check.breakpoint]] targets
    std::vector<Diagnostic> m_warnings;
    double m_camera_reach = 0;              ///< largest |coordinate| of the camera position
    std::vector<SourceLoc> m_emission_locs; ///< per material: its `emission` value, if given
    std::map<fs::path, std::shared_ptr<const Texture>> m_textures; ///< one decode per file
    int64_t m_texture_bytes = 0; ///< decoded so far, against the scene's budget
    int64_t m_triangles = 0;     ///< tessellated so far, against the scene's limit
};

/// "Error while parsing key-value pair: expected value" -> "TOML syntax error in key-value
/// pair: expected value" (the Diagnostic already says "error:").
std::string syntax_message(std::string_view description) {
    constexpr std::string_view prefix = "Error while parsing ";
    std::string d = printable(description);
    if (d.rfind(prefix, 0) == 0) return "TOML syntax error in " + d.substr(prefix.size());
    return "TOML syntax error: " + d;
}

} // namespace

Expected<Scene> load_scene_from_string(std::string_view text, const std::filesystem::path& file) {
    const std::string display = file.string();
    fs::path folder = file.parent_path();
    if (folder.empty()) folder = ".";
    toml::table root;
    try {
        root = toml::parse(text, display);
    } catch (const toml::parse_error& e) {
        const auto& b = e.source().begin;
        return make_error(SourceLoc{display, int(b.line), int(b.column)},
                          syntax_message(e.description()));
    }
    try {
        Loader loader(display, folder);
        Scene scene = loader.load(root);
        scene.file = file;
        scene.folder = folder;
        return scene;
    } catch (const LoadFailure& f) {
        return f.diagnostic;
    }
}

Expected<Scene> load_scene(const std::filesystem::path& file) {
    std::error_code ec;
    if (!fs::is_regular_file(file, ec))
        return io_error(file.string(), "scene file not found (or not a regular file)");
    std::ifstream in(file, std::ios::binary);
    if (!in) return io_error(file.string(), "cannot open scene file");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) return io_error(file.string(), "cannot read scene file");
    return load_scene_from_string(text.str(), file);
}

} // namespace cl
