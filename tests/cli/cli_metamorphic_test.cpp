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

} // namespace
