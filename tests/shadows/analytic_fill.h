#pragma once
/// Shadow maps filled with exact depths of analytic occluders: for every texel the ray through
/// its centre is intersected in double with planes, half-planes and boxes, and the nearest
/// hit's linear light depth is stored. Real data of known geometry, no rasterizer needed.

#include "core/shadows/shadow_map.h"

#include <cmath>
#include <functional>
#include <limits>

namespace cl::shadows::testing {

constexpr double k_no_hit = std::numeric_limits<double>::infinity();

/// Ray parameter of the plane n.x + d = 0, or +inf (parallel / behind).
inline double hit_plane(const Ray3& r, const Vec3& n, double d) {
    const double denom = dot(n, r.direction);
    if (denom == 0.0) return k_no_hit;
    const double t = -(dot(n, r.origin) + d) / denom;
    return t > 0 ? t : k_no_hit;
}

/// Ray parameter of the axis-aligned box (slab method), nearest t > 0, or +inf.
inline double hit_box(const Ray3& r, const Vec3& lo, const Vec3& hi) {
    double t0 = 0, t1 = k_no_hit;
    for (int a = 0; a < 3; ++a) {
        if (r.direction[a] == 0.0) {
            if (r.origin[a] < lo[a] || r.origin[a] > hi[a]) return k_no_hit;
            continue;
        }
        double ta = (lo[a] - r.origin[a]) / r.direction[a];
        double tb = (hi[a] - r.origin[a]) / r.direction[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
        if (t0 > t1) return k_no_hit;
    }
    return t0 > 0 ? t0 : (t1 > 0 ? t1 : k_no_hit);
}

/// Stores, for every texel of every face, the depth of the nearest `hit(ray)` (t along the
/// unit ray; +inf = nothing).
inline void fill_map(ShadowMap& map, const std::function<double(const Ray3&)>& hit) {
    for (int f = 0; f < map.face_count(); ++f)
        for (int y = 0; y < map.size(); ++y)
            for (int x = 0; x < map.size(); ++x) {
                const Ray3 r = texel_ray(map.face(f), x + 0.5, y + 0.5, map.size());
                const double t = hit(r);
                const LightFace& lf = map.face(f);
                map.store(f, x, y,
                          t < k_no_hit ? dot(r.origin + r.direction * t - lf.eye, lf.forward)
                                       : k_no_hit);
            }
}

} // namespace cl::shadows::testing
