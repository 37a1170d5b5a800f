// [[check.metamorphic]] end to end on small scenes (issue 12): relations that must hold to float
// rounding where the renderer is exact in the transformation, and each relation shown able to
// fail with a deliberately wrong expectation. Cheap enough for CI: the scenes are the 64 x 48
// two-light stress scene or smaller, our own methods only (no external oracle), 16 paths a
// pixel at most.

#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

const fs::path k_stress = fs::path(CL_SOURCE_DIR) / "scenes/stress";

/// The two-light stress scene (a sphere on a floor at y = 0, a point and a spot light) without
/// its [check] section, which each test writes itself.
std::string two_light_scene() {
    const std::string text = slurp(k_stress / "metamorphic-two-lights.toml");
    const size_t check = text.find("\n[check]");
    EXPECT_NE(check, std::string::npos);
    return text.substr(0, check + 1);
}

/// Writes `scene` as <scratch>/stress/NAME.toml and validates the folder; returns the run and
/// the metamorphic comparisons of results.json.
struct Validation {
    Result result;
    nlohmann::json relations = nlohmann::json::array();
};
Validation validate(const Scratch& s, const std::string& name, const std::string& scene) {
    const fs::path dir = s / "stress";
    fs::create_directories(dir);
    std::ofstream(dir / (name + ".toml")) << scene;
    Validation run;
    run.result = s.crosslight("validate stress --out " + name + " --no-progress");
    const fs::path results = s / name / "results.json";
    if (!fs::exists(results)) return run;
    const auto j = nlohmann::json::parse(slurp(results));
    for (const auto& c : j["scenes"][0]["comparisons"])
        if (c["kind"] == "metamorphic") run.relations.push_back(c);
    return run;
}

// Issue 12, item 1: pathtrace with one bounce is scale-invariant to float rounding. A
// power-of-two scale is exact in binary and the radiometry compensation (point and spot
// intensities x k^2) too, so every position, distance and 1/r^2 is the same number times a
// power of two; what was not was offset_ray_origin's absolute step near the origin (1/65536 m
// below |x| = 1/32 m whatever the scene's size), which moved the floor's (y = 0) bounce rays
// to a different relative height: max_rel 4.5e-5 at x1024 before the step followed the scene's
// extent; x1/1024 was worse (max_rel 0.95 at 0.9% of pixels: the fixed step is then 1/80 of the
// sphere). Now both measure 0 (bit-identical images); the bound 1e-6 is ~16 float32 roundings
// (2^-24 each) of a pixel's 16-path sum, room for a summation order that differs, not more.
TEST(CliMetamorphic, PathtraceOneBounceIsScaleInvariantToFloatRounding) {
    Scratch s;
    const std::string scene = two_light_scene() + R"(
[check]
methods = ["pathtrace"]
oracles = []

[check.settings.pathtrace]
bounces = 1
spp = 16

[[check.metamorphic]]
relation = "uniform-scale"
factor = 1024.0
tolerance = { metric = "max_rel", max = 1e-6, why = "power-of-two scale: float rounding only" }

[[check.metamorphic]]
relation = "uniform-scale"
factor = 0.0009765625
tolerance = { metric = "max_rel", max = 1e-6, why = "power-of-two scale: float rounding only" }
)";
    const Validation run = validate(s, "scale", scene);
    EXPECT_EQ(run.result.code, 0) << run.result.err;
    ASSERT_EQ(run.relations.size(), 2u) << run.result.err;
    for (const auto& c : run.relations)
        EXPECT_EQ(c["verdict"], "pass") << c.dump(2);
}

// Issue 12, item 3: the mirror relation holds for every axis and every method that renders the
// sphere (raster, raytrace, pathtrace), and fails without the flip back: the two lights sit on
// opposite sides (x = 1.2 and -1.5), so the unflipped image has its highlights and shadows on
// the wrong sides.
TEST(CliMetamorphic, MirrorHoldsOnEveryAxisAndFailsUnflipped) {
    Scratch s;
    std::string scene = two_light_scene() + R"(
[check]
methods = ["raster", "raytrace", "pathtrace"]
oracles = []

[check.settings.pathtrace]
bounces = 0
spp = 4
)";
    // Measured: raytrace and pathtrace 0 (negation is exact: mirrored positions, directions and
    // the camera frame are the same numbers with signs flipped), raster 1.1e-7 (its float
    // interpolation across mirrored triangles); 1e-6 is float rounding, nothing more.
    const std::string tolerance =
        R"(tolerance = { metric = "max_rel", max = 1e-6, why = "a mirror )"
        R"(of scene and camera is exact but for float rounding" })";
    for (const char* axis : {"x", "y", "z"})
        scene += std::string("\n[[check.metamorphic]]\nrelation = \"mirror\"\naxis = \"") + axis +
                 "\"\n" + tolerance + "\n";
    scene += "\n[[check.metamorphic]]\nrelation = \"mirror\"\naxis = \"x\"\nflip = false\n" +
             tolerance + "\n";
    const Validation run = validate(s, "mirror", scene);
    EXPECT_EQ(run.result.code, 1) << run.result.err;
    ASSERT_EQ(run.relations.size(), 12u) << run.result.err;
    int passed = 0;
    for (const auto& c : run.relations) { // failures come first: told apart by the relation
        const bool unflipped = c["why"].get<std::string>().find("not flipped") != std::string::npos;
        EXPECT_EQ(c["verdict"], unflipped ? "fail" : "pass") << c.dump(2);
        passed += c["verdict"] == "pass" ? 1 : 0;
    }
    EXPECT_EQ(passed, 9);
}

// Issue 12, item 4: every relation can fail. Each is judged against a deliberately wrong weight
// of the scene's own image (expect_weight): 1% off, ten thousand times the relations' float
// rounding (max_rel 1e-6), on the ray tracer (one sample at each pixel centre, deterministic).
TEST(CliMetamorphic, EveryRelationFailsAgainstAWrongWeight) {
    Scratch s;
    const std::string tol =
        R"(tolerance = { metric = "max_rel", max = 1e-5, why = "a wrong weight must fail" })";
    const std::string scene = two_light_scene() + R"(
[check]
methods = ["raytrace"]
oracles = []

[[check.metamorphic]]
relation = "light-power"
factor = 2.0
expect_weight = 2.02
)" + tol + R"(

[[check.metamorphic]]
relation = "superposition"
expect_weight = 1.01
)" + tol + R"(

[[check.metamorphic]]
relation = "translation"
offset = [1.0, 0.0, 0.0]
expect_weight = 1.01
)" + tol + R"(

[[check.metamorphic]]
relation = "uniform-scale"
factor = 4.0
expect_weight = 1.01
)" + tol + R"(

[[check.metamorphic]]
relation = "mirror"
axis = "x"
expect_weight = 1.01
)" + tol + "\n";
    const Validation run = validate(s, "wrong", scene);
    EXPECT_EQ(run.result.code, 1) << run.result.err;
    ASSERT_EQ(run.relations.size(), 5u) << run.result.err;
    for (const auto& c : run.relations) {
        EXPECT_EQ(c["verdict"], "fail") << c.dump(2);
        EXPECT_NE(c["why"].get<std::string>().find("expect_weight"), std::string::npos);
    }
}

} // namespace
