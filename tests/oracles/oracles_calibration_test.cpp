// Every external oracle against the closed form on the calibration scenes, with the real
// binaries. Each bound is the precision oracles/CONVENTIONS.md records, written beside
// it; one test shows that a 1% brighter light fails the POV-Ray bound.

#include "core/scene/loader.h"
#include "reports/metrics/metrics.h"
#include "reports/suite/registry.h"
#include "reports/suite/statistics.h"
#include "tests/oracles/oracle_render.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <tuple>
#include <unistd.h>

using namespace cl;
using cl::oracle_test::render_fresh;
namespace fs = std::filesystem;

namespace {

const fs::path k_scenes = fs::path(CL_SOURCE_DIR) / "scenes/calibration";

struct Pair {
    Reference oracle, analytic;
};

/// Renders `scene` with `oracle` and with analytic (no cache: this is the calibration).
std::optional<Pair> render_pair(const Registry& reg, const Scene& scene,
                                const std::string& oracle) {
    auto o = render_fresh(*reg.oracle(oracle), scene);
    auto a = render_fresh(*reg.oracle("analytic"), scene);
    if (!o || !a) return std::nullopt;
    return Pair{std::move(*o), std::move(*a)};
}

Comparison against_analytic(const Pair& p) {
    CompareOptions opts;
    opts.mask = p.analytic.mask;
    opts.threshold = 2e-3;
    auto c = compare_images(p.oracle.image, p.analytic.image, opts);
    EXPECT_TRUE(c);
    return c ? *c : Comparison{};
}

Scene load(const std::string& name) {
    auto s = load_scene(k_scenes / (name + ".toml"));
    EXPECT_TRUE(s) << (s ? "" : s.error().format());
    return s ? std::move(*s) : Scene{};
}

const Registry& registry() {
    static const Registry r = make_registry(OracleConfig{});
    return r;
}

} // namespace

class PovrayCalibration : public ::testing::TestWithParam<std::string> {};

// POV-Ray writes half-float EXR: relative rounding 2^-11 = 4.9e-4; 1e-3 is twice that.
// Measured: 1.7e-4 ... 4.9e-4 on the untextured scenes; 2.4e-4 (nearest) and 6.5e-4 (bilinear) on
// the textured ones, whose premultiplied float texels POV interpolates and writes as half.
TEST_P(PovrayCalibration, MatchesAnalyticToHalfPrecision) {
    const Scene s = load(GetParam());
    ASSERT_TRUE(registry().oracle("povray")->unsupported(s).empty());
    auto p = render_pair(registry(), s, "povray");
    ASSERT_TRUE(p);
    const Comparison c = against_analytic(*p);
    EXPECT_LE(c.metrics.at("max_rel"), 1e-3) << GetParam();
    EXPECT_EQ(c.metrics.at("nonfinite_pixels"), 0);
}

INSTANTIATE_TEST_SUITE_P(Calibration, PovrayCalibration,
                         ::testing::Values("lambert-point", "lambert-directional", "spot-light",
                                           "mirror-emitter", "glass-slab-emitter", "camera-grid",
                                           "texture-nearest", "texture-bilinear"),
                         [](const auto& info) {
                             std::string n = info.param;
                             for (char& ch : n)
                                 if (ch == '-') ch = '_';
                             return n;
                         });

// The same bound must fail when POV-Ray's light is 1% too bright (max_rel becomes 1e-2).
TEST(PovrayCalibrationCanFail, OnePercentBrighterLight) {
    Scene bright = load("lambert-point");
    auto& light = std::get<PointLight>(bright.lights.at(0).shape);
    light.intensity *= 1.01;
    auto pov = render_fresh(*registry().oracle("povray"), bright);
    ASSERT_TRUE(pov);
    auto ana = render_fresh(*registry().oracle("analytic"), load("lambert-point"));
    ASSERT_TRUE(ana);
    CompareOptions o;
    o.mask = ana->mask;
    auto c = compare_images(pov->image, ana->image, o);
    ASSERT_TRUE(c);
    EXPECT_GT(c->metrics.at("max_rel"), 1e-3);
    EXPECT_NEAR(c->gain, 1.0 / 1.01, 1e-3); // the alignment report names the cause
}

// The texture translation can fail: POV's nearest lookup against the bilinear closed form (every
// interior pixel's taps are 3/4 and 1/4, so the texel values differ by 25-50%); clamp wrapping
// and mip-maps, which POV's image_map does not have, are n.a. with their reason.
TEST(PovrayCalibrationCanFail, NearestTextureAgainstTheBilinearClosedForm) {
    Scene nearest = load("texture-bilinear");
    nearest.materials.at(0).filter = TextureFilter::nearest;
    auto pov = render_fresh(*registry().oracle("povray"), nearest);
    ASSERT_TRUE(pov);
    auto ana = render_fresh(*registry().oracle("analytic"), load("texture-bilinear"));
    ASSERT_TRUE(ana);
    CompareOptions o;
    o.mask = ana->mask;
    auto c = compare_images(pov->image, ana->image, o);
    ASSERT_TRUE(c);
    EXPECT_GT(c->metrics.at("max_rel"), 0.1);
    for (const auto& [filter, wrap, reason] :
         {std::tuple{TextureFilter::trilinear, TextureWrap::repeat, "no mip-maps"},
          std::tuple{TextureFilter::bilinear, TextureWrap::clamp, "no clamp-to-edge"}}) {
        Scene s = load("texture-bilinear");
        s.materials.at(0).filter = filter;
        s.materials.at(0).wrap = wrap;
        const std::vector<std::string> why = registry().oracle("povray")->unsupported(s);
        ASSERT_EQ(why.size(), 1u);
        EXPECT_NE(why[0].find(reason), std::string::npos) << why[0];
    }
}

// Cycles with delta lights on Lambert is noise-free but for the Gaussian 0.01 filter's
// +-0.015 px jitter (oracles/CONVENTIONS.md "Known oracle defects": ~1e-3 on steep gradients). Measured 2.7e-4 (point), 9e-7 (sun).
TEST(CyclesCalibration, LambertUnderPointAndSun) {
    for (const char* name : {"lambert-point", "lambert-directional"}) {
        auto p = render_pair(registry(), load(name), "cycles");
        ASSERT_TRUE(p);
        EXPECT_LE(against_analytic(*p).metrics.at("max_rel"), 2e-3) << name;
        ASSERT_TRUE(p->oracle.second_seed)
            << "ci quality renders a second seed for the noise floor";
    }
}

// Through a mirror the emitter's edge is where the filter jitter flips pixels: at most 1% of
// pixels beyond 2e-3 (measured 0.07%: 3 of 4096).
TEST(CyclesCalibration, MirrorWithinFilterJitter) {
    auto p = render_pair(registry(), load("mirror-emitter"), "cycles");
    ASSERT_TRUE(p);
    EXPECT_LE(against_analytic(*p).metrics.at("fraction_over"), 0.01);
}

// Cycles reads the premultiplied texture (oracles/common/textures.h) with Closest or Linear and
// REPEAT: nearest matches the closed form to float rounding (measured 6e-7); bilinear within the
// filter jitter along its ramp (measured 9.1e-3 at one pixel, the scene's 2% bound); EXTEND in
// place of REPEAT on the bilinear scene moves the wrapped border pixels by 25-100% and fails.
TEST(CyclesCalibration, TexturesMatchTheirClosedFormsAndTheWrongWrapDoesNot) {
    auto nearest = render_pair(registry(), load("texture-nearest"), "cycles");
    ASSERT_TRUE(nearest);
    EXPECT_LE(against_analytic(*nearest).metrics.at("max_rel"), 1e-5);
    auto bilinear = render_pair(registry(), load("texture-bilinear"), "cycles");
    ASSERT_TRUE(bilinear);
    EXPECT_LE(against_analytic(*bilinear).metrics.at("max_rel"), 2e-2);
    Scene extend = load("texture-bilinear");
    extend.materials.at(0).wrap = TextureWrap::clamp;
    auto cyc = render_fresh(*registry().oracle("cycles"), extend);
    ASSERT_TRUE(cyc);
    CompareOptions o;
    o.mask = bilinear->analytic.mask;
    auto c = compare_images(cyc->image, bilinear->analytic.image, o);
    ASSERT_TRUE(c);
    EXPECT_GT(c->metrics.at("max_rel"), 0.2);
}

// EEVEE's light fits are off by ~5e-4 (oracles/CONVENTIONS.md "EEVEE lights": point +5.2e-4, sun -5e-4): a global gain,
// so the gain is within 1e-3 of 1 and what remains after it is below 1e-3.
TEST(EeveeCalibration, LambertGainIsTheDocumentedFit) {
    for (const char* name : {"lambert-point", "lambert-directional", "spot-light"}) {
        auto p = render_pair(registry(), load(name), "eevee");
        ASSERT_TRUE(p);
        const Comparison c = against_analytic(*p);
        EXPECT_NEAR(c.gain, 1.0, 1e-3) << name;
        EXPECT_LE(c.after_gain.at("max_rel"), 1e-3) << name;
    }
}

// Glass in Cycles is stochastic (reflection or refraction per sample): judged by the bias
// against its own seed-to-seed noise (reports/suite/statistics.h). Measured 0.74 sigma; an emitter 1%
// brighter must stand out (z ~ 40), so 4 sigma separates the two.
TEST(CyclesCalibration, GlassIsUnbiasedAgainstItsOwnNoiseAndABrighterEmitterIsNot) {
    Scene s = load("glass-slab-emitter");
    auto p = render_pair(registry(), s, "cycles");
    ASSERT_TRUE(p && p->oracle.second_seed);
    auto t = two_sample_test(p->analytic.image, Image(), p->oracle.image, *p->oracle.second_seed,
                             NoiseTestOptions{p->analytic.mask});
    ASSERT_TRUE(t) << t.error().format();
    EXPECT_LT(t->bias_z, 4.0);
    for (auto& m : s.materials)
        m.emission *= 1.01;
    auto bright = render_pair(registry(), s, "cycles");
    ASSERT_TRUE(bright && bright->oracle.second_seed);
    auto tb = two_sample_test(p->analytic.image, Image(), bright->oracle.image,
                              *bright->oracle.second_seed, NoiseTestOptions{p->analytic.mask});
    ASSERT_TRUE(tb);
    EXPECT_GT(tb->bias_z, 4.0);
}
