#include "core/math/precision.h"
#include "core/math/transform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace cl;

namespace {
// Matrices here are products of a few exactly-representable or sin/cos values; 1e-12 is ~1e4
// ulps of double at magnitude 1, far above their rounding and far below any real mistake.
constexpr double k_tol = 1e-12;

void expect_near(const Vec3& a, const Vec3& b, double tol = k_tol) {
    EXPECT_NEAR(a.x, b.x, tol);
    EXPECT_NEAR(a.y, b.y, tol);
    EXPECT_NEAR(a.z, b.z, tol);
}
} // namespace

TEST(Transform, ModelOrderIsScaleRotateXYZTranslate) {
    // (1,0,0) scaled by 2 -> (2,0,0); rotate Z 90 -> (0,2,0); translate (1,1,1) -> (1,3,1).
    const Mat4 m = model_matrix({1, 1, 1}, {0, 0, 90}, {2, 2, 2});
    expect_near(m.point({1, 0, 0}), {1, 3, 1});
    // X then Y: (0,1,0) rotX 90 -> (0,0,1); rotY 90 -> (1,0,0).
    expect_near(model_matrix({0, 0, 0}, {90, 90, 0}, {1, 1, 1}).point({0, 1, 0}), {1, 0, 0});
}

TEST(Transform, InverseTimesMatrixIsIdentity) {
    const Mat4 m = model_matrix({1, -2, 3}, {10, 20, 30}, {2, 3, 0.5});
    Mat4 inv;
    ASSERT_TRUE(m.inverse(inv));
    const Mat4 p = inv * m;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            EXPECT_NEAR(p(i, j), i == j ? 1.0 : 0.0, k_tol);
    Mat4 singular = scale({1, 0, 1}), out;
    EXPECT_FALSE(singular.inverse(out));
}

TEST(Transform, NormalMatrixKeepsNormalsPerpendicular) {
    const Mat4 m = model_matrix({0, 0, 0}, {0, 0, 30}, {3, 1, 1});
    Mat4 n;
    ASSERT_TRUE(normal_matrix(m, n));
    const Vec3 tangent{1, -1, 0}, normal{1, 1, 0}; // perpendicular before the transform
    EXPECT_NEAR(dot(m.vector(tangent), n.vector(normal)), 0.0, k_tol);
}

TEST(Transform, LookAtPutsTargetOnMinusZ) {
    const Mat4 v = look_at({1, 2, 3}, {1, 2, -7}, {0, 1, 0});
    expect_near(v.point({1, 2, -7}), {0, 0, -10});
    expect_near(v.point({1, 3, 3}), {0, 1, 0}); // world up stays eye up
    expect_near(v.point({2, 2, 3}), {1, 0, 0}); // right-handed: +X world is +X eye here
}

TEST(Transform, PerspectiveMapsFrustumCornersToNdc) {
    const double fov = 60, aspect = 2, n = 0.5, f = 10;
    const Mat4 p = perspective(fov, aspect, n, f);
    const double t = std::tan(fov * std::numbers::pi / 360.0);
    // Top-right corner of the near plane -> (1, 1, -1); of the far plane -> (1, 1, 1).
    expect_near(p.point({n * t * aspect, n * t, -n}), {1, 1, -1});
    expect_near(p.point({f * t * aspect, f * t, -f}), {1, 1, 1}, 1e-10);
    // w = -z_eye: the homogeneous coordinate a clipper must test before dividing.
    EXPECT_NEAR((p * Vec4(0, 0, -3, 1)).w, 3.0, k_tol);
}

TEST(Transform, OrthographicAndViewport) {
    const Mat4 o = orthographic(4, 1.5, 1, 11);
    expect_near(o.point({3, 2, -1}), {1, 1, -1});
    expect_near(o.point({-3, -2, -11}), {-1, -1, 1});
    const Mat4 vp = viewport(200, 100);
    // NDC (-1, 1) is the top-left corner: pixel row 0 at the top, as the scene format says.
    expect_near(vp.point({-1, 1, -1}), {0, 0, 0});
    expect_near(vp.point({1, -1, 1}), {200, 100, 1});
}

TEST(Transform, CameraFrameIsOrthonormalRightHanded) {
    const CameraFrame c = camera_frame({0, 1, 5}, {0, 1, 0}, {0, 1, 0});
    expect_near(c.forward, {0, 0, -1});
    expect_near(c.right, {1, 0, 0});
    expect_near(c.up, {0, 1, 0});
    expect_near(cross(c.right, c.up), -c.forward);
}

namespace cl {
namespace {

// The precision switch's transform (core/math/precision.h): its double instance is Mat4's own
// product bit for bit (the goldens rely on it), and its float instance loses what float32 loses
// when a view matrix cancels a translation of 1e5 m back to a point 3 m in front of the eye:
// ulp(1e5) = 7.8e-3, so the eye-space z is off by millimetres, not by double's 1e-11.
TEST(Precision, TransformInDoubleIsMat4AndFloatLosesTheTranslationsDigits) {
    const double far = 1e5;
    const Vec3 eye(far, far, far + 3.0);
    const Mat4 view = look_at(eye, Vec3(far, far, far), Vec3(0, 1, 0));
    const Vec4 p(far + 0.123456789, far + 0.5, far, 1.0);
    const Vec4 d = transform_in(Precision::f64, view, p), m = view * p;
    for (int i = 0; i < 4; ++i)
        EXPECT_EQ(d[i], m[i]) << i;
    EXPECT_NEAR(d.z, -3.0, 1e-9);
    const Vec4 f = transform_in(Precision::f32, view, p);
    EXPECT_GT(std::abs(f.x - d.x), 1e-4); // x = 0.123456789 lands on float32's 7.8 mm grid
    EXPECT_LT(std::abs(f.x - d.x), 3 * 7.9e-3);
    EXPECT_EQ(precision_from("float"), Precision::f32);
    EXPECT_EQ(precision_from("double"), Precision::f64);
}

} // namespace
} // namespace cl
