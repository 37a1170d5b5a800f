// Planar projection shadows (Blinn 1988): the matrix, a known point's shadow in closed form,
// and the false shadows of geometry behind the plane or beyond the light, with the guard.

#include "core/shadows/planar.h"
#include "core/shadows/shadow_volume.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cl;
using namespace cl::shadows;

namespace {
// Projections here are a 4x4 product and one divide of O(1) values: 1e-12 is ~1e4 ulps.
constexpr double k_tol = 1e-12;

void expect_near(const Vec3& a, const Vec3& b) {
    EXPECT_NEAR(a.x, b.x, k_tol);
    EXPECT_NEAR(a.y, b.y, k_tol);
    EXPECT_NEAR(a.z, b.z, k_tol);
}
Vec3 project(const Mat4& m, const Vec3& p) {
    const Vec4 h = m * Vec4(p, 1.0);
    return h.xyz() / h.w;
}
} // namespace

TEST(PlanarShadow, PointLightProjectsAlongTheRayToTheClosedFormSpot) {
    // Light (0, 4, 0), point (1, 2, 0), floor y = 0: L + t (p - L) reaches y = 0 at
    // t = 4 / (4 - 2) = 2, i.e. x = 2.
    const Mat4 m =
        planar_shadow_matrix(plane_through({0, 0, 0}, {0, 1, 0}), point_light_h({0, 4, 0}));
    expect_near(project(m, {1, 2, 0}), {2, 0, 0});
    // General: a tilted plane n.x + d = 0 and an arbitrary point: the image is on the plane and
    // on the line through L and p, at t = (n.L + d) / (n.(L - p)).
    const Plane pl = plane_through({0.3, -0.2, 0.1}, {0.2, 1, -0.3});
    const Vec3 L{0.5, 6, -1}, p{-0.7, 1.3, 0.4};
    const Vec3 q = project(planar_shadow_matrix(pl, point_light_h(L)), p);
    const double t = pl.eval(L) / dot(pl.n, L - p);
    expect_near(q, L + (p - L) * t);
    EXPECT_NEAR(pl.eval(q), 0.0, k_tol);
    // Can fail: the same point with the light 1% higher lands elsewhere by far more than k_tol.
    const Vec3 q2 = project(planar_shadow_matrix(pl, point_light_h(L * 1.01)), p);
    EXPECT_GT(length(q2 - q), 1e3 * k_tol);
}

TEST(PlanarShadow, DirectionalLightShiftsAlongTheDirection) {
    // Light travelling along (1, -1, 0): the point (0, 1, 0) lands at (1, 0, 0).
    const Mat4 m =
        planar_shadow_matrix(plane_through({0, 0, 0}, {0, 1, 0}), directional_light_h({1, -1, 0}));
    expect_near(project(m, {0, 1, 0}), {1, 0, 0});
    expect_near(project(m, {2, 3, -1}), {5, 0, -1});
}

// The false shadow: a triangle entirely BEHIND the receiver plane (y = -1 under the floor
// y = 0, the light above) is flattened onto the floor by the matrix although it cannot shadow
// it. The guard clips it away; a straddling triangle keeps only its part above the plane, and
// the guarded polygon covers exactly the true shadow.
TEST(PlanarShadow, FalseShadowsBehindThePlaneAreGuardedAgainst) {
    const Plane floor = plane_through({0, 0, 0}, {0, 1, 0});
    const Vec4 L = point_light_h({0, 4, 0});
    const std::array<Vec3, 3> below = {Vec3{-0.5, -1, -0.5}, Vec3{0.5, -1, -0.5}, Vec3{0, -1, 0.5}};
    EXPECT_EQ(planar_shadow_polygon(below, floor, L, false).size(), 3u); // the naive false shadow
    EXPECT_TRUE(planar_shadow_polygon(below, floor, L, true).empty());
    for (const Vec3& q : planar_shadow_polygon(below, floor, L, false))
        EXPECT_FALSE(point_in_true_shadow(q * 0.9, below, L)); // really not shadowed

    // Straddling: from y = -1 to y = 1. Its guarded shadow is the projection of the part with
    // y >= 0; sample the floor and compare with the exact ray test.
    const std::array<Vec3, 3> tri = {Vec3{-0.5, -1, 0.2}, Vec3{0.6, 1, -0.3}, Vec3{-0.4, 1, 0.5}};
    const std::vector<Vec3> guarded = planar_shadow_polygon(tri, floor, L, true);
    const std::vector<Vec3> naive = planar_shadow_polygon(tri, floor, L, false);
    ASSERT_GE(guarded.size(), 3u);
    auto inside = [](const std::vector<Vec3>& poly, const Vec3& q) {
        // Convex polygon in the floor: same side of every edge (x-z plane).
        int pos = 0, neg = 0;
        for (size_t i = 0; i < poly.size(); ++i) {
            const Vec3 a = poly[i], b = poly[(i + 1) % poly.size()];
            const double c = (b.x - a.x) * (q.z - a.z) - (b.z - a.z) * (q.x - a.x);
            pos += c > 0;
            neg += c < 0;
        }
        return pos == 0 || neg == 0;
    };
    int naive_false = 0, guarded_wrong = 0;
    for (double x = -2; x <= 2; x += 0.0137)
        for (double z = -2; z <= 2; z += 0.0131) {
            const Vec3 q{x, 0, z};
            const bool truth = point_in_true_shadow(q, tri, L);
            naive_false += inside(naive, q) && !truth;
            guarded_wrong += inside(guarded, q) != truth;
        }
    EXPECT_GT(naive_false, 100);
    // The sample grid never lands exactly on a polygon edge (irrational-ish steps), and both
    // sides are exact in double: no mismatch.
    EXPECT_EQ(guarded_wrong, 0);
}

// Anti-shadow: a point light between the plane and part of the object. Points above the light
// (pi . x > pi . L) have w < 0 and project through infinity to the far side; the guard keeps
// only the part below the light's level.
TEST(PlanarShadow, GeometryAboveThePointLightCastsNoShadow) {
    const Plane floor = plane_through({0, 0, 0}, {0, 1, 0});
    const Vec4 L = point_light_h({0, 2, 0});
    const std::array<Vec3, 3> above = {Vec3{1, 3, 0}, Vec3{2, 3, 0}, Vec3{1.5, 3, 1}};
    const Mat4 m = planar_shadow_matrix(floor, L);
    EXPECT_LT((m * Vec4(above[0], 1.0)).w, 0.0); // the naive divide would mirror it
    EXPECT_TRUE(planar_shadow_polygon(above, floor, L, true).empty());
    // And a light below the plane's lit side casts nothing at all.
    EXPECT_TRUE(planar_shadow_polygon({Vec3{0, 1, 0}, Vec3{1, 1, 0}, Vec3{0, 1, 1}}, floor,
                                      point_light_h({0, -1, 0}), true)
                    .empty());
}
