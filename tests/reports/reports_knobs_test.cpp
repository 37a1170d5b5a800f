// Every method's knob declarations against themselves (each default parses under its own
// declaration, names are unique, ranges and choices are well formed), and study's axis types
// taken from the declarations rather than from how the swept values look.

#include "core/scene/knob.h"
#include "reports/suite/registry.h"
#include "reports/suite/study.h"

#include <gtest/gtest.h>

#include <set>

namespace cl {
namespace {

TEST(Knobs, EveryMethodsDefaultsParseUnderItsOwnDeclarations) {
    const Registry registry = make_registry();
    ASSERT_FALSE(registry.method_list().empty());
    for (const Method* m : registry.method_list()) {
        const std::vector<Knob> knobs = m->knobs();
        std::set<std::string> names;
        for (const Knob& k : knobs) {
            EXPECT_TRUE(names.insert(k.name).second) << m->name() << ": " << k.name << " twice";
            EXPECT_FALSE(k.help.empty()) << m->name() << "." << k.name;
            if (k.numeric()) {
                EXPECT_LE(k.min, k.max) << m->name() << "." << k.name;
            }
            if (k.type == KnobType::choice) {
                EXPECT_FALSE(k.choices.empty()) << m->name() << "." << k.name;
            }
            if (k.cost_axis) {
                EXPECT_TRUE(k.numeric()) << m->name() << "." << k.name;
            }
        }
        const Expected<KnobValues> d = knob_values(*m, Options{});
        ASSERT_TRUE(d.has_value()) << m->name() << ": " << d.error().format();
        for (const Knob& k : knobs)
            EXPECT_FALSE(d->at(k.name).given) << m->name() << "." << k.name;
    }
}

/// Raster's declarations as the converted methods use them: typed, so study and the GL oracle
/// read them without guessing.
TEST(Knobs, ConvertedMethodsDeclareEveryKnobTyped) {
    const Registry registry = make_registry();
    for (const std::string name : {"raster", "raytrace", "pathtrace", "radiosity"}) {
        const Method* m = registry.method(name);
        ASSERT_NE(m, nullptr) << name;
        for (const Knob& k : m->knobs())
            EXPECT_NE(k.type, KnobType::text) << name << "." << k.name;
    }
}

/// A method whose choice knob has values that look like numbers.
class LooksNumeric : public Method {
  public:
    std::string name() const override { return "looks"; }
    std::string description() const override { return "a choice of numbers, an integer"; }
    std::vector<Knob> knobs() const override {
        return {Knob::choice("preset", {"1", "2", "4"}, "1", "a named preset, not a quantity"),
                Knob::integer("samples", 1, 64, "1", "samples").or_word("scene").costly(),
                Knob::boolean("wireframe", false, "on/off"),
                Knob{"legacy", "1", "undeclared type"}};
    }
    std::vector<std::string> unsupported(const Scene&) const override { return {}; }
    std::vector<Pass> passes(const Scene&) const override { return {}; }
    Expected<RenderResult> render(const Scene&, const Options&) const override {
        return RenderResult{};
    }
};

TEST(Knobs, StudyAxisTypeComesFromTheDeclaration) {
    const LooksNumeric m;
    // Numbers, but a choice: grouped by value, never fitted as a quantity.
    EXPECT_FALSE(numeric_axis(m, "preset", {"1", "2", "4"}));
    EXPECT_TRUE(numeric_axis(m, "samples", {"1", "4", "16"}));
    EXPECT_FALSE(numeric_axis(m, "samples", {"scene", "16"})); // its word is no point on an axis
    EXPECT_FALSE(numeric_axis(m, "wireframe", {"off", "on"}));
    // Legacy knobs (radiosity, pathtrace until converted): as the values look.
    EXPECT_TRUE(numeric_axis(m, "legacy", {"1", "2"}));
    EXPECT_FALSE(numeric_axis(m, "legacy", {"a", "2"}));
}

} // namespace
} // namespace cl
