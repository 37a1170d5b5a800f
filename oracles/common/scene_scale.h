#pragma once
/// Scale normalisation for the external oracles. POV-Ray and Blender have tolerances fixed in
/// scene units, so a scene far from metre size renders wrongly in them although its image is
/// scale-invariant. The adapters therefore hand them the scene with every length multiplied by
/// a power of two k (exact in binary: no digit changes) and the radiometry compensated, so the
/// closed-form image is the same pixel for pixel.
///
/// The fixed tolerances (measured with scenes/stress/, the calibration scenes scaled by 1e-4 to
/// 1e4; povray 3.7.0.10, Blender 3.4), and what the 1e-3 scale did to them before:
/// | oracle  | tolerance (scene units)                                  | at 1e-3 scale, before          |
/// |---------|----------------------------------------------------------|--------------------------------|
/// | POV-Ray | our fade_distance FD = 1e-3: 1/(r^2 + FD^2) for 1/r^2     | point light gain 1.546 (now FD = 1e-7, sdl.h) |
/// | POV-Ray | polygon dropped when |u x v|^2 <= EPSILON = 1e-10         | floor gone below 7e-4 (now a unit polygon, sdl.cpp) |
/// | POV-Ray | MIN_ISECT_DEPTH 1e-4: nearer hits ignored                  | nothing nearer than 1e-4 seen  |
/// | POV-Ray | SHADOW_TOLERANCE, SMALL_TOLERANCE 1e-3: occluders nearer than that to either end of a shadow ray ignored | contact shadows lost |
/// | POV-Ray | MAX_DISTANCE 1e7: farther hits ignored                     | (large scenes)                 |
/// | EEVEE   | point and spot light radius at least 1e-3 (a sphere light) | point light gain 1.547         |
/// The last four cannot be set from SDL or Python; normalisation keeps a uniformly scaled scene
/// away from them. A small feature of an ordinary scene can still meet them (EEVEE: n.a. for a
/// light nearer than 32 mm to a surface, blender.cpp).
///
/// Scenes whose extent lies in [k_min_extent, k_max_extent] are passed unchanged (k = 1), so
/// the calibration figures measured on them, and their cached references, stay valid; any
/// other scene is brought to an extent in [2, 4) m, the size of the calibration scenes.

#include "core/scene/scene.h"

namespace cl {

/// Scenes at least this large render unchanged: at 0.5 m (the calibration scene at 1/8 scale,
/// nearest light distance 0.16 m) EEVEE's 1 mm light radius costs (1 mm / 0.16 m)^2 = 4e-5,
/// far below its 2e-3 calibration bound, and POV's 1e-4 / 1e-3 tolerances are 2e-4 / 2e-3 of
/// the extent.
inline constexpr double k_min_extent = 0.5;
/// ... and at most this large: 1 km is 1e-4 of POV's MAX_DISTANCE and the calibration scene
/// measured the same at 1e4 scale (40 km) as at 1.
inline constexpr double k_max_extent = 1024.0;

/// Largest side of the axis-aligned box around every object (world space, after transforms),
/// the camera position and every positioned light (point, spot, area corners). 0 when the
/// scene has nothing with a position besides a single point.
double scene_extent(const Scene& scene);

/// The power of two by which the oracle adapters multiply the scene's lengths: 1 when
/// scene_extent() is in [k_min_extent, k_max_extent] (or 0: nothing to measure), otherwise
/// the k that brings the extent into [2, 4).
double normalizing_scale(const Scene& scene);

/// `scene` with every length multiplied by k and every radiometric quantity compensated so
/// that the image (radiance per pixel) is unchanged; see scene_scale.cpp for the derivation.
/// Source locations, names, materials and [check] are kept as they are.
Scene scaled_scene(const Scene& scene, double k);

} // namespace cl
