// Scale robustness of the external oracles. scenes/stress/ holds calibration scenes with every
// length multiplied by s (1e-4 ... 1e4) and point and spot intensities by s^2: their closed-form
// image is the unscaled one (each file derives it), so an oracle must pass the same
// calibration there. Before the adapters normalised the scale (oracles/common/scene_scale.h),
// POV-Ray and EEVEE rendered the 1e-3 point light 35% too dark (gain 1.546 / 1.547: POV's
// fade_distance 1e-3 and EEVEE's 1 mm minimum light radius), and POV dropped the floor below
// 7e-4 (its degenerate-polygon test |u x v|^2 <= 1e-10).

#include "core/scene/loader.h"
#include "oracles/common/scene_scale.h"
#include "reports/metrics/metrics.h"
#include "reports/suite/evaluate.h"
#include "reports/suite/registry.h"
#include "tests/oracles/oracle_render.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <tuple>
#include <unistd.h>

using namespace cl;
namespace fs = std::filesystem;

namespace {

const fs::path k_scenes = fs::path(CL_SOURCE_DIR) / "scenes";

Scene load(const fs::path& file) {
    auto s = load_scene(file);
    EXPECT_TRUE(s) << (s ? "" : s.error().format());
    return s ? std::move(*s) : Scene{};
}

Scene stress(const std::string& base, const std::string& scale) {
    return load(k_scenes / "stress" / (base + "-scale-" + scale + ".toml"));
}

const Registry& registry() {
    static const Registry r = make_registry(OracleConfig{}); // no cache: this is the calibration
    return r;
}

/// One render in a fresh work folder of its own.
std::optional<Reference> render(const Scene& scene, const std::string& oracle) {
    auto r = cl::oracle_test::render_fresh(*registry().oracle(oracle), scene);
    if (!r) return std::nullopt;
    return std::move(*r);
}

/// The calibration verdict validate gives `oracle` against the closed form: the scene's
/// tolerance for "oracle:analytic", else the oracle's default (reports/suite/evaluate.cpp).
ComparisonRecord calibrate(const Scene& scene, const std::string& oracle, const Reference& got,
                           const Reference& truth) {
    const auto tol = tolerance_for(scene, oracle, "analytic");
    CompareOptions opts;
    opts.mask = truth.mask;
    if (tol) opts.threshold = tol->threshold;
    auto c = compare_images(got.image, truth.image, opts);
    EXPECT_TRUE(c);
    ComparisonRecord r;
    r.method = oracle;
    r.against = "analytic";
    if (c) apply_tolerance(r, *c, tol);
    return r;
}

/// max_rel of two closed-form images (both noiseless doubles written as float32).
double analytic_max_rel(const Scene& a, const Scene& b) {
    auto ra = render(a, "analytic"), rb = render(b, "analytic");
    if (!ra || !rb) return NAN;
    CompareOptions o;
    o.mask = rb->mask;
    auto c = compare_images(ra->image, rb->image, o);
    return c ? c->metrics.at("max_rel") : NAN;
}

std::string base_of(const fs::path& stress_file) {
    const std::string n = stress_file.stem().string();
    return n.substr(0, n.find("-scale-"));
}

/// The scaled calibration scenes of scenes/stress (`<calibration>-scale-<k>.toml`); the stiff-case
/// scenes beside them (`rt-3-planet.toml`, ...) are no calibration scene scaled.
std::vector<fs::path> stress_files() {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(k_scenes / "stress"))
        if (e.path().extension() == ".toml" &&
            e.path().stem().string().find("-scale-") != std::string::npos)
            files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

} // namespace

// Each stress file's own claim: its closed form is the unscaled scene's. 1e-6: both are the same
// double-precision formula rounded to float32 (2^-24 = 6e-8); the scaled lengths are decimal
// products, so the hit points differ by a few ulps of double.
TEST(StressScenes, ClosedFormEqualsTheUnscaledScene) {
    const auto files = stress_files();
    ASSERT_GE(files.size(), 6u);
    for (const auto& f : files) {
        SCOPED_TRACE(f.filename().string());
        const Scene s = load(f);
        const Scene base = load(k_scenes / "calibration" / (base_of(f) + ".toml"));
        EXPECT_LE(analytic_max_rel(s, base), 1e-6);
        EXPECT_EQ(s.check.probes.size(), base.check.probes.size());
    }
}

// scaled_scene's compensation (k^2 for point and spot intensities, nothing for directional
// irradiance, area radiance, emission, background) keeps the closed form, for powers of two and
// for a decimal k. Same 1e-6 as above.
TEST(SceneScale, ScaledSceneKeepsTheClosedForm) {
    for (const char* name :
         {"lambert-point", "lambert-directional", "spot-light", "area-light", "phong-highlight",
          "ao-wall", "ao-corner"}) { // ao: max_distance is a length too
        const Scene s = load(k_scenes / "calibration" / (std::string(name) + ".toml"));
        for (double k : {std::ldexp(1.0, -10), std::ldexp(1.0, 10), 1e-3}) {
            SCOPED_TRACE(std::string(name) + " k = " + std::to_string(k));
            EXPECT_LE(analytic_max_rel(scaled_scene(s, k), s), 1e-6);
        }
    }
}

TEST(SceneScale, OrdinaryScenesAreLeftAloneAndOthersBroughtToTwoToFourMetres) {
    int ordinary = 0;
    for (const auto& e : fs::recursive_directory_iterator(k_scenes)) {
        if (e.path().extension() != ".toml" || e.path().parent_path().filename() == "stress")
            continue;
        // scenes/ holds only valid scenes: one that stops loading must fail here, not be
        // skipped (it would leave its scale unchecked).
        auto s = load_scene(e.path());
        ASSERT_TRUE(s.has_value()) << s.error().format();
        EXPECT_EQ(normalizing_scale(*s), 1.0) << e.path() << " extent " << scene_extent(*s);
        ++ordinary;
    }
    EXPECT_GE(ordinary, 20) << "the loop must see the suite's scenes"; // 35 today
    for (const auto& f : stress_files()) {
        const Scene s = load(f);
        const double k = normalizing_scale(s), extent = scene_extent(s) * k;
        int e = 0;
        EXPECT_EQ(std::frexp(k, &e), 0.5) << f << ": a power of two, so every product is exact";
        EXPECT_NE(k, 1.0) << f << ": 1e-4 ... 1e4 all put the extent outside [0.5, 1024] m";
        EXPECT_GE(extent, 2.0) << f;
        EXPECT_LT(extent, 4.0) << f;
    }
}

using OracleScale = std::tuple<std::string, std::string, std::string>; // oracle, scene, scale

class OracleAtScale : public ::testing::TestWithParam<OracleScale> {};

// Every oracle passes the calibration it passes unscaled: validate's own verdict (the oracle's
// default tolerance, e.g. povray at most 1% of pixels beyond 1e-3).
TEST_P(OracleAtScale, PassesCalibration) {
    const auto& [oracle, base, scale] = GetParam();
    const Scene s = stress(base, scale);
    ASSERT_TRUE(registry().oracle(oracle)->unsupported(s).empty());
    auto got = render(s, oracle);
    auto truth = render(s, "analytic");
    ASSERT_TRUE(got && truth);
    const ComparisonRecord c = calibrate(s, oracle, *got, *truth);
    EXPECT_STREQ(verdict_name(c.verdict), "pass")
        << c.reason << "; gain " << c.gain << ", max_rel " << c.metrics.at("max_rel");
}

std::vector<OracleScale> cases() {
    std::vector<OracleScale> v;
    for (const char* scale : {"1e-3", "1e3"}) {
        for (const char* oracle : {"povray", "eevee", "cycles"})
            for (const char* base : {"lambert-point", "lambert-directional"})
                v.emplace_back(oracle, base, scale);
        // Cycles has no spot light of our kind (blender.cpp: unsupported at every scale).
        for (const char* oracle : {"povray", "eevee"})
            v.emplace_back(oracle, "spot-light", scale);
    }
    return v;
}

INSTANTIATE_TEST_SUITE_P(Stress, OracleAtScale, ::testing::ValuesIn(cases()), [](const auto& p) {
    std::string n = std::get<0>(p.param) + "_" + std::get<1>(p.param) + "_" + std::get<2>(p.param);
    for (char& ch : n)
        if (ch == '-')
            ch = '_';
        else if (ch == '.')
            ch = 'p';
    return n;
});

class OracleAtScaleCanFail : public ::testing::TestWithParam<std::string> {};

// The same verdict fails a 1% brighter light at millimetre scale, and the gain names it.
TEST_P(OracleAtScaleCanFail, OnePercentBrighterLightAtMillimetreScale) {
    const Scene s = stress("lambert-point", "1e-3");
    Scene bright = s;
    std::get<PointLight>(bright.lights.at(0).shape).intensity *= 1.01;
    auto got = render(bright, GetParam());
    auto truth = render(s, "analytic");
    ASSERT_TRUE(got && truth);
    const ComparisonRecord c = calibrate(s, GetParam(), *got, *truth);
    EXPECT_STREQ(verdict_name(c.verdict), "fail") << c.reason;
    EXPECT_NEAR(c.gain, 1.0 / 1.01,
                1e-3); // EEVEE's own fit is 5e-4 off (measured on scenes/calibration)
}

INSTANTIATE_TEST_SUITE_P(Stress, OracleAtScaleCanFail, ::testing::Values("povray", "eevee"));

namespace {

/// lambert-point scaled by s plus a dark point light (intensity 0) 1 m up: the extent is
/// ordinary (1 m), so nothing is normalised, and the floor, the camera height and the light's
/// distance are small features of an ordinary scene. The closed form is unchanged.
Scene small_features(double scale) {
    Scene s = scaled_scene(load(k_scenes / "calibration" / "lambert-point.toml"), scale);
    Light dark = s.lights.at(0);
    dark.name = "dark";
    dark.shape = PointLight{Vec3(0, 1, 0), Rgb(0)};
    s.lights.push_back(dark);
    EXPECT_EQ(normalizing_scale(s), 1.0);
    return s;
}

} // namespace

class SmallFeatures : public ::testing::TestWithParam<std::string> {};

// POV-Ray renders millimetre and 0.1 mm features of a metre-sized scene: the floor quad is
// written as a unit polygon with a matrix (POV drops a polygon with |u x v|^2 <= 1e-10, here
// 1.6e-11 and 2.6e-14) and the fade distance is 1e-7 (the 1e-3 it was made 1/r^2 35% dark at
// r = 1.25e-3). Measured before the fix: gain 1.546 at 1e-3, an empty image at 1e-4.
TEST_P(SmallFeatures, PovrayPassesCalibration) {
    const Scene s = small_features(std::stod(GetParam()));
    auto got = render(s, "povray");
    auto truth = render(s, "analytic");
    ASSERT_TRUE(got && truth);
    const ComparisonRecord c = calibrate(s, "povray", *got, *truth);
    EXPECT_STREQ(verdict_name(c.verdict), "pass") << c.reason << "; gain " << c.gain;
}

INSTANTIATE_TEST_SUITE_P(Stress, SmallFeatures, ::testing::Values("1e-3", "1e-4"),
                         [](const auto& p) {
                             return p.param == "1e-3" ? std::string("millimetre")
                                                      : std::string("tenth_millimetre");
                         });

// EEVEE cannot be helped: every point and spot light is a sphere of radius >= 1 mm in it,
// which darkens a surface r away by about (1 mm / r)^2 (measured with small_features(): gain
// 1.547 at r = 1.25 mm, +6.4e-3 at 12.5 mm, +7e-4 at 37.6 mm). So a light nearer than 32 mm
// to a surface, after the normalisation, is n.a. for EEVEE, with the threshold in the reason;
// the ordinary and the normalised scenes are not.
TEST(SmallFeatures, EeveeIsNotApplicableNearALightAndSaysWhy) {
    const Scene s = small_features(1e-3);
    const auto why = registry().oracle("eevee")->unsupported(s);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("light 'key'"), std::string::npos) << why[0];
    EXPECT_NE(why[0].find("1 mm"), std::string::npos) << why[0];
    EXPECT_NE(why[0].find("32 mm"), std::string::npos) << why[0];
    EXPECT_TRUE(registry().oracle("cycles")->unsupported(s).empty())
        << "Cycles' point light has no size";
    EXPECT_TRUE(registry().oracle("eevee")->unsupported(small_features(1e-1)).empty())
        << "12 cm away";
    for (const char* name : {"lambert-point", "spot-light", "area-light"})
        EXPECT_TRUE(
            registry()
                .oracle("eevee")
                ->unsupported(load(k_scenes / "calibration" / (std::string(name) + ".toml")))
                .empty())
            << name;
}
