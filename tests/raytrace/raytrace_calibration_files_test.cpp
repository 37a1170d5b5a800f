// The calibration scene files themselves (scenes/calibration/*.toml): they load, the analytic
// oracle solves them, every [[check.probe]] holds for the oracle and for raytrace, the
// "raytrace:analytic" tolerance holds, and the in-code copies (calibration_scenes.h) agree
// with the files pixel for pixel.

#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"
#include "oracles/analytic/analytic.h"
#include "tests/analytic/calibration_scenes.h"
#include "tests/raytrace/calibration_compare.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <filesystem>

namespace cl {
namespace {

namespace fs = std::filesystem;
using namespace cl::testing;

std::vector<fs::path> calibration_files() {
    std::vector<fs::path> files;
    for (const auto& e : fs::directory_iterator(fs::path(CL_SOURCE_DIR) / "scenes" / "calibration"))
        if (e.path().extension() == ".toml") files.push_back(e.path());
    std::sort(files.begin(), files.end());
    return files;
}

void expect_probe(const Image& img, const Probe& p, const std::string& who) {
    const Vec3f v = img.rgb(p.x, p.y);
    for (int c = 0; c < 3; ++c)
        EXPECT_LE(std::fabs(v[c] - p.value[c]), p.abs_tol + p.rel_tol * std::fabs(p.value[c]))
            << who << " probe (" << p.x << ", " << p.y << ") channel " << c << ": " << v[c]
            << " vs " << p.value[c] << " (" << p.why << ")";
}

TEST(CalibrationFiles, EveryFileHoldsItsProbesAndTolerance) {
    const auto files = calibration_files();
    ASSERT_GE(files.size(), 5u);
    RaytraceMethod method;
    AnalyticOracle oracle;
    for (const auto& f : files) {
        SCOPED_TRACE(f.filename().string());
        auto scene = load_scene(f);
        ASSERT_TRUE(scene.has_value()) << scene.error().format();
        // Ambient-occlusion scenes are Monte Carlo against per-pixel closed forms, with no
        // probes: raytrace_ao_test.cpp checks them.
        if (scene->ambient_occlusion) continue;
        EXPECT_TRUE(oracle.unsupported(*scene).empty());
        // A scene that excludes raytrace in [check].methods (furnace.toml: Whitted has no GI)
        // is checked here for its analytic probes only; its own method's test covers the rest.
        if (const auto& ms = scene->check.methods;
            ms && std::find(ms->begin(), ms->end(), "raytrace") == ms->end()) {
            auto truth = oracle.render(*scene, Quality::ci, {});
            ASSERT_TRUE(truth.has_value()) << truth.error().format();
            ASSERT_FALSE(scene->check.probes.empty());
            for (const Probe& p : scene->check.probes)
                expect_probe(truth->image, p, "analytic");
            continue;
        }
        EXPECT_TRUE(method.unsupported(*scene).empty());
        Options opt;
        if (auto it = scene->check.settings.find("raytrace"); it != scene->check.settings.end())
            opt.values = it->second;
        auto ours = method.render(*scene, opt);
        auto truth = oracle.render(*scene, Quality::ci, {});
        ASSERT_TRUE(ours.has_value()) << ours.error().format();
        ASSERT_TRUE(truth.has_value()) << truth.error().format();
        ASSERT_FALSE(scene->check.probes.empty());
        for (const Probe& p : scene->check.probes) {
            EXPECT_FALSE(p.why.empty());
            expect_probe(truth->image, p, "analytic");
            expect_probe(ours->image, p, "raytrace");
        }
        auto tol = scene->check.tolerances.find("raytrace:analytic");
        ASSERT_NE(tol, scene->check.tolerances.end());
        EXPECT_EQ(tol->second.metric, "max_rel");
        EXPECT_FALSE(tol->second.why.empty());
        EXPECT_LE(max_rel(ours->image, truth->image, truth->mask), tol->second.max);

        // Textured scenes need their texture file next to them, so they have no in-code copy
        // (raytrace_texture_test.cpp builds its own textured scenes from files it writes).
        const bool textured = std::any_of(scene->materials.begin(), scene->materials.end(),
                                          [](const Material& m) { return m.texture.has_value(); });
        if (textured) continue;
        bool matched = false;
        for (const auto& c : all_calibration_cases()) {
            const Scene code = c.make();
            if (code.name != scene->name) continue;
            matched = true;
            EXPECT_EQ(c.max_rel, tol->second.max) << "calibration_scenes.h is out of date";
            auto mine = oracle.render(code, Quality::ci, {});
            ASSERT_TRUE(mine.has_value());
            EXPECT_EQ(std::memcmp(mine->image.data().data(), truth->image.data().data(),
                                  truth->image.data().size() * sizeof(float)),
                      0)
                << "calibration_scenes.h differs from " << f.filename();
        }
        EXPECT_TRUE(matched) << "no in-code copy of " << scene->name;
    }
}

} // namespace
} // namespace cl
