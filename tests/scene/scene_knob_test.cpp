// Knob declarations (core/scene/knob.h): per type, a value parses, an out-of-range or malformed
// value is bad_input at the value's location, the default applies when the knob is not given,
// and the echo is the canonical text. check_knobs reports typed errors before any render.

#include "core/scene/knob.h"
#include "core/scene/method.h"

#include <gtest/gtest.h>

#include <stdexcept>

namespace cl {
namespace {

const SourceLoc k_at{"s.toml", 12, 9};

Options with(const std::string& name, const std::string& text) {
    Options o;
    o.values[name] = SettingValue{text, k_at};
    return o;
}

/// The one knob of a declaration list, parsed from `text` (or its default with "").
Expected<KnobValues> parse_one(const Knob& k, const std::string& text) {
    return parse_knobs("m", {k}, text.empty() ? Options{} : with(k.name, text));
}

void expect_error_at_value(const Expected<KnobValues>& r, const std::string& message) {
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(r.error().loc.file, "s.toml");
    EXPECT_EQ(r.error().loc.line, 12);
    EXPECT_EQ(r.error().loc.col, 9);
    EXPECT_EQ(r.error().message, message);
}

std::string echo_of(const Expected<KnobValues>& r, const std::string& name) {
    std::map<std::string, std::string> settings;
    echo_knobs(*r, settings);
    return settings.at(name);
}

TEST(Knob, IntegerParsesChecksItsRangeAndEchoes) {
    const Knob k = Knob::integer("samples", 1, 4096, "16", "pixel samples");
    const auto given = parse_one(k, "64");
    ASSERT_TRUE(given.has_value());
    EXPECT_EQ(given->integer("samples"), 64);
    EXPECT_TRUE(given->at("samples").given);
    EXPECT_EQ(echo_of(given, "samples"), "64");
    const auto fallback = parse_one(k, "");
    ASSERT_TRUE(fallback.has_value());
    EXPECT_EQ(fallback->integer("samples"), 16);
    EXPECT_FALSE(fallback->at("samples").given);
    expect_error_at_value(parse_one(k, "x"),
                          "m knob samples = 'x': expected an integer in 1..4096");
    expect_error_at_value(parse_one(k, "4097"),
                          "m knob samples = '4097': expected an integer in 1..4096");
    expect_error_at_value(parse_one(k, "2.5"),
                          "m knob samples = '2.5': expected an integer in 1..4096");
    EXPECT_TRUE(parse_one(k, "4096").has_value()); // the bounds are inclusive
    EXPECT_FALSE(parse_one(k, "0").has_value());
}

TEST(Knob, IntegerWordIsAValueOfItsOwn) {
    const Knob k = Knob::integer("bounces", 0, 1000, "all", "bounces").or_word("all");
    const auto d = parse_one(k, "");
    ASSERT_TRUE(d.has_value());
    EXPECT_TRUE(d->is_word("bounces"));
    EXPECT_THROW(d->integer("bounces"), std::logic_error); // never read as a number
    EXPECT_EQ(echo_of(d, "bounces"), "all");
    const auto three = parse_one(k, "3");
    ASSERT_TRUE(three.has_value());
    EXPECT_FALSE(three->is_word("bounces"));
    EXPECT_EQ(three->integer("bounces"), 3);
    expect_error_at_value(parse_one(k, "many"),
                          "m knob bounces = 'many': expected an integer in 0..1000 or 'all'");
}

TEST(Knob, RealParsesChecksItsRangeAndEchoes) {
    const Knob k = Knob::real("tolerance", 1e-15, 0.5, "0.001", "residual").with_unit("W/m^2");
    const auto given = parse_one(k, "0.25");
    ASSERT_TRUE(given.has_value());
    EXPECT_EQ(given->real("tolerance"), 0.25);
    EXPECT_EQ(echo_of(given, "tolerance"), "0.25");
    EXPECT_EQ(parse_one(k, "")->real("tolerance"), 0.001);
    expect_error_at_value(parse_one(k, "1"),
                          "m knob tolerance = '1': expected a number in 1e-15..0.5");
    expect_error_at_value(parse_one(k, "nan"),
                          "m knob tolerance = 'nan': expected a number in 1e-15..0.5");
    EXPECT_FALSE(parse_one(k, "inf").has_value());
}

TEST(Knob, ChoiceParsesChecksItsListAndEchoes) {
    const Knob k = Knob::choice("shading", {"flat", "gouraud", "phong"}, "phong", "model");
    const auto given = parse_one(k, "flat");
    ASSERT_TRUE(given.has_value());
    EXPECT_EQ(given->choice("shading"), "flat");
    EXPECT_EQ(echo_of(given, "shading"), "flat");
    EXPECT_EQ(parse_one(k, "")->choice("shading"), "phong");
    expect_error_at_value(parse_one(k, "toon"),
                          "m knob shading = 'toon': expected one of flat, gouraud, phong");
    EXPECT_FALSE(parse_one(k, "Phong").has_value()); // names are exact
}

TEST(Knob, BooleanParsesOnOffAndEchoesCanonically) {
    const Knob k = Knob::boolean("wireframe", false, "AOV");
    EXPECT_FALSE(parse_one(k, "")->boolean("wireframe"));
    EXPECT_TRUE(parse_one(k, "on")->boolean("wireframe"));
    const auto t = parse_one(k, "true"); // a TOML boolean's text
    ASSERT_TRUE(t.has_value());
    EXPECT_TRUE(t->boolean("wireframe"));
    EXPECT_EQ(echo_of(t, "wireframe"), "on");
    EXPECT_EQ(echo_of(parse_one(k, "false"), "wireframe"), "off");
    expect_error_at_value(parse_one(k, "yes"), "m knob wireframe = 'yes': expected on or off");
}

TEST(Knob, LegacyTextKnobIsLeftToTheMethod) {
    const Knob k{"spp", "64", "paths per pixel", KnobKind::pixel_samples};
    EXPECT_EQ(k.type, KnobType::text);
    const auto r = parse_one(k, "lots");
    ASSERT_TRUE(r.has_value());
    EXPECT_EQ(r->text("spp"), "lots");
}

TEST(Knob, UndeclaredNameAndWrongTypeAreRefused) {
    const std::vector<Knob> knobs = {Knob::integer("depth", 0, 8, "4", "bounces")};
    const auto r = parse_knobs("m", knobs, with("detph", "3"));
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().message, "method 'm' has no knob 'detph' (knobs: depth)");
    EXPECT_EQ(r.error().loc.line, 12);
    const auto ok = parse_knobs("m", knobs, Options{});
    ASSERT_TRUE(ok.has_value());
    EXPECT_THROW(ok->choice("depth"), std::logic_error);
    EXPECT_THROW(ok->integer("nope"), std::logic_error);
}

TEST(Knob, DescriptionShowsTypeRangeUnitAndCost) {
    const Knob k =
        Knob::integer("map_size", 1, 8192, "2048", "texels per side").with_unit("texels").costly();
    EXPECT_EQ(describe_knob(k), "map_size = 2048  (an integer in 1..8192)  texels per side "
                                "[texels] (more is more accurate, and costs more)");
}

/// A method with typed knobs, for check_knobs.
class TypedMethod : public Method {
  public:
    std::string name() const override { return "typed"; }
    std::string description() const override { return "typed knobs"; }
    std::vector<Knob> knobs() const override {
        return {Knob::integer("samples", 1, 4096, "1", "pixel samples").per_pixel(),
                Knob::choice("mode", {"a", "b"}, "a", "mode")};
    }
    std::vector<std::string> unsupported(const Scene&) const override { return {}; }
    std::vector<Pass> passes(const Scene&) const override { return {}; }
    Expected<RenderResult> render(const Scene&, const Options&) const override {
        return RenderResult{};
    }
};

TEST(Knob, CheckKnobsReportsATypedValueAtItsLocation) {
    const TypedMethod m;
    const Status bad = check_knobs(m, with("samples", "x"));
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().format(),
              "s.toml:12:9: error: typed knob samples = 'x': expected an integer in 1..4096\n");
    EXPECT_FALSE(check_knobs(m, with("mode", "c")));
    EXPECT_TRUE(check_knobs(m, with("mode", "b")));
    // The work limit still applies on top of the range, with its own message.
    const ImageSpec image{1024, 1024, 1};
    const Status over = check_knobs(m, with("samples", "4096"), &image);
    ASSERT_FALSE(over);
    EXPECT_NE(over.error().message.find("knob 'samples' = '4096': 1024 x 1024 pixels"),
              std::string::npos)
        << over.error().message;
}

} // namespace
} // namespace cl
