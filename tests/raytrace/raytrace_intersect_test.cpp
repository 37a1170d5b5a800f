// Analytic intersection stress cases of scenes/stress/STIFF-CASES.md "Ray tracer": ray/sphere RT-1..RT-5 (in
// float, where the doc states its bounds, and in double, which the renderer uses), the ray
// parallel to a plane RT-14, and self-intersection at large coordinates RT-8 through the
// whole Embree scene and offset_ray_origin.

#include "core/math/robust.h"
#include "core/raytrace/embree_scene.h"
#include "core/raytrace/intersect.h"
#include "tests/analytic/calibration_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>

namespace cl {
namespace {

using namespace cl::testing;

/// Common setup of section 2: origin 0, direction (0,0,1), centre (b, 0, D), radius r.
/// Truth t0 = D - sqrt(r^2 - b^2) in long double (64-bit significand on x86-64), with
/// r^2 - b^2 factored as (r - b)(r + b) so the truth itself does not cancel.
long double truth_t0(long double r, long double D, long double b) {
    return D - std::sqrt((r - b) * (r + b));
}

template <class T> SphereRoots<T> hit(double r, double D, double b) {
    return intersect_sphere<T>(Vec3T<T>(0, 0, 0), Vec3T<T>(0, 0, 1), Vec3T<T>(T(b), 0, T(D)), T(r));
}

double ulp(double x) {
    return std::nextafter(x, INFINITY) - x;
}
float ulpf(float x) {
    return std::nextafter(x, INFINITY) - x;
}

TEST(SphereRT1, TinyNearSphere) {
    const double r = 1e-6, D = 1;
    for (double b : {0.0, 0.5e-6}) {
        const auto f = hit<float>(r, D, b);
        ASSERT_TRUE(f.hit);
        // RT-1 expected: |t0 - truth| <= 0.05 r in float32 (naive float loses all of r).
        EXPECT_LE(std::fabs(f.t0 - double(truth_t0(r, D, b))), 0.05 * r) << b;
        const auto d = hit<double>(r, D, b);
        // Double: the error floor is ulp(t) ~ 2.2e-16 = 2.2e-10 r (RT-1: Haines in float64 at 1e-10 r).
        EXPECT_LE(std::fabs(d.t0 - double(truth_t0(r, D, b))), 2 * ulp(1.0)) << b;
    }
    EXPECT_FALSE(hit<float>(r, D, 2e-6).hit); // false-hit test: must miss
    EXPECT_FALSE(hit<double>(r, D, 2e-6).hit);
}

TEST(SphereRT2, UnitSphereFarAway) {
    const double r = 1, D = 1e6;
    EXPECT_FALSE(hit<float>(r, D, 1.5).hit);
    EXPECT_FALSE(hit<double>(r, D, 1.5).hit);
    EXPECT_EQ(hit<float>(r, D, 0).t0, float(D - 1));
    const auto f = hit<float>(r, D, 0.5);
    ASSERT_TRUE(f.hit);
    // RT-2: t0 within 1 ulp(t) in float.
    EXPECT_LE(std::fabs(double(f.t0) - double(truth_t0(r, D, 0.5))), ulpf(f.t0));
    EXPECT_LE(std::fabs(hit<double>(r, D, 0.5).t0 - double(truth_t0(r, D, 0.5))), ulp(D));
    // At D = 1e4: 1.001 misses, 0.999 hits (naive float32 gets both wrong).
    EXPECT_FALSE(hit<float>(r, 1e4, 1.001).hit);
    EXPECT_TRUE(hit<float>(r, 1e4, 0.999).hit);
    EXPECT_NE(hit<float>(r, 1e4, 0.999).t0, 10000.0f);
}

TEST(SphereRT3, PlanetCaseNeedsTheFactoredC) {
    const double r = 1e6, D = 1e6 + 1;
    // b = 0: t0 = 1 exactly. b = sqrt(r - 0.25) gives t0 = 1.5 (derived: r^2 - b^2 = (r - 1/2)^2).
    const double b15 = std::sqrt(1e6 - 0.25);
    const auto f0 = hit<float>(r, D, 0), f1 = hit<float>(r, D, b15);
    ASSERT_TRUE(f0.hit && f1.hit);
    // RT-3 expected: relative error of t0 <= 1e-6 (Press/Haines without the factored c: 1.6%).
    EXPECT_LE(std::fabs(f0.t0 - 1.0) / 1.0, 1e-6);
    EXPECT_LE(std::fabs(f1.t0 - double(truth_t0(r, D, b15))) / 1.5, 1e-6);
    const auto d1 = hit<double>(r, D, b15);
    // Double: c = (|f| - r)(|f| + r) with |f| ~ 1e6 carries ulp(1e6)/1 ~ 1.2e-10 relative.
    EXPECT_LE(std::fabs(d1.t0 - double(truth_t0(r, D, b15))) / 1.5, 1e-9);
}

TEST(SphereRT4, TinySphereVeryFar) {
    const double r = 1e-6, D = 1e6, b = 0.5e-6;
    const auto f = hit<float>(r, D, b);
    ASSERT_TRUE(f.hit);
    // Representability floor (ulp(1e6) = 0.0625 >> r): only "hit, within 1 ulp of 1e6".
    EXPECT_LE(std::fabs(double(f.t0) - 1e6), ulpf(1e6f));
    const auto d = hit<double>(r, D, b);
    ASSERT_TRUE(d.hit);
    EXPECT_LE(std::fabs(d.t0 - double(truth_t0(r, D, b))), 2 * ulp(D)); // RT-4: 1.2e-11 in float64
}

TEST(SphereRT5, GrazingRay) {
    const double r = 1, D = 10, b = 1 - 1e-7;
    const auto f = hit<float>(r, D, b);
    ASSERT_TRUE(f.hit);
    EXPECT_LE(std::fabs(f.t0 - double(truth_t0(r, D, b))), 1e-4); // RT-5 bound in float32
    const auto d = hit<double>(r, D, b);
    EXPECT_LE(std::fabs(d.t0 - double(truth_t0(r, D, b))), 1e-12); // RT-5: float64 gives 1e-14
}

TEST(Sphere, RootsAreOrderedAndInsideOriginHitsFarSide) {
    const auto d = intersect_sphere<double>({0, 0, 0}, {0, 0, 2}, {0, 0, 0}, 1); // non-unit d
    ASSERT_TRUE(d.hit);
    EXPECT_DOUBLE_EQ(d.t0, -0.5);
    EXPECT_DOUBLE_EQ(d.t1, 0.5);
    const auto tangent = intersect_sphere<double>({1, 0, -5}, {0, 0, 1}, {0, 0, 0}, 1);
    ASSERT_TRUE(tangent.hit);
    EXPECT_DOUBLE_EQ(tangent.t0, 5.0);
    EXPECT_DOUBLE_EQ(tangent.t1, 5.0);
}

TEST(QuadRT14, RayParallelToThePlaneNeverHits) {
    // Unit quad in y = 0 with n = u x v = (0, 1, 0); origin 1 below: numerator n.(p0 - o) = 1.
    const QuadGeometry q = QuadGeometry::from_centre({0, 0, 0}, {0, 0, 1}, {1, 0, 0});
    ASSERT_EQ(q.n, Vec3(0, 1, 0));
    const double denormal = double(std::numeric_limits<float>::denorm_min()); // 1.4e-45
    for (double s : {0.0, -0.0, 1e-30, denormal}) {
        double t = -1;
        EXPECT_FALSE(intersect_quad(q, {0, -1, 0}, {1, s, 0}, 0.0,
                                    std::numeric_limits<double>::infinity(), t))
            << "n.d = " << s;
        EXPECT_EQ(t, -1.0); // untouched: no inf or NaN leaks out
    }
    // A quad big enough to contain the 1e30-away point: the finite range (a camera's far
    // plane, 1e6 here) rejects t = 1e30, and t = +inf (float-style overflow) is never a hit.
    const QuadGeometry big = QuadGeometry::from_centre({0, 0, 0}, {0, 0, 1e31}, {1e31, 0, 0});
    double t = -1;
    EXPECT_FALSE(intersect_quad(big, {0, -1, 0}, {1, 1e-30, 0}, 0.0, 1e6, t));
    EXPECT_FALSE(intersect_quad(big, {0, -1, 0}, {1, 1e-320, 0}, 0.0,
                                std::numeric_limits<double>::infinity(), t));
}

TEST(QuadRT14, SharedEdgeIsHitByBothNeighbours) {
    const QuadGeometry a = QuadGeometry::from_centre({0.5, 0, 0}, {0, 0, 1}, {1, 0, 0});
    const QuadGeometry b = QuadGeometry::from_centre({-0.5, 0, 0}, {0, 0, 1}, {1, 0, 0});
    double ta = 0, tb = 0;
    EXPECT_TRUE(intersect_quad(a, {0, 1, 0.1}, {0, -1, 0}, 0, 10, ta));
    EXPECT_TRUE(intersect_quad(b, {0, 1, 0.1}, {0, -1, 0}, 0, 10, tb));
}

TEST(Box, SlabsWithZeroDirectionComponents) {
    // Ray inside the y and z slabs, parallel to them: no 0 * inf = NaN.
    const BoxSpan s = intersect_box({-1, -1, -1}, {1, 1, 1}, {-5, 0, 0}, {1, 0, 0});
    ASSERT_TRUE(s.hit);
    EXPECT_EQ(s.t_in, 4.0);
    EXPECT_EQ(s.t_out, 6.0);
    EXPECT_EQ(s.face_in, 0);
    EXPECT_EQ(s.face_out, 1);
    EXPECT_FALSE(intersect_box({-1, -1, -1}, {1, 1, 1}, {-5, 2, 0}, {1, 0, 0}).hit);
    // On a face plane, moving along it: inside (closed box), still no NaN.
    const BoxSpan e = intersect_box({-1, -1, -1}, {1, 1, 1}, {-5, 1, 0}, {1, 0, 0});
    EXPECT_TRUE(e.hit);
}

// ---- RT-8 through the Embree scene -------------------------------------------------------

Scene plane_scene(Shape floor, Transform t = {}) {
    Scene s;
    s.image = {1, 1, 1};
    s.materials.push_back(make_material("m", Lambert{}));
    Object o = make_object(std::move(floor), "m", 0);
    o.transform = t;
    s.objects.push_back(o);
    return s;
}

std::shared_ptr<TriangleMesh> two_triangles(double half) {
    auto m = std::make_shared<TriangleMesh>();
    const float h = float(half);
    m->positions = {{-h, 0, -h}, {h, 0, -h}, {h, 0, h}, {-h, 0, h}};
    m->indices = {0, 2, 1, 0, 3, 2}; // counter-clockwise seen from +Y
    return m;
}

/// For a point near |x| = scale on the plane y = 0: hit it from above (so the hit point
/// carries real float rounding), then cast a ray along the normal and one at 80 degrees from
/// offset_ray_origin: neither may hit the plane itself.
int self_hits(const EmbreeScene& rt, double scale) {
    int bad = 0;
    for (int k = 0; k < 64; ++k) {
        const double x = scale * (1 + 0.013 * k), z = scale * 0.37 * (k % 7 - 3) / 3;
        RtRay down{Vec3f(Vec3(x, 1 + scale * 1e-3, z)), Vec3f(normalize(Vec3(0.1, -1, 0.05))), 0.0f,
                   std::numeric_limits<float>::infinity()};
        const RtHit h = rt.intersect(down, false);
        if (h.object < 0) return -1;
        const SurfaceHit s = rt.surface(down, h);
        const double a = 80.0 * 3.14159265358979323846 / 180;
        for (const Vec3& w : {Vec3(0, 1, 0), Vec3(std::sin(a), std::cos(a), 0)}) {
            RtRay up{offset_ray_origin(Vec3f(s.p), Vec3f(s.ng), Vec3f(w), rt.ray_offset()),
                     Vec3f(w), 0.0f, std::numeric_limits<float>::infinity()};
            bad += rt.occluded(up, false) ? 1 : 0;
        }
    }
    return bad;
}

TEST(SelfIntersectionRT8, NoAcneAtAnyScale) {
    // A plane extending past |p| = 1e6: analytic quad and Embree triangles.
    auto quad = EmbreeScene::build(plane_scene(Quad{{0, 0, 0}, {0, 0, -4e6}, {4e6, 0, 0}}));
    ASSERT_TRUE(quad.has_value()) << quad.error().format();
    auto tris = EmbreeScene::build(plane_scene(Mesh{"", "", false, two_triangles(4e6)}));
    ASSERT_TRUE(tris.has_value()) << tris.error().format();
    for (double scale : {1e-3, 1.0, 100.0, 1e4, 1e5, 1e6}) {
        EXPECT_EQ(self_hits(**quad, scale), 0) << "quad at " << scale;
        EXPECT_EQ(self_hits(**tris, scale), 0) << "triangles at " << scale;
    }
}

TEST(SelfIntersectionRT8, SphereFarFromTheOrigin) {
    for (double c : {0.0, 1e3, 1e5}) {
        auto rt = EmbreeScene::build(plane_scene(Sphere{{c, 0, 0}, 1.0, 64}));
        ASSERT_TRUE(rt.has_value());
        int bad = 0;
        for (int k = 0; k < 100; ++k) {
            const double a = 0.03 * k - 1.5;
            RtRay ray{Vec3f(Vec3(c + 0.9 * std::sin(a), 0.9 * std::cos(a), 5)), Vec3f(0, 0, -1),
                      0.0f, std::numeric_limits<float>::infinity()};
            const RtHit h = (*rt)->intersect(ray, false);
            ASSERT_GE(h.object, 0);
            const SurfaceHit s = (*rt)->surface(ray, h);
            const Vec3 w = normalize(s.ng + Vec3(0.3, 0.1, 0.0) * 0.5);
            if (dot(w, s.ng) <= 0) continue;
            RtRay out{offset_ray_origin(Vec3f(s.p), Vec3f(s.ng), Vec3f(w), (*rt)->ray_offset()),
                      Vec3f(w), 0.0f, std::numeric_limits<float>::infinity()};
            bad += (*rt)->occluded(out, false) ? 1 : 0;
        }
        EXPECT_EQ(bad, 0) << "sphere at x = " << c;
    }
}

TEST(SelfIntersectionRT8, MillimetreStepCastsItsContactShadow) {
    Scene s = plane_scene(Quad{{0, 0, 0}, {0, 0, -1}, {1, 0, 0}});
    s.objects.push_back(make_object(Box{{0, 0, 0}, {1e-3, 1e-3, 1e-3}}, "m", 0));
    auto rt = EmbreeScene::build(s);
    ASSERT_TRUE(rt.has_value());
    // A point 0.5 mm beside the step, light low from the step's side (slope 0.2): the ray
    // meets the step's face at height 1e-4 < 1e-3 and must be blocked. An offset of a fixed
    // 1e-4 would start it at the step's height scale; ours (near 0: 2^-16 x 2^(ilogb(extent) - 2),
    // 3.8e-6 for this 1 m plane) does not.
    const Vec3 p{1.5e-3, 0, 0.5e-3};
    const Vec3 w = normalize(Vec3{-1, 0.2, 0});
    RtRay r{offset_ray_origin(Vec3f(p), Vec3f(0, 1, 0), Vec3f(w), (*rt)->ray_offset()), Vec3f(w),
            0.0f, 10.0f};
    EXPECT_TRUE((*rt)->occluded(r, false));
}

// The ray offset's near-origin threshold and step follow the scene's bounds by a power of two:
// Ray Tracing Gems' constants for a 5 m floor, exactly 1/1024 of them for the 5 mm one, so a
// scene scaled by 2^k moves its secondary rays' origins by exactly 2^k times as much.
TEST(EmbreeScene, RayOffsetFollowsTheSceneBounds) {
    auto metre = EmbreeScene::build(plane_scene(Quad{{0, 0, 0}, {5, 0, 0}, {0, 0, -5}}));
    auto milli =
        EmbreeScene::build(plane_scene(Quad{{0, 0, 0}, {5.0 / 1024, 0, 0}, {0, 0, -5.0 / 1024}}));
    ASSERT_TRUE(metre.has_value() && milli.has_value());
    EXPECT_EQ((*metre)->ray_offset().origin, 1.0f / 32.0f);
    EXPECT_EQ((*metre)->ray_offset().step, 1.0f / 65536.0f);
    EXPECT_EQ((*milli)->ray_offset().origin, 1.0f / 32.0f / 1024.0f);
    EXPECT_EQ((*milli)->ray_offset().step, 1.0f / 65536.0f / 1024.0f);
}

TEST(EmbreeScene, TransformedSphereAndBox) {
    Scene s = plane_scene(Sphere{{0, 0, 0}, 1.0, 64});
    s.objects[0].transform.scale = {2, 1, 1}; // ellipsoid with semi-axis 2 along x
    s.objects[0].transform.translate = {0, 0, -10};
    auto rt = EmbreeScene::build(s);
    ASSERT_TRUE(rt.has_value());
    RtRay r{Vec3f(1.9, 0, 0), Vec3f(0, 0, -1), 0.0f, 100.0f};
    const RtHit h = (*rt)->intersect(r, false);
    ASSERT_EQ(h.object, 0);
    // (1.9/2)^2 + z^2 = 1 -> z = sqrt(1 - 0.9025); t = 10 - that.
    EXPECT_NEAR(h.t, 10 - std::sqrt(1 - 0.9025), 1e-5);
    const SurfaceHit sh = (*rt)->surface(r, h);
    // Normal by the inverse transpose: proportional to (x/4, y, z).
    const Vec3 n = normalize(Vec3(1.9 / 4, 0, std::sqrt(1 - 0.9025)));
    EXPECT_NEAR(dot(sh.ng, n), 1.0, 1e-12);

    Scene b = plane_scene(Box{{-1, -1, -1}, {1, 1, 1}});
    b.objects[0].transform.rotate = {0, 45, 0};
    auto rb = EmbreeScene::build(b);
    ASSERT_TRUE(rb.has_value());
    RtRay rx{Vec3f(-5, 0, 0), Vec3f(1, 0, 0), 0.0f, 100.0f};
    const RtHit hb = (*rb)->intersect(rx, false);
    ASSERT_EQ(hb.object, 0);
    EXPECT_NEAR(hb.t, 5 - std::sqrt(2.0), 1e-5); // the rotated cube's edge at x = -sqrt 2
}

TEST(EmbreeScene, SingularTransformIsBadInput) {
    Scene s = plane_scene(Sphere{{0, 0, 0}, 1.0, 64});
    s.objects[0].transform.scale = {1, 0, 1};
    auto rt = EmbreeScene::build(s);
    ASSERT_FALSE(rt.has_value());
    EXPECT_EQ(rt.error().kind, ErrorKind::bad_input);
}

} // namespace
} // namespace cl
