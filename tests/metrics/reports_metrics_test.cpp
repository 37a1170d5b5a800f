// Tests of compare_images() and its helpers (reports/metrics/metrics.h). Expected values are worked out
// by hand in the comments; inputs are chosen exactly representable in float so the arithmetic
// in the comments is the arithmetic the code does.

#include "reports/metrics/metrics.h"

#include "core/base/parallel.h"
#include "core/image/color.h"
#include "metrics_test_images.h"
#include "reports/metrics/flip.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

namespace cl {
namespace {

using test::gradient_image;
using test::grey_image;
using test::noise_image;
using test::scaled_shifted;

Comparison compare_ok(const Image& t, const Image& r, const CompareOptions& o = {}) {
    auto c = compare_images(t, r, o);
    EXPECT_TRUE(c.has_value()) << (c ? "" : c.error().format());
    return c ? std::move(c).value() : Comparison{};
}

// Values computed in double from exactly representable inputs and a 0.01 floor: they agree with
// the hand arithmetic to a few ulps; 1e-12 leaves room for a different summation order.
constexpr double exact_tol = 1e-12;
// Map pixels are stored as float: 2^-24 relative rounding, i.e. below 1e-7 for values <= 1.
constexpr double map_tol = 1e-7;

TEST(Metrics, HandComputed2x2) {
    // Grey pixels (R = G = B), row-major: (0,0), (1,0), (0,1), (1,1).
    const Image ref = grey_image(2, 2, {0.5f, 0.25f, 1.0f, 0.0f});
    const Image tst = grey_image(2, 2, {0.5f, 0.5f, 0.875f, 0.015625f});
    const Comparison c = compare_ok(tst, ref);
    // d = a - b:            0, 0.25, -0.125, 0.015625
    // |d| / max(|b|, 0.01): 0, 1,    0.125,  1.5625   (the last is floored: b = 0)
    // d^2:                  0, 0.0625, 0.015625, 0.000244140625     sum 0.078369140625
    // d^2 / (b^2 + 1e-4):   0, 0.0625/0.0626, 0.015625/1.0001, 2.44140625
    // Every channel is the same, so means over the 12 values equal means over the 4 pixels.
    EXPECT_EQ(c.compared_pixels, 4);
    EXPECT_DOUBLE_EQ(c.metrics.at("max_abs"), 0.25);
    EXPECT_DOUBLE_EQ(c.metrics.at("mean_abs"), 0.390625 / 4.0);
    EXPECT_NEAR(c.metrics.at("rmse"), std::sqrt(0.078369140625 / 4.0), exact_tol); // 0.13997
    EXPECT_NEAR(c.metrics.at("max_rel"), 1.5625, exact_tol);
    EXPECT_NEAR(c.metrics.at("mean_rel"), 2.6875 / 4.0, exact_tol);
    EXPECT_NEAR(c.metrics.at("rel_mse"), (0.0625 / 0.0626 + 0.015625 / 1.0001 + 2.44140625) / 4.0,
                exact_tol);
    // PSNR, peak 1: 10 log10(1 / 0.01959228515625) = 17.0791 dB.
    EXPECT_NEAR(c.metrics.at("psnr"), 17.0791, 1e-4); // 4 decimals of the hand value
    EXPECT_NEAR(c.metrics.at("psnr"), -10.0 * std::log10(0.078369140625 / 4.0), exact_tol);
    // Relative error > 0.01 on pixels 1, 2, 3: 3 of 4.
    EXPECT_DOUBLE_EQ(c.metrics.at("fraction_over"), 0.75);
    // Gain: sum a b / sum a^2
    //     = (0.25 + 0.125 + 0.875 + 0) / (0.25 + 0.25 + 0.765625 + 0.000244140625)
    EXPECT_NEAR(c.gain, 1.25 / 1.265869140625, exact_tol);
    EXPECT_EQ(c.metrics.at("nonfinite_pixels"), 0.0);

    // Maps: per-pixel channel means, pixel (1, 0) is the second value.
    EXPECT_NEAR(c.maps.at("abs").at(1, 0, 0), 0.25, map_tol);
    EXPECT_NEAR(c.maps.at("rel").at(1, 1, 0), 1.5625, map_tol);
    EXPECT_NEAR(c.maps.at("sq").at(0, 1, 0), 0.015625, map_tol);
    EXPECT_EQ(c.maps.at("over").at(0, 0, 0), 0.0f);
    EXPECT_EQ(c.maps.at("over").at(1, 0, 0), 1.0f);
    for (const char* name : {"abs", "rel", "sq", "over", "ssim", "flip_ldr", "flip_hdr"}) {
        ASSERT_TRUE(c.maps.count(name)) << name;
        EXPECT_EQ(c.maps.at(name).channels(), 1) << name;
        EXPECT_EQ(c.maps.at(name).width(), 2) << name;
    }
}

TEST(Metrics, IdenticalImagesHaveNoError) {
    for (const Image& img : {gradient_image(), noise_image(16, 16, 1, 0.0f, 20.0f)}) {
        const Comparison c = compare_ok(img, img);
        for (const char* m : {"max_abs", "mean_abs", "rmse", "max_rel", "mean_rel", "rel_mse",
                              "fraction_over", "flip_ldr", "flip_hdr"})
            EXPECT_EQ(c.metrics.at(m), 0.0) << m;
        EXPECT_EQ(c.metrics.at("psnr"), std::numeric_limits<double>::infinity());
        EXPECT_EQ(c.metrics.at("ssim"), 1.0);
        EXPECT_EQ(c.gain, 1.0);
        EXPECT_EQ(c.after_gain.at("rmse"), 0.0);
    }
}

TEST(Metrics, SymmetricMetricsAreSymmetric) {
    const Image a = noise_image(24, 20, 2), b = noise_image(24, 20, 3);
    const Comparison ab = compare_ok(a, b), ba = compare_ok(b, a);
    // |a - b| = |b - a| term by term, and SSIM's and LDR-FLIP's formulas are symmetric, so the
    // same operations run in the same order: equal to the last bit.
    for (const char* m : {"rmse", "max_abs", "mean_abs", "ssim", "flip_ldr"})
        EXPECT_EQ(ab.metrics.at(m), ba.metrics.at(m)) << m;
}

TEST(Metrics, RelativeMetricsUseTheReferenceAsDenominator) {
    // Test 2 against reference 1: |2 - 1| / 1 = 1. Swapped: |1 - 2| / 2 = 0.5. Documented
    // asymmetry (metrics.h): relative error is relative to the reference.
    const Image one = grey_image(1, 1, {1.0f}), two = grey_image(1, 1, {2.0f});
    EXPECT_DOUBLE_EQ(compare_ok(two, one).metrics.at("max_rel"), 1.0);
    EXPECT_DOUBLE_EQ(compare_ok(one, two).metrics.at("max_rel"), 0.5);
    // rel_mse: 1 / (1 + 1e-4) against 1 / (4 + 1e-4).
    EXPECT_NEAR(compare_ok(two, one).metrics.at("rel_mse"), 1.0 / 1.0001, exact_tol);
    EXPECT_NEAR(compare_ok(one, two).metrics.at("rel_mse"), 1.0 / 4.0001, exact_tol);
}

TEST(Metrics, SsimOfConstantImagesIsTheLuminanceTerm) {
    // Constant images: every variance and covariance is 0, so SSIM = (2 x y + C1)/(x^2 + y^2 + C1)
    // with x, y the display values srgb(aces(Y)) of metrics.h and C1 = (0.01 * 1)^2.
    const Image a(8, 8, 3, 0.5f), b(8, 8, 3, 0.25f);
    const double x = linear_to_srgb(aces_fitted(luminance(Vec3(0.5))));
    const double y = linear_to_srgb(aces_fitted(luminance(Vec3(0.25))));
    const double c1 = 1e-4;
    const double expected = (2 * x * y + c1) / (x * x + y * y + c1);
    // The variances are E[x^2] - E[x]^2 in double, a few 1e-17 from 0, against C2 = 9e-4.
    EXPECT_NEAR(compare_ok(a, b).metrics.at("ssim"), expected, 1e-9);
    EXPECT_LT(expected, 1.0);
}

TEST(Metrics, SsimAndFlipStayInRange) {
    for (unsigned seed = 10; seed < 14; ++seed) {
        const Image a = noise_image(20, 17, seed, 0.0f, 4.0f), b = noise_image(20, 17, seed + 100);
        const Comparison c = compare_ok(a, b);
        for (int y = 0; y < 17; ++y)
            for (int x = 0; x < 20; ++x) {
                const float s = c.maps.at("ssim").at(x, y, 0);
                EXPECT_LE(s, 1.0f);
                EXPECT_GE(s, -1.0f);
                for (const char* m : {"flip_ldr", "flip_hdr"}) {
                    EXPECT_GE(c.maps.at(m).at(x, y, 0), 0.0f) << m;
                    EXPECT_LE(c.maps.at(m).at(x, y, 0), 1.0f) << m;
                }
            }
        EXPECT_LT(c.metrics.at("ssim"), 1.0);
    }
}

TEST(Metrics, GainIsReportedApartFromTheRawError) {
    const Image ref = noise_image(16, 16, 4);
    const Image twice = scaled_shifted(ref, 2.0f, 0);
    const Comparison c = compare_ok(twice, ref);
    // sum (2r) r / sum (2r)^2 = 2 sum r^2 / 4 sum r^2: doubling is exact in binary, so 0.5 exactly,
    // and 0.5 * 2r = r exactly: no error after the gain.
    EXPECT_EQ(c.gain, 0.5);
    EXPECT_EQ(c.after_gain.at("rmse"), 0.0);
    EXPECT_EQ(c.after_gain.at("max_rel"), 0.0);
    EXPECT_EQ(c.after_gain.at("mean_rel"), 0.0);
    EXPECT_EQ(c.after_gain.at("psnr"), std::numeric_limits<double>::infinity());
    // The raw error is not hidden: relative error is 1 everywhere above the floor.
    EXPECT_GT(c.metrics.at("rmse"), 0.1);
    EXPECT_NEAR(c.metrics.at("max_rel"), 1.0, exact_tol);
}

TEST(Metrics, GainOfBlackTestIsUndefined) {
    const Image ref = noise_image(4, 4, 5), black(4, 4, 3, 0.0f);
    const Comparison c = compare_ok(black, ref);
    EXPECT_TRUE(std::isnan(c.gain));
    // Any scale of a black image is black: the after-gain error is the raw error.
    EXPECT_EQ(c.after_gain.at("rmse"), c.metrics.at("rmse"));
}

TEST(Metrics, MaskRestrictsTheComparison) {
    const Image ref(2, 2, 3, 0.5f);
    const Image tst = grey_image(2, 2, {0.5f, 0.5f, 0.5f, 1.0f}); // differs at (1, 1) only
    CompareOptions o;
    Image mask(2, 2, 1, 1.0f);
    mask.at(1, 1, 0) = 0.0f;
    o.mask = mask;
    const Comparison out = compare_ok(tst, ref, o);
    EXPECT_EQ(out.compared_pixels, 3);
    EXPECT_EQ(out.metrics.at("max_abs"), 0.0);
    EXPECT_EQ(out.maps.at("abs").at(1, 1, 0), 0.0f); // masked out: "no difference"
    EXPECT_EQ(out.maps.at("ssim").at(1, 1, 0), 1.0f);

    Image only(2, 2, 1, 0.0f);
    only.at(1, 1, 0) = 1.0f;
    o.mask = only;
    const Comparison in = compare_ok(tst, ref, o);
    EXPECT_EQ(in.compared_pixels, 1);
    EXPECT_EQ(in.metrics.at("max_abs"), 0.5);
    EXPECT_EQ(in.metrics.at("mean_abs"), 0.5);

    // A NaN outside the mask is outside the comparison (Image::nan_count() still sees it).
    Image nan_outside = tst;
    nan_outside.at(1, 1, 0) = std::numeric_limits<float>::quiet_NaN();
    o.mask = mask;
    EXPECT_EQ(compare_ok(nan_outside, ref, o).nan_test, 0);
}

TEST(Metrics, NonFiniteValuesAreCountedNotHidden) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    const Image ref(2, 2, 3, 0.5f);
    Image tst = grey_image(2, 2, {0.5f, 0.5f, 0.5f, 0.75f});
    tst.at(1, 0, 1) = nan; // one channel is enough to make the pixel non-finite
    tst.at(0, 1, 0) = inf;
    const Comparison c = compare_ok(tst, ref);
    EXPECT_EQ(c.nan_test, 1);
    EXPECT_EQ(c.inf_test, 1);
    EXPECT_EQ(c.nan_reference, 0);
    EXPECT_EQ(c.inf_reference, 0);
    EXPECT_EQ(c.metrics.at("nonfinite_pixels"), 2.0);
    EXPECT_EQ(c.compared_pixels, 2);
    // Means over the two finite pixels: |d| = 0 and 0.25.
    EXPECT_DOUBLE_EQ(c.metrics.at("mean_abs"), 0.125);
    EXPECT_DOUBLE_EQ(c.metrics.at("max_abs"), 0.25);
    for (const char* m : {"abs", "rel", "sq", "over", "ssim", "flip_ldr", "flip_hdr"}) {
        EXPECT_TRUE(std::isnan(c.maps.at(m).at(1, 0, 0))) << m;
        EXPECT_TRUE(std::isnan(c.maps.at(m).at(0, 1, 0))) << m;
        EXPECT_FALSE(std::isnan(c.maps.at(m).at(1, 1, 0))) << m;
    }
    for (const char* m : {"ssim", "flip_ldr", "flip_hdr"})
        EXPECT_TRUE(std::isfinite(c.metrics.at(m)));

    // On the reference side too.
    Image bad_ref = ref;
    bad_ref.at(0, 0, 2) = -inf;
    const Comparison r = compare_ok(ref, bad_ref);
    EXPECT_EQ(r.inf_reference, 1);
    EXPECT_EQ(r.metrics.at("nonfinite_pixels"), 1.0);

    // Nothing comparable: NaN metrics (a verdict fails on NaN), and the count says why.
    const Image all_nan(2, 2, 3, nan);
    const Comparison n = compare_ok(all_nan, ref);
    EXPECT_EQ(n.compared_pixels, 0);
    EXPECT_EQ(n.metrics.at("nonfinite_pixels"), 4.0);
    EXPECT_TRUE(std::isnan(n.metrics.at("rmse")));
    EXPECT_TRUE(std::isnan(n.metrics.at("flip_ldr")));
}

TEST(Metrics, BadInputIsADiagnostic) {
    const auto fails = [](const Image& t, const Image& r, const CompareOptions& o = {}) {
        auto c = compare_images(t, r, o);
        EXPECT_FALSE(c.has_value());
        return c ? std::string() : c.error().message;
    };
    const std::string shape = fails(Image(64, 64, 3), Image(32, 64, 3));
    EXPECT_NE(shape.find("64x64"), std::string::npos) << shape;
    EXPECT_NE(shape.find("32x64"), std::string::npos) << shape;
    EXPECT_EQ(compare_images(Image(4, 4, 3), Image(4, 5, 3)).error().kind, ErrorKind::bad_input);
    fails(Image(4, 4, 1), Image(4, 4, 3)); // grey against colour: a different quantity
    fails(Image(), Image());
    EXPECT_TRUE(compare_images(Image(4, 4, 4), Image(4, 4, 3)).has_value()); // alpha ignored

    CompareOptions o;
    o.mask = Image(3, 4, 1, 1.0f);
    fails(Image(4, 4, 3), Image(4, 4, 3), o);
    o.mask = Image(4, 4, 3, 1.0f);
    fails(Image(4, 4, 3), Image(4, 4, 3), o);
    o.mask = Image(4, 4, 1, 0.0f);
    EXPECT_NE(fails(Image(4, 4, 3), Image(4, 4, 3), o).find("no pixel"), std::string::npos);
    o = {};
    o.rel_floor = 0.0;
    fails(Image(4, 4, 3), Image(4, 4, 3), o);
    o = {};
    o.flip_ppd = -1.0;
    fails(Image(4, 4, 3), Image(4, 4, 3), o);
}

// The tolerance a scene might set for an exact method: max relative error 1e-3.
constexpr double max_rel_tolerance = 1e-3;

TEST(Metrics, OnePercentBrighterFailsATightTolerance) {
    const Image ref = gradient_image();
    const Comparison same = compare_ok(ref, ref);
    EXPECT_LE(same.metrics.at("max_rel"), max_rel_tolerance); // the check can pass...
    const Comparison bright = compare_ok(scaled_shifted(ref, 1.01f, 0), ref);
    EXPECT_GT(bright.metrics.at("max_rel"), max_rel_tolerance); // ...and fails on a 1% error
    // 1.01f * r in float is 1.01 r to 2^-24 relative: 1e-6 is ample.
    EXPECT_NEAR(bright.metrics.at("max_rel"), 0.01, 1e-6);
    // The gain explains it: ~1/1.01, and almost nothing is left after it.
    EXPECT_NEAR(bright.gain, 1.0 / 1.01, 1e-6);
    EXPECT_LT(bright.after_gain.at("max_rel"), 1e-6);
}

TEST(Metrics, PsnrPeakFromTheReferenceWhenNotPositive) {
    const Image ref = grey_image(2, 1, {0.25f, 0.5f}), tst = grey_image(2, 1, {0.25f, 0.25f});
    CompareOptions o;
    o.peak = 0.0;
    const Comparison c = compare_ok(tst, ref, o);
    EXPECT_EQ(c.psnr_peak, 0.5);
    // MSE = (0 + 0.0625) / 2 = 0.03125; PSNR = 10 log10(0.25 / 0.03125) = 10 log10(8).
    EXPECT_NEAR(c.metrics.at("psnr"), 10.0 * std::log10(8.0), exact_tol);
}

TEST(Metrics, NamesAreTheContract) {
    const std::vector<std::string> names = metric_names();
    const std::set<std::string> expected = {
        "max_abs", "max_rel", "mean_abs", "mean_rel", "rmse",          "rel_mse",
        "psnr",    "ssim",    "flip_ldr", "flip_hdr", "fraction_over", "nonfinite_pixels"};
    EXPECT_EQ(std::set<std::string>(names.begin(), names.end()), expected);
    EXPECT_EQ(names.size(), expected.size());
    const Comparison c = compare_ok(gradient_image(8), gradient_image(8));
    for (const std::string& n : names)
        EXPECT_TRUE(c.metrics.count(n)) << n;
    EXPECT_EQ(c.metrics.size(), names.size());
    EXPECT_TRUE(higher_is_better("psnr"));
    EXPECT_TRUE(higher_is_better("ssim"));
    for (const char* m : {"rmse", "flip_ldr", "flip_hdr", "max_rel", "nonfinite_pixels"})
        EXPECT_FALSE(higher_is_better(m)) << m;
}

TEST(Metrics, MapsCanBeSkipped) {
    CompareOptions o;
    o.maps = false;
    const Comparison c = compare_ok(gradient_image(8), noise_image(8, 8, 6), o);
    EXPECT_TRUE(c.maps.empty());
    EXPECT_GT(c.metrics.at("flip_ldr"), 0.0);
}

TEST(Metrics, HeatmapUsesMagmaAndFlagsNan) {
    Image map(5, 1, 1);
    map.at(0, 0, 0) = 0.0f;
    map.at(1, 0, 0) = 2.0f;  // = vmax
    map.at(2, 0, 0) = 10.0f; // above vmax: clamped
    map.at(3, 0, 0) = -1.0f; // below 0: clamped
    map.at(4, 0, 0) = std::numeric_limits<float>::quiet_NaN();
    const Image h = heatmap(map, 2.0);
    ASSERT_EQ(h.channels(), 3);
    // magma[0] = (0.001462, 0.000466, 0.013866) and magma[255] = (0.987053, 0.991438, 0.749504),
    // sRGB-encoded; the heatmap holds linear values.
    EXPECT_NEAR(h.at(0, 0, 2), srgb_to_linear(0.013866), map_tol);
    EXPECT_NEAR(h.at(1, 0, 0), srgb_to_linear(0.987053), map_tol);
    EXPECT_NEAR(h.at(1, 0, 2), srgb_to_linear(0.749504), map_tol);
    EXPECT_EQ(h.rgb(2, 0), h.rgb(1, 0));
    EXPECT_EQ(h.rgb(3, 0), h.rgb(0, 0));
    EXPECT_EQ(h.rgb(4, 0), Vec3f(0.0f, 1.0f, 0.0f));
    // Magma's lightness rises monotonically: luminance along a ramp never falls.
    Image ramp(256, 1, 1);
    for (int x = 0; x < 256; ++x)
        ramp.at(x, 0, 0) = float(x);
    const Image hr = heatmap(ramp, 0.0); // vmax <= 0: the map's maximum, 255
    EXPECT_NEAR(hr.at(255, 0, 0), srgb_to_linear(0.987053), map_tol);
    for (int x = 1; x < 256; ++x)
        EXPECT_GE(luminance(Vec3(hr.rgb(x, 0))), luminance(Vec3(hr.rgb(x - 1, 0)))) << x;
}

TEST(Metrics, DifferenceImageIsAbsolutePerChannel) {
    Image a(1, 1, 3), b(1, 1, 3);
    a.set_rgb(0, 0, Vec3f(0.5f, 0.25f, 1.0f));
    b.set_rgb(0, 0, Vec3f(0.25f, 0.5f, 1.0f));
    const Image d = difference_image(a, b);
    EXPECT_EQ(d.rgb(0, 0), Vec3f(0.25f, 0.25f, 0.0f));
    a.at(0, 0, 2) = std::numeric_limits<float>::quiet_NaN();
    EXPECT_TRUE(std::isnan(difference_image(a, b).at(0, 0, 2))); // kept, not repaired
    EXPECT_TRUE(difference_image(Image(2, 2, 3), Image(2, 3, 3)).empty());
}

TEST(Metrics, ResultDoesNotDependOnThreadCount) {
    // Filters split rows across threads, but every output value is one fixed-order sum and the
    // means are summed serially: one thread and all threads agree to the last bit.
    const Image a = noise_image(40, 33, 20, 0.0f, 3.0f), b = noise_image(40, 33, 21, 0.0f, 3.0f);
    const Comparison all = compare_ok(a, b);
    set_thread_count(1);
    const Comparison one = compare_ok(a, b);
    set_thread_count(0);
    EXPECT_EQ(all.metrics, one.metrics);
    for (const auto& [name, map] : all.maps)
        EXPECT_EQ(map.data(), one.maps.at(name).data()) << name;
}

// The pair documented in the issue note: the 64 x 64 gradient of metrics_test_images.h against
// the same image 2% brighter and moved right by one pixel (column 0 repeats). 2%, not 1%: with
// the 1% threshold, a 1% brighter G or B channel sits exactly on the threshold and float
// rounding would decide fraction_over. Values printed for the note; checked here against the
// hand arithmetic below.
TEST(Metrics, DocumentedGradientPair) {
    const Image ref = gradient_image();
    const Image tst = scaled_shifted(ref, 1.02f, 1);
    const Comparison c = compare_ok(tst, ref);
    for (const std::string& n : metric_names())
        std::printf("  %-16s %.6g\n", n.c_str(), c.metrics.at(n));
    std::printf("  gain %.6g; after gain: rmse %.6g, max_abs %.6g, max_rel %.6g, mean_rel %.6g\n",
                c.gain, c.after_gain.at("rmse"), c.after_gain.at("max_abs"),
                c.after_gain.at("max_rel"), c.after_gain.at("mean_rel"));
    std::printf("  flip_hdr exposures %.4f .. %.4f, %d\n", c.flip_hdr_exposures.start,
                c.flip_hdr_exposures.stop, c.flip_hdr_exposures.count);
    // G is not shifted, only 2% brighter: d_G = 0.02 g, largest on the bottom row,
    // 0.02 * 63.5/64 = 0.0198438;
    // R: d_R = 1.02 (r - 1/64) - r = -1/64 + 0.02 (r - 1/64), at most 0.0154688 in size.
    // Float rounding of 1.02f * v: 2^-24 relative, so 1e-7 absolute is ample.
    EXPECT_NEAR(c.metrics.at("max_abs"), 0.02 * 63.5 / 64.0, 1e-7);
    // Largest relative error: R at x = 1, r = 1.5/64: (1/64 - 0.02 * 0.5/64) / (1.5/64) = 0.66.
    EXPECT_NEAR(c.metrics.at("max_rel"), 0.66, 1e-5);
    // B = 0.5 is 2% off on every pixel, so every pixel is over the 1% threshold.
    EXPECT_EQ(c.metrics.at("fraction_over"), 1.0);
    EXPECT_GT(c.metrics.at("ssim"), 0.99); // a smooth gradient barely changes structure
    EXPECT_LT(c.metrics.at("ssim"), 1.0);
    EXPECT_GT(c.metrics.at("flip_ldr"), 0.0);
    EXPECT_LT(c.metrics.at("flip_ldr"), 0.1); // small, smooth, barely visible differences
    EXPECT_LT(c.after_gain.at("rmse"), c.metrics.at("rmse")); // the gain removes the 2% part
}

} // namespace
} // namespace cl
