// The oracles' GI settings ([check.settings.povray], [check.settings.cycles]): what they write
// into the POV-Ray SDL and the Blender description, how they reject bad keys, and POV-Ray's
// area light as N x N point lights. Text checks need no binary; the one render is tiny.

#include "core/scene/loader.h"
#include "oracles/blender/blender.h"
#include "oracles/povray/povray.h"
#include "oracles/povray/sdl.h"
#include "reports/metrics/metrics.h"
#include "reports/suite/registry.h"
#include "tests/oracles/oracle_render.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <unistd.h>

using namespace cl;
namespace fs = std::filesystem;

namespace {

const fs::path k_source = fs::path(CL_SOURCE_DIR);

Scene load(const fs::path& rel) {
    auto s = load_scene(k_source / rel);
    EXPECT_TRUE(s) << (s ? "" : s.error().format());
    return s ? std::move(*s) : Scene{};
}

SettingValue value(std::string text, int line = 9, int col = 11) {
    return SettingValue{std::move(text), SourceLoc{"scene.toml", line, col}};
}

size_t count(const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1))
        ++n;
    return n;
}

} // namespace

// bounces = N switches on the radiosity block of oracles/CONVENTIONS.md "Diffuse GI and bounce counting" with recursion_limit N and the ci
// preset; without it the SDL has no radiosity at all (direct light only, as before).
TEST(PovraySettings, RadiosityBlockFollowsTheSheet) {
    Scene s = load("scenes/radiosity/cornell-box.toml");
    auto ci = povray_sdl_options(s, Quality::ci);
    ASSERT_TRUE(ci) << ci.error().format();
    const std::string text = write_sdl(s, *ci).text;
    EXPECT_EQ(count(text, "radiosity {"), 1u);
    for (const char* k : {"count 200", "nearest_count 10", "error_bound 0.5", "recursion_limit 4",
                          "pretrace_end 0.005", "always_sample off", "adc_bailout 0.0001"})
        EXPECT_NE(text.find(k), std::string::npos) << k;
    auto full = povray_sdl_options(s, Quality::full);
    ASSERT_TRUE(full);
    EXPECT_EQ(full->radiosity.count, 1600);
    EXPECT_EQ(full->radiosity.error_bound, 0.05);
    EXPECT_EQ(full->area_light_grid, 4); // the scene's own grid wins over the quality's 16
    EXPECT_EQ(count(text, "light_source"), 16u);

    s.check.settings.erase("povray");
    auto off = povray_sdl_options(s, Quality::ci);
    ASSERT_TRUE(off);
    EXPECT_EQ(write_sdl(s, *off).text.find("radiosity"), std::string::npos);
}

TEST(PovraySettings, BadKeysAndValuesAreErrorsAtTheirLocation) {
    const auto oracle = make_povray_oracle({});
    EXPECT_TRUE(oracle->check_settings({{"bounces", value("3")}, {"count", value("800")}}));
    auto typo = oracle->check_settings({{"bounce", value("3", 12, 10)}});
    ASSERT_FALSE(typo);
    EXPECT_NE(typo.error().message.find("unknown setting 'bounce'"), std::string::npos);
    EXPECT_EQ(typo.error().loc.line, 12);
    EXPECT_EQ(typo.error().loc.col, 10);
    auto range = oracle->check_settings({{"bounces", value("21")}}); // POV's limit is 20
    ASSERT_FALSE(range);
    EXPECT_NE(range.error().message.find("must be in [0, 20]"), std::string::npos)
        << range.error().message;
    EXPECT_FALSE(oracle->check_settings({{"error_bound", value("nan")}}));
}

// bounces = "all" (pathtrace's and radiosity's unbounded setting): POV's largest
// recursion_limit, 20 (sdl.h: a documented limit); Cycles' largest bounce count, 1024.
TEST(PovraySettings, AllBouncesIsPovsMaximumRecursion) {
    Scene s = load("scenes/radiosity/cornell-box.toml");
    s.check.settings["povray"]["bounces"] = value("all");
    auto o = povray_sdl_options(s, Quality::ci);
    ASSERT_TRUE(o) << o.error().format();
    EXPECT_EQ(o->radiosity.recursion_limit, 20);
    EXPECT_FALSE(make_povray_oracle({})->check_settings({{"bounces", value("ALL")}}));
}

TEST(CyclesSettings, AllBouncesIsCyclesMaximum) {
    Scene s = load("scenes/radiosity/cornell-box.toml");
    s.check.settings["cycles"]["bounces"] = value("all");
    const nlohmann::json d = blender_description(s, BlenderEngine::cycles, Quality::ci);
    EXPECT_EQ(d["cycles"]["diffuse_bounces"], 1024);
    EXPECT_EQ(d["cycles"]["max_bounces"], 1024 + 16);
}

// Cycles diffuse bounces follow [check.settings.cycles] bounces (the pathtrace meaning, see
// blender.h); without it they stay 0 (direct light plus specular chains, as raytrace).
TEST(CyclesSettings, BouncesReachTheDescription) {
    Scene s = load("scenes/radiosity/cornell-box.toml");
    const nlohmann::json d = blender_description(s, BlenderEngine::cycles, Quality::ci);
    EXPECT_EQ(d["cycles"]["diffuse_bounces"], 4);
    EXPECT_EQ(d["cycles"]["max_bounces"], 20); // 4 diffuse + room for 16 glossy
    EXPECT_EQ(d["cycles"]["emitters_as_lights"], false);
    s.check.settings.erase("cycles");
    const nlohmann::json d0 = blender_description(s, BlenderEngine::cycles, Quality::ci);
    EXPECT_EQ(d0["cycles"]["diffuse_bounces"], 0);
    EXPECT_FALSE(d0["cycles"].contains("emitters_as_lights"));

    const auto cycles = make_blender_oracle(BlenderEngine::cycles, {});
    EXPECT_TRUE(cycles->check_settings({{"bounces", value("4")}}));
    EXPECT_FALSE(cycles->check_settings({{"bounces", value("-1")}}));
    EXPECT_FALSE(cycles->check_settings({{"diffuse_bounces", value("4")}}));
    const auto eevee = make_blender_oracle(BlenderEngine::eevee, {});
    EXPECT_FALSE(eevee->check_settings({{"bounces", value("4")}})); // EEVEE has no GI to set
}

// The area light becomes N x N point lights of 1/N^2 the power each (ci: N = 8), so every
// sample has its own shadow ray (sdl.cpp says why POV's area_light is biased in shadows).
TEST(PovraySettings, AreaLightIsAGridOfPointLights) {
    const Scene s = load("scenes/calibration/area-light.toml");
    auto o = povray_sdl_options(s, Quality::ci);
    ASSERT_TRUE(o);
    const std::string text = write_sdl(s, *o).text;
    EXPECT_EQ(count(text, "light_source"), 64u);
    EXPECT_EQ(text.find("area_light"), std::string::npos);
}

// The real binary on the area-light calibration: the scene's bound (8 x 8 midpoint rule plus
// half float, 3e-3; see the file) holds, and a 1% brighter light fails it.
TEST(PovraySettings, AreaLightWithinTheMidpointBoundAndABrighterLightIsNot) {
    const Registry reg = make_registry(OracleConfig{});
    Scene s = load("scenes/calibration/area-light.toml");
    const double bound = s.check.tolerances.at("povray:analytic").max;
    const auto render = [&](const Scene& sc, const std::string& oracle) {
        auto r = cl::oracle_test::render_fresh(*reg.oracle(oracle), sc);
        return r ? std::move(*r) : Reference{};
    };
    const Reference truth = render(s, "analytic");
    const Reference pov = render(s, "povray");
    auto c = compare_images(pov.image, truth.image, {});
    ASSERT_TRUE(c);
    EXPECT_LE(c->metrics.at("max_rel"), bound);
    std::get<AreaLight>(s.lights.at(0).shape).radiance *= 1.01;
    auto b = compare_images(render(s, "povray").image, truth.image, {});
    ASSERT_TRUE(b);
    EXPECT_GT(b->metrics.at("max_rel"), bound);
}
