#pragma once
/// Our scene as POV-Ray 3.7 SDL, following oracles/CONVENTIONS.md (measured recipes):
///
/// | our scene                         | POV-Ray                                                       |
/// |-----------------------------------|---------------------------------------------------------------|
/// | perspective camera, vertical fov V | `right -x*W/H` (right-handed image), `angle 2 atan(W/H tan(V/2))` (POV's angle is horizontal), `sky` = up, `look_at` |
/// | orthographic camera, height h      | `orthographic`, `up y*h`, `right -x*h*W/H`                    |
/// | point light, I W/sr                | `color I/(2 pi FD^2) fade_distance FD fade_power 2`: C atten = I / (pi (r^2 + FD^2)); FD = 1e-7 |
/// | directional, E W/m^2               | `parallel`, `color E/pi`, placed beyond the scene             |
/// | spot (cone c, blend b), no cos     | point recipe + `spotlight falloff c radius acos(cos c + (1 - cos c) b) tightness 0` |
/// | quad (position, u, v)              | `polygon` of the unit square with `matrix <u, v, normalize(u x v), position>` (POV drops small polygons given by their corners) |
/// | area light (u, v, L)               | N x N point lights at the cell midpoints (midpoint rule), each `color L A/(N^2 2 pi FD^2)`, fade as point, `spotlight radius 90 falloff 90 tightness 1` along u x v (Lambertian emitter); not `area_light`, whose single averaged visibility is biased where shadows and cos correlate (sdl.cpp) |
/// | lambert rho                        | `pigment rgb rho`, `finish { ambient 0 diffuse 1 }` (1/pi lives in the light colour) |
/// | phong k_s, h (grey k_s)            | `phong k_s phong_size h`, ambient = world.ambient             |
/// | blinn-phong k_s, h (grey k_s)      | `specular k_s roughness 1/h`                                  |
/// | mirror c                           | `finish { diffuse 0 reflection rgb c }`                       |
/// | glass ior n, tint t                | `pigment rgbf <t, 1>`, `reflection { 0, 1 fresnel on } conserve_energy`, `interior { ior n }`; the glass casts no shadow itself, an opaque proxy (`no_image no_reflection`) does, as our ray tracer's glass does |
/// | emission E                         | `finish { emission E/rho }` (POV emits pigment x emission)    |
/// | transform                          | `matrix` with our model matrix (exact; no rotation conventions involved) |
/// | scene extent outside [0.5, 1024] m | every length x 2^n, point/spot intensity x 2^2n, bringing the extent to [2, 4) m (oracles/common/scene_scale.h: POV's tolerances are fixed in scene units); the image is unchanged |
/// | [check.settings.povray] bounces N  | `radiosity { count nearest_count error_bound recursion_limit N pretrace_end low_error_factor adc_bailout always_sample off }` (oracles/CONVENTIONS.md "Diffuse GI and bounce counting"), run with +WT1 (radiosity is reproducible only single-threaded) |
///
/// No name, path or string from the scene is written into the SDL: objects become anonymous
/// geometry with numbers only, so nothing in a scene can inject SDL (or #system directives).

#include "core/base/diagnostics.h"
#include "core/scene/scene.h"

#include <string>
#include <utility>
#include <vector>

namespace cl {

/// POV radiosity (Ward irradiance caching, oracles/CONVENTIONS.md "Diffuse GI and bounce counting") for diffuse GI
/// scenes; off (recursion_limit 0) unless the scene asks for it with
/// [check.settings.povray] bounces = N. N is POV's recursion_limit: with light sources it
/// gives direct light plus N diffuse inter-reflections, the meaning of pathtrace `bounces`
/// (oracles/CONVENTIONS.md "Diffuse GI and bounce counting", measured in a furnace).
/// POV-Ray's largest radiosity recursion_limit (its documentation: 1..20).
inline constexpr int pov_max_recursion = 20;

struct SdlRadiosity {
    int recursion_limit = 0;     ///< 0: no radiosity block at all
    int count = 200;             ///< gather rays per cache sample
    int nearest_count = 10;      ///< cache samples blended per lookup (POV maximum 20)
    double error_bound = 0.5;    ///< reuse radius control: smaller = more samples
    int area_light_grid = 0;     ///< > 0: the scene's own N for area lights (SdlOptions)
    double pretrace_end = 0.005; ///< finest pretrace pass, fraction of the image
    double low_error_factor = 0.5;
    double adc_bailout =
        1e-4; ///< per-gather-ray cut-off (oracles/CONVENTIONS.md "Diffuse GI and bounce counting": 1e-4)
};

/// The settings POV-Ray reads from [check.settings.povray], for the quality:
/// | key             | type  | default           | meaning                                     |
/// |-----------------|-------|-------------------|---------------------------------------------|
/// | bounces         | int or "all" | 0 (no radiosity) | 1..20: radiosity on, recursion_limit = bounces; "all": 20, POV's maximum (a limit: the series stops after 20 bounces, a relative deficit rho^21, 0.81 at rho 0.99, so a high-albedo closed scene cannot be compared with "all") |
/// | count           | int   | ci 200, full 1600 | gather rays per cache sample, 1..4096        |
/// | error_bound     | float | ci 0.5, full 0.05 | POV error_bound, [1e-6, 10]                  |
/// | area_light_grid | int   | ci 8, full 16     | N x N point lights per area light, 1..64     |
/// ci: count 200, nearest_count 10, error_bound 0.5, pretrace_end 0.005, between oracles/CONVENTIONS.md's
/// two cheap presets (its count 100 / error_bound 1 gave indirect -5.4%, count 400 / 0.2
/// -1.2%): on the Cornell box with 4 bounces, total -1.1% and 6.6 CPU seconds (count 400 /
/// nearest 20 took > 100 s of a shared machine's wall time, past the ci timeout). full: the
/// preset with count 1600, error_bound 0.05, nearest_count 20, low_error_factor 1 (indirect -0.19%).
/// Unknown keys and bad values: bad_input at the value's location. `ci` selects the preset.
Expected<SdlRadiosity> povray_radiosity_settings(const Scene& scene, bool ci);

struct SdlOptions {
    SdlRadiosity radiosity;
    int area_light_grid = 16;  ///< N per side: N x N point lights (midpoint rule)
    int max_trace_level = 16;  ///< >= our Whitted depth + 2 (glass slabs need the bounces)
    double adc_bailout = 1e-6; ///< the default 1/255 cuts glass inter-reflections by 0.18%
    /// FD: relative error FD^2 / r^2 of the inverse square, 1e-6 at r = 1e-4 (POV's own
    /// MIN_ISECT_DEPTH). Not smaller: POV gives an empty image at FD = 1e-10 (measured: 3e-10
    /// still renders), and the colour I / (2 pi FD^2) = 1.6e13 I stays far below float's 3e38.
    /// It was 1e-3, which made a point light 1.25 mm from a surface 35% too dark.
    double fade_distance = 1e-7;
};

struct Sdl {
    std::string text;
    /// (first SDL line of an object, the scene location it came from), ascending.
    std::vector<std::pair<int, SourceLoc>> line_map;
};

/// Why POV-Ray cannot render this scene exactly (empty when it can).
std::vector<std::string> povray_unsupported(const Scene& scene);

/// The SDL for a scene that povray_unsupported() accepts.
Sdl write_sdl(const Scene& scene, const SdlOptions& options);

/// The scene location behind an SDL line (the object whose block contains it).
SourceLoc sdl_origin(const Sdl& sdl, int line);

} // namespace cl
