// The two-sample test against a noisy reference: unbiased noise passes, a 1% bias fails.

#include "core/base/rng.h"
#include "reports/suite/statistics.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace cl;

namespace {

/// truth + Gaussian noise of standard deviation sigma (Box-Muller), deterministic per seed.
Image noisy(const Image& truth, double sigma, uint32_t seed) {
    Image out = truth;
    for (int y = 0; y < truth.height(); ++y)
        for (int x = 0; x < truth.width(); ++x) {
            Rng r = Rng::for_sample(uint32_t(x), uint32_t(y), 0, seed);
            for (int c = 0; c < 3; ++c) {
                const double u1 = 1.0 - r.next_double(), u2 = r.next_double();
                out.at(x, y, c) +=
                    float(sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2));
            }
        }
    return out;
}

Image gradient(int w, int h) {
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            img.set_rgb(x, y, Vec3f(1.0f + 0.01f * float(x), 2.0f, 1.5f + 0.01f * float(y)));
    return img;
}

} // namespace

TEST(TwoSampleTest, UnbiasedNoiseIsIndistinguishable) {
    const Image truth = gradient(64, 64);
    const Image r1 = noisy(truth, 0.05, 1), r2 = noisy(truth, 0.05, 2);
    auto t = two_sample_test(truth, Image(), r1, r2);
    ASSERT_TRUE(t) << t.error().format();
    EXPECT_LT(t->bias_z, 4.0);        // |N(0,1)| < 4 with probability 1 - 6e-5
    EXPECT_LT(t->fdr_fraction, 0.01); // at q = 0.01 under the null, few false discoveries
    // The measured floor: sigma of the mean of 3 channels = 0.05 / sqrt(3) = 0.0289 (+- 3%).
    EXPECT_NEAR(t->noise_rmse, 0.05 / std::sqrt(3.0), 0.003);
}

TEST(TwoSampleTest, OnePercentBiasIsDetected) {
    const Image truth = gradient(64, 64);
    const Image r1 = noisy(truth, 0.05, 1), r2 = noisy(truth, 0.05, 2);
    Image bright = truth;
    for (float& v : bright.data())
        v *= 1.01f;
    auto t = two_sample_test(bright, Image(), r1, r2);
    ASSERT_TRUE(t);
    // Mean shift ~0.0185 against a standard error 0.0289 / 64 = 4.5e-4: z ~ 40.
    EXPECT_GT(t->bias_z, 4.0);
    EXPECT_GT(t->mean_difference, 0.0);
}

TEST(TwoSampleTest, TestVarianceWidensTheBand) {
    const Image truth = gradient(32, 32);
    const Image r1 = noisy(truth, 0.01, 1), r2 = noisy(truth, 0.01, 2),
                t_img = noisy(truth, 0.2, 3);
    Image var(32, 32, 3,
              float(0.2 * 0.2)); // the test's own variance, as the pathtrace AOV gives it
    auto without = two_sample_test(t_img, Image(), r1, r2);
    auto with = two_sample_test(t_img, var, r1, r2);
    ASSERT_TRUE(without && with);
    EXPECT_GT(without->fdr_fraction, 0.1); // ignoring the test's noise calls it biased
    EXPECT_LT(with->fdr_fraction, 0.01);
    EXPECT_LT(with->bias_z, 4.0);
}

TEST(TwoSampleTest, ShapeMismatchIsAnError) {
    EXPECT_FALSE(two_sample_test(Image(4, 4, 3), Image(), Image(4, 4, 3), Image(5, 4, 3)));
}
