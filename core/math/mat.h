#pragma once
/// 4x4 matrices in double, row-major, acting on column vectors (p' = M p).

#include "core/math/vec.h"

#include <array>

namespace cl {

struct Mat4 {
    std::array<std::array<double, 4>, 4> m{};

    static constexpr Mat4 identity() {
        Mat4 r;
        for (int i = 0; i < 4; ++i)
            r.m[i][i] = 1;
        return r;
    }
    constexpr double operator()(int r, int c) const { return m[r][c]; }
    constexpr double& operator()(int r, int c) { return m[r][c]; }

    constexpr Mat4 operator*(const Mat4& o) const {
        Mat4 r;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) {
                double s = 0;
                for (int k = 0; k < 4; ++k)
                    s += m[i][k] * o.m[k][j];
                r.m[i][j] = s;
            }
        return r;
    }
    constexpr Vec4 operator*(const Vec4& v) const {
        Vec4 r;
        for (int i = 0; i < 4; ++i)
            r[i] = m[i][0] * v.x + m[i][1] * v.y + m[i][2] * v.z + m[i][3] * v.w;
        return r;
    }
    /// Affine point transform (w = 1), divided by w when the matrix is projective.
    Vec3 point(const Vec3& p) const {
        const Vec4 r = *this * Vec4(p, 1.0);
        return r.w == 1.0 ? r.xyz() : r.xyz() / r.w;
    }
    /// Direction transform (w = 0): translation ignored.
    constexpr Vec3 vector(const Vec3& v) const { return (*this * Vec4(v, 0.0)).xyz(); }

    constexpr Mat4 transposed() const {
        Mat4 r;
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j)
                r.m[i][j] = m[j][i];
        return r;
    }
    /// Inverse by cofactors; returns false (and leaves out untouched) when singular.
    bool inverse(Mat4& out) const;
    constexpr bool operator==(const Mat4&) const = default;
};

} // namespace cl
