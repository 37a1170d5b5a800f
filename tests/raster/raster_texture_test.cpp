// Texture mapping through the raster method's LOD path (per-quad finite differences, shading.h):
// RZ-9 (checkerboard far field is 0.5 under trilinear; NaN never reaches the level select at
// the horizon) and RZ-8 (uv far from the origin).

#include "tests/raster/raster_test_scene.h"

#include "core/image/image_io.h"
#include "core/image/texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <unistd.h>

namespace cl {
namespace {

using namespace cl::raster_test;

// RZ-9: the far field must be 0.5 within one 8-bit step (scenes/stress/STIFF-CASES.md); here it is exact,
// since every mip level >= 1 of a 1-texel checkerboard is exactly 0.5.
constexpr double rz9_tolerance = 1.0 / 255.0;
// RZ-8: a sample far from the uv origin must equal the one near it within 1/256.
constexpr double rz8_tolerance = 1.0 / 256.0;

std::filesystem::path temp_folder() {
    const auto p = std::filesystem::temp_directory_path() /
                   ("cl_raster_texture_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(p);
    return p;
}

/// Writes a w x h linear EXR whose texel (i, j) (file row j from the top) is f(i, j).
template <class F> std::filesystem::path write_texture(const std::string& name, int w, int h, F f) {
    Image img(w, h, 3);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const float v = float(f(i, j));
            img.set_rgb(i, j, Vec3f(v, v, v));
        }
    const auto path = temp_folder() / name;
    const Status st = write_image(path.string(), img);
    EXPECT_TRUE(st.has_value()) << (st ? "" : st.error().format());
    return path;
}

/// Ground plane y = 0, x in [-L/2, L/2], z from 0 to -L, uv 0..1, textured with albedo 1 and
/// ambient 1 and no light: a pixel is the filtered texel value itself.
Scene ground(const std::filesystem::path& tex, double L, Vec3 eye, Vec3 at, double far) {
    Scene s = base_scene(64, 64, eye, at, 60);
    s.camera.far = far;
    s.world.ambient = {1, 1, 1};
    s.world.background = {-1, -1, -1}; // impossible texel value: marks "no plane here"
    Material m = material("checker", Phong{{1, 1, 1}, {0, 0, 0}, 1});
    m.texture = TextureRef{tex.filename().string(), tex, {}};
    m.wrap = TextureWrap::repeat;
    s.materials.push_back(m);
    s.objects.push_back(object(Quad{{0, 0, -L / 2}, {L, 0, 0}, {0, 0, -L}}, 0));
    return s;
}

TEST(RasterTexture, RZ9CheckerboardFarFieldIsHalfUnderTrilinear) {
    const auto tex =
        write_texture("checker.exr", 256, 256, [](int i, int j) { return (i + j) % 2; });
    // Camera 1 m above the plane looking horizontally: row centre y (pixels) sees the ground at
    // distance D(y) = 1 / ((2 y / 64 - 1) tan 30deg). The texture has 256 texels over L = 64 m,
    // 4 texels per metre along v. The quad of rows (y0, y0 + 1), y0 even, has
    // rho >= rho_v = 4 |D(y0 + 1.5) - D(y0 + 0.5)| texels per pixel; where rho_v >= 2.5,
    // lambda >= log2(2.5) > 1 and trilinear blends two levels >= 1, both exactly 0.5.
    const double L = 64;
    const Scene s = ground(tex, L, {0, 1, 0}, {0, 1, -10}, 100);
    const double t30 = std::tan(std::numbers::pi / 6);
    auto D = [&](double y) { return 1.0 / ((2.0 * y / 64.0 - 1.0) * t30); };
    const RenderResult tri = render(s, {{"filter", "trilinear"}});
    const RenderResult bil = render(s, {{"filter", "bilinear"}});
    const RenderResult nea = render(s, {{"filter", "nearest"}});
    int checked = 0, ones = 0;
    double bil_dev = 0;
    for (int j = 33; j < 64; ++j) {
        const int y0 = j & ~1;
        if (y0 < 33) continue;
        const double rho_v = 4.0 * std::abs(D(y0 + 1.5) - D(y0 + 0.5));
        if (rho_v < 2.5 || D(j + 0.5) > L - 1) continue;
        for (int i = 8; i < 56; ++i) {
            if (tri.aovs.at("coverage").at(i, j, 0) != 1.0f) continue;
            ++checked;
            EXPECT_NEAR(tri.image.rgb(i, j).x, 0.5, rz9_tolerance) << i << "," << j;
            const float n = nea.image.rgb(i, j).x;
            EXPECT_TRUE(n == 0.0f || n == 1.0f);
            ones += n == 1.0f ? 1 : 0;
            bil_dev = std::max(bil_dev, std::abs(double(bil.image.rgb(i, j).x) - 0.5));
        }
    }
    EXPECT_GT(checked, 100);
    // Nearest level-0 sampling: values in {0, 1} in roughly equal numbers (variance ~0.25).
    EXPECT_GT(ones, checked / 4);
    EXPECT_LT(ones, 3 * checked / 4);
    // The tolerance can fail: bilinear on level 0 (no mipmaps) aliases far beyond 1/255.
    EXPECT_GT(bil_dev, 10 * rz9_tolerance);
    EXPECT_EQ(tri.counters.at("nan_samples"), 0);
}

TEST(RasterTexture, RZ9HorizonNeverFeedsNaNToTheLevelSelect) {
    // Pitch the camera up so the horizon lies at window y = 33 (between rows 32 and 33):
    // tan(pitch) = tan 30deg / 32. Row 33 sees the plane (out to the far plane at 1000 m), but
    // its quad partner row 32 lies beyond the plane's horizon, where 1/w <= 0: the derivative
    // is not finite, counted in lod_nonfinite, and sampled at the coarsest level (0.5).
    const auto tex =
        write_texture("checker2.exr", 256, 256, [](int i, int j) { return (i + j) % 2; });
    const double pitch = std::tan(std::numbers::pi / 6) / 32.0;
    const Scene s = ground(tex, 4000, {0, 1, 0}, {0, 1 + 10 * pitch, -10}, 1000);
    const RenderResult r = render(s, {{"filter", "trilinear"}});
    EXPECT_GT(r.counters.at("lod_nonfinite"), 0);
    EXPECT_EQ(r.counters.at("nan_samples"), 0);
    EXPECT_EQ(r.image.nan_count(), 0);
    for (int i = 0; i < 64; ++i) {
        EXPECT_EQ(r.aovs.at("coverage").at(i, 32, 0), 0.0f);
        if (r.aovs.at("coverage").at(i, 33, 0) == 1.0f) {
            EXPECT_NEAR(r.image.rgb(i, 33).x, 0.5, rz9_tolerance);
        }
    }
}

TEST(RasterTexture, RZ8UvFarFromTheOriginSamplesLikeNearIt) {
    // Columns alternate 0/1 per texel, so a bilinear weight error shows 1:1 in the value.
    // 1024 texels along u as in RZ-8; 4 rows are enough (v plays no part) and keep it fast.
    const int n = 1024;
    const auto tex = write_texture("stripes.exr", n, 4, [](int i, int) { return i % 2; });
    auto t = Texture::load(tex);
    ASSERT_TRUE(t.has_value());
    // Direct: "5.3 texels into" a tile (texel-space x = 4.8, weight 0.8) at base 0 and 8192.
    const double u = 5.3 / n;
    const Vec3f near_origin = t->sample_bilinear(Vec2(u, 0.5), 0, TextureWrap::repeat);
    const Vec3f far_double = t->sample_bilinear(Vec2(8192.0 + u, 0.5), 0, TextureWrap::repeat);
    EXPECT_NEAR(far_double.x, near_origin.x, rz8_tolerance);
    // The check can fail: u rounded to float at base 8192 loses the fraction (ulp = 1 texel).
    const Vec3f far_float =
        t->sample_bilinear(Vec2(double(float(8192.0 + u)), 0.5), 0, TextureWrap::repeat);
    EXPECT_GT(std::abs(far_float.x - near_origin.x), rz8_tolerance);

    // Through the method: the same quad with uvs offset by 8192 (exact in float at the
    // vertices) renders like the one at the origin, since interpolation runs in double.
    Scene s = base_scene(48, 48, {0, 0.8, 1.2}, {0, 0, 0}, 50);
    s.world.ambient = {1, 1, 1};
    Material m = material("stripes", Phong{{1, 1, 1}, {0, 0, 0}, 1});
    m.texture = TextureRef{"stripes.exr", tex, {}};
    m.filter = TextureFilter::bilinear;
    s.materials.push_back(m);
    auto quad = [](float base) {
        auto q = std::make_shared<TriangleMesh>();
        q->positions = {{-0.5f, 0, 0.5f}, {0.5f, 0, 0.5f}, {0.5f, 0, -0.5f}, {-0.5f, 0, -0.5f}};
        q->normals.assign(4, Vec3f(0, 1, 0));
        q->uvs = {{base, 0}, {base + 1, 0}, {base + 1, 1}, {base, 1}};
        q->indices = {0, 1, 2, 0, 2, 3};
        return q;
    };
    Scene far_scene = s;
    s.objects.push_back(mesh_object(quad(0.0f), 0));
    far_scene.objects.push_back(mesh_object(quad(8192.0f), 0));
    const RenderResult a = render(s), b = render(far_scene);
    double worst = 0;
    for (size_t k = 0; k < a.image.data().size(); ++k)
        worst = std::max(worst, double(std::abs(a.image.data()[k] - b.image.data()[k])));
    EXPECT_LE(worst, rz8_tolerance);
}

} // namespace
} // namespace cl

namespace cl {
namespace {

using namespace cl::raster_test;

TEST(RasterTexture, FlatGouraudPhongAgreeOnATexturedLambertPlane) {
    // Lambert under a directional light on a plane: D = rho/pi E cos(theta) is constant and S = 0,
    // so T (x) D (flat, gouraud) equals evaluating with albedo rho T (phong), texel by texel
    // (float storage: 2^-24 relative; 1e-6 covers it).
    const auto tex =
        write_texture("ramp.exr", 8, 8, [](int i, int j) { return 0.1 + 0.1 * i + 0.01 * j; });
    Scene s = base_scene(32, 32, {0, 2, 1}, {0, 0, 0}, 60);
    Material m = material("ramp", Lambert{{0.9, 0.6, 0.3}});
    m.texture = TextureRef{"ramp.exr", tex, {}};
    m.filter = TextureFilter::nearest;
    s.materials.push_back(m);
    s.objects.push_back(object(Quad{{0, 0, 0}, {2, 0, 0}, {0, 0, -2}}, 0));
    s.lights.push_back(light(DirectionalLight{normalize(Vec3(0.2, -1, 0.1)), {2, 2, 2}}));
    const RenderResult ph = render(s, {{"shading", "phong"}});
    for (const char* mode : {"flat", "gouraud"}) {
        const RenderResult r = render(s, {{"shading", mode}});
        for (int j = 0; j < 32; ++j)
            for (int i = 0; i < 32; ++i) {
                if (ph.aovs.at("coverage").at(i, j, 0) != 1.0f) continue;
                for (int c = 0; c < 3; ++c)
                    EXPECT_NEAR(r.image.rgb(i, j)[c] / ph.image.rgb(i, j)[c], 1.0, 1e-6) << mode;
            }
    }
    // The texture is really applied: the ramp spans 0.1 .. 0.87, so the brightest covered pixel
    // is several times the darkest.
    float lo = 1e9f, hi = 0;
    for (int j = 0; j < 32; ++j)
        for (int i = 0; i < 32; ++i)
            if (ph.aovs.at("coverage").at(i, j, 0) == 1.0f) {
                lo = std::min(lo, ph.image.rgb(i, j).x);
                hi = std::max(hi, ph.image.rgb(i, j).x);
            }
    EXPECT_GT(hi, 2.0f * lo);
}

} // namespace
} // namespace cl
