// Texture sampling against closed forms derived from the GL 4.5 rules (sections 8.14 / 8.15)
// written out by hand in each test.
#include "core/image/color.h"
#include "core/image/image_io.h"
#include "core/image/texture.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <unistd.h>

using namespace cl;
namespace fs = std::filesystem;

namespace {

fs::path temp(const std::string& name) {
    return fs::temp_directory_path() / ("cl-tex-" + std::to_string(::getpid()) + "-" + name);
}

/// Texture whose texel (i, j) of level 0 holds (f, 2 f, -f), f = value(i, j).
template <class F> Texture make_texture(int w, int h, F value) {
    Image img(w, h, 3);
    for (int j = 0; j < h; ++j)
        for (int i = 0; i < w; ++i) {
            const float f = float(value(i, j));
            img.set_rgb(i, j, {f, 2 * f, -f});
        }
    return Texture::from_image(std::move(img));
}

// 2x2 texture, rows bottom-up: A = texel (0,0), B = (1,0), C = (0,1), D = (1,1).
constexpr double kA = 1, kB = 2, kC = 4, kD = 8;
Texture two_by_two() {
    return make_texture(
        2, 2, [](int i, int j) { return j == 0 ? (i == 0 ? kA : kB) : (i == 0 ? kC : kD); });
}

/// Bilinear weights in [0,1] and texel values below 2^6 are exact in double; the only rounding
/// is the final double -> float conversion, half an ulp of the result.
double float_rounding(double v) {
    return 0.5 * std::abs(v) * std::ldexp(1.0, -23);
}

} // namespace

TEST(TextureMip, LevelSizesFollowGl) {
    // GL: level l is max(1, floor(size / 2^l)), down to 1x1; count = floor(log2(max)) + 1.
    EXPECT_EQ(Texture::level_count(1, 1), 1);
    EXPECT_EQ(Texture::level_count(2, 2), 2);
    EXPECT_EQ(Texture::level_count(5, 3), 3); // 5x3, 2x1, 1x1
    EXPECT_EQ(Texture::level_count(8, 2), 4); // 8x2, 4x1, 2x1, 1x1
    EXPECT_EQ(Texture::level_count(256, 256), 9);
    EXPECT_EQ(Texture::level_count(257, 1), 9); // floor(log2 257) = 8
    const Texture t = make_texture(8, 2, [](int, int) { return 1.0; });
    ASSERT_EQ(t.levels(), 4);
    const int widths[] = {8, 4, 2, 1}, heights[] = {2, 1, 1, 1};
    for (int l = 0; l < 4; ++l) {
        EXPECT_EQ(t.level(l).width(), widths[l]);
        EXPECT_EQ(t.level(l).height(), heights[l]);
        EXPECT_EQ(t.level(l).channels(), 3);
    }
}

TEST(TextureMip, ConstantStaysConstantOnOddSizes) {
    // Box weights sum to 1 (5 -> 2: 0.4, 0.4, 0.2; 3 -> 1: 1/3 each); the double sum is within
    // a few 1e-17 of 0.7f, far below half a float ulp, so the stored float is 0.7f exactly.
    for (auto [w, h] : {std::pair{5, 3}, {7, 7}, {1, 9}, {6, 10}}) {
        const Texture t = make_texture(w, h, [](int, int) { return 0.7; });
        for (int l = 0; l < t.levels(); ++l)
            for (float v : t.level(l).data())
                EXPECT_TRUE(v == 0.7f || v == 1.4f || v == -0.7f);
    }
}

TEST(TextureMip, CheckerAveragesToHalf) {
    // 8x8 checker of 2x2 blocks: level 1 is the 1-texel checker (2x2 boxes fall inside one
    // block), level 2 and 3 average one white and one black texel per pair: 0.5 everywhere.
    const Texture t =
        make_texture(8, 8, [](int i, int j) { return ((i / 2 + j / 2) % 2) ? 1.0 : 0.0; });
    ASSERT_EQ(t.levels(), 4);
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 4; ++i)
            EXPECT_EQ(t.level(1).at(i, j, 0), float((i + j) % 2));
    for (int l = 2; l < 4; ++l)
        for (int j = 0; j < t.level(l).height(); ++j)
            for (int i = 0; i < t.level(l).width(); ++i)
                EXPECT_EQ(t.level(l).at(i, j, 0), 0.5f);
}

TEST(TextureMip, OddWidthUsesExactFootprint) {
    // 5x1 -> 2x1: texel 0 covers [0, 2.5): (v0 + v1 + 0.5 v2) / 2.5, texel 1 covers [2.5, 5):
    // (0.5 v2 + v3 + v4) / 2.5; -> 1x1 is the mean of all five (area preserving).
    const double v[5] = {1, 2, 3, 5, 7};
    const Texture t = make_texture(5, 1, [&](int i, int) { return v[i]; });
    ASSERT_EQ(t.levels(), 3);
    const double l1a = (v[0] + v[1] + 0.5 * v[2]) / 2.5, l1b = (0.5 * v[2] + v[3] + v[4]) / 2.5;
    // Tolerance: one float rounding per stored level (level 2 is built from the rounded level 1).
    EXPECT_NEAR(t.level(1).at(0, 0, 0), l1a, float_rounding(l1a));
    EXPECT_NEAR(t.level(1).at(1, 0, 0), l1b, float_rounding(l1b));
    const double mean = (v[0] + v[1] + v[2] + v[3] + v[4]) / 5;
    EXPECT_NEAR(t.level(2).at(0, 0, 0), mean, 3 * float_rounding(mean));
    // A plain 2-tap average of texels (0,1) and (2,3) would give 1.5 / 4.0: far outside.
    EXPECT_GT(std::abs(1.5 - l1a), 10 * float_rounding(l1a));
}

TEST(TextureSample, NearestOnTwoByTwo) {
    const Texture t = two_by_two();
    // Texel centres (i + 0.5) / 2.
    EXPECT_EQ(t.sample_nearest({0.25, 0.25}, 0, TextureWrap::repeat).x, kA);
    EXPECT_EQ(t.sample_nearest({0.75, 0.25}, 0, TextureWrap::repeat).x, kB);
    EXPECT_EQ(t.sample_nearest({0.25, 0.75}, 0, TextureWrap::clamp).x, kC);
    EXPECT_EQ(t.sample_nearest({0.75, 0.75}, 0, TextureWrap::clamp).x, kD);
    EXPECT_EQ(t.sample_nearest({0.75, 0.75}, 0, TextureWrap::clamp), Vec3f(8, 16, -8));
    // u = 0.5: floor(1.0) = 1 -> the right texel (GL floors, the boundary belongs to the right).
    EXPECT_EQ(t.sample_nearest({0.5, 0.25}, 0, TextureWrap::repeat).x, kB);
    // u = 1: floor(2) = 2 -> repeat 2 mod 2 = 0 (A), clamp -> 1 (B).
    EXPECT_EQ(t.sample_nearest({1.0, 0.25}, 0, TextureWrap::repeat).x, kA);
    EXPECT_EQ(t.sample_nearest({1.0, 0.25}, 0, TextureWrap::clamp).x, kB);
    // u = -0.25: floor(-0.5) = -1 -> repeat 1 (B), clamp 0 (A).
    EXPECT_EQ(t.sample_nearest({-0.25, 0.25}, 0, TextureWrap::repeat).x, kB);
    EXPECT_EQ(t.sample_nearest({-0.25, 0.25}, 0, TextureWrap::clamp).x, kA);
    // Far from the origin: u = 1000.75 -> floor(2001.5) = 2001, odd -> B; v = -999.25 ->
    // floor(-1998.5) = -1999 -> mod 2 = 1 -> top row: D.
    EXPECT_EQ(t.sample_nearest({1000.75, -999.25}, 0, TextureWrap::repeat).x, kD);
    EXPECT_EQ(t.sample_nearest({1e300, 0.25}, 0, TextureWrap::clamp).x, kB); // no int overflow
}

TEST(TextureSample, BilinearOnTwoByTwo) {
    const Texture t = two_by_two();
    for (TextureWrap w : {TextureWrap::repeat, TextureWrap::clamp}) {
        // At texel centres u - 1/2 is an integer: alpha = beta = 0, the texel itself.
        EXPECT_EQ(t.sample_bilinear({0.25, 0.25}, 0, w).x, kA);
        EXPECT_EQ(t.sample_bilinear({0.75, 0.75}, 0, w).x, kD);
        // Centre of the texture: alpha = beta = 1/2 over all four texels.
        EXPECT_EQ(t.sample_bilinear({0.5, 0.5}, 0, w).x, (kA + kB + kC + kD) / 4);
        // (0.375, 0.25): x = 0.25 -> alpha = 0.25 between A and B, beta = 0.
        EXPECT_EQ(t.sample_bilinear({0.375, 0.25}, 0, w).x, 0.75 * kA + 0.25 * kB);
    }
    // Corner (0, 0): x = y = -1/2 -> floor -1, alpha = beta = 1/2. Repeat wraps -1 -> 1 and mixes
    // all four; clamp pins both taps to texel 0.
    EXPECT_EQ(t.sample_bilinear({0, 0}, 0, TextureWrap::repeat).x, (kA + kB + kC + kD) / 4);
    EXPECT_EQ(t.sample_bilinear({0, 0}, 0, TextureWrap::clamp).x, kA);
    // (0.125, 0.25): x = -0.25 -> i0 = -1, alpha = 0.75: repeat 0.25 B + 0.75 A; clamp A.
    EXPECT_EQ(t.sample_bilinear({0.125, 0.25}, 0, TextureWrap::repeat).x, 0.25 * kB + 0.75 * kA);
    EXPECT_EQ(t.sample_bilinear({0.125, 0.25}, 0, TextureWrap::clamp).x, kA);
    // Top-right corner (1, 1), clamp: D; repeat: x = 1.5 -> taps 1 and 2 mod 2 = 0: all four.
    EXPECT_EQ(t.sample_bilinear({1, 1}, 0, TextureWrap::clamp).x, kD);
    EXPECT_EQ(t.sample_bilinear({1, 1}, 0, TextureWrap::repeat).x, (kA + kB + kC + kD) / 4);
}

TEST(TextureSample, BilinearReproducesAPlaneInside) {
    // f(i, j) = i + 4 j is affine, so bilinear interpolation reproduces it exactly between the
    // outer texel centres: value(u, v) = (4u - 1/2) + 4 (4v - 1/2) for u, v in [1/8, 7/8].
    const Texture t = make_texture(4, 4, [](int i, int j) { return i + 4.0 * j; });
    for (double u : {0.125, 0.2, 0.5, 0.61, 0.875})
        for (double v : {0.125, 0.33, 0.7, 0.875}) {
            const double expect = (4 * u - 0.5) + 4 * (4 * v - 0.5);
            // Tolerance: u * 4 - 0.5 and the weights are rounded in double (a few 1e-16 on
            // values below 16) plus the final float rounding.
            const Vec3f s = t.sample_bilinear({u, v}, 0, TextureWrap::clamp);
            EXPECT_NEAR(s.x, expect, float_rounding(expect) + 1e-14);
            EXPECT_NEAR(s.y, 2 * expect, float_rounding(2 * expect) + 1e-14);
        }
    // Outside [1/8, 7/8] clamp flattens: u = 0 gives the column-0 value, not -1/2.
    EXPECT_EQ(t.sample_bilinear({0.0, 0.125}, 0, TextureWrap::clamp).x, 0.0f);
}

TEST(TextureSample, FarFromOriginKeepsSubTexelPrecision) {
    // RZ-8: a 1024-texel ramp f(i) = i sampled 5.3 texels into the tile at base 8192:
    // u = 8192 + 5.3/1024 -> texel x = u * 1024 - 1/2 = 8192 * 1024 + 4.8 -> taps 4 and 5 of the
    // tile, alpha = 0.8 -> 4.8. uv is double: ulp(8192) = 2^-39, times 1024 = 2^-29 texels.
    const Texture t = make_texture(1024, 1, [](int i, int) { return double(i); });
    const double tol = float_rounding(4.8) + std::ldexp(1.0, -28); // two double roundings of x
    for (double base : {0.0, 64.0, 1024.0, 8192.0}) {
        const double u = base + 5.3 / 1024;
        EXPECT_NEAR(t.sample_bilinear({u, 0.5}, 0, TextureWrap::repeat).x, 4.8, tol) << base;
    }
    // Float32 u, as a GPU would hold it, collapses to texel x = 4.5 at base 8192 (RZ-8 table):
    // the tolerance above would catch that loss.
    const float uf = float(8192.0 + 5.3 / 1024);
    const float lost = t.sample_bilinear({double(uf), 0.5}, 0, TextureWrap::repeat).x;
    EXPECT_NEAR(lost, 4.5, float_rounding(4.5));
    EXPECT_GT(std::abs(lost - 4.8), tol);
}

TEST(TextureSample, NonFiniteUvGivesNan) {
    const Texture t = two_by_two();
    EXPECT_TRUE(std::isnan(t.sample_nearest({NAN, 0.5}, 0, TextureWrap::repeat).x));
    EXPECT_TRUE(std::isnan(t.sample_bilinear({0.5, INFINITY}, 0, TextureWrap::clamp).x));
}

TEST(TextureLod, MatchesHandDerivedValues) {
    // GL eq. 8.7-8.9: rho = max(|(du/dx w, dv/dx h)|, |(du/dy w, dv/dy h)|), lambda = log2 rho.
    const Texture sq = make_texture(256, 256, [](int, int) { return 1.0; });
    constexpr double tol = 1e-15; // log2 of exactly scaled inputs: a few ulps near 1
    EXPECT_NEAR(sq.lod({4.0 / 256, 0}, {0, 0}), 2.0, tol);
    EXPECT_NEAR(sq.lod({3.0 / 256, 4.0 / 256}, {0, 1.0 / 256}), std::log2(5.0), tol); // 3-4-5
    EXPECT_NEAR(sq.lod({1.0 / 256, 0}, {0, 8.0 / 256}), 3.0, tol);                    // y wins
    // The exact length, not GL's max-of-abs approximation (8.8): |(1, 1)| = sqrt 2 -> 0.5.
    EXPECT_NEAR(sq.lod({1.0 / 256, 1.0 / 256}, {0, 0}), 0.5, tol);
    // Non-square: v derivatives scale by the height.
    const Texture wide = make_texture(256, 64, [](int, int) { return 1.0; });
    EXPECT_NEAR(wide.lod({0, 2.0 / 64}, {0, 0}), 1.0, tol);
    EXPECT_NEAR(wide.lod({2.0 / 256, 0}, {0, 0}), 1.0, tol);
}

TEST(TextureLod, ExtremesClampAndMagnify) {
    // RZ-9 on a 256x256 texture (levels 0..8). The lod itself is unclamped.
    const Texture ramp = make_texture(256, 256, [](int i, int) { return double(i); });
    EXPECT_EQ(ramp.lod({0, 0}, {0, 0}), -INFINITY);
    EXPECT_NEAR(ramp.lod({0.25 / 256, 0}, {0, 0}), -2.0, 1e-15);
    EXPECT_NEAR(ramp.lod({1e6 / 256, 0}, {0, 0}), std::log2(1e6), 1e-14);
    EXPECT_EQ(ramp.lod({INFINITY, 0}, {0, 0}), INFINITY);
    EXPECT_TRUE(std::isnan(ramp.lod({NAN, 0}, {0, 0})));

    // Ramp f(i) = i: level l texel i holds the mean of its 2^l fine texels, i 2^l + (2^l - 1)/2.
    // At u = 0.25, level 7 (2 texels: 63.5, 191.5) samples texel 0 exactly = 63.5, the 1x1 top
    // level 8 is the global mean 127.5; levels 0..6 all give 63.5 (affine, interior).
    const Vec2 uv{0.25, 0.5};
    auto at_rho = [&](double rho) {
        return ramp.sample(uv, {rho / 256, 0}, {0, 0}, TextureFilter::trilinear, TextureWrap::clamp)
            .x;
    };
    EXPECT_EQ(at_rho(1e6), 127.5f);                 // lambda 19.93 -> clamped to 8
    EXPECT_EQ(at_rho(INFINITY), 127.5f);            // lambda inf -> 8
    EXPECT_EQ(at_rho(256), 127.5f);                 // lambda exactly 8 = levels - 1
    EXPECT_EQ(at_rho(128 * std::sqrt(2.0)), 95.5f); // lambda 7.5: (63.5 + 127.5) / 2
    EXPECT_EQ(at_rho(0), 63.5f);
    EXPECT_TRUE(std::isnan(
        ramp.sample(uv, {NAN, 0}, {0, 0}, TextureFilter::trilinear, TextureWrap::clamp).x));

    // 1-texel checker: level 0 alternates 0/1, every coarser level is 0.5. At the centre of
    // texel (0, 0) (value 1): lambda <= 0 is magnification (level 0 bilinear = 1), lambda 0.5
    // blends 1 and 0.5 -> 0.75, lambda 2 -> 0.5.
    const Texture checker =
        make_texture(256, 256, [](int i, int j) { return (i + j) % 2 ? 0.0 : 1.0; });
    const Vec2 centre{0.5 / 256, 0.5 / 256};
    auto chk = [&](double rho, TextureFilter f) {
        return checker.sample(centre, {rho / 256, 0}, {0, 0}, f, TextureWrap::repeat).x;
    };
    EXPECT_EQ(chk(0, TextureFilter::trilinear), 1.0f);
    EXPECT_EQ(chk(0.25, TextureFilter::trilinear), 1.0f); // lambda -2 -> magnification
    EXPECT_EQ(chk(1, TextureFilter::trilinear), 1.0f);    // lambda 0 -> magnification (c = 0)
    EXPECT_EQ(chk(std::sqrt(2.0), TextureFilter::trilinear), 0.75f);
    EXPECT_EQ(chk(4, TextureFilter::trilinear), 0.5f);
    // nearest and bilinear never use the mip chain, whatever the footprint.
    EXPECT_EQ(chk(64, TextureFilter::nearest), 1.0f);
    EXPECT_EQ(chk(64, TextureFilter::bilinear), 1.0f);
}

TEST(TextureLoad, PngIsSrgbDecodedAndFlippedBottomUp) {
    // File row 0 is the TOP of the image (codes 0, 64), row 1 the bottom (128, 255). Written
    // sRGB-encoded from linear srgb_to_linear(code / 255), so the 8-bit codes are exact.
    Image file(2, 2, 3);
    const int codes[2][2] = {{0, 64}, {128, 255}}; // [file row][column]
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x)
            file.set_rgb(x, y, Vec3f(float(srgb_to_linear(codes[y][x] / 255.0))));
    const fs::path p = temp("srgb.png");
    ASSERT_TRUE(write_image(p.string(), file));
    auto t = Texture::load(p);
    fs::remove(p);
    ASSERT_TRUE(t) << t.error().format();
    ASSERT_EQ(t->width(), 2);
    ASSERT_EQ(t->levels(), 2);
    // Tolerance: the decoder's float code/255 (relative 6e-8) through the sRGB slope (< 2.4)
    // and a float result; adjacent codes differ by > 1e-4 in linear, so a wrong code fails.
    constexpr double tol = 1e-6;
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 2; ++x) {
            const double expect = srgb_to_linear(codes[y][x] / 255.0);
            EXPECT_NEAR(t->level(0).at(x, 1 - y, 0), expect, tol) << x << "," << y;
            EXPECT_NEAR(t->level(0).at(x, 1 - y, 2), expect, tol);
        }
    // uv (0.25, 0.25) is the bottom-left texel: file row 1, column 0 (code 128).
    EXPECT_NEAR(t->sample_nearest({0.25, 0.25}, 0, TextureWrap::clamp).x,
                srgb_to_linear(128 / 255.0), tol);
    // The code-64 neighbour of code 65 is caught by the tolerance.
    EXPECT_GT(srgb_to_linear(65 / 255.0) - srgb_to_linear(64 / 255.0), 100 * tol);
}

TEST(TextureLoad, ExrIsLinearAndBadFilesAreDiagnosed) {
    Image file(1, 1, 3, 0.3f);
    const fs::path p = temp("lin.exr");
    ASSERT_TRUE(write_image(p.string(), file));
    auto t = Texture::load(p);
    ASSERT_TRUE(t);
    EXPECT_EQ(t->level(0).at(0, 0, 1), 0.3f); // no decode on float files
    file.at(0, 0, 1) = NAN;
    ASSERT_TRUE(write_image(p.string(), file));
    auto bad = Texture::load(p);
    fs::remove(p);
    ASSERT_FALSE(bad);
    EXPECT_EQ(bad.error().kind, ErrorKind::bad_input);
    auto missing = Texture::load(temp("missing.png"));
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().kind, ErrorKind::io);
}

// ---- limits, checked from the header before decoding -----------------------------------------

namespace {
const fs::path k_corpus_textures = fs::path(CL_SOURCE_DIR) / "tests/malformed/textures";
}

// 16 bytes per texel (RGB float, mip chain 1/3 more): 4096 x 4096 is the largest square that
// fits the default budget, and decoded_bytes is exact (GL level sizes, floor halving).
TEST(TextureLimits, DecodedBytesAndTheDefaultBudget) {
    EXPECT_EQ(Texture::decoded_bytes(1, 1), 12);
    EXPECT_EQ(Texture::decoded_bytes(4, 2), (8 + 2 + 1) * 12);  // 4x2, 2x1, 1x1
    EXPECT_EQ(Texture::decoded_bytes(5, 3), (15 + 2 + 1) * 12); // 5x3, 2x1, 1x1
    EXPECT_LE(Texture::decoded_bytes(4096, 4096), k_max_texture_bytes);
    EXPECT_GT(Texture::decoded_bytes(4096, 4097), k_max_texture_bytes);
    EXPECT_EQ(Texture::decoded_bytes(65535, 65535) / (int64_t(1) << 30), 63); // not an overflow
}

TEST(TextureLimits, OversizedHeadersAreRefusedWithTheirSize) {
    auto side = Texture::load(k_corpus_textures / "header_65535x65535.png", "huge.png");
    ASSERT_FALSE(side);
    EXPECT_EQ(side.error().kind, ErrorKind::bad_input);
    EXPECT_NE(side.error().message.find("texture 'huge.png' is 65535 x 65535 texels: over 16384 on "
                                        "a side"),
              std::string::npos)
        << side.error().message;
    auto bytes = Texture::load(k_corpus_textures / "header_8192x8192.png");
    ASSERT_FALSE(bytes);
    EXPECT_NE(bytes.error().message.find("texture 'header_8192x8192.png' is 8192 x 8192 texels: "
                                         "1024 MiB decoded"),
              std::string::npos)
        << bytes.error().message;
    // The budget is the caller's: a 4 x 4 texture (16 + 4 + 1 texels) needs 252 bytes.
    Image small(4, 4, 3, 0.5f);
    const fs::path p = temp("small.exr");
    ASSERT_TRUE(write_image(p.string(), small));
    EXPECT_TRUE(Texture::load(p, {}, 252));
    auto tight = Texture::load(p, {}, 251);
    fs::remove(p);
    ASSERT_FALSE(tight);
    EXPECT_NE(tight.error().message.find("over the 251 bytes it may use"), std::string::npos)
        << tight.error().message;
}

TEST(TextureLimits, CorruptFilesAreBadInputNamingTheTexture) {
    for (const char* f : {"truncated.png", "not_an_image.png", "nan.exr"}) {
        auto t = Texture::load(k_corpus_textures / f);
        ASSERT_FALSE(t) << f;
        EXPECT_EQ(t.error().kind, ErrorKind::bad_input) << f;
        EXPECT_EQ(t.error().message.rfind(std::string("texture '") + f + "'", 0), 0u)
            << t.error().message;
    }
}
