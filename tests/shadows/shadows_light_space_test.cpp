#include "core/shadows/light_space.h"
#include "core/shadows/shadow_map.h"

#include "analytic_fill.h"

#include "core/base/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

using namespace cl;
using namespace cl::shadows;

namespace {
// Light-space coordinates here are a few dot products and one divide of O(10) values in
// double: 1e-9 is ~1e6 ulps, far above their rounding and far below a texel (>= 1e-3).
constexpr double k_coord_tol = 1e-9;
constexpr int k_size = 512;

Bounds3 box_bounds(const Vec3& lo, const Vec3& hi) {
    Bounds3 b;
    b.extend(lo);
    b.extend(hi);
    return b;
}

/// NDC of p through the face's GL matrix (the rasterizer's path), for comparison.
Vec3 ndc_of(const LightFace& f, const Vec3& p) {
    const Vec4 c = f.view_proj * Vec4(p, 1.0);
    return c.xyz() / c.w;
}
double radians(double d) {
    return d * std::numbers::pi / 180.0;
}
} // namespace

TEST(LightSpace, DirectionalFitCoversEveryCornerInsideTheMap) {
    const Bounds3 b = box_bounds({-3, -0.5, -2}, {4, 2, 5});
    const Vec3 dir = normalize(Vec3(0.3, -1.0, 0.45));
    const LightView v = directional_light_view(dir, b);
    ASSERT_EQ(v.faces.size(), 1u);
    for (int i = 0; i < 8; ++i) {
        const ShadowCoord c = light_space_coord(v, b.corner(i), k_size);
        EXPECT_EQ(c.status, LookupStatus::inside) << i;
    }
    // The fit is tight: some corner lies within 1% of the window's edge (margin k_fit_margin
    // = 1e-3 of the extent, so within 1% fails only if the fit were loose).
    double max_ndc = 0;
    for (int i = 0; i < 8; ++i) {
        const Vec3 n = ndc_of(v.faces[0], b.corner(i));
        max_ndc = std::max({max_ndc, std::abs(n.x), std::abs(n.y)});
    }
    EXPECT_GT(max_ndc, 0.99);
}

TEST(LightSpace, FaceFrameAgreesWithTheRasterizerMatrices) {
    // The lookup uses the face frame; the rasterizer uses view_proj. Same texel, same depth.
    const Bounds3 b = box_bounds({-2, 0, -2}, {2, 1, 2});
    std::vector<LightView> views = {
        directional_light_view(normalize(Vec3(1, -2, 0.5)), b),
        spot_light_view({0.5, 6, 0.2}, normalize(Vec3(0, -1, 0.1)), 35.0, b),
        point_light_view({0.1, 0.5, -0.2}, b)};
    for (const LightView& v : views)
        for (int f = 0; f < int(v.faces.size()); ++f)
            for (int k = 0; k < 50; ++k) {
                const LightFace& face = v.faces[size_t(f)];
                // Points along texel rays at a few depths: known texel, known depth.
                const double tx = 3.25 + 10.0 * k, ty = 500.0 - 9.5 * k;
                const Ray3 r = texel_ray(face, tx, ty, k_size);
                const Vec3 p = r.origin + r.direction * (0.7 + 0.05 * k);
                const ShadowCoord c = face_coord(face, f, p, k_size);
                EXPECT_NEAR(c.texel.x, tx, k_coord_tol * k_size);
                EXPECT_NEAR(c.texel.y, ty, k_coord_tol * k_size);
                const Vec3 n = ndc_of(face, p);
                EXPECT_NEAR((n.x + 1) * 0.5 * k_size, tx, k_coord_tol * k_size);
                EXPECT_NEAR((1 - n.y) * 0.5 * k_size, ty, k_coord_tol * k_size);
                EXPECT_NEAR((n.z + 1) * 0.5, standard_window_depth(face, c.depth), k_coord_tol);
                // Can fail: the neighbouring texel's ray is a whole texel away.
                const Ray3 r2 = texel_ray(face, tx + 1, ty, k_size);
                EXPECT_GT(
                    std::abs(face_coord(face, f, r2.origin + r2.direction, k_size).texel.x - tx),
                    0.5);
            }
}

TEST(LightSpace, SpotFieldOfViewIsTwiceTheCone) {
    const double cone = 25.0;
    const Bounds3 b = box_bounds({-5, -1, -5}, {5, 0, 5});
    const LightView v = spot_light_view({0, 4, 0}, {0, -1, 0}, cone, b);
    const LightFace& f = v.faces[0];
    EXPECT_NEAR(f.half_width, std::tan(radians(cone)), 1e-15);
    // A point on the cone, in the face's right direction, lands on the right edge (u = 1).
    const Vec3 p =
        f.eye + (f.forward * std::cos(radians(cone)) + f.right * std::sin(radians(cone))) * 3.0;
    const ShadowCoord c = light_space_coord(v, p, k_size);
    EXPECT_NEAR(c.texel.x, k_size, k_coord_tol * k_size);
    EXPECT_NEAR(c.texel.y, 0.5 * k_size, k_coord_tol * k_size);
    // Slightly outside the cone: outside the frustum (lit).
    const Vec3 q =
        f.eye +
        (f.forward * std::cos(radians(cone + 0.5)) + f.right * std::sin(radians(cone + 0.5))) * 3.0;
    EXPECT_EQ(light_space_coord(v, q, k_size).status, LookupStatus::outside_frustum);
}

TEST(LightSpace, CubeFacesPickTheMajorAxisAndCentreIt) {
    const Vec3 L{1, 2, 3};
    const LightView v = cube_view(L, 0.01, 50);
    ASSERT_EQ(v.faces.size(), 6u);
    const Vec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (int i = 0; i < 6; ++i) {
        const ShadowCoord c = light_space_coord(v, L + axes[i] * 2.0, k_size);
        EXPECT_EQ(c.face, i);
        EXPECT_EQ(c.status, LookupStatus::inside);
        EXPECT_NEAR(c.texel.x, 0.5 * k_size, k_coord_tol * k_size);
        EXPECT_NEAR(c.texel.y, 0.5 * k_size, k_coord_tol * k_size);
        EXPECT_NEAR(c.depth, 2.0, k_coord_tol);
    }
    // Every direction lands inside the face it selects (the six frusta tile the sphere).
    Rng rng(7, 1);
    for (int k = 0; k < 2000; ++k) {
        const Vec3 d(2 * rng.next_double() - 1, 2 * rng.next_double() - 1,
                     2 * rng.next_double() - 1);
        if (length(d) == 0) continue;
        const ShadowCoord c = light_space_coord(v, L + d, k_size);
        EXPECT_EQ(c.status, LookupStatus::inside) << d;
    }
}

// SM-7: lookups outside the light frustum and behind a spot light are lit; a point behind the
// light is rejected before the divide that would mirror it into the frustum.
TEST(LightSpace, SM7_BehindTheSpotLightIsRejectedBeforeDividing) {
    const LightView v = perspective_view({0, 0, 0}, {0, 0, -1}, 60.0, 0.1, 20.0);
    ShadowMap map(v, 64);
    // An occluder filling the whole frustum at depth 1.
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            map.store(0, x, y, 1.0);
    const Vec3 behind{0.3, -0.2, 5.0}; // behind the light: clip w = -5
    const ShadowCoord c = light_space_coord(v, behind, 64);
    EXPECT_EQ(c.status, LookupStatus::behind_light);
    const ShadowSample s = shadow_visibility(map, behind, {0, 0, -1}, {}, {});
    EXPECT_EQ(s.visibility, 1.0);
    // The naive divide mirrors it to (-0.3, 0.2, -5) and lands inside the frustum at a texel
    // whose occluder (depth 1 < 5) would shadow it: the failure SM-7 guards against.
    const Vec4 clip = v.faces[0].view_proj * Vec4(behind, 1.0);
    ASSERT_LT(clip.w, 0.0);
    const Vec3 ndc = clip.xyz() / clip.w;
    EXPECT_LT(std::abs(ndc.x), 1.0);
    EXPECT_LT(std::abs(ndc.y), 1.0);
    EXPECT_LT(map.depth(0, int((ndc.x + 1) * 32), int((1 - ndc.y) * 32)), 5.0);

    // Outside uv, and beyond far: lit (border 1.0), not clamped to the occluded border texels.
    const Vec3 outside{10.0, 0.0, -2.0};
    EXPECT_EQ(light_space_coord(v, outside, 64).status, LookupStatus::outside_frustum);
    EXPECT_EQ(shadow_visibility(map, outside, {0, 0, 1}, {}, {}).visibility, 1.0);
    const Vec3 beyond{0.0, 0.0, -25.0};
    EXPECT_EQ(light_space_coord(v, beyond, 64).status, LookupStatus::outside_frustum);
    EXPECT_EQ(shadow_visibility(map, beyond, {0, 0, 1}, {}, {}).visibility, 1.0);
    // And a point inside, beyond the occluder, is shadowed (the map is really used).
    EXPECT_EQ(shadow_visibility(map, {0.1, 0.1, -5.0}, {0, 0, 1}, {}, {}).visibility, 0.0);
}

TEST(LightSpace, LightViewForAreaLightFailsWhenTheGeometrySurroundsIt) {
    Light light;
    light.loc = {"scene.toml", 12, 1};
    light.shape = AreaLight{{0, 0, 0}, {1, 0, 0}, {0, 0, -1}, {1, 1, 1}}; // emits along +y
    const Expected<LightView> ok = light_view_for(light, box_bounds({-1, 1, -1}, {1, 2, 1}));
    ASSERT_TRUE(ok.has_value());
    const Expected<LightView> bad = light_view_for(light, box_bounds({-5, -5, -5}, {5, 5, 5}));
    ASSERT_FALSE(bad.has_value());
    EXPECT_EQ(bad.error().loc.line, 12);
    EXPECT_NE(bad.error().message.find("area light"), std::string::npos);
    EXPECT_FALSE(light_view_for(light, Bounds3{}).has_value());
}
