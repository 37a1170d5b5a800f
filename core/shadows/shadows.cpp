#include "core/shadows/shadows.h"

#include <fmt/format.h>

#include <cmath>

namespace cl::shadows {

namespace {
// Every bias model adds this constant, in units of the light's far depth: 2^-20 = 8 ulps of a
// float depth at the far plane, enough for the float rounding of stored and receiver depths and
// no more (SM-3: receiver-plane bias needs only rounding cover).
constexpr double k_constant_bias_of_far = 0x1p-20;
constexpr int k_max_map_size = 8192; // 8192^2 float texels = 256 MiB a face (6 for a cube map)
constexpr int k_max_pcf = 64;        // 64 x 64 = 4096 depth taps per shaded sample: the cost bound
} // namespace

std::vector<Knob> shadow_knobs() {
    return {
        Knob::choice("shadows", {"none", "map", "volume", "planar"}, "map",
                     "shadow technique for lights that cast shadows"),
        Knob::integer("map_size", 1, k_max_map_size, "2048", "shadow-map texels per face side")
            .with_unit("texels")
            .costly(),
        Knob::choice("bias", {"constant", "slope", "normal", "receiver"}, "slope",
                     "shadow-map depth bias model"),
        Knob::integer("pcf", 1, k_max_pcf, "1",
                      "PCF filter width in texels (1: nearest texel, no filtering)")
            .with_unit("texels"),
        Knob::choice("soft", {"off", "pcss"}, "off",
                     "percentage-closer soft shadows for area lights"),
    };
}

ShadowSettings shadow_settings_from(const KnobValues& k) {
    ShadowSettings s;
    const std::string& tech = k.choice("shadows");
    s.technique = tech == "none"     ? Technique::none
                  : tech == "volume" ? Technique::volume
                  : tech == "planar" ? Technique::planar
                                     : Technique::map;
    s.map_size = int(k.integer("map_size"));
    const std::string& bias = k.choice("bias");
    s.bias.model = bias == "constant"   ? BiasModel::constant
                   : bias == "normal"   ? BiasModel::normal
                   : bias == "receiver" ? BiasModel::receiver
                                        : BiasModel::slope;
    s.bias.slope_scale = 1.0;
    s.bias.normal_texels = 1.0;
    const int64_t pcf = k.integer("pcf");
    s.filter.kind = pcf == 1 ? FilterKind::nearest : FilterKind::pcf;
    s.filter.width = double(pcf);
    // Slope-scaled bias under a box PCF of width w: the taps' texel centres lie up to (w + 1) / 2
    // texels from the lookup per axis, so a plane's depth differs from the receiver's by up to
    // max_slope (|dx| + |dy|) <= (w + 1) max_slope; one texel-slope (nearest: |dx|, |dy| <= 1/2)
    // leaves the outer taps in acne (measured: mean |dV| 0.15 at pcf 3 on box-on-plane).
    if (pcf > 1) s.bias.slope_scale = double(pcf) + 1.0;
    if (k.choice("soft") == "pcss") s.filter.kind = FilterKind::pcss;
    return s;
}

Expected<ShadowSettings> parse_shadow_settings(const Options& options) {
    const std::vector<Knob> knobs = shadow_knobs();
    Options mine; // only the shadow knobs: the options may hold every raster knob
    for (const auto& [name, v] : options.values)
        if (find_knob(knobs, name)) mine.values[name] = v;
    Expected<KnobValues> k = parse_knobs("raster", knobs, mine);
    if (!k) return k.error();
    return shadow_settings_from(*k);
}

Expected<std::vector<LightShadowMap>> prepare_shadow_maps(const Scene& scene,
                                                          const std::vector<TriangleMesh>& meshes,
                                                          const ShadowSettings& settings) {
    std::vector<LightShadowMap> out;
    const Bounds3 bounds = bounds_of(meshes);
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& light = scene.lights[i];
        if (!light.shadows) continue;
        Expected<LightView> view = light_view_for(light, bounds);
        if (!view) return view.error();
        out.push_back({int(i), ShadowMap(std::move(*view), settings.map_size)});
    }
    return out;
}

FilterSettings filter_for(const Scene& scene, const LightShadowMap& m, const ShadowSettings& s) {
    return filter_for(scene, m.light, s);
}

FilterSettings filter_for(const Scene& scene, int light_index, const ShadowSettings& s) {
    FilterSettings f = s.filter;
    if (f.kind != FilterKind::pcss) return f;
    const Light& light = scene.lights.at(size_t(light_index));
    if (const auto* area = std::get_if<AreaLight>(&light.shape)) {
        f.light_width = std::sqrt(length(cross(area->u, area->v)));
        return f;
    }
    f.kind = f.width > 1 ? FilterKind::pcf : FilterKind::nearest;
    return f;
}

BiasSettings bias_for(const ShadowMap& map, const ShadowSettings& settings) {
    BiasSettings b = settings.bias;
    b.constant = k_constant_bias_of_far * map.face(0).far;
    return b;
}

} // namespace cl::shadows
