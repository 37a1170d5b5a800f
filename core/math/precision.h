#pragma once
/// The arithmetic a method runs its own hot steps in (issue 12, the `precision` knob): double,
/// every method's default and the arithmetic its goldens were accepted with, or float32, to
/// measure what the double buys (the Stability section's float - double column). The switch
/// sits in a few places per method (the raster vertex transform and depth plane, the ray
/// tracers' hit point, radiosity's solver); each is a template on the scalar, so the double
/// instance is the code as it was, operation for operation (cl_fp_strict pins contraction), and
/// the default images stay bit for bit.
///
/// A float instance rounds every operand to float and runs each operation in float: x86-64 and
/// AArch64 evaluate float in float (FLT_EVAL_METHOD 0), so this is what a float32 build does.

#include "core/math/mat.h"
#include "core/math/vec.h"

#include <string_view>

namespace cl {

enum class Precision { f64, f32 };

/// The knob's words: "double", "float".
constexpr std::string_view precision_name(Precision p) {
    return p == Precision::f32 ? "float" : "double";
}
constexpr Precision precision_from(std::string_view word) {
    return word == "float" ? Precision::f32 : Precision::f64;
}

/// m v with every product and sum in T, in Mat4::operator*'s order (so T = double is it).
template <class T> Vec4 transform_in(const Mat4& m, const Vec4& v) {
    Vec4 r;
    for (int i = 0; i < 4; ++i)
        r[i] = double(T(m.m[i][0]) * T(v.x) + T(m.m[i][1]) * T(v.y) + T(m.m[i][2]) * T(v.z) +
                      T(m.m[i][3]) * T(v.w));
    return r;
}

inline Vec4 transform_in(Precision p, const Mat4& m, const Vec4& v) {
    return p == Precision::f32 ? transform_in<float>(m, v) : transform_in<double>(m, v);
}

/// The point o + t d evaluated in T (a float32 ray's own hit point when T = float).
template <class T> Vec3 ray_point_in(const Vec3& o, const Vec3& d, double t) {
    const Vec3T<T> p = Vec3T<T>(o) + Vec3T<T>(d) * T(t);
    return Vec3(p);
}

} // namespace cl
