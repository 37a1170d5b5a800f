#pragma once
/// What the raster method calls: its shadow knobs, parsed settings, and one shadow map per
/// shadow-casting light, ready for the depth-only pass. The exact definitions of every technique
/// as raster draws them (depth pass, bias, PCF taps, stencil ops, planar receivers: the contract
/// with the OpenGL twin) are at the top of core/raster/shadow_pass.h. See shadow_map.h (maps, bias,
/// filters), shadow_volume.h (stencil volumes) and planar.h (projection shadows) for the
/// techniques.
///
/// Use from the raster method:
///   1. knobs():   append shadow_knobs() (shadows, map_size, bias, pcf, soft: ARCHITECTURE.md "Methods and knobs").
///   2. render():  ShadowSettings s = shadow_settings_from(knob_values(...)) (raster's parsed
///                 knobs), or parse_shadow_settings(options) (bad_input on bad values)
///                 maps = prepare_shadow_maps(scene, world_meshes, s)  (bad_input, light's loc)
///                 for each map: raster::fill_shadow_map(map, meshes) (render_depth per face,
///                   then store_window; or fill_by_ray_casting(map, meshes) as the reference);
///                 per shaded sample: shadow_visibility(map, p, n, s.bias, s.filter) multiplies
///                   that light's direct term.

#include "core/base/diagnostics.h"
#include "core/scene/method.h"
#include "core/scene/scene.h"
#include "core/shadows/shadow_map.h"

#include <string>
#include <vector>

namespace cl::shadows {

enum class Technique { none, map, volume, planar };

struct ShadowSettings {
    Technique technique = Technique::map;
    int map_size = 2048;
    BiasSettings bias;     ///< model from `bias`; constants below
    FilterSettings filter; ///< `pcf` width (1 = nearest), or PCSS with `soft = pcss`
};

/// The declarations (raster's knobs): shadows = none|map|volume|planar (map) · map_size = N
/// (2048) · bias = constant|slope|normal|receiver (slope) · pcf = N texels (1: none) ·
/// soft = off|pcss (off).
std::vector<Knob> shadow_knobs();

/// The settings from the parsed knobs above (values that include them, e.g. raster's).
ShadowSettings shadow_settings_from(const KnobValues& knobs);

/// Parses the knobs above out of `options` (other names are ignored) as raster's knobs. Bias constants (documented in shadows.cpp): slope scale 1 texel of
/// depth slope (pcf + 1 with pcf > 1: the kernel's outer taps), normal offset 1 texel, and a
/// constant of 2^-20 of the light's far depth (8 ulps of float depth) under every model.
Expected<ShadowSettings> parse_shadow_settings(const Options& options);

/// A light's map, with the index of the light in scene.lights.
struct LightShadowMap {
    int light = -1;
    ShadowMap map;
};

/// One empty map per light with shadows = true, its view fitted to the bounds of all meshes
/// (world space). Area lights use PCSS's perspective view (and light_width = sqrt(area) when
/// soft = pcss). Fails (bad_input at the light's loc) where no view can be made.
Expected<std::vector<LightShadowMap>> prepare_shadow_maps(const Scene& scene,
                                                          const std::vector<TriangleMesh>& meshes,
                                                          const ShadowSettings& settings);

/// The filter for a map's light: PCSS needs a light size, so it applies to area lights only
/// (light_width = sqrt(|u x v|), the side of the square of equal area); point, spot and
/// directional lights have none and keep the `pcf` filter.
FilterSettings filter_for(const Scene& scene, const LightShadowMap& map,
                          const ShadowSettings& settings);
/// The same for scene.lights[light].
FilterSettings filter_for(const Scene& scene, int light, const ShadowSettings& settings);

/// The bias constant for a map: settings.bias with `constant` set for this light's depth range.
BiasSettings bias_for(const ShadowMap& map, const ShadowSettings& settings);

} // namespace cl::shadows
