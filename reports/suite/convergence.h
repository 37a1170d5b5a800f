#pragma once
/// Convergence orders that a study can trust: error ~ C * x^order, fitted on log-log axes by
/// least squares, with the 95% confidence interval of the slope (Student t with n - 2 degrees
/// of freedom). A fit is refused, with the reason, where a straight line would mislead:
///   - fewer than 3 usable points (2 points give a slope but no interval);
///   - the curve is flat: the error changes by less than k_flat_ratio over the whole axis, or
///     by no more than its own noise (the knob buys nothing there);
///   - the curve is not monotone: two significant steps go in opposite directions;
///   - x itself is not increasing with the knob (time axes: timer noise or start-up cost).
/// Points limited by the truth's own error are the caller's to leave out (truth_limited).

#include <cmath>
#include <string>
#include <vector>

namespace cl {

/// One point of a curve: where it is on the axis, its error, and the error's spread (the
/// standard deviation over seeds; 0 for deterministic methods).
struct CurvePoint {
    double x = NAN;
    double error = NAN;
    double spread = 0.0;
    bool truth_limited = false; ///< excluded from the fit
};

struct OrderFit {
    double order = NAN;        ///< d log(error) / d log(x)
    double lo = NAN, hi = NAN; ///< 95% interval of the order
    double log_c = NAN;        ///< intercept: error = exp(log_c) * x^order
    int points = 0;            ///< points the fit used
    std::string reason;        ///< non-empty: not fitted, and why
    bool fitted() const { return reason.empty(); }
};

/// The curve's error must change by at least this factor over the axis to be called a
/// convergence curve: 10% is well above the run-to-run change of a deterministic method
/// (bit-identical images) and below the smallest real step of any sweep in the suite (a
/// doubling of samples lowers Monte Carlo RMSE by 29%).
inline constexpr double k_flat_ratio = 1.10;

/// Two errors differ significantly when they are further apart than this many combined
/// standard deviations (about 95% two-sided for Gaussian seed-to-seed spread).
inline constexpr double k_significant_sigmas = 2.0;

/// A point whose error is within this factor of the truth's own error estimate measures the
/// truth, not the method: measured^2 ~ true^2 + truth^2, so at 2x the truth contributes a
/// quarter of the squared error and the slope is bent toward 0.
inline constexpr double k_truth_limited_factor = 2.0;

/// Two-sided 95% quantile of Student's t with `dof` >= 1 degrees of freedom.
double student_t_975(int dof);

/// Fits log(error) on log(x) over the points that are not truth-limited and have x, error > 0
/// and finite; checks flatness and monotonicity first (points sorted by x).
OrderFit fit_order(std::vector<CurvePoint> points);

/// True when x does not increase along the knob (the points in knob order): a time axis on
/// which a larger setting ran faster than a smaller one cannot carry a fit.
bool increasing(const std::vector<double>& x_in_knob_order);

/// Mean and sample standard deviation (0 for one value) of the finite values.
struct MeanSpread {
    double mean = NAN, spread = 0.0;
    int n = 0;
};
MeanSpread mean_spread(const std::vector<double>& v);

/// Median, min and max of the finite values (NaN when none).
struct TimeSummary {
    double median = NAN, min = NAN, max = NAN;
    std::vector<double> runs;
};
TimeSummary summarize_times(std::vector<double> runs);

/// Time (on the fitted line) at which the error reaches `target`: x = (target / C)^(1/order).
/// NaN when the fit is missing or the order is not negative (the error does not fall).
double time_to_error(const OrderFit& fit, double target);

} // namespace cl
