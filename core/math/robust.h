#pragma once
/// Floating-point error bookkeeping in plain sight (Pharr, Jakob, Humphreys, "Physically Based
/// Rendering", 4th ed., section 6.8): the gamma(n) bound on n rounding errors, ulp steps, an
/// accurate difference of products, and THE ray-origin offset every secondary ray uses.

#include "core/math/vec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace cl {

/// Unit roundoff of float (2^-24) and double (2^-53).
template <class T> constexpr T unit_roundoff = std::numeric_limits<T>::epsilon() / 2;

/// gamma(n) = n u / (1 - n u): bound on the relative error of n chained roundings (PBRT 6.8.1).
template <class T = float> constexpr T gamma(int n) {
    return (T(n) * unit_roundoff<T>) / (T(1) - T(n) * unit_roundoff<T>);
}

inline float next_float_up(float v) {
    return std::nextafter(v, std::numeric_limits<float>::infinity());
}
inline float next_float_down(float v) {
    return std::nextafter(v, -std::numeric_limits<float>::infinity());
}
inline double next_float_up(double v) {
    return std::nextafter(v, std::numeric_limits<double>::infinity());
}
inline double next_float_down(double v) {
    return std::nextafter(v, -std::numeric_limits<double>::infinity());
}

/// a*b - c*d with one rounding error of the result (Kahan's algorithm with FMA; PBRT 6.8.5).
template <class T> T difference_of_products(T a, T b, T c, T d) {
    const T cd = c * d;
    const T err = std::fma(-c, d, cd);
    const T dop = std::fma(a, b, -cd);
    return dop + err;
}

/// The size-dependent part of offset_ray_origin: below |x| = `origin` a coordinate is "near
/// zero" and moves by the absolute `step` (elsewhere by ulps, which follow the scene's size by
/// themselves). Ray Tracing Gems' constants (1/32, 1/65536) are for a scene of a few metres;
/// for_extent() multiplies both by the power of two that follows the scene's extent, so a
/// scene scaled by a power of two moves its origins by exactly the scaled amounts.
struct RayOffsetScale {
    float origin = 1.0f / 32.0f;
    float step = 1.0f / 65536.0f;

    /// The scale for a scene whose largest side is `extent`: the constants as they are for an
    /// extent in [4, 8) m (the canonical scenes' 4 and 5 m floors, so their images keep the
    /// offsets they were accepted with), times 2^(ilogb(extent) - 2) otherwise. A power of
    /// two, so scaling the scene by one scales every offset exactly. Extent 0, infinite or
    /// NaN (nothing to measure): the constants as they are.
    static RayOffsetScale for_extent(double extent) {
        RayOffsetScale s;
        if (!(extent > 0.0) || !std::isfinite(extent)) return s;
        // ilogb(4) = 2 is the reference. The clamp keeps both numbers normal floats: the
        // format's extents (1e-12 ... 1e12 m, core/scene/limits.h) are 2^-40 ... 2^40.
        const int e = std::clamp(std::ilogb(extent) - 2, -96, 96);
        s.origin = std::ldexp(s.origin, e);
        s.step = std::ldexp(s.step, e);
        return s;
    }
};

/// Moves a ray origin p off a surface with normal n, far enough that the new ray cannot
/// re-hit the surface it leaves, and no farther. This is the only ray-offset function in
/// crosslight: every reflection, refraction and shadow ray starts at offset_ray_origin(...),
/// with the RayOffsetScale of its scene (EmbreeScene::ray_offset(), set from the scene's
/// bounds when it is built).
///
/// Method: Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection",
/// Ray Tracing Gems (2019), chapter 6. The point is moved along the normal by a number of
/// ulps proportional to its magnitude (integer steps far from the origin, an absolute step
/// near it, both from `scale`), on the side of `w` (the outgoing direction). float, as
/// Embree stores it.
inline Vec3f offset_ray_origin(const Vec3f& p, const Vec3f& n, const Vec3f& w,
                               const RayOffsetScale& scale) {
    // int_scale = 256 ulps (Ray Tracing Gems ch. 6): relative, so it needs no scene scale.
    constexpr float int_scale = 256.0f;
    const Vec3f nn = dot(n, w) < 0.0f ? -n : n;
    Vec3f out;
    for (int i = 0; i < 3; ++i) {
        const auto of_i = static_cast<int32_t>(int_scale * nn[i]);
        const int32_t bits = std::bit_cast<int32_t>(p[i]);
        const float p_i = std::bit_cast<float>(bits + (p[i] < 0.0f ? -of_i : of_i));
        out[i] = std::fabs(p[i]) < scale.origin ? p[i] + scale.step * nn[i] : p_i;
    }
    return out;
}

} // namespace cl
