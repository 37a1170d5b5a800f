#include "core/scene/method.h"

#include "core/scene/limits.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>

namespace cl {

namespace {
Diagnostic bad_value(const SettingValue& v, const std::string& k, const std::string& what) {
    return make_error(v.loc, fmt::format("knob '{}' = '{}': {}", k, v.text, what));
}
} // namespace

Expected<int64_t> Options::get_int(const std::string& k, int64_t fallback, int64_t min,
                                   int64_t max) const {
    auto it = values.find(k);
    if (it == values.end()) return fallback;
    const std::string& t = it->second.text;
    int64_t v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size())
        return bad_value(it->second, k, "expected an integer");
    if (v < min || v > max)
        return bad_value(it->second, k, fmt::format("must be in [{}, {}]", min, max));
    return v;
}

Expected<double> Options::get_double(const std::string& k, double fallback, double min,
                                     double max) const {
    auto it = values.find(k);
    if (it == values.end()) return fallback;
    const std::string& t = it->second.text;
    double v = 0;
    auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || p != t.data() + t.size() || !std::isfinite(v))
        return bad_value(it->second, k, "expected a finite number");
    if (v < min || v > max)
        return bad_value(it->second, k, fmt::format("must be in [{}, {}]", min, max));
    return v;
}

Expected<std::string> Options::get_choice(const std::string& k, const std::string& fallback,
                                          const std::vector<std::string>& choices) const {
    auto it = values.find(k);
    if (it == values.end()) return fallback;
    for (const auto& c : choices)
        if (c == it->second.text) return c;
    return bad_value(it->second, k, fmt::format("expected one of: {}", fmt::join(choices, ", ")));
}

namespace {

/// A pixel_samples knob's value against the work limit: pixels x samples per pixel.
Status check_pixel_samples(const Knob& knob, const Options& options, const ImageSpec& image) {
    const auto it = options.values.find(knob.name);
    const std::string& text = it != options.values.end() ? it->second.text : knob.default_value;
    int64_t spp = 0;
    const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), spp);
    if (ec != std::errc() || p != text.data() + text.size() || spp < 1) return Ok{};
    const int64_t pixels = int64_t(image.width) * image.height;
    // Compared by division: pixels x spp may overflow int64 for a hostile value.
    if (spp <= k_max_pixel_samples / std::max<int64_t>(pixels, 1)) return Ok{};
    const SettingValue used = it != options.values.end() ? it->second : SettingValue{text, {}};
    return bad_value(used, knob.name,
                     fmt::format("{} x {} pixels x {} samples = {:.3g} pixel samples: over the "
                                 "work limit of {} (2^30, ~30 min of path tracing on 2 cores)",
                                 image.width, image.height, spp, double(pixels) * double(spp),
                                 k_max_pixel_samples));
}

} // namespace

Status check_knobs(const Method& method, const Options& options, const ImageSpec* image) {
    const auto knobs = method.knobs();
    if (auto parsed = parse_knobs(method.name(), knobs, options); !parsed) return parsed.error();
    if (image)
        for (const Knob& kn : knobs)
            if (kn.kind == KnobKind::pixel_samples)
                if (Status s = check_pixel_samples(kn, options, *image); !s) return s;
    return Ok{};
}

Status check_renderable(const Method& method, const Scene& scene, const Options& options) {
    if (Status k = check_knobs(method, options, &scene.image); !k) return k;
    const auto why = method.unsupported(scene);
    if (why.empty()) return Ok{};
    Diagnostic d = make_error(SourceLoc{scene.file.string(), 0, 0},
                              method.name() + " cannot render this scene: " + why.front());
    for (size_t i = 1; i < why.size(); ++i)
        d.notes.push_back(why[i]);
    return d;
}

void object_reasons(const Scene& scene, std::vector<std::string>& why,
                    const std::function<void(size_t, const Object&, int, bool)>& check) {
    if (scene.ambient_occlusion)
        why.push_back("the scene asks for ambient occlusion ([ambient_occlusion]); this method "
                      "renders radiance (the `ao` method renders ambient occlusion)");
    std::vector<bool> seen(scene.materials.size(), false);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        const int mi = scene.material_index_of(o);
        if (mi < 0) {
            why.push_back(fmt::format("object {} uses unknown material '{}'", i, o.material));
            continue;
        }
        const bool first_use = !seen[size_t(mi)];
        seen[size_t(mi)] = true;
        check(i, o, mi, first_use);
        if (const auto* mesh = std::get_if<Mesh>(&o.shape); mesh && !mesh->data)
            why.push_back(fmt::format("object {}: mesh '{}' was not loaded", i, mesh->file));
    }
}

} // namespace cl
