// Break-point sweeps ([[check.breakpoint]]): where a curve first crosses its tolerance, the
// verdict of an expect_break bracket (a regression fails, an improvement warns), and the scene
// each value renders. No render: the curves are made by hand.

#include "reports/suite/breakpoint.h"

#include "core/scene/loader.h"

#include <gtest/gtest.h>

#include <cmath>

namespace cl {
namespace {

TEST(Breakpoint, BreakIsTheFirstValueOverTheTolerance) {
    // Walking toward the limit the error rises; it crosses 1e-3 at the third value.
    EXPECT_EQ(break_index({1e-6, 1e-4, 2e-3, 1e-5}, 1e-3, false), 2u);
    // Exactly on the tolerance holds (the verdicts' convention: error <= max passes).
    EXPECT_EQ(break_index({1e-3, 1e-3}, 1e-3, false), std::nullopt);
    EXPECT_EQ(break_index({}, 1e-3, false), std::nullopt);
}

TEST(Breakpoint, NanBreaksItNeverHolds) {
    EXPECT_TRUE(exceeds(NAN, 1e-3, false));
    EXPECT_TRUE(exceeds(NAN, 30.0, true));
    EXPECT_EQ(break_index({0.0, NAN, 0.0}, 1e-3, false), 1u);
}

TEST(Breakpoint, HigherIsBetterMetricsBreakBelowTheirMinimum) {
    EXPECT_EQ(break_index({60.0, 45.0, 39.0}, 40.0, true), 2u); // psnr >= 40 dB
}

BreakpointRecord sweep(std::vector<double> values) {
    BreakpointRecord r;
    r.name = "translation";
    r.parameter = "translation";
    r.values = std::move(values);
    r.metric = "fraction_over";
    r.tolerance = 0.02;
    return r;
}

BreakpointCurve curve(const BreakpointRecord& r, std::optional<size_t> b) {
    BreakpointCurve c;
    c.subject = "raster";
    c.errors.assign(r.values.size(), 0.0);
    if (b)
        for (size_t i = *b; i < c.errors.size(); ++i)
            c.errors[i] = 0.5;
    c.notes.assign(r.values.size(), "");
    c.break_index = b;
    return c;
}

ExpectedBreak bracket(double lo, double hi) {
    ExpectedBreak e;
    e.subject = "raster";
    e.lo = lo;
    e.hi = hi;
    return e;
}

TEST(Breakpoint, BreakInsideTheBracketPasses) {
    const BreakpointRecord r = sweep({1e3, 1e4, 1e5, 1e6, 1e7});
    const BreakpointCurve c = curve(r, 2);
    const ComparisonRecord v = expect_break_verdict(r, &c, bracket(1e4, 1e6));
    EXPECT_EQ(v.verdict, Verdict::pass) << v.reason;
    EXPECT_EQ(v.kind, "breakpoint");
    EXPECT_NE(v.reason.find("1e+05"), std::string::npos) << v.reason;
}

TEST(Breakpoint, BreakBeforeTheBracketIsARegressionAndFails) {
    const BreakpointRecord r = sweep({1e3, 1e4, 1e5, 1e6, 1e7});
    const BreakpointCurve c = curve(r, 0);
    const ComparisonRecord v = expect_break_verdict(r, &c, bracket(1e4, 1e6));
    EXPECT_EQ(v.verdict, Verdict::fail) << v.reason;
    EXPECT_NE(v.reason.find("regression"), std::string::npos) << v.reason;
}

TEST(Breakpoint, BreakAfterTheBracketOrNoneIsAnImprovementAndWarns) {
    const BreakpointRecord r = sweep({1e3, 1e4, 1e5, 1e6, 1e7});
    const BreakpointCurve later = curve(r, 4), never = curve(r, std::nullopt);
    EXPECT_EQ(expect_break_verdict(r, &later, bracket(1e4, 1e6)).verdict, Verdict::warn);
    const ComparisonRecord v = expect_break_verdict(r, &never, bracket(1e4, 1e6));
    EXPECT_EQ(v.verdict, Verdict::warn);
    EXPECT_NE(v.reason.find("holds through 1e+07"), std::string::npos) << v.reason;
}

TEST(Breakpoint, DecreasingSweepsWalkInFileOrder) {
    // near/far toward 1e-7: "earlier" is the larger value, the bracket's bounds in any order.
    const BreakpointRecord r = sweep({1e-3, 1e-4, 1e-5, 1e-6, 1e-7});
    const BreakpointCurve early = curve(r, 1), inside = curve(r, 3);
    EXPECT_EQ(expect_break_verdict(r, &early, bracket(1e-7, 1e-6)).verdict, Verdict::fail);
    EXPECT_EQ(expect_break_verdict(r, &inside, bracket(1e-7, 1e-6)).verdict, Verdict::pass);
}

TEST(Breakpoint, HoldsFailsOnAnyBreakAndPassesOnNone) {
    const BreakpointRecord r = sweep({1e3, 1e4});
    ExpectedBreak holds;
    holds.subject = "raster";
    holds.holds = true;
    const BreakpointCurve broke = curve(r, 1), held = curve(r, std::nullopt);
    EXPECT_EQ(expect_break_verdict(r, &broke, holds).verdict, Verdict::fail);
    EXPECT_EQ(expect_break_verdict(r, &held, holds).verdict, Verdict::pass);
    EXPECT_EQ(expect_break_verdict(r, nullptr, holds).verdict, Verdict::na);
}

TEST(Breakpoint, AFailedRenderIsAnErrorNotARegression) {
    const BreakpointRecord r = sweep({1e3, 1e4, 1e5});
    BreakpointCurve c = curve(r, 0);
    c.errors[0] = NAN;
    c.notes[0] = "did not render: povray crashed";
    c.failed_render = 0;
    const ComparisonRecord v = expect_break_verdict(r, &c, bracket(1e4, 1e5));
    EXPECT_EQ(v.verdict, Verdict::error) << v.reason;
    EXPECT_NE(v.reason.find("povray crashed"), std::string::npos) << v.reason;
}

TEST(Breakpoint, PlotAxisPutsTheLimitAtZeroForAlbedoAndAngle) {
    EXPECT_DOUBLE_EQ(plot_x("albedo", 0.999), 1.0 - 0.999);
    EXPECT_DOUBLE_EQ(plot_x("light-angle", 89.9), 90.0 - 89.9);
    EXPECT_DOUBLE_EQ(plot_x("translation", 1e6), 1e6);
}

constexpr const char* k_scene = R"(format = 1
name = "sweep"
[image]
width = 8
height = 8
[camera]
position = [0.0, 2.0, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov = 40.0
near = 0.01
far = 100.0
[[light]]
type = "directional"
name = "sun"
direction = [0.0, -1.0, 0.0]
irradiance = [1.0, 1.0, 1.0]
[[light]]
type = "point"
name = "bulb"
position = [0.0, 3.0, 0.0]
intensity = [1.0, 1.0, 1.0]
[material.floor]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[[object]]
type = "quad"
material = "floor"
position = [0.0, 0.0, 0.0]
u = [0.0, 0.0, 4.0]
v = [4.0, 0.0, 0.0]
[[check.breakpoint]]
name = "near"
parameter = "near-ratio"
values = [1e-3, 1e-7]
tolerance = { metric = "max_rel", max = 1e-3, why = "same image" }
[[check.breakpoint]]
name = "albedo"
parameter = "albedo"
material = "floor"
values = [0.9, 0.99]
tolerance = { metric = "probe_rel", max = 1e-2, why = "closed form" }
[[check.breakpoint.probe]]
pixel = [4, 4]
values = [0.25, [0.5, 0.5, 0.5]]
why = "made up"
[[check.breakpoint]]
name = "angle"
parameter = "light-angle"
light = "sun"
axis = [0.0, 0.0, 1.0]
values = [0.0, 60.0]
tolerance = { metric = "probe_rel", max = 1e-3, why = "cos law" }
[[check.breakpoint.probe]]
pixel = [4, 4]
values = [1.0, 0.5]
why = "made up"
[[check.breakpoint]]
name = "distance"
parameter = "light-distance"
light = "bulb"
toward = [0.0, 0.0, 0.0]
values = [1.0, 1e-3]
tolerance = { metric = "probe_rel", max = 1e-3, why = "inverse square" }
[[check.breakpoint.probe]]
pixel = [4, 4]
values = [1.0, 1e6]
why = "made up"
)";

TEST(Breakpoint, EachValueChangesOnlyItsParameter) {
    const Expected<Scene> s = load_scene_from_string(k_scene, "sweep.toml");
    ASSERT_TRUE(s) << s.error().format();
    ASSERT_EQ(s->check.breakpoints.size(), 4u);
    const auto& bp = s->check.breakpoints;

    const Scene near = breakpoint_scene(*s, bp[0], 1);
    EXPECT_DOUBLE_EQ(near.camera.near, 100.0 * 1e-7);
    EXPECT_EQ(near.camera.far, 100.0);

    const Scene albedo = breakpoint_scene(*s, bp[1], 1);
    EXPECT_EQ(std::get<Lambert>(albedo.materials[0].model).albedo, Rgb(0.99));
    ASSERT_EQ(albedo.check.probes.size(), 1u); // the value's probes replace the file's
    EXPECT_EQ(albedo.check.probes[0].value, Rgb(0.5));
    EXPECT_EQ(albedo.check.probes[0].rel_tol, 1e-2);

    const Scene turned = breakpoint_scene(*s, bp[2], 1);
    const Vec3 d = std::get<DirectionalLight>(turned.lights[0].shape).direction;
    // (0, -1, 0) turned 60 degrees about +z: (sin 60, -cos 60, 0).
    EXPECT_NEAR(d.x, std::sqrt(3.0) / 2, 1e-15);
    EXPECT_NEAR(d.y, -0.5, 1e-15);
    EXPECT_NEAR(d.z, 0.0, 1e-15);

    const Scene moved = breakpoint_scene(*s, bp[3], 1);
    EXPECT_EQ(std::get<PointLight>(moved.lights[1].shape).position, Vec3(0, 1e-3, 0));
    EXPECT_EQ(std::get<DirectionalLight>(moved.lights[0].shape).direction, Vec3(0, -1, 0));
}

} // namespace
} // namespace cl
