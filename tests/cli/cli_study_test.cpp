// The accuracy atlas end to end (scenes/studies/): studies of methods and oracles on one figure,
// their Pareto front, and expected orders that fail when a sampler loses its stratification.
// Each test runs the real binary, POV-Ray and Blender (no mocks).

#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::copy_scenes;
using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

using cl::cli_test::replace_once;

const nlohmann::json* find_study(const nlohmann::json& scene, const std::string& method) {
    for (const auto& st : scene["studies"])
        if (st["method"] == method) return &st;
    return nullptr;
}

// The Cornell figure at ci: pathtrace, radiosity, Cycles and POV-Ray against one truth, each
// oracle timed by its own render clock, a Pareto front, the order verdict, the figure's HTML.
TEST(StudyAtlas, CornellFigurePutsEveryRendererOnOneTruth) {
    Scratch s;
    copy_scenes(s, "studies");
    const Result r =
        s.crosslight("validate scenes/studies/cornell-gi.toml --out rep --no-progress");
    ASSERT_LE(r.code, 1) << r.err;
    const auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
    const auto& scene = j["scenes"][0];
    ASSERT_EQ(scene["figures"].size(), 1u) << scene["figures"].dump(2);
    const auto& fig = scene["figures"][0];
    EXPECT_EQ(fig["name"], "cornell-gi");
    EXPECT_EQ(fig["members"], nlohmann::json({"pathtrace", "radiosity", "cycles", "povray"}));
    EXPECT_FALSE(fig["pareto"].empty());
    // Only the ci members ran.
    EXPECT_EQ(scene["studies"].size(), 4u);
    for (const char* oracle : {"cycles", "povray"}) {
        const nlohmann::json* st = find_study(scene, oracle);
        ASSERT_NE(st, nullptr) << oracle;
        EXPECT_EQ((*st)["subject"], "oracle");
        EXPECT_NE((*st)["clock"].get<std::string>().find("own render clock"), std::string::npos)
            << (*st)["clock"];
        for (const auto& p : (*st)["points"]) {
            EXPECT_EQ(p["error"], "") << p.dump();
            EXPECT_GT(p["rmse"].get<double>(), 0.0);
        }
        // Every member is measured against the first member's truth: pathtrace at 1024 spp.
        EXPECT_EQ((*st)["truth"], find_study(scene, "pathtrace")->at("truth"));
    }
    bool verdict = false;
    for (const auto& c : scene["comparisons"])
        if (c["kind"] == "study") {
            verdict = true;
            EXPECT_EQ(c["verdict"], "pass") << c.dump(2);
        }
    EXPECT_TRUE(verdict);
    const std::string html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("figure: cornell-gi"), std::string::npos);
    EXPECT_NE(html.find("Pareto front"), std::string::npos);
    EXPECT_NE(html.find("seconds to reach an RMSE"), std::string::npos);
}

// The soft-shadow figure's orders pass as shipped and fail when pathtrace's points are forced
// onto independent random samples (order -0.5 against an expected [-1.1, -0.7]). Cycles is left
// out with EEVEE: the verdicts under test are our methods', and Blender would add a minute.
TEST(StudyAtlas, SoftShadowOrderFailsWhenTheSamplerLosesItsStratification) {
    Scratch s;
    const fs::path dir = copy_scenes(s, "studies");
    const fs::path f = dir / "soft-shadow.toml";
    std::string text = slurp(f);
    replace_once(text, "oracles = [\"cycles\", \"eevee\"]\ntruth = \"cycles\"", "oracles = []");
    std::ofstream(f) << text;
    const std::string only = " --no-progress scenes/studies/soft-shadow.toml";
    {
        const Result r = s.crosslight("validate --out good" + only);
        ASSERT_LE(r.code, 1) << r.err;
        const auto j = nlohmann::json::parse(slurp(s / "good/results.json"));
        int verdicts = 0;
        for (const auto& c : j["scenes"][0]["comparisons"])
            if (c["kind"] == "study") {
                ++verdicts;
                EXPECT_EQ(c["verdict"], "pass") << c.dump(2);
            }
        EXPECT_EQ(verdicts, 2); // raytrace light_samples and pathtrace spp
        EXPECT_EQ(j["scenes"][0]["figures"][0]["members"],
                  nlohmann::json({"raytrace", "pathtrace", "raster"}));
    }
    text = slurp(f);
    replace_once(text, "sweep = [\"spp=4,16,64\"]",
                 "sweep = [\"spp=4,16,64\"]\nset = [\"sampler=random\"]");
    std::ofstream(f) << text;
    const Result r = s.crosslight("validate --out bad" + only);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("OUTSIDE"), std::string::npos) << r.err;
}

// The shadow-map figure's order passes with the slope and normal bias models and fails with
// the constant one (acne at every map size: a flat curve); the anti-aliasing figure passes, and
// fails against a truth too coarse for the edges.
TEST(StudyAtlas, ShadowMapOrderFailsWithAConstantBias) {
    Scratch s;
    const fs::path dir = copy_scenes(s, "studies");
    {
        const Result r =
            s.crosslight("validate --out good --no-progress scenes/studies/shadow-map.toml "
                         "scenes/studies/aa-edges.toml");
        ASSERT_EQ(r.code, 0) << r.err;
    }
    const fs::path f = dir / "shadow-map.toml";
    std::string text = slurp(f);
    replace_once(text, "\"bias=slope,normal\"", "\"bias=constant\"");
    std::ofstream(f) << text;
    const Result r =
        s.crosslight("validate --out bad --no-progress scenes/studies/shadow-map.toml");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("flat"), std::string::npos) << r.err;
    // The anti-aliasing order fails when its truth is too coarse to resolve the edges it
    // measures (4 samples): the curve flattens onto the truth's own error.
    const fs::path aa = dir / "aa-edges.toml";
    text = slurp(aa);
    replace_once(text, "truth_set = [\"samples=256\"]", "truth_set = [\"samples=4\"]");
    std::ofstream(aa) << text;
    const Result coarse =
        s.crosslight("validate --out coarse --no-progress scenes/studies/aa-edges.toml");
    EXPECT_EQ(coarse.code, 1) << coarse.err;
}

// The Cornell and hemicube orders fail when the method converges to another answer than its
// truth (a bias regression: the error stops falling at the bias, a flat curve): pathtrace's
// truth at 2 bounces against points at 4, the hemicube's truth on 0.14 m patches (at 128 per
// face: cheaper than the shipped 512, and it is the patches that differ) against points on 0.2 m.
// The oracles are left out (the order under test is our methods'; Cycles and POV-Ray would add a
// minute); the shipped orders pass in CornellFigurePutsEveryRendererOnOneTruth and in the atlas
// run. Cost: ~30 s of CPU (18 s Cornell: the pathtrace truth at 512 spp over two seeds; 12 s
// hemicube).
TEST(StudyAtlas, CornellAndHemicubeOrdersFailWhenTheMethodConvergesElsewhere) {
    Scratch s;
    const fs::path dir = copy_scenes(s, "studies");
    const fs::path cornell = dir / "cornell-gi.toml";
    std::string text = slurp(cornell);
    replace_once(text, "oracles = [\"povray\", \"cycles\"]\ntruth = \"cycles\"", "oracles = []");
    replace_once(text, "truth_set = [\"spp=512\"]", "truth_set = [\"spp=512\", \"bounces=2\"]");
    std::ofstream(cornell) << text;
    const fs::path hemicube = dir / "hemicube.toml";
    text = slurp(hemicube);
    replace_once(text, "truth_set = [\"hemicube_res=512\"]",
                 "truth_set = [\"hemicube_res=128\", \"patch_size=0.14\"]");
    std::ofstream(hemicube) << text;
    for (const char* scene : {"cornell-gi", "hemicube"}) {
        const Result r = s.crosslight(std::string("validate --out ") + scene +
                                      " --no-progress scenes/studies/" + scene + ".toml");
        EXPECT_EQ(r.code, 1) << scene << "\n" << r.err;
        const auto j = nlohmann::json::parse(slurp(s / scene / "results.json"));
        int failed = 0;
        for (const auto& c : j["scenes"][0]["comparisons"])
            if (c["kind"] == "study" && c["verdict"] == "fail") ++failed;
        EXPECT_EQ(failed, 1) << scene;
    }
}

// The texture-minification figure passes as shipped (raster bilinear and raytrace trilinear
// orders on samples) and fails against a truth too coarse to resolve the checker (4 samples):
// the curves flatten onto the truth's own error. ~3 s: a 64 x 48 image with no shadow map.
TEST(StudyAtlas, TextureMinificationOrdersFailAgainstACoarseTruth) {
    Scratch s;
    const fs::path dir = copy_scenes(s, "studies");
    const std::string only = " --no-progress scenes/studies/texture-minification.toml";
    {
        const Result r = s.crosslight("validate --out good" + only);
        ASSERT_EQ(r.code, 0) << r.err;
        const auto j = nlohmann::json::parse(slurp(s / "good/results.json"));
        int passed = 0;
        for (const auto& c : j["scenes"][0]["comparisons"])
            if (c["kind"] == "study" && c["verdict"] == "pass") ++passed;
        EXPECT_EQ(passed, 2) << "raster bilinear and raytrace";
    }
    const fs::path f = dir / "texture-minification.toml";
    std::string text = slurp(f);
    replace_once(text, "truth_set = [\"samples=256\"]", "truth_set = [\"samples=4\"]");
    std::ofstream(f) << text;
    const Result r = s.crosslight("validate --out bad" + only);
    EXPECT_EQ(r.code, 1) << r.err;
}

// `study --oracle` sweeps an oracle's settings with fresh renders (never the cache) and says
// which clock it timed; --method and --oracle together are a usage error.
TEST(StudyCli, OracleStudyTimesTheToolsOwnRenderClock) {
    Scratch s;
    copy_scenes(s, "studies");
    // The truth is POV-Ray's own at a larger count: the plan's (Cycles at full) would cost a minute.
    const Result r =
        s.crosslight("study scenes/studies/cornell-gi.toml --oracle povray --sweep count=20,40 "
                     "--truth-set count=100 --repeat 1 --out st --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_NE(j["clock"].get<std::string>().find("povray's own render clock"), std::string::npos)
        << j["clock"];
    ASSERT_EQ(j["points"].size(), 2u);
    for (const auto& p : j["points"])
        EXPECT_GT(p["seconds"]["median"].get<double>(), 0.0) << p.dump();
    EXPECT_FALSE(fs::exists(s / ".cache/povray"))
        << "a study's oracle renders must not come from or go to the cache";
    const Result both =
        s.crosslight("study scenes/studies/cornell-gi.toml --method pathtrace --oracle povray "
                     "--sweep spp=4,16 --out st2");
    EXPECT_EQ(both.code, 2) << both.err;
    EXPECT_FALSE(fs::exists(s / "st2"));
}

} // namespace
