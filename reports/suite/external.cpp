#include "reports/suite/external.h"

#include "core/base/hash.h"
#include "core/image/image_io.h"
#include "oracles/common/cache.h"
#include "oracles/common/process.h"
#include "oracles/common/scene_json.h"
#include "oracles/common/textures.h"
#include "oracles/povray/povray.h"
#include "oracles/povray/sdl.h"
#include "reports/suite/outputs.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>

namespace cl {

namespace fs = std::filesystem;

namespace {

/// A timeout longer than this is a typo more likely than a wish: full-quality POV-Ray, the
/// slowest oracle, gets 1800 s (oracles/povray/povray.cpp).
constexpr double k_max_timeout_seconds = 3600.0;

SourceLoc loc_of(const fs::path& file, const toml::node& n) {
    return SourceLoc{file.string(), int(n.source().begin.line), int(n.source().begin.column)};
}

Diagnostic bad(const fs::path& file, const toml::node& n, const std::string& message) {
    return make_error(loc_of(file, n), message);
}

Expected<std::vector<std::string>> read_command(const fs::path& file, const toml::node& n) {
    const toml::array* a = n.as_array();
    if (!a || a->empty())
        return bad(file, n, "command must be a non-empty array of strings (program, arguments)");
    std::vector<std::string> argv;
    for (const toml::node& e : *a) {
        if (!e.is_string()) return bad(file, e, "command: every element must be a string");
        argv.push_back(e.as_string()->get());
    }
    bool writes = false;
    for (const std::string& s : argv)
        writes = writes || s.find("{output}") != std::string::npos;
    if (!writes) return bad(file, n, "command must name its output EXR with {output}");
    return argv;
}

/// One [renderer.NAME] table.
Expected<ExternalRendererSpec> read_renderer(const fs::path& file, const std::string& name,
                                             const toml::node& node) {
    const toml::table* t = node.as_table();
    if (!t) return bad(file, node, fmt::format("renderer.{} must be a table", name));
    ExternalRendererSpec spec;
    spec.name = name;
    spec.where = loc_of(file, node);
    spec.dir = fs::absolute(file).parent_path();
    for (const auto& [key, value] : *t) {
        const std::string k(key.str());
        if (k == "command") {
            auto argv = read_command(file, value);
            if (!argv) return argv.error();
            spec.command = std::move(*argv);
        } else if (k == "input") {
            const auto v = value.value<std::string>();
            if (!v || (*v != "json" && *v != "povray"))
                return bad(file, value, "input must be \"json\" or \"povray\" (the export read)");
            spec.input = *v;
        } else if (k == "timeout") {
            const auto v = value.value<double>();
            if (!v || !std::isfinite(*v) || *v <= 0 || *v > k_max_timeout_seconds)
                return bad(
                    file, value,
                    fmt::format("timeout must be seconds in (0, {}]", k_max_timeout_seconds));
            spec.timeout_seconds = *v;
        } else if (k == "description") {
            const auto v = value.value<std::string>();
            if (!v) return bad(file, value, "description must be a string");
            spec.description = *v;
        } else {
            return bad(
                file, value,
                fmt::format("unknown key '{}' (keys: command, input, timeout, description)", k));
        }
    }
    if (spec.command.empty())
        return bad(file, node, fmt::format("renderer.{} has no command", name));
    if (spec.input.empty()) return bad(file, node, fmt::format("renderer.{} has no input", name));
    return spec;
}

/// A name that can be a method, a cache folder and a file name: [a-z0-9_-], a letter first.
bool good_name(const std::string& n) {
    if (n.empty() || n.size() > 64 || !std::islower(static_cast<unsigned char>(n[0]))) return false;
    for (char c : n)
        if (!std::islower(static_cast<unsigned char>(c)) &&
            !std::isdigit(static_cast<unsigned char>(c)) && c != '-' && c != '_')
            return false;
    return true;
}

} // namespace

Expected<std::vector<ExternalRendererSpec>> load_renderers(const fs::path& file) {
    std::ifstream f(file);
    if (!f) return io_error(file.string(), "cannot read the renderers file");
    std::stringstream text;
    text << f.rdbuf();
    toml::table root;
    try {
        root = toml::parse(text.str(), file.string());
    } catch (const toml::parse_error& e) {
        return make_error(
            SourceLoc{file.string(), int(e.source().begin.line), int(e.source().begin.column)},
            std::string(e.description()));
    }
    std::vector<ExternalRendererSpec> specs;
    for (const auto& [key, value] : root) {
        if (key.str() != "renderer" || !value.is_table())
            return bad(file, value,
                       fmt::format("unknown table '{}' (expected [renderer.NAME])", key.str()));
        for (const auto& [name, node] : *value.as_table()) {
            if (!good_name(std::string(name.str())))
                return bad(file, node,
                           fmt::format("renderer name '{}': use a-z, 0-9, '-' and '_', a letter "
                                       "first, at most 64",
                                       name.str()));
            auto spec = read_renderer(file, std::string(name.str()), node);
            if (!spec) return spec.error();
            specs.push_back(std::move(*spec));
        }
    }
    return specs;
}

namespace {

class ExternalMethod final : public Method {
  public:
    ExternalMethod(ExternalRendererSpec spec, OracleConfig config)
        : m_spec(std::move(spec)), m_config(std::move(config)) {}
    std::string name() const override { return m_spec.name; }
    std::string description() const override {
        return m_spec.description.empty()
                   ? fmt::format("external renderer reading the {} export", m_spec.input)
                   : m_spec.description;
    }
    std::vector<Knob> knobs() const override { return {}; }
    std::vector<std::string> unsupported(const Scene& scene) const override {
        return m_spec.input == "povray" ? povray_unsupported(scene) : std::vector<std::string>{};
    }
    std::vector<Pass> passes(const Scene&) const override {
        return {Pass{"external render", true,
                     fmt::format("{} on the {} export", m_spec.command[0], m_spec.input)}};
    }
    Expected<RenderResult> render(const Scene& scene, const Options& options) const override;

  private:
    /// The export's text and the textures it names.
    Expected<std::string> export_text(const Scene& scene) const;
    std::vector<std::string> argv(const fs::path& input, const fs::path& output,
                                  const Scene& scene) const;
    ExternalRendererSpec m_spec;
    OracleConfig m_config;
};

Expected<std::string> ExternalMethod::export_text(const Scene& scene) const {
    if (m_spec.input == "json")
        return scene_to_json(scene).dump(2, ' ', false, nlohmann::json::error_handler_t::replace);
    auto so = povray_sdl_options(scene, Quality::ci);
    if (!so) return so.error();
    return write_sdl(scene, *so).text;
}

std::vector<std::string> ExternalMethod::argv(const fs::path& input, const fs::path& output,
                                              const Scene& scene) const {
    const std::vector<std::pair<std::string, std::string>> values = {
        {"{input}", input.string()},
        {"{output}", output.string()},
        {"{width}", std::to_string(scene.image.width)},
        {"{height}", std::to_string(scene.image.height)},
        {"{dir}", m_spec.dir.string()}};
    std::vector<std::string> out;
    for (std::string arg : m_spec.command) {
        for (const auto& [from, to] : values)
            for (size_t at = arg.find(from); at != std::string::npos;
                 at = arg.find(from, at + to.size()))
                arg.replace(at, from.size(), to);
        out.push_back(std::move(arg));
    }
    return out;
}

/// What decides the pixels besides the export: the command, and the content of every file it
/// names (a wrapper script edited is a new key).
std::map<std::string, std::string> key_settings(const std::vector<std::string>& argv,
                                                const Scene& scene) {
    std::map<std::string, std::string> s;
    s["size"] = fmt::format("{}x{}", scene.image.width, scene.image.height);
    for (size_t k = 0; k < argv.size(); ++k) {
        s[fmt::format("arg{}", k)] = argv[k];
        std::error_code ec;
        if (fs::is_regular_file(argv[k], ec)) {
            std::ifstream f(argv[k], std::ios::binary);
            std::stringstream text;
            text << f.rdbuf();
            s[fmt::format("arg{}:sha256", k)] = sha256_hex(text.str());
        }
    }
    for (const OracleTexture& t : premultiplied_textures(scene))
        s["texture:" + t.file] = texels_hash(t.image);
    return s;
}

RenderResult result_of(const Reference& ref, const ExternalRendererSpec& spec,
                       const std::vector<std::string>& argv) {
    RenderResult r;
    r.image = ref.image;
    r.wall_seconds = ref.provenance.wall_seconds;
    r.settings["command"] = fmt::format("{}", fmt::join(argv, " "));
    r.settings["input"] = spec.input;
    r.settings["cache_hit"] = ref.provenance.cache_hit ? "true" : "false";
    return r;
}

} // namespace

Expected<RenderResult> ExternalMethod::render(const Scene& scene, const Options& options) const {
    if (Status s = check_renderable(*this, scene, options); !s) return s.error();
    Expected<std::string> text = export_text(scene);
    if (!text) return text.error();
    // A work folder of this host, process and thread: cells of one run render at once.
    const TempPath work(fs::temp_directory_path() /
                        fmt::format("crosslight-{}-{}", m_spec.name, writer_id()));
    const fs::path input = work.path() / (m_spec.input == "json" ? "scene.json" : "scene.pov");
    const fs::path output = work.path() / "out.exr";
    // The key uses the work folder's fixed names, not its per-process path.
    const std::vector<std::string> shown =
        argv("scene" + input.extension().string(), "out.exr", scene);
    const std::vector<std::string> args = argv(input, output, scene);
    const std::string key = reference_key(*text, "external", key_settings(shown, scene));
    const std::string cache_name = "external-" + m_spec.name;
    const std::optional<ReferenceCache> cache = oracle_cache(m_config);
    if (auto hit = cached_reference(cache, m_config, cache_name, key))
        return result_of(*hit, m_spec, shown);
    fs::remove_all(work.path()); // left by a killed run with our host and pid
    if (Status s = make_folders(work.path()); !s) return s.error();
    if (Status s = write_oracle_textures(premultiplied_textures(scene), work.path()); !s)
        return s.error();
    if (Status s = write_text_atomic(input, *text); !s) return s.error();
    ProcessSpec spec;
    spec.argv = args;
    spec.work_dir = work.path();
    spec.timeout_seconds =
        m_config.timeout_seconds > 0 ? m_config.timeout_seconds : m_spec.timeout_seconds;
    Expected<ProcessResult> run = run_process(spec);
    if (!run) return run.error();
    if (run->exit_code != 0 || run->signal != 0) return process_failure(m_spec.name, *run);
    std::error_code ec;
    if (!fs::is_regular_file(output, ec))
        return make_error(SourceLoc{},
                          fmt::format("{}: exited 0 but wrote no {{output}} EXR\n{}", m_spec.name,
                                      log_tail(run->log)),
                          ErrorKind::tool);
    Expected<Image> img = read_image(output.string());
    if (!img) return img.error();
    Reference ref;
    ref.image = Image(img->width(), img->height(), 3);
    for (int y = 0; y < img->height(); ++y)
        for (int x = 0; x < img->width(); ++x)
            ref.image.set_rgb(x, y, img->rgb(x, y));
    ref.provenance.tool = m_spec.name;
    ref.provenance.version = "external";
    ref.provenance.settings = key_settings(shown, scene);
    ref.provenance.input_hash = sha256_hex(*text);
    ref.provenance.wall_seconds = run->wall_seconds;
    ref.provenance.log = run->log;
    store_reference(cache, cache_name, key, ref);
    return result_of(ref, m_spec, shown);
}

std::unique_ptr<Method> make_external_method(ExternalRendererSpec spec,
                                             const OracleConfig& config) {
    return std::make_unique<ExternalMethod>(std::move(spec), config);
}

} // namespace cl
