// The `ao` method against the analytic oracle's AO closed forms on the calibration scenes
// (scenes/calibration/ao-*.toml), judged by the report's own test (bias_z of
// reports/suite/statistics.h, the scene's "ao:analytic" tolerance), and the known-wrong inputs
// that tolerance must catch: a 1% darker image and a 10% longer max_distance. Each scene is
// 64 x 64 at 64 samples (0.5 M rays, milliseconds): the files' own CI cost.

#include "core/raytrace/ao.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"
#include "oracles/analytic/analytic.h"
#include "reports/suite/statistics.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>

namespace cl {
namespace {

namespace fs = std::filesystem;

Scene load(const std::string& name) {
    auto s = load_scene(fs::path(CL_SOURCE_DIR) / "scenes" / "calibration" / (name + ".toml"));
    EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().format());
    return s ? std::move(*s) : Scene{};
}

Options settings_of(const Scene& s) {
    Options o;
    if (auto it = s.check.settings.find("ao"); it != s.check.settings.end()) o.values = it->second;
    return o;
}

/// The report's bias_z of `ours` (with its variance AOV) against the exact image.
double bias_z(const RenderResult& ours, const Reference& truth) {
    NoiseTestOptions no;
    no.mask = truth.mask;
    const auto nt =
        two_sample_test(ours.image, ours.aovs.at("variance"), truth.image, truth.image, no);
    EXPECT_TRUE(nt.has_value()) << (nt ? "" : nt.error().format());
    return nt ? nt->bias_z : NAN;
}

class AoCalibration : public ::testing::TestWithParam<std::string> {};

TEST_P(AoCalibration, MatchesTheClosedFormAndCatchesAOnePercentError) {
    const Scene s = load(GetParam());
    ASSERT_TRUE(s.ambient_occlusion.has_value());
    AoMethod ao;
    ASSERT_TRUE(ao.unsupported(s).empty());
    auto ours = ao.render(s, settings_of(s));
    auto truth = AnalyticOracle().render(s, Quality::ci, {});
    ASSERT_TRUE(ours.has_value()) << ours.error().format();
    ASSERT_TRUE(truth.has_value()) << truth.error().format();
    EXPECT_EQ(truth->provenance.settings.at("model"), "ao-quads");
    EXPECT_EQ(ours->counters.at("nan_samples"), 0);
    double defined = 0;
    for (float m : truth->mask.data())
        defined += m;
    EXPECT_GE(defined, 0.5 * 64 * 64) << "the closed form must cover most of the image";
    const Tolerance& tol = s.check.tolerances.at("ao:analytic");
    EXPECT_EQ(tol.metric, "bias_z");
    const double z = bias_z(*ours, *truth);
    EXPECT_LE(z, tol.max);
    RenderResult darker = *ours;
    for (float& v : darker.image.data())
        v *= 0.99f;
    EXPECT_GT(bias_z(darker, *truth), tol.max) << "a 1% darker AO must fail";
    std::cout << GetParam() << ": bias_z " << z << ", 1% darker " << bias_z(darker, *truth) << "\n";
}

INSTANTIATE_TEST_SUITE_P(Files, AoCalibration,
                         ::testing::Values("ao-wall", "ao-corner", "ao-ceiling"));

// A 10% longer max_distance occludes more: the tolerance of the distance-limited scenes fails.
TEST(AoMethod, ATenPercentLongerDistanceFails) {
    for (const char* name : {"ao-wall", "ao-corner"}) {
        SCOPED_TRACE(name);
        const Scene s = load(name);
        Scene longer = s;
        longer.ambient_occlusion->max_distance *= 1.1;
        auto ours = AoMethod().render(longer, settings_of(s));
        auto truth = AnalyticOracle().render(s, Quality::ci, {});
        ASSERT_TRUE(ours && truth);
        const double z = bias_z(*ours, *truth);
        EXPECT_GT(z, s.check.tolerances.at("ao:analytic").max);
        std::cout << name << ": 10% longer max_distance, bias_z " << z << "\n";
    }
}

// Seeded by (pixel, sample): two renders are the same bits; another seed is not.
TEST(AoMethod, DeterministicPerSeed) {
    const Scene s = load("ao-corner");
    Options a = settings_of(s), b = a;
    b.values["seed"] = SettingValue{"7", {}};
    auto r1 = AoMethod().render(s, a), r2 = AoMethod().render(s, a), r3 = AoMethod().render(s, b);
    ASSERT_TRUE(r1 && r2 && r3);
    const size_t bytes = r1->image.data().size() * sizeof(float);
    EXPECT_EQ(std::memcmp(r1->image.data().data(), r2->image.data().data(), bytes), 0);
    EXPECT_NE(std::memcmp(r1->image.data().data(), r3->image.data().data(), bytes), 0);
    EXPECT_EQ(r1->counters.at("rays_ao"), 64.0 * 64 * 64 - r1->counters.at("rays_escaped"));
}

// AO scenes go to the ao method only, radiance scenes to the others.
TEST(AoMethod, QuantityDecidesTheMethod) {
    const Scene s = load("ao-wall");
    const auto why = RaytraceMethod().unsupported(s);
    ASSERT_FALSE(why.empty());
    EXPECT_NE(why[0].find("ambient occlusion"), std::string::npos) << why[0];
    Scene radiance = s;
    radiance.ambient_occlusion.reset();
    EXPECT_TRUE(RaytraceMethod().unsupported(radiance).empty());
    const auto no = AoMethod().unsupported(radiance);
    ASSERT_FALSE(no.empty());
    EXPECT_NE(no[0].find("radiance"), std::string::npos) << no[0];
}

} // namespace
} // namespace cl
