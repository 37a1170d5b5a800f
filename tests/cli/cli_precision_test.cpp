// The `precision` knob's float - double column end to end (issue 12): a break-point sweep shows,
// for each method with a float switch, its float image against its double image at every value,
// and that column can exceed the tolerance where the double curve holds. Cheap enough for CI:
// 32 x 24 pixels, one sample, raster only, no oracle, 2 values (4 renders plus the cell).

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

/// scenes/stress/breakpoint-invariance.toml's ball on a floor and its translation sweep, cut to
/// two values and the rasterizer.
std::string translation_scene() {
    return R"(format = 1
name = "float-translation"
[image]
width = 32
height = 24
[camera]
position = [0.0, 1.6, 3.2]
look_at = [0.0, 0.4, 0.0]
fov = 45.0
near = 0.05
far = 50.0
[world]
background = [0.02, 0.03, 0.04]
[[light]]
type = "point"
position = [1.2, 2.5, 1.0]
intensity = [6.0, 5.0, 4.0]
[material.floor]
type = "lambert"
albedo = [0.7, 0.7, 0.7]
[material.ball]
type = "lambert"
albedo = [0.6, 0.3, 0.2]
[[object]]
type = "quad"
material = "floor"
position = [0.0, 0.0, 0.0]
u = [5.0, 0.0, 0.0]
v = [0.0, 0.0, -5.0]
[[object]]
type = "sphere"
material = "ball"
center = [0.0, 0.5, 0.0]
radius = 0.5
[check]
methods = ["raster"]
oracles = []
[[check.breakpoint]]
name = "translation"
parameter = "translation"
direction = [1.0, 1.0, 1.0]
values = [1e3, 1e5]
tolerance = { metric = "fraction_over", threshold = 0.01, max = 0.02, why = "the same image up to rounding" }
)";
}

// Measured: raster double 0 and 0.0065 (holds at both), float - double 0 at 1e3 and 0.034 at
// 1e5 m (26 of 768 pixels off by more than 1%): the float32 vertex transform cancels
// coordinates of 1e5 m to a few metres with 7.8 mm steps, a tenth of a pixel here, and the
// float depth plane loses the ball's contact with the floor.
TEST(CliPrecision, FloatRasterDiffersFromDoubleAt1e5WhereDoubleHolds) {
    Scratch s;
    fs::create_directories(s / "stress");
    std::ofstream(s / "stress/float-translation.toml") << translation_scene();
    const Result r = s.crosslight("validate stress --out rep --no-progress");
    ASSERT_EQ(r.code, 0) << r.err << r.out; // informational: a float break is no failure
    const auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
    ASSERT_EQ(j.at("breakpoints").size(), 1u) << j.dump(2);
    const auto& sweep = j["breakpoints"][0];
    const double tol = sweep.at("tolerance").at("max");
    const auto& raster = sweep.at("methods").at("raster");
    EXPECT_TRUE(raster.at("break_point").is_null()) << sweep.dump(2); // double holds
    const auto& diff = raster.at("float_minus_double");
    ASSERT_EQ(diff.size(), 2u) << sweep.dump(2);
    EXPECT_LE(diff[0].get<double>(), tol) << sweep.dump(2);
    EXPECT_GT(diff[1].get<double>(), tol) << sweep.dump(2);
    EXPECT_EQ(raster.at("float_break_point"), 1e5) << sweep.dump(2);
    const std::string html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("raster float &minus; double"), std::string::npos);
}

} // namespace
