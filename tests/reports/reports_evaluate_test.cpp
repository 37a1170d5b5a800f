// Tolerances, verdicts, probes and knob merging: the rules that turn numbers into verdicts.

#include "core/scene/loader.h"
#include "reports/suite/evaluate.h"
#include "reports/suite/registry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace {

using namespace cl;

Comparison comparison_with(const std::string& metric, double value) {
    Comparison c;
    c.metrics[metric] = value;
    return c;
}

/// A 4 x 4 scene with nothing in it but `tail` (its [check] tables), loaded as NAME.toml.
Expected<Scene> small_scene(const std::string& name, const std::string& tail = "") {
    return load_scene_from_string("format = 1\nname = \"" + name + "\"\n" + R"([image]
width = 4
height = 4
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
)" + tail,
                                  name + ".toml");
}

ComparisonRecord record() {
    ComparisonRecord r;
    r.method = "raytrace";
    r.against = "analytic";
    return r;
}

} // namespace

TEST(ApplyTolerance, PassAtTheLimitFailJustAbove) {
    ToleranceSpec t{"max_rel", 1e-3, false, 0.01, "test", true};
    ComparisonRecord a = record(), b = record();
    apply_tolerance(a, comparison_with("max_rel", 1e-3), t);
    apply_tolerance(b, comparison_with("max_rel", std::nextafter(1e-3, 1.0)), t);
    EXPECT_EQ(a.verdict, Verdict::pass);
    EXPECT_EQ(b.verdict, Verdict::fail);
}

TEST(ApplyTolerance, MinimumForHigherIsBetter) {
    ToleranceSpec t{"psnr", 40.0, true, 0.01, "test", true};
    ComparisonRecord a = record(), b = record();
    apply_tolerance(a, comparison_with("psnr", 41.0), t);
    apply_tolerance(b, comparison_with("psnr", 39.0), t);
    EXPECT_EQ(a.verdict, Verdict::pass);
    EXPECT_EQ(b.verdict, Verdict::fail);
}

TEST(ApplyTolerance, NanMetricAndNonFinitePixelsFail) {
    ToleranceSpec t{"rmse", 1.0, false, 0.01, "test", true};
    ComparisonRecord a = record(), b = record();
    apply_tolerance(a, comparison_with("rmse", NAN), t);
    EXPECT_EQ(a.verdict, Verdict::fail);
    Comparison c = comparison_with("rmse", 0.0);
    c.nan_test = 1; // a NaN pixel left out of the mean must still fail the comparison
    c.metrics["nonfinite_pixels"] = 1;
    apply_tolerance(b, c, t);
    EXPECT_EQ(b.verdict, Verdict::fail);
    EXPECT_NE(b.reason.find("NaN"), std::string::npos);
}

TEST(ApplyTolerance, NoToleranceIsAWarningWithReason) {
    ComparisonRecord a = record();
    a.against = "somewhere";
    apply_tolerance(a, comparison_with("rmse", 0.5), std::nullopt);
    EXPECT_EQ(a.verdict, Verdict::warn);
    EXPECT_FALSE(a.reason.empty());
}

TEST(ToleranceFor, SceneOverridesDefaultAndDefaultsHaveReasons) {
    Expected<Scene> s = small_scene("tol", R"([check.tolerance]
"raytrace:analytic" = { metric = "rmse", max = 0.5, why = "because" }
)");
    ASSERT_TRUE(s) << s.error().format();
    auto t = tolerance_for(*s, "raytrace", "analytic");
    ASSERT_TRUE(t);
    EXPECT_EQ(t->metric, "rmse");
    EXPECT_EQ(t->why, "because");
    auto g = tolerance_for(*s, "raytrace", "golden");
    ASSERT_TRUE(g);
    EXPECT_FALSE(g->why.empty());
    EXPECT_FALSE(tolerance_for(*s, "raytrace", "unknown-oracle"));
}

TEST(CheckProbes, RelativeAndAbsoluteToleranceAndNan) {
    Expected<Scene> s = small_scene("probes", R"([[check.probe]]
pixel = [1, 2]
value = [0.5, 0.5, 0.5]
rel_tol = 1e-2
why = "test"
)");
    ASSERT_TRUE(s) << s.error().format();
    Image img(4, 4, 3, 0.0f);
    img.set_rgb(1, 2, {0.504f, 0.5f, 0.496f});
    EXPECT_TRUE(check_probes(*s, "m", img)[0].pass);
    img.set_rgb(1, 2, {0.506f, 0.5f, 0.5f}); // 1.2% off > 1%
    EXPECT_FALSE(check_probes(*s, "m", img)[0].pass);
    img.set_rgb(1, 2, {NAN, 0.5f, 0.5f});
    EXPECT_FALSE(check_probes(*s, "m", img)[0].pass);
}

TEST(MethodOptions, CommandLineOverridesSceneAndRejectsMalformed) {
    const Registry reg = make_registry();
    const Method* m = reg.method("raytrace");
    ASSERT_TRUE(m);
    Expected<Scene> s = small_scene("knobs", R"([check.settings.raytrace]
depth = 3
)");
    ASSERT_TRUE(s) << s.error().format();
    auto o = method_options(*s, *m, {});
    ASSERT_TRUE(o);
    EXPECT_EQ(o->values.at("depth").text, "3");
    o = method_options(*s, *m, {"depth=5"});
    ASSERT_TRUE(o);
    EXPECT_EQ(o->values.at("depth").text, "5");
    EXPECT_FALSE(method_options(*s, *m, {"depth"}));
    EXPECT_FALSE(method_options(*s, *m, {"nope=1"}));
    // A malformed value is an error under the knob's declaration, before any render.
    auto bad = method_options(*s, *m, {"depth=abc"});
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().loc.file, "<command line>");
    EXPECT_EQ(bad.error().message, "raytrace knob depth = 'abc': expected an integer in 0..1000");
}

// raster against its OpenGL twin: the default passes the float-shading error measured on the
// raster scenes (1.6e-4 at a tight highlight) and fails a light only 1% brighter.
TEST(ToleranceFor, OpenglDefaultPassesFloatShadingAndFailsABrighterLight) {
    Expected<Scene> s = small_scene("tol");
    ASSERT_TRUE(s) << s.error().format();
    const auto t = tolerance_for(*s, "raster", "opengl");
    ASSERT_TRUE(t);
    ComparisonRecord a = record(), b = record();
    apply_tolerance(a, comparison_with(t->metric, 1.6e-4), t);
    apply_tolerance(b, comparison_with(t->metric, 1e-2), t);
    EXPECT_EQ(a.verdict, Verdict::pass);
    EXPECT_EQ(b.verdict, Verdict::fail);
}
