// The report's Stability section end to end (scenes/stress/STIFF-CASES.md): validate on two stiff
// cases writes the table into index.html and results.json, and a probe value moved past its
// tolerance turns that case red. Cheap enough for CI: both scenes are 16 x 16 pixels, one sample,
// our three ray and raster methods, no external oracle: 2.3 s a test, measured on the shared
// 2-core machine under load.

#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <iomanip>
#include <regex>
#include <sstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

const fs::path k_stress = fs::path(CL_SOURCE_DIR) / "scenes/stress";
// Named, not globbed: a stiff case that fails honestly stays red in `validate scenes/stress`
// without breaking this test.
const char* const k_planet = "rt-3-planet.toml";
const char* const k_mirror = "rt-10c-mirror-sphere-invisible.toml";

/// Copies the two cases into <scratch>/stress (the folder name is the topic the section keys on).
fs::path copy_cases(const Scratch& s) {
    const fs::path dst = s / "stress";
    fs::create_directories(dst);
    for (const char* f : {k_planet, k_mirror})
        fs::copy_file(k_stress / f, dst / f);
    return dst;
}

/// Multiplies every probe value of a scene by (1 + 2 rel_tol): twice the tolerance each probe
/// states, so every probe of the case must fail (the probes of these two scenes are all rel_tol).
void perturb_probes(const fs::path& scene) {
    std::string text = slurp(scene);
    const std::regex probe(R"(value = \[([^\]]*)\]\s*\nrel_tol = ([0-9.e+-]+))");
    std::string out;
    auto it = std::sregex_iterator(text.begin(), text.end(), probe);
    size_t last = 0;
    for (; it != std::sregex_iterator(); ++it) {
        const double tol = std::stod((*it)[2].str());
        std::string values = (*it)[1].str(), scaled;
        const std::regex number(R"([0-9.e+-]+)");
        for (auto n = std::sregex_iterator(values.begin(), values.end(), number);
             n != std::sregex_iterator(); ++n) {
            std::ostringstream v;
            v << std::setprecision(17)
              << std::stod(n->str()) * (1 + 2 * tol); // to_string keeps 6 digits only
            scaled += (scaled.empty() ? "" : ", ") + v.str();
        }
        out += text.substr(last, it->position() - last) + "value = [" + scaled +
               "]\nrel_tol = " + (*it)[2].str();
        last = it->position() + it->length();
    }
    std::ofstream(scene) << out + text.substr(last);
}

nlohmann::json stability_of(const Scratch& s) {
    return nlohmann::json::parse(slurp(s / "rep/results.json")).at("stability");
}

TEST(CliStability, ValidateWritesTheStabilityTableToHtmlAndJson) {
    Scratch s;
    copy_cases(s);
    const Result r = s.crosslight("validate stress --out rep --no-progress");
    ASSERT_EQ(r.code, 0) << r.err << r.out;
    const std::string html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("<h2 id=stability>Stability</h2>"), std::string::npos);
    EXPECT_NE(html.find("rt-3-planet"), std::string::npos);
    const auto rows = stability_of(s);
    int planet = 0, mirror = 0;
    EXPECT_NE(html.find("<th>float &minus; double</th>"), std::string::npos);
    for (const auto& row : rows) {
        EXPECT_EQ(row.at("verdict"), "pass") << row.dump();
        // Every method here has a float switch; measured 0 on both cases (the camera rays and
        // the analytic spheres' normals stay double, and float32 hit points on these 16 x 16
        // views move no probe pixel).
        EXPECT_EQ(row.at("float_minus_double"), 0.0) << row.dump();
        EXPECT_FALSE(row.at("float_over_tolerance").get<bool>()) << row.dump();
        planet += row.at("case") == "rt-3-planet";
        mirror += row.at("case") == "rt-10c-mirror-sphere-invisible";
    }
    EXPECT_EQ(planet, 9); // 3 probes x (raytrace, pathtrace, raster); goldens are not rows
    EXPECT_EQ(mirror, 6); // 3 probes x (raytrace, pathtrace): raster has no mirror
}

TEST(CliStability, AProbeMovedByTwiceItsToleranceFailsItsCase) {
    Scratch s;
    const fs::path dir = copy_cases(s);
    perturb_probes(dir / k_mirror);
    const Result r = s.crosslight("validate stress --out rep --no-progress");
    EXPECT_EQ(r.code, 1) << r.err << r.out;
    int failed = 0, passed = 0;
    for (const auto& row : stability_of(s)) {
        if (row.at("case") == "rt-10c-mirror-sphere-invisible") {
            EXPECT_EQ(row.at("verdict"), "fail") << row.dump();
            failed += row.at("verdict") == "fail";
        } else {
            EXPECT_EQ(row.at("verdict"), "pass") << row.dump();
            passed += row.at("verdict") == "pass";
        }
    }
    EXPECT_EQ(failed, 6);
    EXPECT_EQ(passed, 9);
    EXPECT_NE(slurp(s / "rep/index.html").find("v-fail"), std::string::npos);
}

} // namespace

namespace {

// [[check.metamorphic]] end to end: on scenes/stress/metamorphic-two-lights every relation holds
// for raster, raytrace, pathtrace and POV-Ray, and for OpenGL on light-power and translation (16
// comparisons of kind metamorphic), and moving the scene 65536 m away breaks the rasterizer's
// float32 vertex pipeline (3.7% of pixels off by more than 1e-3, bound 1%) while the ray
// tracers, whose camera rays are double, still pass.
TEST(CliMetamorphic, RelationsHoldAndAFarTranslationBreaksTheRasterizer) {
    Scratch s;
    const fs::path dst = s / "stress";
    fs::create_directories(dst);
    const char* const scene = "metamorphic-two-lights.toml";
    fs::copy_file(k_stress / scene, dst / scene);
    {
        const Result r = s.crosslight("validate stress --out good --no-progress");
        ASSERT_EQ(r.code, 0) << r.err;
        const auto j = nlohmann::json::parse(slurp(s / "good/results.json"));
        int relations = 0;
        for (const auto& c : j["scenes"][0]["comparisons"])
            if (c["kind"] == "metamorphic") {
                ++relations;
                EXPECT_EQ(c["verdict"], "pass") << c.dump(2);
            }
        EXPECT_EQ(relations, 16);
    }
    std::string text = slurp(dst / scene);
    const std::string near = "offset = [64.0, 0.0, 32.0]";
    ASSERT_NO_FATAL_FAILURE(
        cl::cli_test::replace_once(text, near, "offset = [65536.0, 0.0, 32768.0]"));
    std::ofstream(dst / scene) << text;
    const Result r = s.crosslight("validate stress --out far --no-progress");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("raster vs translation"), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("raytrace vs translation"), std::string::npos) << r.err;
}

} // namespace

namespace {

// [[check.breakpoint]] end to end: a translation sweep finds the rasterizer's float32 break
// between 1e3 and 1e6 m (measured on this scene: every pixel equal at 64 m, 3.4% of them off by
// more than 1e-3 at 65536 m and 10% at 1e7 m), writes it to results.json and the Stability section,
// and an expect_break bracket that declares a later break fails the run (a regression). Cheap
// enough for CI: 32 x 24 pixels, one sample, raster only, no oracle, 3 values.
std::string sweep_scene(const std::string& bracket) {
    return R"(format = 1
name = "sweep-translation"
[image]
width = 32
height = 24
[camera]
position = [0.0, 1.6, 3.2]
look_at = [0.0, 0.4, 0.0]
fov = 45.0
near = 0.05
far = 50.0
[[light]]
type = "point"
position = [1.2, 2.5, 1.0]
intensity = [6.0, 5.0, 4.0]
[material.grey]
type = "lambert"
albedo = [0.7, 0.7, 0.7]
[[object]]
type = "quad"
material = "grey"
position = [0.0, 0.0, 0.0]
u = [5.0, 0.0, 0.0]
v = [0.0, 0.0, -5.0]
[[object]]
type = "sphere"
material = "grey"
center = [0.0, 0.5, 0.0]
radius = 0.5
[check]
methods = ["raster"]
oracles = []
[[check.breakpoint]]
name = "translation"
parameter = "translation"
direction = [2.0, 0.0, 1.0]
values = [64.0, 65536.0, 1e7]
tolerance = { metric = "fraction_over", threshold = 1e-3, max = 0.01, why = "the same image up to rounding" }
expect_break = { raster = )" +
           bracket + " }\n";
}

TEST(CliBreakpoint, TranslationSweepFindsTheRasterBreakAndABadBracketFails) {
    Scratch s;
    fs::create_directories(s / "stress");
    std::ofstream(s / "stress/sweep.toml") << sweep_scene("[1e3, 1e6]");
    {
        const Result r = s.crosslight("validate stress --out rep --no-progress");
        ASSERT_EQ(r.code, 0) << r.err << r.out;
        const auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
        ASSERT_EQ(j.at("breakpoints").size(), 1u) << j.dump(2);
        const auto& sweep = j["breakpoints"][0];
        EXPECT_EQ(sweep.at("name"), "translation");
        EXPECT_EQ(sweep.at("values").size(), 3u);
        const auto& raster = sweep.at("methods").at("raster");
        EXPECT_EQ(raster.at("break_point"), 65536.0) << sweep.dump(2);
        EXPECT_EQ(raster.at("errors")[0], 0.0) << sweep.dump(2);
        const std::string html = slurp(s / "rep/index.html");
        EXPECT_NE(html.find("id=breakpoints"), std::string::npos);
        EXPECT_NE(html.find("<svg"), std::string::npos);
    }
    // Declared to hold until 1e6 at least: breaking at 65536 is earlier, a regression.
    std::ofstream(s / "stress/sweep.toml") << sweep_scene("[1e6, 1e7]");
    const Result r = s.crosslight("validate stress --out rep --no-progress");
    EXPECT_EQ(r.code, 1) << r.err << r.out;
    EXPECT_NE(r.err.find("raster vs translation"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("regression"), std::string::npos) << r.err;
}

} // namespace
