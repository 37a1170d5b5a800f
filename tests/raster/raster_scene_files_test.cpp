// The scenes of scenes/raster load, are supported by raster, and show what each is for
// (derivations in the scene files' headers); a scene file renders the same bits on any number
// of threads.

#include "tests/raster/raster_test_scene.h"

#include "core/base/parallel.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <numbers>
#include <vector>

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
    EXPECT_EQ(n, 7);
}

TEST(RasterScenes, SphereHighlightIsBitIdenticalOnOneTwoAndThreeThreads) {
    // 128 x 128 x 4 samples: 16 tiles shared out among the threads, ~20 ms a render. Tiles
    // draw their triangles in submission order and nothing is summed across tiles, so the image,
    // every AOV and the counters are the same bits whatever thread runs which tile.
    const Scene s = load("sphere-highlight.toml");
    auto same = [](const Image& a, const Image& b) {
        return a.same_shape(b) &&
               std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
    };
    set_thread_count(1);
    const RenderResult one = render(s);
    for (int threads : {2, 3}) {
        set_thread_count(threads);
        const RenderResult r = render(s);
        EXPECT_TRUE(same(one.image, r.image)) << threads;
        for (const auto& [name, aov] : one.aovs)
            EXPECT_TRUE(same(aov, r.aovs.at(name))) << name << " " << threads;
        EXPECT_EQ(one.counters, r.counters);
    }
    set_thread_count(0);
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

TEST(RasterScenes, CheckerHorizonFiltersAsTheFileDerives) {
    // checker-horizon.toml: 16 texels per metre (256 texels repeated 16 times over 256 m), the
    // camera 1 m up looking along -z, no light, ambient 1 and albedo 1, so a ground pixel shows
    // the filtered texel itself. Row centre y sees the ground at D = 1 / ((2 y / H - 1) t),
    // t = tan(fov / 2); one row spans dD = 2 t D^2 / H there, 16 dD = 0.117 D^2 texels (across
    // the row, 2 t aspect D / W, is less), so from D = 4.2 m on the footprint exceeds 2 texels:
    // lambda >= 1, where every mip level is exactly 0.5. Rows with 5 m < D < 100 m (well inside
    // the 256 m plane): trilinear gives 0.5 within 1/255 (the file's bound), nearest one texel,
    // exactly 0 or 1.
    const Scene s = load("checker-horizon.toml");
    const int W = s.image.width, H = s.image.height;
    const double t = std::tan(0.5 * s.camera.fov * std::numbers::pi / 180.0);
    std::vector<int> rows;
    for (int j = 0; j < H; ++j) {
        const double a = 2.0 * (j + 0.5) / H - 1.0;
        if (a > 0 && 1.0 / (a * t) > 5.0 && 1.0 / (a * t) < 100.0) rows.push_back(j);
    }
    ASSERT_GE(rows.size(), 20u) << "the derivation must cover a band of rows";
    const RenderResult tri = render(s, {{"filter", "trilinear"}});
    const RenderResult near = render(s, {{"filter", "nearest"}});
    int zeros = 0, ones = 0;
    for (int j : rows)
        for (int i = 0; i < W; ++i) {
            const Vec3f v = tri.image.rgb(i, j), n = near.image.rgb(i, j);
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(v[c], 0.5f, 1.0f / 255.0f) << "trilinear at (" << i << ", " << j << ")";
                EXPECT_TRUE(n[c] == 0.0f || n[c] == 1.0f)
                    << "nearest at (" << i << ", " << j << "): " << n[c];
            }
            zeros += n.x == 0.0f;
            ones += n.x == 1.0f;
        }
    // Nearest aliases: both colours show in the band (a checker, not a flat grey or one colour).
    EXPECT_GT(zeros, W) << "nearest must alias between 0 and 1";
    EXPECT_GT(ones, W) << "nearest must alias between 0 and 1";
    const RenderResult bil = render(s, {{"filter", "bilinear"}});
    EXPECT_EQ(bil.image.nan_count(), 0);
    EXPECT_EQ(tri.image.nan_count(), 0);
}

TEST(RasterScenes, CameraInsideASphereSeesItsInnerSideAsRaytraceDoes) {
    // camera-inside-sphere.toml: every sphere triangle faces away from the eye inside it.
    // Culled (the old rule: every sphere and box), the sphere vanished and the floor outside
    // showed (1153 of 3072 pixels uncovered, 2915 off by more than 1e-2 against raytrace, the
    // image mean by 79%); drawn two-sided, every pixel is covered and shaded like raytrace's
    // hit on the inner side. Only the box inside, which the camera is outside of, is culled.
    // Against raytrace's exact sphere the 64-segment tessellation is off by up to
    // r (1 - cos(pi / 64)) = 1.2e-3 r radially, which moves cos / d^2 by a few 1e-3 (measured
    // max 3.7e-3 away from edges): 1e-2 per pixel. Pixel centres within the 1/256-pixel vertex
    // snapping of a box edge can land on the other side (2 pixels measured): at most 0.5% of
    // the pixels may exceed it, and the image mean within 1e-2 (measured 1.8e-3).
    const Scene s = load("camera-inside-sphere.toml");
    const RenderResult r = render(s);
    Options o;
    auto rt = make_raytrace_method()->render(s, o);
    ASSERT_TRUE(rt.has_value()) << rt.error().format();
    constexpr double pixel_tol = 1e-2, over_fraction = 5e-3, mean_tol = 1e-2;
    int uncovered = 0, over = 0;
    double sum_r = 0.0, sum_t = 0.0;
    for (int j = 0; j < s.image.height; ++j)
        for (int i = 0; i < s.image.width; ++i) {
            uncovered += r.aovs.at("coverage").at(i, j, 0) == 1.0f ? 0 : 1;
            bool off = false;
            for (int c = 0; c < 3; ++c) {
                const double a = r.image.rgb(i, j)[c], b = rt->image.rgb(i, j)[c];
                sum_r += a;
                sum_t += b;
                off = off || !(std::abs(a - b) <= pixel_tol * b);
            }
            over += off ? 1 : 0;
        }
    const int pixels = s.image.width * s.image.height;
    const double mean_rel = std::abs(sum_r / sum_t - 1.0);
    std::printf("camera inside the sphere: %d uncovered pixels, %g of %g triangles culled; raster "
                "vs raytrace: %d of %d pixels over %g, image mean %.3g\n",
                uncovered, r.counters.at("triangles_culled_backface"),
                r.counters.at("triangles_in"), over, pixels, pixel_tol, mean_rel);
    EXPECT_EQ(uncovered, 0);
    // The box's 12 triangles are the only ones culled (about half of them face away).
    EXPECT_GT(r.counters.at("triangles_culled_backface"), 0);
    EXPECT_LE(r.counters.at("triangles_culled_backface"), 12);
    EXPECT_LE(over, over_fraction * pixels);
    EXPECT_LT(mean_rel, mean_tol);
}

} // namespace
} // namespace cl
