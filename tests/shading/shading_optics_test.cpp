// Dielectric optics (core/shading/optics.h) against scenes/stress/STIFF-CASES.md RT-9 and values derived
// here in double.

#include "core/shading/optics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace cl {
namespace {

constexpr double pi = std::numbers::pi;
/// RT-9's table gives 10 decimals computed with mpmath; our double formula differs from it
/// by rounding only (~1e-16) plus the table's last-digit rounding (5e-11).
constexpr double table_tol = 1e-10;

double cosd(double deg) {
    return std::cos(deg * pi / 180);
}

TEST(Fresnel, NormalIncidenceIsSquaredIndexRatio) {
    // ((n - 1)/(n + 1))^2 = (0.5/2.5)^2 = 0.04 from both sides.
    EXPECT_NEAR(fresnel_dielectric(1.0, 1.5), 0.04, 1e-16);
    EXPECT_NEAR(fresnel_dielectric(1.0, 1.0 / 1.5), 0.04, 1e-16);
}

TEST(Fresnel, AirToGlassTableRT9) {
    struct Row {
        double deg, r;
    };
    for (const Row& row : {Row{0, 0.0400000000}, Row{45, 0.0502399110}, Row{80, 0.3877043547},
                           Row{89, 0.9041849498}, Row{89.9, 0.9899118769}})
        EXPECT_NEAR(fresnel_dielectric(cosd(row.deg), 1.5), row.r, table_tol) << row.deg;
    EXPECT_DOUBLE_EQ(fresnel_dielectric(0.0, 1.5), 1.0); // grazing: total reflection
}

TEST(Fresnel, BrewsterAngleHasNoPReflection) {
    // tan(theta_B) = n: theta_B = atan(1.5) = 56.3099324740 deg (RT-9).
    const double tb = std::atan(1.5);
    EXPECT_NEAR(tb * 180 / pi, 56.3099324740, 1e-9);
    const FresnelSP sp = fresnel_dielectric_sp(std::cos(tb), 1.5);
    EXPECT_LT(sp.rp, 1e-30);
    EXPECT_NEAR(0.5 * sp.rs, 0.0739644970, table_tol);
}

TEST(Fresnel, GlassToAirTableAndTIR) {
    const double eta = 1.0 / 1.5;
    struct Row {
        double deg, r;
    };
    for (const Row& row : {Row{30, 0.0551901673}, Row{40, 0.2452912043}, Row{41.8, 0.8907719215},
                           Row{41.81, 0.9798553651}})
        EXPECT_NEAR(fresnel_dielectric(cosd(row.deg), eta), row.r, table_tol) << row.deg;
    // Critical angle asin(1/1.5) = 41.8103148958 deg; beyond it TIR gives exactly 1.
    EXPECT_NEAR(std::asin(1 / 1.5) * 180 / pi, 41.8103148958, 1e-9);
    EXPECT_EQ(fresnel_dielectric(cosd(41.82), eta), 1.0);
    EXPECT_EQ(fresnel_dielectric(cosd(60), eta), 1.0);
    Vec3 t;
    EXPECT_FALSE(refract(normalize(Vec3{std::sin(0.8), -std::cos(0.8), 0}), {0, 1, 0}, eta, t));
}

TEST(Fresnel, CosineNearTheCriticalAngleKeepsPrecision) {
    // RT-9: at theta_c - 1e-7 rad the exact cos(theta_t) is 4.7287e-4 (float32 gives 5.98e-4).
    const double theta = std::asin(1 / 1.5) - 1e-7;
    const double cos_t = refracted_cosine(std::cos(theta), 1.0 / 1.5);
    EXPECT_NEAR(cos_t, 4.7287e-4, 1e-8);
    // Derived here: sin t = 1.5 sin(theta); cos t = sqrt((1 - sin t)(1 + sin t)).
    const double st = 1.5 * std::sin(theta);
    EXPECT_NEAR(cos_t, std::sqrt((1 - st) * (1 + st)), 1e-12);
}

TEST(Fresnel, IndexMatchedInterfaceIsInvisible) {
    EXPECT_LT(fresnel_dielectric(cosd(37), 1.0), 1e-30);
    const Vec3 d = normalize(Vec3{0.3, -0.8, 0.1});
    Vec3 t;
    ASSERT_TRUE(refract(d, {0, 1, 0}, 1.0, t));
    EXPECT_NEAR(length(t - d), 0.0, 1e-15);
}

TEST(Fresnel, ReciprocalAcrossTheInterface) {
    // Stokes: R(i, n1 -> n2) = R(t, n2 -> n1); what makes the slab series close.
    for (double deg : {0.0, 20.0, 45.0, 70.0, 85.0}) {
        const double ci = cosd(deg), ct = refracted_cosine(ci, 1.5);
        EXPECT_NEAR(fresnel_dielectric(ci, 1.5), fresnel_dielectric(ct, 1 / 1.5), 1e-14) << deg;
    }
}

TEST(Snell, RefractedDirectionObeysSnellAndIsUnit) {
    const Vec3 n{0, 1, 0};
    for (double deg : {0.0, 10.0, 45.0, 80.0, 89.9}) {
        const double a = deg * pi / 180;
        const Vec3 d{std::sin(a), -std::cos(a), 0};
        Vec3 t;
        ASSERT_TRUE(refract(d, n, 1.5, t));
        EXPECT_NEAR(length(t), 1.0, 1e-15);
        EXPECT_NEAR(std::sin(a), 1.5 * t.x, 1e-15); // n1 sin i = n2 sin t
        EXPECT_LT(t.y, 0);                          // continues through the surface
    }
}

TEST(Schlick, EndPoints) {
    EXPECT_NEAR(schlick_f0(1.5), 0.04, 1e-16);
    EXPECT_NEAR(fresnel_schlick(1.0, 0.04), 0.04, 1e-16);
    EXPECT_DOUBLE_EQ(fresnel_schlick(0.0, 0.04), 1.0);
    // RT-9's Schlick column: 0.0421 at 45 deg, 0.4099 at 80 deg.
    EXPECT_NEAR(fresnel_schlick(cosd(45), 0.04), 0.0421, 1e-4);
    EXPECT_NEAR(fresnel_schlick(cosd(80), 0.04), 0.4099, 1e-4);
}

TEST(Mirror, ReflectsAboutTheNormal) {
    const Vec3 r = mirror_direction(normalize(Vec3{1, -1, 0}), {0, 1, 0});
    EXPECT_NEAR(r.x, std::sqrt(0.5), 1e-15);
    EXPECT_NEAR(r.y, std::sqrt(0.5), 1e-15);
}

} // namespace
} // namespace cl
