// The scenes of scenes/raster load, are supported by raster, and show what each is for
// (derivations in the scene files' headers).

#include "tests/raster/raster_test_scene.h"

#include "core/scene/loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>

namespace cl {
namespace {

using namespace cl::raster_test;

Scene load(const std::string& name) {
    const auto path = std::filesystem::path(CL_SOURCE_DIR) / "scenes" / "raster" / name;
    auto s = load_scene(path);
    EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().format());
    return s ? std::move(*s) : Scene{};
}

TEST(RasterScenes, AllLoadAndAreSupported) {
    const auto dir = std::filesystem::path(CL_SOURCE_DIR) / "scenes" / "raster";
    int n = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) {
        if (e.path().extension() != ".toml") continue;
        ++n;
        const Scene s = load(e.path().filename().string());
        const auto why = make_raster_method()->unsupported(s);
        EXPECT_TRUE(why.empty()) << e.path() << ": " << (why.empty() ? "" : why[0]);
    }
    EXPECT_EQ(n, 6);
}

TEST(RasterScenes, MillionTriangleSphereHasAMillionTriangles) {
    const Scene s = load("million-triangles.toml");
    const int seg = std::get<Sphere>(s.objects[0].shape).segments;
    EXPECT_EQ(2 * seg * (seg / 2 - 1), 1002000); // tessellate.h: seg around, seg/2 rings
}

TEST(RasterScenes, ZFightStandardTiesReversedNever) {
    Scene s = load("z-fight.toml");
    s.image.width = s.image.height = 32;
    auto red = [&](const char* depth) {
        const RenderResult r = render(s, {{"depth", depth}});
        int n = 0;
        for (int j = 0; j < 32; ++j)
            for (int i = 0; i < 32; ++i)
                n += r.image.rgb(i, j).x > 0.5f ? 1 : 0;
        return n / 1024.0;
    };
    EXPECT_EQ(red("reversed"), 0.0);
    EXPECT_GT(red("standard"), 0.9);
}

TEST(RasterScenes, CyclicOverlapPainterWrongAtTwoCorners) {
    const Scene s = load("cyclic-overlap.toml");
    const RenderResult z = render(s), p = render(s, {{"visibility", "painter"}});
    const double half = 0.5 * s.camera.height, W = s.image.width, H = s.image.height;
    int z_right = 0, p_right = 0;
    for (int k = 0; k < 3; ++k) {
        // Corner T_{k+1}, where bar k (colour channel k) is in front.
        const double a = (90.0 + 120.0 * ((k + 1) % 3)) * std::numbers::pi / 180.0;
        const int i = int((std::cos(a) / half + 1) * 0.5 * W),
                  j = int((1 - std::sin(a) / half) * 0.5 * H);
        z_right += z.image.rgb(i, j)[k] == 1.0f ? 1 : 0;
        p_right += p.image.rgb(i, j)[k] == 1.0f ? 1 : 0;
    }
    EXPECT_EQ(z_right, 3);
    EXPECT_EQ(p_right, 1);
}

TEST(RasterScenes, NearClipKeepsTheRZ1TriangleInTheLowerQuarter) {
    const Scene s = load("near-clip.toml");
    const RenderResult r = render(s);
    EXPECT_EQ(r.counters.at("nan_samples"), 0);
    EXPECT_EQ(r.counters.at("triangles_nonfinite"), 0);
    EXPECT_GE(r.counters.at("triangles_clipped"), 2);
    // The red RZ-1 triangle (red-dominant pixels: the floor is grey, the other one green) may
    // cover only rows with y_ndc <= -1/2, i.e. j >= 3H/4.
    int red_upper = 0, red_lower = 0;
    for (int j = 0; j < s.image.height; ++j)
        for (int i = 0; i < s.image.width; ++i) {
            const Vec3f c = r.image.rgb(i, j);
            if (c.x > 2 * c.y) (j < 3 * s.image.height / 4 ? red_upper : red_lower)++;
        }
    EXPECT_EQ(red_upper, 0);
    EXPECT_GT(red_lower, 0);
}

TEST(RasterScenes, SphereHighlightPhongPeaksAboveGouraud) {
    Scene s = load("sphere-highlight.toml");
    s.image.samples = 1;
    const RenderResult ph = render(s, {{"shading", "phong"}}),
                       go = render(s, {{"shading", "gouraud"}});
    float max_ph = 0, max_go = 0;
    for (int j = 0; j < s.image.height; ++j)
        for (int i = 0; i < s.image.width; ++i) {
            max_ph = std::max(max_ph, ph.image.rgb(i, j).y);
            max_go = std::max(max_go, go.image.rgb(i, j).y);
        }
    EXPECT_GT(max_ph, 1.5f * max_go);
}

TEST(RasterScenes, CheckerHorizonHasNoNaN) {
    const Scene s = load("checker-horizon.toml");
    for (const char* f : {"nearest", "bilinear", "trilinear"}) {
        const RenderResult r = render(s, {{"filter", f}});
        EXPECT_EQ(r.image.nan_count(), 0) << f;
        EXPECT_GT(r.counters.at("fragments_shaded"), 0);
    }
}

} // namespace
} // namespace cl
