// Energy conservation (issue 12): the closed boxes of scenes/stress (walls reflect 99% and
// 99.9%, emit L_e = 1: L = L_e / (1 - rho) = 100 and 1000), the hemisphere form factors whose
// rows sum to 1 there, the energy-balance warning of the other kinds, the bounces knob's
// "all" / 0 meaning, and the patch-size default that follows the scene's extent. Each closed-box
// render is 16 x 16 pixels and 384 patches (~0.1 s): cheap enough for CI.

#include "core/base/parallel.h"
#include "core/radiosity/radiosity.h"
#include "tests/radiosity/radiosity_test_util.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>

namespace cl {
namespace {

using radiosity_test::load;
using radiosity_test::render_with;

/// Largest |pixel / want - 1| over the image (channel 0; the boxes are grey).
double max_rel_to(const Image& im, double want) {
    double worst = 0;
    for (int y = 0; y < im.height(); ++y)
        for (int x = 0; x < im.width(); ++x)
            worst = std::max(worst, std::fabs(im.at(x, y, 0) / want - 1.0));
    return worst;
}

struct Box {
    const char* file;
    double truth, tol;     // the scene's "radiosity:analytic" bound
    const char* tolerance; // solver tolerance: the default, or 1e-4 for the 99.9% box, whose
                           // 1e-6 takes ~7000 sweeps (3 s; `crosslight validate` runs that)
};
constexpr Box boxes[] = {{"scenes/stress/closed-box-99.toml", 100.0, 2e-2, "1e-6"},
                         {"scenes/stress/closed-box-999.toml", 1000.0, 5e-2, "1e-4"}};

TEST(ClosedBox, DefaultRadiosityConservesEnergy) {
    for (const Box& b : boxes) {
        const Scene s = load(b.file);
        const RenderResult r = render_with(RadiosityMethod{}, s, {{"tolerance", b.tolerance}});
        ASSERT_FALSE(r.image.empty());
        const double err = max_rel_to(r.image, b.truth);
        std::printf("%s default: pixel (8,8) %.4f, max_rel %.2e, rows [%.15f, %.15f], deficit "
                    "%.2e, error bound %.2e, %.2f s\n",
                    b.file, r.image.at(8, 8, 0), err, r.counters.at("row_sum_min"),
                    r.counters.at("row_sum_max"), r.counters.at("energy_deficit_mean"),
                    r.counters.at("error_bound"), r.wall_seconds);
        EXPECT_LE(err, b.tol) << b.file;
        // Every hemisphere ray meets a wall: each row sums to exactly 1 (to rounding: a sum of
        // 576 terms of 1/576) and nothing escapes.
        EXPECT_NEAR(r.counters.at("row_sum_min"), 1.0, 1e-12);
        EXPECT_NEAR(r.counters.at("row_sum_max"), 1.0, 1e-12);
        EXPECT_EQ(r.counters.at("escaped_fraction"), 0.0);
        EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
        EXPECT_EQ(r.settings.at("form_factor"), "hemisphere");
        EXPECT_EQ(r.settings.at("bounces"), "all");
        EXPECT_EQ(r.counters.at("patches"), 384); // 2 m box / 8: 0.25 m patches, 8 x 8 a wall
    }
}

TEST(ClosedBox, HemisphereRowsAreTheSameBitsForOneAndTwoThreads) {
    // Seeds by patch, point and stratum, never by thread: the golden holds on any machine.
    const Scene s = load("scenes/stress/closed-box-99.toml");
    set_thread_count(1);
    const RenderResult a = render_with(RadiosityMethod{}, s, {});
    set_thread_count(2);
    const RenderResult b = render_with(RadiosityMethod{}, s, {});
    set_thread_count(0);
    ASSERT_TRUE(a.image.same_shape(b.image));
    EXPECT_EQ(a.image.data(), b.image.data());
}

TEST(ClosedBox, RaycastDeficitIsWarnedWithItsPrediction) {
    // The former default: row sums 0.9866..0.9998 lose ~0.7% a bounce, amplified ~99x.
    const Scene s = load("scenes/stress/closed-box-99.toml");
    const RenderResult r = render_with(RadiosityMethod{}, s, {{"form_factor", "raycast"}});
    ASSERT_FALSE(r.image.empty());
    const double err = max_rel_to(r.image, 100.0);
    ASSERT_EQ(r.warnings.size(), 1u);
    std::printf("raycast: pixel %.3f, predicted %.3f; %s\n", r.image.at(8, 8, 0),
                r.counters.at("predicted_energy_error"), r.warnings[0].c_str());
    EXPECT_GT(err, 0.2); // it is wrong: -29% measured
    EXPECT_NE(r.warnings[0].find("too dark"), std::string::npos);
    EXPECT_NE(r.warnings[0].find("rho d / (1 - q)"), std::string::npos);
    // The prediction has the sign and the size of the error (first order: within 2x).
    const double actual = r.image.at(8, 8, 0) / 100.0 - 1.0,
                 predicted = r.counters.at("predicted_energy_error");
    EXPECT_LT(predicted, 0.0);
    EXPECT_GT(std::fabs(predicted), 0.5 * std::fabs(actual));
    EXPECT_LT(std::fabs(predicted), 2.0 * std::fabs(actual));
}

TEST(ClosedBox, OpenCornellBoxIsNotWarned) {
    // An open scene loses light legitimately: the closure rays count what escapes, so the
    // Cornell box (open front) with hemisphere form factors draws no warning.
    const Scene s = load("scenes/radiosity/cornell-box.toml");
    const RenderResult r = render_with(RadiosityMethod{}, s, {{"patch_size", "0.2"}});
    ASSERT_FALSE(r.image.empty());
    EXPECT_GT(r.counters.at("escaped_fraction"), 0.01);
    EXPECT_LT(std::fabs(r.counters.at("energy_deficit_mean")), 1e-12);
    EXPECT_TRUE(r.warnings.empty()) << r.warnings.front();
}

TEST(ClosedBox, BouncesZeroIsDirectOnlyAndAllIsTheDefault) {
    const Scene s = load("scenes/stress/closed-box-99.toml");
    // k = 0: emission alone (no indirect bounce), L_e = 1 on every pixel.
    const RenderResult zero = render_with(RadiosityMethod{}, s, {{"bounces", "0"}});
    ASSERT_FALSE(zero.image.empty());
    EXPECT_LE(max_rel_to(zero.image, 1.0), 6e-8); // float image rounding
    EXPECT_EQ(zero.counters.at("converged"), 0.0);
    // k = 4: L_e (1 + rho + ... + rho^4) = 4.90, pathtrace's default count.
    const RenderResult four = render_with(RadiosityMethod{}, s, {{"bounces", "4"}});
    const double series = 1 + 0.99 + 0.99 * 0.99 + std::pow(0.99, 3) + std::pow(0.99, 4);
    EXPECT_LE(max_rel_to(four.image, series), 1e-6);
    // "all" spelled out is the default.
    const RenderResult all = render_with(RadiosityMethod{}, s, {{"bounces", "all"}});
    EXPECT_EQ(all.counters.at("converged"), 1.0);
    EXPECT_LE(max_rel_to(all.image, 100.0), 2e-2);
    EXPECT_FALSE(
        RadiosityMethod{}.render(s, radiosity_test::options_of({{"bounces", "-1"}})).has_value());
    EXPECT_FALSE(
        RadiosityMethod{}.render(s, radiosity_test::options_of({{"bounces", "ALL"}})).has_value());
}

TEST(PatchSize, DefaultFollowsTheSceneExtent) {
    // The calibration floor (4 m) and its copies scaled by 1e-4 .. 1e4 mesh alike: the old
    // absolute 0.25 m asked the 1e3 copy for 2.6e8 patches and failed.
    const RenderResult unscaled =
        render_with(RadiosityMethod{}, load("scenes/calibration/lambert-point.toml"), {});
    ASSERT_FALSE(unscaled.image.empty());
    for (const char* f : {"scenes/stress/lambert-point-scale-1e3.toml",
                          "scenes/stress/lambert-point-scale-1e4.toml",
                          "scenes/stress/lambert-point-scale-1e-4.toml"}) {
        const RenderResult r = render_with(RadiosityMethod{}, load(f), {});
        ASSERT_FALSE(r.image.empty()) << f;
        EXPECT_EQ(r.counters.at("patches"), unscaled.counters.at("patches")) << f;
    }
    EXPECT_EQ(unscaled.counters.at("patches"), 64); // 4 m / 8 = 0.5 m: 8 x 8
}

// Measurement for the issue, not run in CI (hemicube alone takes ~10 s): the closed boxes for
// every form-factor kind. Run with --gtest_also_run_disabled_tests --gtest_filter='*Table*'.
TEST(ClosedBox, DISABLED_EveryFormFactorKindTable) {
    for (const Box& b : boxes) {
        const Scene s = load(b.file);
        for (const char* ff : {"hemisphere", "raycast", "analytic", "hemicube"}) {
            const RenderResult r = render_with(RadiosityMethod{}, s, {{"form_factor", ff}});
            if (r.image.empty()) continue;
            std::printf("%-34s %-10s pixel(8,8) %9.3f  max_rel %.3e  rows [%.5f, %.5f]  "
                        "reciprocity %.2e  predicted %+.3f  warned %zu  %.2f s\n",
                        b.file, ff, r.image.at(8, 8, 0), max_rel_to(r.image, b.truth),
                        r.counters.at("row_sum_min"), r.counters.at("row_sum_max"),
                        r.counters.at("reciprocity_error"), r.counters.at("predicted_energy_error"),
                        r.warnings.size(), r.wall_seconds);
        }
    }
}

} // namespace
} // namespace cl
