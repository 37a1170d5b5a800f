#include "core/math/robust.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cl;

TEST(Robust, GammaBoundsMatchDefinition) {
    const float u = std::numeric_limits<float>::epsilon() / 2;
    EXPECT_FLOAT_EQ(gamma<float>(1), u / (1 - u));
    EXPECT_GT(gamma<float>(3), 3 * u);
    EXPECT_LT(gamma<double>(3), 1e-15);
}

TEST(Robust, NextFloatMovesOneUlp) {
    EXPECT_EQ(next_float_up(1.0f), 1.0f + std::numeric_limits<float>::epsilon());
    EXPECT_LT(next_float_down(1.0f), 1.0f);
    EXPECT_GT(next_float_up(0.0f), 0.0f);
}

TEST(Robust, DifferenceOfProductsIsAccurateUnderCancellation) {
    // a*b - c*d with a*b == c*d up to the last bits: the naive float result loses everything.
    const float a = 33962.035f, b = 41563.4f, c = 7706.415f, d = 183165.7f;
    const double exact = double(a) * double(b) - double(c) * double(d);
    const float accurate = difference_of_products(a, b, c, d);
    // One rounding of the result: within 1.5 ulp of the exact value (Kahan's bound).
    EXPECT_NEAR(accurate, exact, 1.5 * std::abs(exact) * std::numeric_limits<float>::epsilon());
}

TEST(Robust, OffsetRayOriginLeavesOnTheSideOfTheDirection) {
    const Vec3f n{0, 0, 1};
    for (float z : {0.0f, 1e-3f, 1.0f, 1e3f, 1e6f}) {
        const Vec3f p{1e5f, -3e4f, z};
        const Vec3f up = offset_ray_origin(p, n, {0, 0, 1}, RayOffsetScale{});
        const Vec3f down = offset_ray_origin(p, n, {0, 0, -1}, RayOffsetScale{});
        EXPECT_GT(up.z, z) << z;
        EXPECT_LT(down.z, z) << z;
        // And not absurdly far: under 1e-3 relative at every scale here, 1/65536 near zero.
        EXPECT_LT(up.z - z, std::max(1e-3f * z, 1.0f / 32768.0f)) << z;
    }
}

TEST(Robust, RayOffsetScaleFollowsTheExtentByPowersOfTwo) {
    // Ray Tracing Gems' constants for the canonical scenes' size, [4, 8) m.
    for (double e : {4.0, 5.0, 7.999}) {
        EXPECT_EQ(RayOffsetScale::for_extent(e).origin, 1.0f / 32.0f) << e;
        EXPECT_EQ(RayOffsetScale::for_extent(e).step, 1.0f / 65536.0f) << e;
    }
    // A scene scaled by 2^k scales both by exactly 2^k, so its offsets scale with it.
    const RayOffsetScale base = RayOffsetScale::for_extent(5.0);
    for (int k : {-30, -10, -1, 1, 10, 30}) {
        const RayOffsetScale s = RayOffsetScale::for_extent(std::ldexp(5.0, k));
        EXPECT_EQ(s.origin, std::ldexp(base.origin, k)) << k;
        EXPECT_EQ(s.step, std::ldexp(base.step, k)) << k;
    }
    // Nothing to measure: the constants.
    for (double e : {0.0, -1.0, std::numeric_limits<double>::infinity(),
                     std::numeric_limits<double>::quiet_NaN()})
        EXPECT_EQ(RayOffsetScale::for_extent(e).step, 1.0f / 65536.0f) << e;
}
