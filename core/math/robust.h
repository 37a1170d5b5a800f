#pragma once
/// Floating-point error bookkeeping in plain sight (Pharr, Jakob, Humphreys, "Physically Based
/// Rendering", 4th ed., section 6.8): the gamma(n) bound on n rounding errors, ulp steps, an
/// accurate difference of products, and THE ray-origin offset every secondary ray uses.

#include "core/math/vec.h"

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

/// Moves a ray origin p off a surface with normal n, far enough that the new ray cannot
/// re-hit the surface it leaves, and no farther. This is the only ray-offset function in
/// crosslight: every reflection, refraction and shadow ray starts at offset_ray_origin(...).
///
/// Method: Wächter and Binder, "A Fast and Robust Method for Avoiding Self-Intersection",
/// Ray Tracing Gems (2019), chapter 6. The point is moved along the normal by a number of
/// ulps proportional to its magnitude (integer steps far from the origin, a fixed absolute
/// step near it), on the side of `w` (the outgoing direction). float, as Embree stores it.
inline Vec3f offset_ray_origin(const Vec3f& p, const Vec3f& n, const Vec3f& w) {
    // Constants from Ray Tracing Gems ch. 6: origin() = 1/32 decides "near zero";
    // float_scale = 1/65536 is the absolute step there; int_scale = 256 ulps elsewhere.
    constexpr float origin = 1.0f / 32.0f;
    constexpr float float_scale = 1.0f / 65536.0f;
    constexpr float int_scale = 256.0f;
    const Vec3f nn = dot(n, w) < 0.0f ? -n : n;
    Vec3f out;
    for (int i = 0; i < 3; ++i) {
        const auto of_i = static_cast<int32_t>(int_scale * nn[i]);
        const int32_t bits = std::bit_cast<int32_t>(p[i]);
        const float p_i = std::bit_cast<float>(bits + (p[i] < 0.0f ? -of_i : of_i));
        out[i] = std::fabs(p[i]) < origin ? p[i] + float_scale * nn[i] : p_i;
    }
    return out;
}

} // namespace cl
