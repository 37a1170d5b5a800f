#pragma once
/// Light evaluation for a shading point, per scenes/FORMAT.md "Lights": the direction to the
/// light, the distance (for the shadow ray), and E_perp, the irradiance the light (or one
/// sample of an area light) delivers at normal incidence. The receiver's cosine is NOT in
/// E_perp: the lighting models (brdf.h) apply max(0, n.l) themselves.
///
/// Parameter block
/// | light        | E_perp at point p                                           | source |
/// |--------------|-------------------------------------------------------------|--------|
/// | point        | I / r^2                                                     | scenes/FORMAT.md: irradiance I cos/r^2 |
/// | spot         | I smoothstep(t) / r^2, t = (cos a - cos cone)/((1 - cos cone) blend), clamped to [0,1]; 0 outside the cone; no extra cos a | scenes/FORMAT.md |
/// | directional  | E (wi = -direction, distance = +inf)                         | scenes/FORMAT.md |
/// | area         | per sample k of N: L cos(theta_l) (A / N) / r^2, theta_l at the light between its normal normalize(u x v) and the direction to p; 0 behind the one-sided emitter | solid-angle form of the area integral, dw = cos(theta_l) dA / r^2 (PBRT 4th ed., eq. 4.9) |
/// smoothstep(t) = t^2 (3 - 2t) (the GLSL / Blender smoothstep on [0,1]).
///
/// Area lights are sampled on a stratified nx x ny grid of the parallelogram
/// (u, v in [0,1)^2 mapped to position + (s - 1/2) u + (t - 1/2) v), one jittered point per
/// stratum; with jitter (1/2, 1/2) the points are the stratum centres (midpoint rule).

#include "core/math/vec.h"
#include "core/scene/scene.h"

namespace cl {

struct LightSample {
    Vec3 wi;         ///< unit, from the shading point toward the light (sample point)
    double distance; ///< to the sample point; +inf for directional lights
    Rgb e_perp;      ///< irradiance at normal incidence carried by this sample, W/m^2
    Vec3 position;   ///< the sample point on the light; unused for directional lights
};

/// nx x ny = n strata, nx the largest divisor of n with nx^2 <= n (16 -> 4x4, 8 -> 2x4,
/// 7 -> 1x7): always exactly n samples, as square as n allows.
struct StrataGrid {
    int nx = 1, ny = 1;
    int count() const { return nx * ny; }
};
StrataGrid strata_grid(int n);

/// Point, spot and directional lights are delta lights: one sample, no jitter.
bool is_delta_light(const LightShape& shape);

/// The smoothstep profile of a spot light for the cosine of the angle off its axis.
double spot_profile(const SpotLight& spot, double cos_alpha);

LightSample sample_point_light(const PointLight& light, const Vec3& p);
LightSample sample_spot_light(const SpotLight& light, const Vec3& p);
LightSample sample_directional_light(const DirectionalLight& light, const Vec3& p);
/// Sample k of the grid (k = ix + nx * iy), with jitter (jx, jy) in [0, 1)^2 inside its stratum.
LightSample sample_area_light(const AreaLight& light, const Vec3& p, const StrataGrid& grid, int k,
                              double jx, double jy);

/// Delta lights: the one sample. Area lights: sample k of `grid`. (jx, jy) used by area only.
LightSample sample_light(const LightShape& shape, const Vec3& p, const StrataGrid& grid, int k,
                         double jx, double jy);

} // namespace cl
