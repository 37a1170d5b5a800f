// Properties of the lighting models (core/shading/brdf.h): exact formulas at chosen
// configurations, Helmholtz reciprocity, energy by numeric hemisphere integration, and the
// Phong exponent extremes of scenes/stress/STIFF-CASES.md RT-12.

#include "core/shading/brdf.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace cl {
namespace {

constexpr double pi = std::numbers::pi;
/// Reciprocity and closed-form checks compare two evaluations of one double formula in a
/// different operation order: a few ulps. 1e-12 relative leaves room for ~4500 ulps.
constexpr double formula_rel_tol = 1e-12;

Vec3 dir(double theta_deg, double phi_deg) {
    const double t = theta_deg * pi / 180, p = phi_deg * pi / 180;
    return {std::sin(t) * std::cos(p), std::cos(t), std::sin(t) * std::sin(p)}; // +Y is the normal
}
const Vec3 n_up{0, 1, 0};

/// Directional albedo: integral of f(wo, wi) cos(theta_i) over the hemisphere, midpoint rule
/// in (mu = cos theta_i, phi) with nu x nphi cells (d omega = d mu d phi).
template <class F> double directional_albedo(F f, const Vec3& wo, int nu, int nphi) {
    double sum = 0;
    for (int i = 0; i < nu; ++i) {
        const double mu = (i + 0.5) / nu, s = std::sqrt(1 - mu * mu);
        for (int j = 0; j < nphi; ++j) {
            const double phi = (j + 0.5) / nphi * 2 * pi;
            const Vec3 wi{s * std::cos(phi), mu, s * std::sin(phi)};
            sum += f(wo, wi) * mu;
        }
    }
    return sum * (1.0 / nu) * (2 * pi / nphi);
}

TEST(Lambert, IsAlbedoOverPi) {
    const Rgb f = lambert_brdf(Lambert{{0.8, 0.5, 0.25}});
    EXPECT_DOUBLE_EQ(f.x, 0.8 / pi);
    EXPECT_DOUBLE_EQ(f.z, 0.25 / pi);
}

TEST(Lambert, HemisphereIntegralIsAlbedo) {
    const Lambert m{{0.8, 0.8, 0.8}};
    const double a = directional_albedo([&](const Vec3&, const Vec3&) { return lambert_brdf(m).x; },
                                        dir(30, 0), 400, 64);
    // Midpoint rule of the integrand mu (linear in mu): exact up to rounding; 1e-12 for the
    // 25600-term sum.
    EXPECT_NEAR(a, 0.8, 1e-12);
}

TEST(Lambert, ReflectedRadianceIsRhoOverPiTimesECos) {
    const MaterialModel m = Lambert{{0.5, 0.5, 0.5}};
    const Vec3 wi = dir(60, 10);
    const Rgb L = reflected_radiance(m, n_up, dir(20, 200), wi, Rgb(2.0));
    // rho/pi * E * cos 60 = 0.5/pi * 2 * 0.5, derived here.
    EXPECT_NEAR(L.x, 0.5 / pi, formula_rel_tol);
}

TEST(Phong, MatchesTheEmpiricalFormula) {
    const Phong m{{0.6, 0.4, 0.2}, {0.3, 0.3, 0.3}, 20.0};
    const Vec3 wi = dir(40, 0), wo = dir(30, 180);
    const Rgb E{1.5, 1.5, 1.5};
    const Rgb L = phong_radiance(m, n_up, wo, wi, E);
    // By hand: r = reflect(-l, n) has theta 40 at phi 180; v has theta 30 at phi 180, so
    // r.v = cos(10 deg). L = rho/pi E cos40 + k_s E/pi cos(10)^20.
    const double c40 = std::cos(40 * pi / 180), c10 = std::cos(10 * pi / 180);
    const double expect = 0.6 / pi * 1.5 * c40 + 0.3 * 1.5 / pi * std::pow(c10, 20.0);
    EXPECT_NEAR(L.x, expect, formula_rel_tol * expect);
}

TEST(BlinnPhong, MatchesTheEmpiricalFormula) {
    const BlinnPhong m{{0.6, 0.4, 0.2}, {0.3, 0.3, 0.3}, 50.0};
    const Vec3 wi = dir(40, 0), wo = dir(20, 180);
    const Rgb L = blinn_phong_radiance(m, n_up, wo, wi, Rgb(1.0));
    // h = normalize(l + v) lies at theta = (40 - 20)/2 = 10 deg: n.h = cos 10.
    const double expect =
        0.6 / pi * std::cos(40 * pi / 180) + 0.3 / pi * std::pow(std::cos(10 * pi / 180), 50.0);
    EXPECT_NEAR(L.x, expect, formula_rel_tol * expect);
}

TEST(Phong, AmbientIsRhoTimesIaOnlyForEmpiricalModels) {
    const Rgb ia{0.1, 0.2, 0.3};
    const Rgb a = ambient_radiance(Phong{{0.5, 0.5, 0.5}, {0, 0, 0}, 32}, ia);
    EXPECT_DOUBLE_EQ(a.y, 0.1);
    EXPECT_EQ(ambient_radiance(Lambert{{0.5, 0.5, 0.5}}, ia), Rgb(0.0));
    EXPECT_EQ(ambient_radiance(CookTorrance{}, ia), Rgb(0.0));
}

TEST(AllModels, LightBelowTheHorizonContributesNothing) {
    const Vec3 below = {0.6, -0.1, 0.0};
    const Vec3 wo = normalize(Vec3{-0.99, 0.05, 0.0}); // grazing view: r.v > 0 for the phong lobe
    for (const MaterialModel& m :
         {MaterialModel{Lambert{}}, MaterialModel{Phong{{0.5, 0.5, 0.5}, {1, 1, 1}, 1.0}},
          MaterialModel{BlinnPhong{{0.5, 0.5, 0.5}, {1, 1, 1}, 1.0}}, MaterialModel{CookTorrance{}},
          MaterialModel{OrenNayar{{0.5, 0.5, 0.5}, 0.5}}})
        EXPECT_EQ(reflected_radiance(m, n_up, wo, normalize(below), Rgb(1.0)), Rgb(0.0));
}

// RT-12: exponent extremes. No NaN anywhere; x <= 0 gives 0 for every exponent, including 0.
TEST(Phong, ExponentExtremesGiveNoNaN) {
    for (double h : {0.0, 1e-3, 1.0, 1e4, 1e6})
        for (double x : {-1.0, -0.0, 0.0, 1e-300, 0.5, 1.0}) {
            const double v = clamped_power(x, h);
            EXPECT_FALSE(std::isnan(v)) << "x " << x << " h " << h;
            if (x <= 0) {
                EXPECT_EQ(v, 0.0) << "pow(0, 0) must not switch the lobe on";
            }
        }
    EXPECT_EQ(clamped_power(1.0, 1e6), 1.0);
}

TEST(Phong, NormalisedLobeIntegratesToOneUpToExponent1e4) {
    // RT-12: (n + 2)/(2 pi) cos^n integrated against cos over the hemisphere is exactly 1
    // (2 pi (n+2)/(2 pi) / (n + 2)). Midpoint rule in mu with 2e6 cells resolves the lobe
    // of n = 1e4 (width ~1e-4 in mu) to better than 1e-3, RT-12's bound.
    for (double n : {1.0, 100.0, 1e4}) {
        const int cells = 2000000;
        double sum = 0;
        for (int i = 0; i < cells; ++i) {
            const double mu = (i + 0.5) / cells;
            sum += (n + 2) / (2 * pi) * clamped_power(mu, n) * mu;
        }
        EXPECT_NEAR(sum * 2 * pi / cells, 1.0, 1e-3) << "n = " << n;
    }
}

TEST(Phong, HalfMaxAngleAtExponent1e6) {
    // RT-12: half-max half-angle 0.06746 deg at n = 1e6. cos^n = 1/2 at
    // theta = acos(2^(-1/n)); derived here in double.
    const double n = 1e6, theta = std::acos(std::pow(2.0, -1.0 / n)) * 180 / pi;
    EXPECT_NEAR(theta, 0.06746, 1e-5);
    // The lobe evaluated through the double dot product of unit vectors at that angle.
    const Vec3 l = dir(45, 0);
    const Vec3 v = dir(45 - theta, 180);
    const Rgb L = phong_radiance(Phong{{0, 0, 0}, {1, 1, 1}, n}, n_up, v, l, Rgb(pi));
    // A 1-ulp error in a double cosine is 2^-53 n = 1e-10 relative here (RT-12's float
    // warning is 6%): 1e-6 is generous.
    EXPECT_NEAR(L.x, 0.5, 1e-6);
}

TEST(CookTorrance, GgxDistributionIsNormalised) {
    // integral of D(h) cos(theta_h) d omega_h = 1 (the GGX normalisation; Walter et al. 2007).
    for (double alpha : {0.05, 0.1, 0.25, 0.5, 1.0}) {
        const int cells = 2000000;
        double sum = 0;
        for (int i = 0; i < cells; ++i) {
            const double mu = (i + 0.5) / cells;
            sum += ggx_distribution(mu, alpha) * mu;
        }
        // Midpoint rule error for the peak of width ~alpha^2 in mu: <1e-6 at these cells.
        EXPECT_NEAR(sum * 2 * pi / cells, 1.0, 1e-6) << "alpha " << alpha;
    }
}

TEST(CookTorrance, Reciprocity) {
    const CookTorrance m{{0.3, 0.2, 0.1}, {1, 1, 1}, 0.4, 1.5};
    for (double ti : {5.0, 30.0, 60.0, 85.0})
        for (double to : {0.0, 20.0, 45.0, 80.0})
            for (double phi : {0.0, 90.0, 170.0}) {
                const Vec3 a = dir(ti, 0), b = dir(to, phi);
                const Rgb f1 = cook_torrance_brdf(m, n_up, a, b),
                          f2 = cook_torrance_brdf(m, n_up, b, a);
                EXPECT_NEAR(f1.x, f2.x, formula_rel_tol * f1.x) << ti << " " << to << " " << phi;
            }
}

TEST(CookTorrance, SpecularLobeReflectsAtMostAllEnergy) {
    // White-furnace test of the lobe alone: albedo 0, specular 1, and ior 1e6 so that
    // Schlick's F0 = ((ior-1)/(ior+1))^2 = 1 - 4e-6: what remains is D G, which with Smith G
    // can only lose energy (single scattering), never create it.
    auto albedo = [](double roughness, double to) {
        const CookTorrance m{{0, 0, 0}, {1, 1, 1}, roughness, 1e6};
        return directional_albedo(
            [&](const Vec3& wo, const Vec3& wi) { return cook_torrance_brdf(m, n_up, wo, wi).x; },
            dir(to, 0), 1500, 360);
    };
    for (double roughness : {0.3, 0.5, 0.7, 1.0})
        for (double to : {0.0, 30.0, 60.0, 80.0}) {
            const double a = albedo(roughness, to);
            // Midpoint quadrature of the lobe (alpha >= 0.09: >= 6 cells across it in mu and
            // phi at 1500 x 360) is within 3e-4 of the 2x finer grid (checked in development).
            EXPECT_LE(a, 1.0 + 1e-3) << "roughness " << roughness << " theta_o " << to;
            EXPECT_GT(a, 0.3);
        }
    // Closed form at alpha = 1, normal view: D = 1/pi, G1(v) = 1, G1(l) = 2c/(1 + c), so
    // albedo = 2 pi int_0^1 c / (2 pi (1 + c)) dc = 1 - ln 2 = 0.30685 (times F in [F0, 1]).
    EXPECT_NEAR(albedo(1.0, 0.0), 1.0 - std::log(2.0), 1e-5);
    // Smooth lobe at normal view keeps almost everything (measured 0.9906 at roughness 0.3).
    EXPECT_GT(albedo(0.3, 0.0), 0.98);
}

TEST(CookTorrance, DiffusePartIsRhoOverPiAndRoughnessZeroIsFinite) {
    const CookTorrance m{{0.5, 0.5, 0.5}, {1, 1, 1}, 0.0, 1.5};
    const Rgb f = cook_torrance_brdf(m, n_up, dir(10, 0), dir(10, 180));
    EXPECT_DOUBLE_EQ(f.x, 0.5 / pi); // the delta lobe is not hit by a light sample
}

TEST(OrenNayar, SigmaZeroIsLambert) {
    const Rgb f = oren_nayar_brdf(OrenNayar{{0.7, 0.7, 0.7}, 0.0}, n_up, dir(30, 0), dir(50, 120));
    EXPECT_DOUBLE_EQ(f.x, 0.7 / pi);
}

TEST(OrenNayar, MatchesEquation30) {
    // sigma = 0.5: A = 1 - 0.5*0.25/0.58, B = 0.45*0.25/0.34; theta_i = 60, theta_r = 30,
    // phi difference 0: sin(alpha) tan(beta) = sin 60 tan 30 = 0.5.
    const double A = 1 - 0.5 * 0.25 / (0.25 + 0.33), B = 0.45 * 0.25 / (0.25 + 0.09);
    const Rgb f = oren_nayar_brdf(OrenNayar{{1, 1, 1}, 0.5}, n_up, dir(30, 0), dir(60, 0));
    EXPECT_NEAR(f.x, (A + B * 0.5) / pi, formula_rel_tol);
}

TEST(OrenNayar, Reciprocity) {
    const OrenNayar m{{0.6, 0.6, 0.6}, 0.8};
    for (double ti : {5.0, 40.0, 75.0})
        for (double to : {10.0, 50.0, 85.0}) {
            const Vec3 a = dir(ti, 0), b = dir(to, 30);
            EXPECT_NEAR(oren_nayar_brdf(m, n_up, a, b).x, oren_nayar_brdf(m, n_up, b, a).x,
                        formula_rel_tol);
        }
}

TEST(OrenNayar, QualitativeModelEnergy) {
    // The qualitative model drops the interreflection term: it loses energy for rough
    // surfaces and, for small sigma, slightly exceeds 1 at grazing view (python3 midpoint
    // integration: sigma 0.2 gives 1.0066 at 80 deg, 1.0144 at 89 deg). Asserted as measured
    // properties of eq. 30, not as conservation.
    auto albedo = [](double sigma, double to) {
        const OrenNayar m{{1, 1, 1}, sigma};
        return directional_albedo(
            [&](const Vec3& wo, const Vec3& wi) { return oren_nayar_brdf(m, n_up, wo, wi).x; },
            dir(to, 0), 600, 400);
    };
    for (double sigma : {0.2, 0.5, 1.0})
        for (double to : {0.0, 45.0})
            EXPECT_LE(albedo(sigma, to), 1.0) << sigma << " " << to;
    EXPECT_NEAR(albedo(0.2, 80.0), 1.0066, 1e-3);
    EXPECT_NEAR(albedo(1.0, 0.0), 0.62406, 1e-3);
}

TEST(Specular, MirrorAndGlassHaveNoLocalTerm) {
    EXPECT_TRUE(is_specular(Mirror{}));
    EXPECT_TRUE(is_specular(Glass{}));
    EXPECT_FALSE(is_specular(Lambert{}));
    EXPECT_EQ(reflected_radiance(Mirror{}, n_up, dir(0, 0), dir(0, 0), Rgb(1.0)), Rgb(0.0));
}

} // namespace
} // namespace cl
