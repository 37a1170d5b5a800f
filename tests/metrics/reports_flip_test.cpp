// Tests of FLIP and HDR-FLIP (reports/metrics/flip.h) against values that follow from the method.

#include "reports/metrics/flip.h"

#include "core/image/color.h"
#include "metrics_test_images.h"

#include <gtest/gtest.h>

#include <cmath>

namespace cl {
namespace {

using test::gradient_image;
using test::noise_image;
using test::scaled_shifted;

double mean(const Image& map) {
    double s = 0.0;
    for (float v : map.data())
        s += v;
    return s / double(map.data().size());
}

TEST(Flip, IdenticalImagesGiveZero) {
    // Identical inputs give identical filtered colours (HyAB = 0) and features (dE_f = 0), and
    // 0^(1 - 0) = 0 exactly.
    for (const Image& img : {gradient_image(), noise_image(13, 9, 1),
                             noise_image(8, 8, 2, 0.0f, 50.0f), Image(1, 1, 3, 0.3f)}) {
        const Image ldr = flip_ldr(img, img), hdr = flip_hdr(img, img);
        for (float v : ldr.data())
            EXPECT_EQ(v, 0.0f);
        for (float v : hdr.data())
            EXPECT_EQ(v, 0.0f);
    }
}

TEST(Flip, ValuesLieInTheUnitInterval) {
    // Noise, saturated primaries against their complements, black against white: FLIP's
    // redistribution maps [0, cmax] onto [0, 1] and cmax is the largest distance in the gamut.
    Image prim(6, 1, 3), comp(6, 1, 3);
    const Vec3f cols[6] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {0, 1, 1}, {1, 0, 1}};
    for (int x = 0; x < 6; ++x) {
        prim.set_rgb(x, 0, cols[x]);
        comp.set_rgb(x, 0, Vec3f(1.0f) - cols[x]);
    }
    const std::pair<Image, Image> pairs[] = {
        {noise_image(32, 32, 3), noise_image(32, 32, 4)},
        {noise_image(16, 16, 5, 0.0f, 1000.0f), noise_image(16, 16, 6, 0.0f, 0.001f)},
        {prim, comp},
        {Image(4, 4, 3, 0.0f), Image(4, 4, 3, 1.0f)},
    };
    for (const auto& [a, b] : pairs)
        for (const Image& m : {flip_ldr(a, b), flip_hdr(a, b), flip_hdr(b, a)})
            for (float v : m.data()) {
                EXPECT_GE(v, 0.0f);
                EXPECT_LE(v, 1.0f);
            }
}

TEST(Flip, BlackAgainstWhite) {
    // Uniform images have no features (dE_f = 0), so FLIP = dE_c. White is L* = 100, black
    // L* = 0, both with a = b = 0, so HyAB = 100 and e = 100^0.7 = 25.12. cmax = HyAB(green,
    // blue)^0.7 with Hunt-adjusted green (87.73, -75.6, 73.2) and blue (32.30, 25.6, -34.9):
    // 55.43 + sqrt(101.2^2 + 108.1^2) = 203.5, ^0.7 = 41.3; pc cmax = 16.5 < e, so
    // FLIP = 0.95 + (25.12 - 16.5) / (41.3 - 16.5) * 0.05 = 0.967.
    const Image black(8, 8, 3, 0.0f), white(8, 8, 3, 1.0f);
    const Image m = flip_ldr(black, white);
    for (float v : m.data())
        EXPECT_NEAR(v, 0.967, 0.001); // three digits of the hand value
}

TEST(Flip, LdrIsSymmetric) {
    const Image a = noise_image(20, 20, 7), b = noise_image(20, 20, 8);
    const Image ab = flip_ldr(a, b), ba = flip_ldr(b, a);
    EXPECT_EQ(ab.data(), ba.data()); // |dL|, ||(da, db)||, |feature_r - feature_t|: symmetric
}

TEST(Flip, BiggerPerturbationGivesBiggerFlip) {
    const Image ref = gradient_image();
    double last_ldr = 0.0, last_hdr = 0.0;
    for (float scale : {1.02f, 1.05f, 1.1f, 1.3f, 1.6f}) {
        const Image tst = scaled_shifted(ref, scale, 0);
        const double l = mean(flip_ldr(tst, ref)), h = mean(flip_hdr(tst, ref));
        EXPECT_GT(l, last_ldr) << scale;
        EXPECT_GT(h, last_hdr) << scale;
        last_ldr = l;
        last_hdr = h;
    }
    // A spot of growing size and contrast.
    double last = 0.0;
    for (float amp : {0.05f, 0.1f, 0.2f, 0.4f}) {
        Image tst = ref;
        for (int y = 28; y < 36; ++y)
            for (int x = 28; x < 36; ++x)
                tst.set_rgb(x, y, ref.rgb(x, y) + Vec3f(amp));
        const double l = mean(flip_ldr(tst, ref));
        EXPECT_GT(l, last) << amp;
        last = l;
    }
}

TEST(Flip, HdrSeesHighlightsThatLdrClips) {
    // Both images are above 1 everywhere: LDR-FLIP clamps both to white and sees nothing;
    // HDR-FLIP's exposures bring them into range and see the factor of 2.
    const Image ref(16, 16, 3, 4.0f), tst(16, 16, 3, 8.0f);
    EXPECT_EQ(mean(flip_ldr(tst, ref)), 0.0);
    EXPECT_GT(mean(flip_hdr(tst, ref)), 0.1);
}

TEST(Flip, ExposureRangeFromTheReference) {
    // x_t: aces_fitted(x_t) = 0.85 (solved in flip.cpp; checked here through the curve itself).
    const FlipExposureRange r = flip_hdr_exposure_range({0.25, 1.0, 4.0, 0.5, 2.0});
    // Y_max = 4; median = 3rd smallest of 5 = 1. start = log2(x_t / 4), stop = log2(x_t / 1),
    // so stop - start = 2 exactly (up to rounding) and count = max(2, ceil(2)) = 2.
    const double x_t = std::exp2(r.stop);
    EXPECT_NEAR(aces_fitted(x_t), 0.85, 1e-12);
    EXPECT_NEAR(r.stop - r.start, 2.0, 1e-12);
    EXPECT_EQ(r.count, 2);
    // 100 stops of range would be 100 exposures; ceil(10.x) = 11 here.
    const FlipExposureRange wide = flip_hdr_exposure_range({1.0, 1.0, 1.0, 1500.0});
    EXPECT_NEAR(wide.stop - wide.start, std::log2(1500.0), 1e-12); // median (index 2) = 1
    EXPECT_EQ(wide.count, 11);
}

TEST(Flip, ExposureRangeWithABlackBackground) {
    // Over half black: the median of the positive luminances (0.5, 1, 2 -> index 1: 1) stands in.
    const FlipExposureRange r = flip_hdr_exposure_range({0, 0, 0, 0, 0.5, 1.0, 2.0, -1.0});
    EXPECT_NEAR(r.stop - r.start, 1.0, 1e-12); // log2(2 / 1)
    EXPECT_TRUE(std::isfinite(r.stop));
    const FlipExposureRange black = flip_hdr_exposure_range({0, 0, 0});
    EXPECT_EQ(black.start, 0.0);
    EXPECT_EQ(black.stop, 0.0);
    EXPECT_EQ(black.count, 2);
    // HDR-FLIP on a black reference still runs and reports the test's light.
    EXPECT_GT(mean(flip_hdr(Image(8, 8, 3, 0.5f), Image(8, 8, 3, 0.0f))), 0.5);
}

TEST(Flip, AcesFittedCurve) {
    EXPECT_EQ(aces_fitted(0.0), 0.0);
    EXPECT_EQ(aces_fitted(-1.0), 0.0);
    // u = 0.6: (0.6 (2.51 * 0.6 + 0.03)) / (0.6 (2.43 * 0.6 + 0.59) + 0.14) = 0.9216 / 1.3688.
    EXPECT_NEAR(aces_fitted(1.0), 0.9216 / 1.3688, 1e-15);
    double last = 0.0;
    for (double x = 1e-4; x < 1e4; x *= 1.5) {
        EXPECT_GT(aces_fitted(x), last) << x; // strictly rising until it saturates
        last = aces_fitted(x);
        if (last == 1.0) break;
    }
    EXPECT_EQ(aces_fitted(1e300), 1.0); // no overflow into inf / inf
    EXPECT_EQ(aces_fitted(std::numeric_limits<double>::infinity()), 1.0);
    EXPECT_TRUE(std::isnan(aces_fitted(std::numeric_limits<double>::quiet_NaN())));
}

TEST(Flip, TinyImagesWork) {
    // Kernels are far wider than the image; borders replicate, so a 1x1 image is a uniform one.
    const Image a(1, 1, 3, 0.2f), b(1, 1, 3, 0.6f);
    const Image m = flip_ldr(a, b);
    ASSERT_EQ(m.width(), 1);
    EXPECT_GT(m.at(0, 0, 0), 0.0f);
    EXPECT_LE(m.at(0, 0, 0), 1.0f);
}

TEST(Flip, PixelsPerDegreeMatter) {
    // A one-pixel checkerboard against flat grey: at 67 ppd the CSF blurs the checks almost to
    // grey; seen from closer (fewer pixels per degree) they are visible.
    Image checks(32, 32, 3), grey(32, 32, 3, 0.5f);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x)
            checks.set_rgb(x, y, Vec3f((x + y) % 2 ? 1.0f : 0.0f));
    // Linear 0/1 checks average to linear 0.5: the same colour as the grey once blurred.
    EXPECT_LT(mean(flip_ldr(checks, grey, flip_default_ppd)), mean(flip_ldr(checks, grey, 10.0)));
}

// Means computed by NVIDIA's reference implementation (NVlabs/flip, FLIP.h, C++ in float, default
// 67.02 ppd and ACES) on the same inputs, in a one-off cross-check. Ours agreed to <= 4e-7 in
// the mean and <= 3e-5 per pixel (float against double). 2e-6 = the 6 decimals printed plus
// that float noise; a real change to the method moves these by far more.
constexpr double reference_tol = 2e-6;

TEST(Flip, MatchesTheReferenceImplementation) {
    const Image g = gradient_image();
    const Image g2 = scaled_shifted(g, 1.02f, 1); // the documented pair (metrics test)
    EXPECT_NEAR(mean(flip_ldr(g2, g)), 0.069666, reference_tol);
    EXPECT_NEAR(mean(flip_hdr(g2, g)), 0.058664, reference_tol);
    const Image a = noise_image(48, 40, 1), b = noise_image(48, 40, 2);
    EXPECT_NEAR(mean(flip_ldr(a, b)), 0.389895, reference_tol);
    EXPECT_NEAR(mean(flip_hdr(a, b)), 0.347971, reference_tol);
    const Image c = noise_image(48, 40, 3, 0.0f, 30.0f), d = noise_image(48, 40, 4, 0.0f, 20.0f);
    EXPECT_NEAR(mean(flip_ldr(c, d)), 0.170965, reference_tol);
    EXPECT_NEAR(mean(flip_hdr(c, d)), 0.384622, reference_tol);
    // The reference's exposure range for that pair: -3.1785 .. -2.2642, 2 exposures.
    std::vector<double> lum;
    for (int y = 0; y < d.height(); ++y)
        for (int x = 0; x < d.width(); ++x)
            lum.push_back(luminance(Vec3(d.rgb(x, y))));
    const FlipExposureRange r = flip_hdr_exposure_range(lum);
    EXPECT_NEAR(r.start, -3.1785, 1e-4); // 4 decimals printed
    EXPECT_NEAR(r.stop, -2.2642, 1e-4);
    EXPECT_EQ(r.count, 2);
}

} // namespace
} // namespace cl
