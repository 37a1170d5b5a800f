#pragma once
/// Statistics for Monte Carlo references (ARCHITECTURE.md "Comparison and statistics"): is the difference between our
/// image and a noisy reference explained by the reference's own noise, or is it bias?
///
/// The reference's per-pixel noise is measured, not assumed: two renders with different seeds
/// r1, r2 give Var[r1(p)] ~ (r1 - r2)^2 / 2, pooled over a (2w+1)^2 window so each estimate
/// rests on many samples. A Monte Carlo test image adds its own variance (the pathtrace
/// `variance` AOV). Per pixel (the mean of R, G, B):
///   z(p) = (t(p) - r1(p)) / sqrt(var_r(p) + var_t(p))
/// two-sided p-values, and the Benjamini-Hochberg procedure at false-discovery rate q decides
/// which pixels differ beyond noise (Benjamini and Hochberg, "Controlling the False Discovery
/// Rate", JRSS B 57(1), 1995). Bias is split from variance by the global test
///   bias_z = sum_p (t - r1) / sqrt(sum_p (var_r + var_t)),
/// which sees a 1% brightness error long before any single pixel does.

#include "core/base/diagnostics.h"
#include "core/image/image.h"

#include <cstdint>

namespace cl {

struct NoiseTestOptions {
    Image mask;        ///< 1-channel, compare where > 0.5; empty = all
    double fdr = 0.01; ///< q of Benjamini-Hochberg
    int window = 2;    ///< pooling half-width w for the reference variance
};

struct NoiseTest {
    double noise_rmse = 0.0;      ///< sqrt(mean var_r): the reference's own noise floor
    double bias_z = 0.0;          ///< |global bias| in standard errors (see above)
    double mean_difference = 0.0; ///< mean of t - r1 (signed bias)
    int64_t tested = 0;           ///< pixels tested
    int64_t rejected = 0;         ///< pixels that differ beyond noise at FDR q
    double fdr_fraction = 0.0;    ///< rejected / tested
};

/// test and reference, reference_second: same shape (RGB). test_variance: empty, or the
/// per-channel variance of the test's pixel estimates (1 or 3 channels).
Expected<NoiseTest> two_sample_test(const Image& test, const Image& test_variance,
                                    const Image& reference, const Image& reference_second,
                                    const NoiseTestOptions& options = {});

} // namespace cl
