// The planner with the real registry: what runs, what is left out and why.

#include "core/scene/loader.h"
#include "core/scene/planner.h"
#include "reports/suite/registry.h"

#include <gtest/gtest.h>

#include <algorithm>

namespace {

using namespace cl;

const std::string k_base = R"(format = 1
name = "plan-test"
[image]
width = 8
height = 8
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[material.grey]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[[object]]
type = "quad"
material = "grey"
position = [0.0, 0.0, 0.0]
u = [2.0, 0.0, 0.0]
v = [0.0, 2.0, 0.0]
)";

Expected<Plan> plan_of(const std::string& text) {
    Expected<Scene> s = load_scene_from_string(text, "plan-test.toml");
    if (!s) return s.error();
    static const Registry registry = make_registry();
    return make_plan(*s, registry.method_list(), registry.candidates(*s));
}

const PlannedMethod* find_method(const Plan& p, const std::string& name) {
    for (const auto& m : p.methods)
        if (m.name == name) return &m;
    return nullptr;
}

} // namespace

TEST(Planner, EveryLeftOutMethodAndOracleHasAReason) {
    auto p = plan_of(
        k_base +
        "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nintensity = [1.0, 1.0, 1.0]\n");
    ASSERT_TRUE(p) << p.error().format();
    for (const auto& m : p->methods)
        EXPECT_EQ(m.runs, m.reasons.empty()) << m.name;
    for (const auto& o : p->oracles)
        EXPECT_EQ(o.runs, o.reasons.empty()) << o.name;
}

TEST(Planner, EveryRunningMethodHasARegressionComparison) {
    auto p = plan_of(k_base);
    ASSERT_TRUE(p) << p.error().format();
    for (const auto& m : p->methods) {
        if (!m.runs) continue;
        const bool has = std::any_of(
            p->comparisons.begin(), p->comparisons.end(), [&](const PlannedComparison& c) {
                return c.method == m.name && c.against == "golden" && c.kind == "regression";
            });
        EXPECT_TRUE(has) << m.name;
    }
}

TEST(Planner, ShadowPassOnlyWithShadowCastingLights) {
    const std::string light =
        "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nintensity = [1.0, 1.0, 1.0]\n";
    auto with = plan_of(k_base + light);
    auto without = plan_of(k_base + light + "shadows = false\n");
    ASSERT_TRUE(with && without);
    EXPECT_EQ(with->features.shadow_casting_lights, 1);
    EXPECT_EQ(without->features.shadow_casting_lights, 0);
    const PlannedMethod* a = find_method(*with, "raytrace");
    const PlannedMethod* b = find_method(*without, "raytrace");
    ASSERT_TRUE(a && b && a->runs && b->runs);
    auto shadow_needed = [](const PlannedMethod* m) {
        for (const auto& pass : m->passes)
            if (pass.name.find("shadow") != std::string::npos) return pass.needed;
        return false;
    };
    EXPECT_TRUE(shadow_needed(a));
    EXPECT_FALSE(shadow_needed(b));
}

TEST(Planner, CheckOraclesRestrictsAndSaysWhy) {
    auto p = plan_of(k_base + "[check]\noracles = [\"analytic\"]\n");
    ASSERT_TRUE(p) << p.error().format();
    for (const auto& o : p->oracles) {
        if (o.name == "analytic") continue;
        EXPECT_FALSE(o.runs) << o.name;
        ASSERT_FALSE(o.reasons.empty());
        EXPECT_NE(o.reasons[0].find("[check].oracles"), std::string::npos);
    }
    for (const auto& c : p->comparisons)
        EXPECT_TRUE(c.against == "analytic" || c.against == "golden") << c.against;
}

TEST(Planner, UnknownNamesInCheckAreErrorsAtTheirPosition) {
    auto p = plan_of(k_base + "[check]\nmethods = [\"raytrace\", \"raytrcae\"]\n");
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("unknown method 'raytrcae'"), std::string::npos)
        << p.error().message;
    EXPECT_EQ(p.error().loc.line, 20);
    EXPECT_EQ(p.error().loc.col, 24); // the opening quote of "raytrcae"
    auto q = plan_of(k_base + "[check]\noracles = [\"povary\"]\n");
    ASSERT_FALSE(q);
    EXPECT_NE(q.error().message.find("unknown oracle 'povary'"), std::string::npos);
    auto r = plan_of(k_base + "[check.settings.raytrace]\nno_such_knob = 3\n");
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("no knob 'no_such_knob'"), std::string::npos)
        << r.error().message;
    EXPECT_EQ(r.error().loc.line, 20);
}

TEST(Planner, FormatPlanNamesEveryMethodAndOracle) {
    auto p = plan_of(k_base);
    ASSERT_TRUE(p);
    const std::string text = format_plan(*p);
    for (const auto& m : p->methods)
        EXPECT_NE(text.find(m.name), std::string::npos);
    for (const auto& o : p->oracles)
        EXPECT_NE(text.find(o.name), std::string::npos);
}

// A tolerance key names real renderers: a typo ("povary") must not silently drop the bound.
TEST(Planner, ToleranceKeyWithUnknownNameIsAnErrorAtTheKey) {
    const std::string tol = "[check.tolerance]\n\"raytrace:povary\" = { metric = \"max_rel\", max "
                            "= 1e-3, why = \"w\" }\n";
    auto p = plan_of(k_base + tol);
    ASSERT_FALSE(p);
    EXPECT_NE(p.error().message.find("'povary' is neither"), std::string::npos)
        << p.error().message;
    EXPECT_EQ(p.error().loc.line, 20); // k_base is 18 lines, then the table header
    EXPECT_EQ(p.error().loc.col, 1);
    auto q = plan_of(k_base + "[check.tolerance]\n\"raytarce:golden\" = { metric = \"max_rel\", "
                              "max = 1e-3, why = \"w\" }\n");
    ASSERT_FALSE(q);
    EXPECT_NE(q.error().message.find("'raytarce' is neither"), std::string::npos)
        << q.error().message;
}

// Method against method only where the scene names the pair (with its bound and why).
TEST(Planner, CrossComparisonOnlyWhenTheSceneNamesThePair) {
    const std::string light =
        "[[light]]\ntype = \"point\"\nposition = [0.0, 0.0, 2.0]\nintensity = [1.0, 1.0, 1.0]\n";
    const auto has_cross = [](const Plan& p) {
        return std::any_of(
            p.comparisons.begin(), p.comparisons.end(), [](const PlannedComparison& c) {
                return c.kind == "cross" && c.method == "pathtrace" && c.against == "raytrace";
            });
    };
    auto without = plan_of(k_base + light);
    ASSERT_TRUE(without) << without.error().format();
    EXPECT_FALSE(has_cross(*without));
    auto with = plan_of(k_base + light +
                        "[check.tolerance]\n\"pathtrace:raytrace\" = { metric = \"max_rel\", max = "
                        "1e-6, why = \"w\" }\n");
    ASSERT_TRUE(with) << with.error().format();
    EXPECT_TRUE(has_cross(*with));
}

namespace {
// k_base ends with a newline: the appended text's first line is this one.
int first_appended_line() {
    return int(std::count(k_base.begin(), k_base.end(), '\n')) + 1;
}
} // namespace

TEST(Planner, StudyKnobsAreTheMethodsKnobs) {
    const std::string study = "[[check.study]]\nmethod = \"raster\"\n";
    EXPECT_TRUE(plan_of(k_base + study +
                        "sweep = [\"filter=nearest,trilinear\"]\nset = [\"samples=4\"]\n"));
    // "filtre" is not a raster knob: bad_input at the string that names it.
    Expected<Plan> p = plan_of(k_base + study +
                               "sweep = [\"filter=nearest\"]\ntruth_set = [\"filtre=nearest\"]\n");
    ASSERT_FALSE(p);
    EXPECT_EQ(p.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(p.error().loc.line, first_appended_line() + 3);
    EXPECT_EQ(p.error().loc.col, 14);
    EXPECT_NE(p.error().message.find("no knob 'filtre'"), std::string::npos) << p.error().message;
    // An unknown method: at its name.
    p = plan_of(k_base + "[[check.study]]\nmethod = \"rastr\"\nsweep = [\"filter=nearest\"]\n");
    ASSERT_FALSE(p);
    EXPECT_EQ(p.error().loc.line, first_appended_line() + 1);
    EXPECT_EQ(p.error().loc.col, 10);
    EXPECT_NE(p.error().message.find("unknown method 'rastr'"), std::string::npos)
        << p.error().message;
}
