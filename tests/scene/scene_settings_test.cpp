// [check.settings.NAME] in the planner: a method's knobs are checked by the method, an
// oracle's settings by the oracle (its check_settings), anything else is bad input at the
// value's location. The oracles' own keys are tested with the oracles (tests/oracles).

#include "core/scene/planner.h"

#include <gtest/gtest.h>

namespace cl {
namespace {

SettingValue value(std::string text, int line, int col) {
    return SettingValue{std::move(text), SourceLoc{"scene.toml", line, col}};
}

Scene scene_with(const std::string& owner, const std::string& key, const SettingValue& v) {
    Scene s;
    s.name = "settings";
    s.image = {4, 4, 1};
    s.check.settings[owner][key] = v;
    return s;
}

/// An oracle that accepts only `bounces`, as the real ones do with their own key lists.
OracleCandidate gi_oracle() {
    OracleCandidate c;
    c.name = "povray";
    c.check_settings = [](const std::map<std::string, SettingValue>& s) -> Status {
        for (const auto& [k, v] : s)
            if (k != "bounces") return make_error(v.loc, "unknown setting '" + k + "'");
        return Ok{};
    };
    return c;
}

TEST(PlannerSettings, AnOracleValidatesItsOwnKeys) {
    const std::vector<OracleCandidate> oracles{gi_oracle()};
    EXPECT_TRUE(make_plan(scene_with("povray", "bounces", value("4", 7, 11)), {}, oracles));
    auto bad = make_plan(scene_with("povray", "bounce", value("4", 7, 10)), {}, oracles);
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().kind, ErrorKind::bad_input);
    EXPECT_NE(bad.error().message.find("unknown setting 'bounce'"), std::string::npos);
    EXPECT_EQ(bad.error().loc.line, 7);
    EXPECT_EQ(bad.error().loc.col, 10);
}

TEST(PlannerSettings, AnOracleWithoutSettingsRejectsEveryKey) {
    OracleCandidate eevee;
    eevee.name = "eevee"; // no check_settings: it takes none
    auto r = make_plan(scene_with("eevee", "samples", value("16", 3, 11)), {}, {eevee});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("takes no settings"), std::string::npos) << r.error().message;
    EXPECT_EQ(r.error().loc.line, 3);
}

TEST(PlannerSettings, AnUnknownOwnerIsNeitherMethodNorOracle) {
    auto r = make_plan(scene_with("povary", "bounces", value("2", 5, 11)), {}, {gi_oracle()});
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("neither a method nor an oracle"), std::string::npos);
    EXPECT_NE(r.error().message.find("povray"), std::string::npos); // the known names are listed
    EXPECT_EQ(r.error().loc.col, 11);
}

} // namespace
} // namespace cl
