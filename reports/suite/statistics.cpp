#include "reports/suite/statistics.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace cl {

namespace {

double grey(const Image& img, int x, int y) {
    const Vec3f c = img.rgb(x, y);
    return (double(c.x) + double(c.y) + double(c.z)) / 3.0;
}

} // namespace

Expected<NoiseTest> two_sample_test(const Image& test, const Image& test_variance,
                                    const Image& reference, const Image& reference_second,
                                    const NoiseTestOptions& o) {
    const int w = reference.width(), h = reference.height();
    auto same = [&](const Image& img) { return img.width() == w && img.height() == h; };
    if (reference.empty() || !same(test) || !same(reference_second) ||
        (!test_variance.empty() && !same(test_variance)) || (!o.mask.empty() && !same(o.mask)))
        return make_error(
            SourceLoc{},
            fmt::format("two-sample test: images of different sizes (reference {}x{})", w, h));
    // Per-pixel squared seed difference, then its window mean: Var[r1] ~ E[(r1 - r2)^2] / 2.
    std::vector<double> d2(size_t(w) * size_t(h), NAN);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double d = grey(reference, x, y) - grey(reference_second, x, y);
            d2[size_t(y) * size_t(w) + size_t(x)] = d * d;
        }
    auto selected = [&](int x, int y) { return o.mask.empty() || o.mask.at(x, y, 0) > 0.5f; };
    NoiseTest r;
    std::vector<double> pvalues;
    double sum_diff = 0.0, sum_var = 0.0, sum_vr = 0.0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (!selected(x, y)) continue;
            const double diff = grey(test, x, y) - grey(reference, x, y);
            if (!std::isfinite(diff)) continue; // non-finite pixels are counted by the metrics
            double acc = 0.0;
            int n = 0;
            for (int v = std::max(0, y - o.window); v <= std::min(h - 1, y + o.window); ++v)
                for (int u = std::max(0, x - o.window); u <= std::min(w - 1, x + o.window); ++u) {
                    const double s = d2[size_t(v) * size_t(w) + size_t(u)];
                    if (std::isfinite(s)) {
                        acc += s;
                        ++n;
                    }
                }
            const double var_r = n > 0 ? 0.5 * acc / n : 0.0;
            double var_t = 0.0;
            if (!test_variance.empty()) {
                const Vec3f v = test_variance.rgb(x, y);
                // Variance of the mean of three channels, channels taken as independent.
                var_t = (double(v.x) + double(v.y) + double(v.z)) / 9.0;
            }
            const double var = var_r + var_t;
            sum_diff += diff;
            sum_var += var;
            sum_vr += var_r;
            ++r.tested;
            // A noiseless pair must agree exactly: any difference is then significant.
            const double z =
                var > 0.0 ? std::abs(diff) / std::sqrt(var) : (diff == 0.0 ? 0.0 : INFINITY);
            pvalues.push_back(std::erfc(z / std::sqrt(2.0)));
        }
    if (r.tested == 0) return make_error(SourceLoc{}, "two-sample test: no pixel to test");
    r.noise_rmse = std::sqrt(sum_vr / double(r.tested));
    r.mean_difference = sum_diff / double(r.tested);
    r.bias_z = sum_var > 0.0 ? std::abs(sum_diff) / std::sqrt(sum_var)
                             : (sum_diff == 0.0 ? 0.0 : INFINITY);
    // Benjamini-Hochberg: the largest k with p_(k) <= k q / m; the k smallest are rejected.
    std::sort(pvalues.begin(), pvalues.end());
    const double m = double(pvalues.size());
    for (size_t k = pvalues.size(); k > 0; --k)
        if (pvalues[k - 1] <= double(k) * o.fdr / m) {
            r.rejected = int64_t(k);
            break;
        }
    r.fdr_fraction = double(r.rejected) / double(r.tested);
    return r;
}

} // namespace cl
