// Raytrace against the analytic oracle on the calibration scenes (ARCHITECTURE.md "Calibration"), each
// within the tolerance written in its scene file, and the proof that the tolerance can fail:
// the same scene with every light and emitter 1% brighter must exceed it.

#include "core/raytrace/whitted.h"
#include "oracles/analytic/analytic.h"
#include "tests/analytic/calibration_scenes.h"
#include "tests/raytrace/calibration_compare.h"

#include <gtest/gtest.h>

#include <cstdio>

namespace cl {
namespace {

using namespace cl::testing;

struct Pair {
    RenderResult ours;
    Reference truth;
};

Pair render_both(const Scene& s, const Options& o = {}) {
    RaytraceMethod m;
    AnalyticOracle a;
    auto ours = m.render(s, o);
    auto truth = a.render(s, Quality::ci, {});
    EXPECT_TRUE(ours.has_value()) << (ours ? "" : ours.error().format());
    EXPECT_TRUE(truth.has_value()) << (truth ? "" : truth.error().format());
    if (!ours || !truth) return {};
    return {std::move(*ours), std::move(*truth)};
}

class Calibration : public ::testing::TestWithParam<CalibrationCase> {};

TEST_P(Calibration, RaytraceMatchesAnalyticWithinTheFileTolerance) {
    const Scene s = GetParam().make();
    const Pair p = render_both(s);
    ASSERT_FALSE(p.ours.image.empty());
    EXPECT_GT(defined_fraction(p.truth.mask), 0.99);
    const double err = max_rel(p.ours.image, p.truth.image, p.truth.mask);
    std::printf("[ calib    ] %-22s max_rel raytrace vs analytic = %.3g (tolerance %.0e)\n",
                s.name.c_str(), err, GetParam().max_rel);
    RecordProperty("max_rel", std::to_string(err));
    EXPECT_LE(err, GetParam().max_rel);
    EXPECT_EQ(p.ours.counters.at("nan_samples"), 0);
}

TEST_P(Calibration, OnePercentBrighterLightFailsTheTolerance) {
    const Scene s = GetParam().make();
    RaytraceMethod m;
    AnalyticOracle a;
    auto ours = m.render(brighter(s, 1.01), {});
    auto truth = a.render(s, Quality::ci, {});
    ASSERT_TRUE(ours && truth);
    const double err = max_rel(ours->image, truth->image, truth->mask);
    EXPECT_GT(err, GetParam().max_rel);
    EXPECT_NEAR(err, 0.01, 1e-4); // the 1% shows up as exactly 1% (plus float noise)
}

TEST_P(Calibration, AntiAliasedRenderIsWithinTheStratificationBound) {
    // 16 stratified jittered samples (one per cell of a 4 x 4 grid) against the exact
    // box-filtered pixel (8x8 Gauss-Legendre, masked where a pixel straddles an edge). With
    // one sample per stratum, |estimate - mean| <= the mean over strata of the radiance's
    // range inside a stratum <= |grad L| * (stratum diagonal sqrt(2)/4 px). |grad L| per pixel
    // is taken as the largest difference to a 4-neighbour in the centre-sampled truth, with
    // 25% for the curvature between pixel centres; plus float rounding of the image. The
    // bound is then 0.44 |grad L| px: a sample grid misplaced by half a pixel (0.5 |grad L|)
    // fails it.
    Scene s = GetParam().make();
    const Reference centre = render_both(s).truth;
    s.image.samples = 16;
    const Pair p = render_both(s);
    ASSERT_FALSE(p.ours.image.empty());
    constexpr double stratum_diagonal = 0.35355339059327373; // sqrt(2)/4 pixel
    constexpr double curvature_margin = 1.25;
    constexpr double float_image = 1e-6; // 2^-24 relative of values up to ~4, plus the sum
    double worst = 0;
    for (int y = 1; y + 1 < s.image.height; ++y)
        for (int x = 1; x + 1 < s.image.width; ++x) {
            if (p.truth.mask.at(x, y, 0) == 0.0f) continue;
            for (int c = 0; c < 3; ++c) {
                const double v = centre.image.at(x, y, c);
                double g = 0;
                for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}})
                    g = std::max(g, std::fabs(centre.image.at(x + dx, y + dy, c) - v));
                const double bound = curvature_margin * stratum_diagonal * g + float_image;
                const double err = std::fabs(p.ours.image.at(x, y, c) - p.truth.image.at(x, y, c));
                worst = std::max(worst, err / bound);
                ASSERT_LE(err, bound) << x << "," << y << " channel " << c;
            }
        }
    std::printf("[ calib    ] %-22s 16 spp vs box filter: worst error / bound = %.3g\n",
                s.name.c_str(), worst);
}

INSTANTIATE_TEST_SUITE_P(Scenes, Calibration, ::testing::ValuesIn(calibration_cases()),
                         [](const auto& param_info) { return param_info.param.name; });

TEST(Calibration, ShallowGlassRecursionMissesExactlyTheTruncatedTerms) {
    // depth = 2 keeps F B (external reflection) and (1-F)^2 L_e (straight through), and drops
    // the rest of the series: T - (1-F)^2 = F^2 (1-F)/(1+F) of L_e and all of R_back B.
    // At the centre pixel (F = 0.04 to 1e-10) in the blue channel, L_e = 4, B = 0.3:
    const double F = 0.04, T = (1 - F) / (1 + F), Rb = F * (1 - F) / (1 + F);
    const double truth = F * 0.3 + T * 4 + Rb * 0.3;
    const double shallow = F * 0.3 + (1 - F) * (1 - F) * 4;
    Options o;
    o.values["depth"] = SettingValue{"2", {}};
    const Pair p = render_both(glass_slab_emitter(), o);
    ASSERT_FALSE(p.ours.image.empty());
    EXPECT_NEAR(p.truth.image.at(32, 31, 2), truth, 1e-6);
    EXPECT_NEAR(p.ours.image.at(32, 31, 2), shallow, 1e-6); // float image: 2^-24 * 3.7
    EXPECT_GT(max_rel(p.ours.image, p.truth.image, p.truth.mask), 1e-6) << "the tolerance sees it";
}

} // namespace
} // namespace cl
