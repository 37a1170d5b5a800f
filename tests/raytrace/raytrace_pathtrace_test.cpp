// The `pathtrace` method: the furnace against its closed form (file and code), the bounce-count
// convention, the no-interreflection calibration scenes (exact, as raytrace), the variance AOV
// (zero where the estimator is, predictive where it is not), NEE to an area light against the
// converged distribution ray tracer, determinism over thread counts, the Sobol sampler's net
// property, and for each tolerance a known-wrong input that fails it.

#include "core/base/parallel.h"
#include "core/base/rng.h"
#include "core/raytrace/pathtrace.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"
#include "oracles/analytic/analytic.h"
#include "oracles/analytic/closed_forms.h"
#include "tests/analytic/calibration_scenes.h"
#include "tests/raytrace/calibration_compare.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <functional>
#include <set>
#include <tuple>

namespace cl {
namespace {

namespace fs = std::filesystem;
using namespace cl::testing;

/// furnace.toml's "pathtrace:analytic" bound: float32 image rounding (6e-8) with room; the
/// estimator itself is zero-variance there.
constexpr double furnace_tol = 1e-6;
/// The raytrace bound of the no-interreflection calibration files: pathtrace must be as exact
/// (delta-light NEE is noise-free and every continuation ray escapes or meets an albedo-0
/// emitter, so all spp paths carry the same value).
constexpr double exact_tol = 1e-6;

Options opts(std::initializer_list<std::pair<const char*, const char*>> kv) {
    Options o;
    for (const auto& [k, v] : kv)
        o.values[k].text = v;
    return o;
}

RenderResult render(const Scene& s, const Options& o) {
    PathtraceMethod m;
    auto r = m.render(s, o);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : RenderResult{};
}

Reference truth(const Scene& s) {
    AnalyticOracle a;
    auto r = a.render(s, Quality::ci, {});
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : Reference{};
}

bool same_bits(const Image& a, const Image& b) {
    return a.same_shape(b) &&
           std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

// ---- furnace ---------------------------------------------------------------------------------

TEST(PathtraceFurnace, FileHoldsItsProbesAndTolerance) {
    auto scene = load_scene(fs::path(CL_SOURCE_DIR) / "scenes/calibration/furnace.toml");
    ASSERT_TRUE(scene.has_value()) << scene.error().format();
    PathtraceMethod m;
    AnalyticOracle a;
    EXPECT_TRUE(m.unsupported(*scene).empty());
    EXPECT_TRUE(a.unsupported(*scene).empty());
    Options o;
    o.values = scene->check.settings.at("pathtrace");
    ASSERT_TRUE(check_knobs(m, o)); // [check.settings.pathtrace] keys are real knobs
    ASSERT_TRUE(scene->check.methods.has_value());
    EXPECT_EQ(*scene->check.methods, std::vector<std::string>{"pathtrace"});

    const auto t0 = std::chrono::steady_clock::now();
    const RenderResult ours = render(*scene, o);
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const Reference ref = truth(*scene);
    ASSERT_FALSE(ours.image.empty());
    EXPECT_EQ(defined_fraction(ref.mask), 1.0);
    for (const Probe& p : scene->check.probes) {
        EXPECT_FALSE(p.why.empty());
        for (int c = 0; c < 3; ++c) {
            const double bound = p.abs_tol + p.rel_tol * std::fabs(p.value[c]);
            EXPECT_LE(std::fabs(ref.image.rgb(p.x, p.y)[c] - p.value[c]), bound) << "analytic";
            EXPECT_LE(std::fabs(ours.image.rgb(p.x, p.y)[c] - p.value[c]), bound) << "pathtrace";
        }
    }
    const auto tol = scene->check.tolerances.at("pathtrace:analytic");
    EXPECT_EQ(tol.metric, "max_rel");
    EXPECT_EQ(tol.max, furnace_tol);
    const double err = max_rel(ours.image, ref.image, ref.mask);
    std::printf("[ furnace  ] max_rel pathtrace vs analytic = %.3g (tolerance %.0e), %.3f s, "
                "%.0f rays\n",
                err, tol.max, secs,
                ours.counters.at("rays_camera") + ours.counters.at("rays_bounce"));
    EXPECT_LE(err, tol.max);
    EXPECT_EQ(ours.counters.at("rays_escaped"), 0); // the box is closed: no leak at the edges
    EXPECT_EQ(ours.counters.at("nan_samples"), 0);
    EXPECT_EQ(ours.counters.at("inf_samples"), 0);

    // The in-code copy is the same scene: identical truth and identical render.
    const Scene code = furnace();
    EXPECT_TRUE(same_bits(truth(code).image, ref.image));
    EXPECT_TRUE(same_bits(render(code, o).image, ours.image));
}

TEST(PathtraceFurnace, BouncesKGiveEmissionAfterZeroToKReflections) {
    const Scene s = furnace();
    const Rgb rho{0.5, 0.4, 0.25}, e{1.0, 1.5, 3.0};
    for (const char* sampler : {"sobol", "random"})
        for (int b : {0, 1, 2, 5}) {
            const std::string bs = std::to_string(b);
            const RenderResult r =
                render(s, opts({{"bounces", bs.c_str()}, {"sampler", sampler}, {"spp", "8"}}));
            ASSERT_FALSE(r.image.empty());
            // b = 0: E; 1: E (1 + rho); 2: E (1 + rho + rho^2); the point-light
            // convention of oracles/CONVENTIONS.md "Diffuse GI and bounce counting" (direct + b
            // indirect) read for emitters.
            double worst = 0;
            for (int y = 0; y < 32; ++y)
                for (int x = 0; x < 32; ++x)
                    for (int c = 0; c < 3; ++c) {
                        const double want = analytic::furnace_radiance_truncated(e[c], rho[c], b);
                        worst = std::max(worst, std::fabs(r.image.at(x, y, c) - want) / want);
                    }
            EXPECT_LE(worst, furnace_tol) << sampler << " bounces " << b;
            // b continuation rays per path, never more, never fewer (no Russian roulette).
            EXPECT_EQ(r.counters.at("rays_bounce"), double(b) * 32 * 32 * 8);
        }
}

// ---- bounces = "all": Russian roulette (issue 12) ---------------------------------------------

/// Image mean of channel 0.
double image_mean(const Image& im) {
    double sum = 0;
    for (int y = 0; y < im.height(); ++y)
        for (int x = 0; x < im.width(); ++x)
            sum += im.at(x, y, 0);
    return sum / (double(im.width()) * im.height());
}

TEST(PathtraceAllBounces, ClosedBox99MeanWithinTwoPercent) {
    // scenes/stress/closed-box-99.toml: L = L_e / (1 - rho) = 100; bounces = 4 gives
    // 1 + 0.99 + ... + 0.99^4 = 4.90. With "all" the roulette is unbiased, so the image mean of
    // 16 x 16 x 128 = 32768 paths is 100 within its standard error: each path has a relative
    // spread ~1 (its length is geometric, mean 100), so 1/sqrt(32768) = 0.55%; 2% is 3.6 of
    // them, and the render is deterministic (fixed seed). ~3 CPU s: the one long-path test.
    auto scene = load_scene(fs::path(CL_SOURCE_DIR) / "scenes/stress/closed-box-99.toml");
    ASSERT_TRUE(scene.has_value()) << scene.error().format();
    Options o;
    o.values = scene->check.settings.at("pathtrace");
    EXPECT_EQ(o.values.at("bounces").text, "all");
    const RenderResult r = render(*scene, o);
    ASSERT_FALSE(r.image.empty());
    const double mean = image_mean(r.image);
    std::printf("[ closed-box-99 ] pathtrace bounces=all spp=%s: mean %.4f (truth 100), %.0f "
                "bounce rays, %.2f s\n",
                r.settings.at("spp").c_str(), mean, r.counters.at("rays_bounce"), r.wall_seconds);
    EXPECT_NEAR(mean / 100.0, 1.0, 2e-2);
    EXPECT_EQ(r.settings.at("bounces"), "all");
    EXPECT_EQ(r.counters.at("rays_escaped"), 0);
    EXPECT_EQ(r.counters.at("nan_samples"), 0);
    EXPECT_EQ(r.counters.at("inf_samples"), 0);
    // The paths are ~1/(1 - rho) = 100 bounces long on average (the roulette's survival is the
    // throughput, rho per bounce), not 4: within 10% of 100 per path.
    const double per_path = r.counters.at("rays_bounce") / r.counters.at("rays_camera");
    EXPECT_NEAR(per_path / 100.0, 1.0, 0.1);
    // The truncated default is the 5-term series, exactly (no roulette with an integer).
    o.values["bounces"].text = "4";
    o.values["spp"].text = "1";
    EXPECT_NEAR(image_mean(render(*scene, o).image),
                analytic::furnace_radiance_truncated(1.0, 0.99, 4), 1e-5);
}

TEST(PathtraceAllBounces, FurnaceAllMatchesTheInfiniteSeries) {
    // The calibration furnace (rho <= 0.5): "all" against E / (1 - rho). The roulette starts
    // after 3 guaranteed bounces; paths then have weight ~1 and a geometric number of emission
    // terms, so the image is noisy: the mean of 32 x 32 x 16 paths is within 1%
    // (relative spread per path <= rho^3 / (1 - rho) ~ 0.25 -> 0.2% standard error).
    const Scene s = furnace();
    const RenderResult r = render(s, opts({{"bounces", "all"}, {"spp", "16"}}));
    ASSERT_FALSE(r.image.empty());
    const Rgb want{2.0, 2.5, 4.0};
    for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x)
                sum += r.image.at(x, y, c);
        EXPECT_NEAR(sum / (32 * 32) / want[c], 1.0, 1e-2) << "channel " << c;
    }
}

TEST(PathtraceFurnace, VarianceAovIsZero) {
    const RenderResult r = render(furnace(), opts({{"bounces", "6"}, {"spp", "16"}}));
    ASSERT_EQ(r.aovs.count("variance"), 1u);
    double worst = 0;
    for (float v : r.aovs.at("variance").data())
        worst = std::max(worst, double(std::fabs(v)));
    // Every path performs the same double operations on the same numbers (weight rho exactly,
    // emission E at every vertex), so the spp values are bitwise equal: variance exactly 0.
    EXPECT_EQ(worst, 0.0);
}

TEST(PathtraceFurnace, OnePercentHigherAlbedoFails) {
    auto scene = load_scene(fs::path(CL_SOURCE_DIR) / "scenes/calibration/furnace.toml");
    ASSERT_TRUE(scene.has_value());
    Options o;
    o.values = scene->check.settings.at("pathtrace");
    const Reference ref = truth(*scene);
    Scene wrong = *scene;
    std::get<Lambert>(wrong.materials[0].model).albedo *= 1.01;
    const double err = max_rel(render(wrong, o).image, ref.image, ref.mask);
    EXPECT_GT(err, furnace_tol);
    // (1 - rho) / (1 - 1.01 rho) - 1 at rho = 0.5: 1.0101e-2.
    EXPECT_NEAR(err, 0.5 / 0.495 - 1.0, 1e-5);
    // And too few bounces fail too: b = 10 leaves 0.5^11 = 4.9e-4.
    o.values["bounces"].text = "10";
    EXPECT_GT(max_rel(render(*scene, o).image, ref.image, ref.mask), furnace_tol);
}

// ---- calibration scenes without interreflection -------------------------------------------

class PathtraceCalibration : public ::testing::TestWithParam<CalibrationCase> {};

// Single plane under delta lights, mirror and glass in front of an albedo-0 emitter: one
// bounce cannot find any other surface with albedo, so every path carries the direct value
// and pathtrace is as exact as raytrace: a deterministic bound, not a statistical one.
TEST_P(PathtraceCalibration, MatchesAnalyticAsExactlyAsRaytrace) {
    const Scene s = GetParam().make();
    for (const char* sampler : {"sobol", "random"}) {
        const RenderResult r = render(s, opts({{"sampler", sampler}}));
        const Reference ref = truth(s);
        ASSERT_FALSE(r.image.empty());
        const double err = max_rel(r.image, ref.image, ref.mask);
        std::printf("[ calib    ] %-22s %-6s max_rel pathtrace vs analytic = %.3g (%.0f rays)\n",
                    s.name.c_str(), sampler, err,
                    r.counters.at("rays_camera") + r.counters.at("rays_bounce") +
                        r.counters.at("rays_shadow") + r.counters.at("rays_reflection") +
                        r.counters.at("rays_refraction"));
        EXPECT_LE(err, exact_tol);
        EXPECT_LE(err,
                  1e-3); // reports/suite/evaluate.cpp's "analytic" default, used once registered
        EXPECT_EQ(r.counters.at("nan_samples"), 0);
        // Zero variance: the AOV says so too.
        double worst = 0;
        for (float v : r.aovs.at("variance").data())
            worst = std::max(worst, double(v));
        EXPECT_EQ(worst, 0.0);
        // The known-wrong input: 1% brighter lights and emitters show up as 1%.
        const double bad = max_rel(render(brighter(s, 1.01), opts({{"sampler", sampler}})).image,
                                   ref.image, ref.mask);
        EXPECT_GT(bad, exact_tol);
        EXPECT_NEAR(bad, 0.01, 1e-4);
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, PathtraceCalibration, ::testing::ValuesIn(calibration_cases()),
                         [](const ::testing::TestParamInfo<CalibrationCase>& case_info) {
                             return case_info.param.name;
                         });

// ---- noisy scenes: statistics and determinism -------------------------------------------------

/// An open box (floor, back and left walls) with a point light, an area light, a lambert, an
/// oren-nayar and a cook-torrance surface and a glass sphere: interreflection, noise, every
/// kind of vertex.
Scene open_box(int w = 24) {
    Scene s;
    s.name = "open-box";
    s.image = {w, w, 1};
    s.camera.type = CameraType::perspective;
    s.camera.position = {0, 1, 3.2};
    s.camera.look_at = {0, 0.8, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 50;
    s.camera.near = 0.01;
    s.camera.far = 100;
    s.world.background = {0.05, 0.05, 0.1};
    s.materials.push_back(make_material("white", Lambert{{0.8, 0.8, 0.8}}));
    s.materials.push_back(make_material("red", OrenNayar{{0.8, 0.2, 0.1}, 0.3}));
    CookTorrance ct;
    ct.albedo = {0.2, 0.5, 0.2};
    ct.specular = {0.5, 0.5, 0.5};
    ct.roughness = 0.5;
    s.materials.push_back(make_material("green", ct));
    s.materials.push_back(make_material("glass", Glass{1.5, {1, 1, 1}}));
    s.objects.push_back(make_object(Quad{{0, 0, 0}, {0, 0, 2}, {2, 0, 0}}, "white", 0));
    s.objects.push_back(make_object(Quad{{0, 1, -1}, {2, 0, 0}, {0, 2, 0}}, "green", 2));
    s.objects.push_back(make_object(Quad{{-1, 1, 0}, {0, 2, 0}, {0, 0, 2}}, "red", 1));
    s.objects.push_back(make_object(Sphere{{0.3, 0.35, 0.2}, 0.35, 64}, "glass", 3));
    s.lights.push_back(make_light(PointLight{{0.4, 1.7, 0.6}, {2, 2, 2}}, "key"));
    s.lights.push_back(make_light(AreaLight{{-0.3, 1.9, -0.2}, {0.6, 0, 0}, {0, 0, 0.6}, {4, 4, 4}},
                                  "panel")); // u x v = -Y: emits down
    return s;
}

TEST(PathtraceDeterminism, SameBitsForOneAndTwoThreads) {
    const Scene s = open_box();
    for (const char* sampler : {"sobol", "random"}) {
        const Options o = opts({{"sampler", sampler}, {"spp", "16"}});
        set_thread_count(1);
        const RenderResult a = render(s, o);
        set_thread_count(2);
        const RenderResult b = render(s, o);
        set_thread_count(0);
        ASSERT_FALSE(a.image.empty());
        EXPECT_TRUE(same_bits(a.image, b.image)) << sampler;
        EXPECT_TRUE(same_bits(a.aovs.at("variance"), b.aovs.at("variance"))) << sampler;
        EXPECT_EQ(a.counters, b.counters);
        // A different seed is a different image (the seed reaches the sampler).
        const RenderResult c =
            render(s, opts({{"sampler", sampler}, {"spp", "16"}, {"seed", "7"}}));
        EXPECT_FALSE(same_bits(a.image, c.image)) << sampler;
    }
}

/// Sum over pixels and channels of (a - b)^2 / (var_a + var_b): the chi-square of the
/// difference of two independent renders, with its number of terms.
std::pair<double, int> chi2(const RenderResult& a, const RenderResult& b) {
    double sum = 0;
    int n = 0;
    const Image &va = a.aovs.at("variance"), &vb = b.aovs.at("variance");
    for (size_t i = 0; i < a.image.data().size(); ++i) {
        const double v = double(va.data()[i]) + vb.data()[i];
        if (!(v > 0)) continue; // background pixels: both exact
        const double d = double(a.image.data()[i]) - b.image.data()[i];
        sum += d * d / v;
        ++n;
    }
    return {sum, n};
}

// The variance AOV predicts the seed-to-seed spread: for independent renders (random sampler,
// seeds 0 and 1) each term (a-b)^2/(var_a+var_b) has mean ~1, so the average over n terms is
// 1 +- sqrt(2/n) (chi-square, 1 dof per term; n ~ 1700 gives sd 0.034), widened by the noise
// of the variance estimates themselves (64 spp: +-18% per pixel, averaging out) and by the
// heavy tail of caustics through the glass ball: [0.75, 1.3] is > 6 sd on the clean side.
TEST(PathtraceStatistics, VarianceAovPredictsSeedToSeedDifferences) {
    const Scene s = open_box();
    const RenderResult a = render(s, opts({{"sampler", "random"}, {"seed", "0"}}));
    const RenderResult b = render(s, opts({{"sampler", "random"}, {"seed", "1"}}));
    const auto [sum, n] = chi2(a, b);
    ASSERT_GT(n, 1000);
    const double ratio = sum / n;
    std::printf("[ stats    ] mean (a-b)^2/(va+vb) over %d terms = %.3f\n", n, ratio);
    EXPECT_GT(ratio, 0.75);
    EXPECT_LT(ratio, 1.3);
    // Known-wrong: a 5% brighter light in one render is a bias the test sees.
    const RenderResult c = render(brighter(s, 1.05), opts({{"sampler", "random"}, {"seed", "1"}}));
    const auto [wrong_sum, wrong_n] = chi2(a, c);
    std::printf("[ stats    ] with a 5%% brighter light: %.3f\n", wrong_sum / wrong_n);
    EXPECT_GT(wrong_sum / wrong_n, 1.3);
}

// Sobol and random estimate the same integral: their images differ by noise only (the Sobol
// variance AOV over-estimates its error, so the ratio may only be smaller than with random).
TEST(PathtraceStatistics, SobolAndRandomAgree) {
    const Scene s = open_box();
    const RenderResult a = render(s, opts({{"sampler", "random"}, {"spp", "128"}}));
    const RenderResult b = render(s, opts({{"sampler", "sobol"}, {"spp", "128"}}));
    const auto [sum, n] = chi2(a, b);
    std::printf("[ stats    ] sobol vs random: mean (a-b)^2/(va+vb) over %d terms = %.3f\n", n,
                sum / n);
    EXPECT_LT(sum / n, 1.3);
    // The global mean of the difference, against its standard error: |z| < 4.
    double d = 0, v = 0;
    for (size_t i = 0; i < a.image.data().size(); ++i) {
        d += double(a.image.data()[i]) - b.image.data()[i];
        v += double(a.aovs.at("variance").data()[i]) + b.aovs.at("variance").data()[i];
    }
    EXPECT_LT(std::fabs(d) / std::sqrt(v), 4.0);
}

// NEE to an area light (uniform by area, solid-angle pdf) is unbiased: with bounces = 0 the
// path tracer computes exactly the direct light that raytrace computes with a converged
// stratified grid (light_samples 4096: 64 x 64 strata, error ~1e-4 relative, below our noise).
// Per term z = (pt - rt) / sqrt(var_pt): |z| > 4.4 has probability ~1e-5 under normality; at
// most 1% of the ~1700 terms may exceed it (penumbra pixels are far from normal at 256 spp).
// The summed difference over all terms, against the square root of the summed variances, is a
// global z that must stay below 4 (probability 6e-5 for an unbiased estimator).
TEST(PathtraceStatistics, AreaLightNeeMatchesDistributionRayTracing) {
    Scene s = open_box();
    s.objects.pop_back(); // no glass: keep the comparison to the direct light on BRDF surfaces
    s.lights.erase(s.lights.begin()); // the area light alone
    const RenderResult pt =
        render(s, opts({{"bounces", "0"}, {"spp", "256"}, {"sampler", "random"}}));
    RaytraceMethod rtm;
    Options ro;
    ro.values["light_samples"].text = "4096";
    auto rt = rtm.render(s, ro);
    ASSERT_TRUE(rt.has_value());
    const Image& var = pt.aovs.at("variance");
    int n = 0, over = 0;
    double d = 0, v = 0;
    for (size_t i = 0; i < pt.image.data().size(); ++i) {
        const double diff = double(pt.image.data()[i]) - rt->image.data()[i];
        const double vi = var.data()[i];
        if (!(vi > 0)) continue;
        ++n;
        over += std::fabs(diff) / std::sqrt(vi) > 4.4 ? 1 : 0;
        d += diff;
        v += vi;
    }
    ASSERT_GT(n, 800); // of 24 x 24 x 3: the rest sees only background or sits in shadow
    std::printf("[ stats    ] area NEE vs raytrace: %d of %d terms over 4.4 sd, global z %.2f\n",
                over, n, d / std::sqrt(v));
    EXPECT_LE(over, n / 100);
    EXPECT_LT(std::fabs(d) / std::sqrt(v), 4.0);
    // Known-wrong: the light 2% brighter for the path tracer only is seen as a bias.
    const RenderResult wrong =
        render(brighter(s, 1.02), opts({{"bounces", "0"}, {"spp", "256"}, {"sampler", "random"}}));
    double dw = 0;
    for (size_t i = 0; i < wrong.image.data().size(); ++i)
        dw += double(wrong.image.data()[i]) - rt->image.data()[i];
    std::printf("[ stats    ] area NEE 2%% brighter: global z %.2f\n", dw / std::sqrt(v));
    EXPECT_GT(std::fabs(dw) / std::sqrt(v), 4.0);
}

// ---- the Sobol sampler ----------------------------------------------------------------------

// Natural-order 2-D Sobol points (dimension 1 from Joe-Kuo d = 2): the first eight.
TEST(PathtraceSobol, FirstPointsAreTheSobolSequence) {
    const double x[8] = {0, 0.5, 0.25, 0.75, 0.125, 0.625, 0.375, 0.875};
    const double y[8] = {0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875};
    for (uint32_t i = 0; i < 8; ++i) {
        EXPECT_EQ(sobol::sample(i, 0) * 0x1p-32, x[i]) << i;
        EXPECT_EQ(sobol::sample(i, 1) * 0x1p-32, y[i]) << i;
    }
}

/// True if points [0, 2^m) have exactly one point in every elementary interval
/// [a/2^j, (a+1)/2^j) x [b/2^(m-j), (b+1)/2^(m-j)), j = 0..m: a (0,m,2)-net in base 2.
bool is_net(int m, const std::function<void(uint32_t, double&, double&)>& pt) {
    const uint32_t n = 1u << m;
    for (int j = 0; j <= m; ++j) {
        std::set<uint64_t> cells;
        for (uint32_t i = 0; i < n; ++i) {
            double u = 0, v = 0;
            pt(i, u, v);
            if (!(u >= 0 && u < 1 && v >= 0 && v < 1)) return false;
            cells.insert((uint64_t(u * double(1u << j)) << 32) |
                         uint64_t(v * double(1u << (m - j))));
        }
        if (cells.size() != n) return false;
    }
    return true;
}

TEST(PathtraceSobol, ScrambledPointsKeepTheNetProperty) {
    for (int m = 0; m <= 10; ++m) {
        EXPECT_TRUE(is_net(m, [](uint32_t i, double& u, double& v) {
            u = sobol::sample(i, 0) * 0x1p-32;
            v = sobol::sample(i, 1) * 0x1p-32;
        })) << m;
        for (uint32_t seed : {1u, 0xdeadbeefu, 12345u})
            EXPECT_TRUE(is_net(
                m, [&](uint32_t i, double& u, double& v) { sobol::scrambled_2d(i, seed, u, v); }))
                << m << " seed " << seed;
    }
    // Known-wrong: random points are not a net (at m = 6 the chance is ~1e-26).
    Rng rng(1, 1);
    std::vector<std::pair<double, double>> r(64);
    for (auto& p : r)
        p = {rng.next_double(), rng.next_double()};
    EXPECT_FALSE(is_net(6, [&](uint32_t i, double& u, double& v) { std::tie(u, v) = r[i]; }));
    // Scrambling changes the points (it is not the identity) but not their count per stratum.
    double u0 = 0, v0 = 0, u1 = 0, v1 = 0;
    sobol::scrambled_2d(3, 1, u0, v0);
    sobol::scrambled_2d(3, 2, u1, v1);
    EXPECT_NE(u0, u1);
}

// ---- knobs -----------------------------------------------------------------------------------

TEST(PathtraceKnobs, BadValuesAreErrors) {
    PathtraceMethod m;
    const Scene s = lambert_point();
    EXPECT_FALSE(m.render(s, opts({{"sampler", "halton"}})).has_value());
    EXPECT_FALSE(m.render(s, opts({{"spp", "0"}})).has_value());
    EXPECT_FALSE(m.render(s, opts({{"bounces", "-1"}})).has_value());
    EXPECT_FALSE(m.render(s, opts({{"bounces", "All"}})).has_value()); // "all", spelled so
    EXPECT_FALSE(m.render(s, opts({{"bounces", "1001"}})).has_value());
    EXPECT_FALSE(m.render(s, opts({{"samples", "4"}})).has_value()); // a raytrace knob
    const RenderResult r = render(s, opts({{"spp", "1"}}));
    EXPECT_EQ(r.aovs.count("variance"), 0u); // undefined from one sample: not written
    EXPECT_EQ(r.settings.at("sampler"), "sobol");
    EXPECT_EQ(r.settings.at("bounces"), "4");
}

TEST(PathtraceKnobs, AmbientWithPhongIsUnsupported) {
    Scene s = lambert_point();
    s.materials[0].model = Phong{{0.5, 0.5, 0.5}, {0.2, 0.2, 0.2}, 16};
    PathtraceMethod m;
    EXPECT_TRUE(m.unsupported(s).empty());
    s.world.ambient = {0.1, 0.1, 0.1};
    ASSERT_EQ(m.unsupported(s).size(), 1u);
    EXPECT_NE(m.unsupported(s)[0].find("ambient"), std::string::npos);
}

} // namespace
} // namespace cl
