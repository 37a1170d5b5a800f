// Light evaluation (core/shading/lights.h): E_perp per light type as scenes/FORMAT.md defines
// it, and the stratified area-light estimate against the closed-form irradiance of a
// rectangle.

#include "core/shading/lights.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace cl {
namespace {

constexpr double pi = std::numbers::pi;

TEST(PointLight, InverseSquare) {
    const LightSample s = sample_point_light(PointLight{{0, 2, 0}, {100, 50, 25}}, {1, 0, 0});
    // r^2 = 5; E_perp = I / 5; the receiver cosine (2/sqrt 5) is NOT included.
    EXPECT_DOUBLE_EQ(s.e_perp.x, 20.0);
    EXPECT_DOUBLE_EQ(s.distance, std::sqrt(5.0));
    EXPECT_NEAR(s.wi.y, 2 / std::sqrt(5.0), 1e-15);
    // RT-11: E = I h/(h^2 + x^2)^1.5 = 100 * 2 / 5^1.5 = 17.88854382 for h = 2, x = 1.
    EXPECT_NEAR(s.e_perp.x * s.wi.y, 17.88854382, 1e-8);
}

TEST(SpotLight, SmoothstepProfileWithoutExtraCosine) {
    const SpotLight spot{{0, 0, 0}, {0, -1, 0}, {1, 1, 1}, 30.0, 0.5};
    const double c = std::cos(30 * pi / 180);
    EXPECT_EQ(spot_profile(spot, std::cos(31 * pi / 180)), 0.0); // outside the cone
    EXPECT_EQ(spot_profile(spot, 1.0), 1.0);                     // on the axis
    // t = 1/2 at cos a = c + 0.5 (1 - c) 0.5: smoothstep(1/2) = 1/2.
    EXPECT_NEAR(spot_profile(spot, c + 0.25 * (1 - c)), 0.5, 1e-15);
    // t = 1/4: 1/16 (3 - 1/2) = 0.15625.
    EXPECT_NEAR(spot_profile(spot, c + 0.125 * (1 - c)), 0.15625, 1e-14);
    // Inside the full-intensity core: exactly I / r^2, no cos a.
    const LightSample s = sample_spot_light(spot, {0.1, -2, 0});
    EXPECT_NEAR(s.e_perp.x, 1.0 / (4 + 0.01), 1e-15);
}

TEST(DirectionalLight, DirectionIsWhereTheLightTravels) {
    const LightSample s =
        sample_directional_light(DirectionalLight{{0, -2, 0}, {3, 3, 3}}, {5, 5, 5});
    EXPECT_EQ(s.wi, Vec3(0, 1, 0));
    EXPECT_TRUE(std::isinf(s.distance));
    EXPECT_EQ(s.e_perp, Rgb(3.0));
}

TEST(Strata, ExactCountAsSquareAsPossible) {
    EXPECT_EQ(strata_grid(16).nx, 4);
    EXPECT_EQ(strata_grid(16).ny, 4);
    EXPECT_EQ(strata_grid(8).nx, 2);
    EXPECT_EQ(strata_grid(8).ny, 4);
    EXPECT_EQ(strata_grid(7).nx, 1);
    EXPECT_EQ(strata_grid(7).count(), 7);
    EXPECT_EQ(strata_grid(1).count(), 1);
}

/// Irradiance at a point on the axis of a rectangle a x b at height h, of radiance L,
/// parallel to the receiver: four corner form factors (Howell catalogue C-11 style,
/// differential area to a parallel rectangle at its corner):
///   F_corner = 1/(2 pi) [X/sqrt(1+X^2) atan(Y/sqrt(1+X^2)) + Y/sqrt(1+Y^2) atan(X/sqrt(1+Y^2))]
/// with X = (a/2)/h, Y = (b/2)/h; E = pi L * 4 F_corner.
double rectangle_irradiance(double L, double a, double b, double h) {
    const double X = a / 2 / h, Y = b / 2 / h;
    const double f = (X / std::sqrt(1 + X * X) * std::atan(Y / std::sqrt(1 + X * X)) +
                      Y / std::sqrt(1 + Y * Y) * std::atan(X / std::sqrt(1 + Y * Y))) /
                     (2 * pi);
    return pi * L * 4 * f;
}

TEST(AreaLight, StratifiedSumApproachesTheRectangleIrradiance) {
    // 1 x 0.5 m panel 1 m above the point, facing down, L = 2.
    const AreaLight light{
        {0, 1, 0}, {0.5, 0, 0}, {0, 0, 1}, {2, 2, 2}}; // u x v = (0, -0.5, 0): faces -Y
    ASSERT_LT(cross(light.u, light.v).y, 0);
    const Vec3 p{0, 0, 0}, n{0, 1, 0};
    const double truth = rectangle_irradiance(2.0, 0.5, 1.0, 1.0);
    for (int side : {4, 16, 64}) {
        const StrataGrid g = strata_grid(side * side);
        double e = 0;
        for (int k = 0; k < g.count(); ++k) {
            const LightSample s = sample_area_light(light, p, g, k, 0.5, 0.5); // stratum centres
            e += s.e_perp.x * dot(n, s.wi);
        }
        // Midpoint rule: error O(1/side^2); 0.5/side^2 relative bounds it here.
        EXPECT_NEAR(e, truth, truth * 0.5 / (side * side)) << side;
    }
}

TEST(AreaLight, OneSided) {
    const AreaLight light{{0, 1, 0}, {0, 0, 1}, {0.5, 0, 0}, {1, 1, 1}}; // u x v = +Y: away from p
    const LightSample s = sample_area_light(light, {0, 0, 0}, strata_grid(1), 0, 0.5, 0.5);
    EXPECT_EQ(s.e_perp, Rgb(0.0));
}

} // namespace
} // namespace cl
