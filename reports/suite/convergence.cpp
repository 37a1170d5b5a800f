#include "reports/suite/convergence.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>

namespace cl {

double student_t_975(int dof) {
    // Two-sided 95% points of Student's t (any statistics table, e.g. Abramowitz and Stegun
    // table 26.10), exact to the 3 decimals printed there.
    static constexpr std::array<double, 30> table = {
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
        2.201,  2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
        2.080,  2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042};
    if (dof < 1) return NAN;
    if (dof <= int(table.size())) return table[size_t(dof - 1)];
    // Beyond the table: the Cornish-Fisher expansion about the normal quantile z (Abramowitz
    // and Stegun 26.7.5); at dof = 30 it gives 2.0423 against the table's 2.042.
    const double z = 1.959963984540054, n = dof;
    const double z2 = z * z;
    return z + z * (z2 + 1) / (4 * n) + z * ((5 * z2 + 16) * z2 + 3) / (96 * n * n) +
           z * (((3 * z2 + 19) * z2 + 17) * z2 - 15) / (384 * n * n * n);
}

namespace {

/// A step between neighbours counts as a change only when it is larger than the points' noise
/// and than 1% of the error: smaller steps are below what any sweep in the suite resolves.
constexpr double k_min_step = 0.01;

bool significant(const CurvePoint& a, const CurvePoint& b) {
    const double noise =
        k_significant_sigmas * std::sqrt(a.spread * a.spread + b.spread * b.spread);
    return std::abs(b.error - a.error) > std::max(noise, k_min_step * std::max(a.error, b.error));
}

} // namespace

OrderFit fit_order(std::vector<CurvePoint> points) {
    OrderFit fit;
    std::erase_if(points, [](const CurvePoint& p) {
        return p.truth_limited || !(p.x > 0) || !(p.error > 0) || !std::isfinite(p.x) ||
               !std::isfinite(p.error);
    });
    std::sort(points.begin(), points.end(),
              [](const CurvePoint& a, const CurvePoint& b) { return a.x < b.x; });
    fit.points = int(points.size());
    if (points.size() < 3) {
        fit.reason =
            fmt::format("{} usable point(s): a fitted order needs 3 or more for its interval "
                        "(truth-limited and failed points are left out)",
                        points.size());
        return fit;
    }
    double lo = INFINITY, hi = 0;
    for (const auto& p : points) {
        lo = std::min(lo, p.error);
        hi = std::max(hi, p.error);
    }
    if (hi / lo < k_flat_ratio || !significant(points.front(), points.back())) {
        fit.reason =
            fmt::format("flat: the error changes by {:.3g}% over the axis ({:.4g} .. {:.4g}), "
                        "less than {:.0f}% or within its noise; this knob buys no accuracy here",
                        100 * (hi / lo - 1), lo, hi, 100 * (k_flat_ratio - 1));
        return fit;
    }
    int falls = 0, rises = 0;
    std::string rise_at;
    for (size_t i = 0; i + 1 < points.size(); ++i) {
        if (!significant(points[i], points[i + 1])) continue;
        if (points[i + 1].error > points[i].error) {
            ++rises;
            if (rise_at.empty())
                rise_at = fmt::format("{:.4g} at {:.4g} -> {:.4g} at {:.4g}", points[i].error,
                                      points[i].x, points[i + 1].error, points[i + 1].x);
        } else {
            ++falls;
        }
    }
    if (falls > 0 && rises > 0) {
        fit.reason = fmt::format("not monotone: the error falls, then rises ({}); a single order "
                                 "would describe neither part",
                                 rise_at);
        return fit;
    }
    const double n = double(points.size());
    double sx = 0, sy = 0;
    for (const auto& p : points) {
        sx += std::log(p.x);
        sy += std::log(p.error);
    }
    const double mx = sx / n, my = sy / n;
    double sxx = 0, sxy = 0;
    for (const auto& p : points) {
        const double dx = std::log(p.x) - mx;
        sxx += dx * dx;
        sxy += dx * (std::log(p.error) - my);
    }
    if (!(sxx > 0)) {
        fit.reason = "every point has the same x: no slope";
        return fit;
    }
    fit.order = sxy / sxx;
    fit.log_c = my - fit.order * mx;
    double ss = 0;
    for (const auto& p : points) {
        const double r = std::log(p.error) - (fit.log_c + fit.order * std::log(p.x));
        ss += r * r;
    }
    const double se = std::sqrt(ss / (n - 2) / sxx);
    const double t = student_t_975(int(n) - 2);
    fit.lo = fit.order - t * se;
    fit.hi = fit.order + t * se;
    return fit;
}

bool increasing(const std::vector<double>& x) {
    for (size_t i = 0; i + 1 < x.size(); ++i)
        if (!(x[i + 1] > x[i])) return false;
    return true;
}

MeanSpread mean_spread(const std::vector<double>& v) {
    MeanSpread m;
    double s = 0;
    for (double x : v)
        if (std::isfinite(x)) {
            s += x;
            ++m.n;
        }
    if (m.n == 0) return m;
    m.mean = s / m.n;
    if (m.n > 1) {
        double ss = 0;
        for (double x : v)
            if (std::isfinite(x)) ss += (x - m.mean) * (x - m.mean);
        m.spread = std::sqrt(ss / (m.n - 1));
    }
    return m;
}

TimeSummary summarize_times(std::vector<double> runs) {
    TimeSummary t;
    t.runs = runs;
    std::erase_if(runs, [](double x) { return !std::isfinite(x); });
    if (runs.empty()) return t;
    std::sort(runs.begin(), runs.end());
    const size_t n = runs.size();
    t.median = n % 2 ? runs[n / 2] : 0.5 * (runs[n / 2 - 1] + runs[n / 2]);
    t.min = runs.front();
    t.max = runs.back();
    return t;
}

double time_to_error(const OrderFit& fit, double target) {
    if (!fit.fitted() || !(fit.order < 0) || !(target > 0)) return NAN;
    return std::exp((std::log(target) - fit.log_c) / fit.order);
}

} // namespace cl
