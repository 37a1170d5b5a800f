#include "core/radiosity/solver.h"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

namespace cl::radiosity {

namespace {

// Iterations between two checks of the observed convergence rate. 64 Jacobi updates of a
// rho = 0.999 box shrink the residual by 0.999^64 = 0.938, far from the stall margin, while
// rho = 1 keeps it constant to rounding; a Southwell "iteration" is one shot, so its window is
// scaled by the patch count (a sweep's worth of shots, several times).
constexpr int64_t rate_window = 64;
constexpr int64_t southwell_window_per_patch = 8;
// Iterations skipped before the first rate window: Gauss-Seidel's max residual rises for the
// first ~3 sweeps of a rho = 0.999 box (0.999 -> 1.99) before it decays; 8 clears that.
constexpr int64_t rate_warmup = 8;
// q >= 1 - stall_margin: the residual did not fall even by 1e-9 per iteration over a whole
// window. Double rounding of a row sum of N <= 1e4 terms is ~1e-12, so a genuinely converging
// system (rho <= 1 - 1e-8, the stiffest the knob range sensibly reaches) is never taken for
// a stalled one.
constexpr double stall_margin = 1e-9;
// Below this relative residual double rounding dominates (N products of 1e-16 each, N up
// to 1e4, with B/E up to 1e3): a stall there is the rounding floor, not a singular system.
// Under precision float the same count of float32 roundings: times u_float / u_double = 2^29.
constexpr double rounding_floor = 1e-11;
double rounding_floor_of(Precision p) {
    return p == Precision::f32 ? std::ldexp(rounding_floor, 29) : rounding_floor;
}
// Direct solve: a reciprocal condition number below 1e-12 gives a relative error bound
// cond * 2^-53 >= 1e-4, worse than any tolerance the knob is for: treat as singular. In float
// the same bound, cond * 2^-24 >= 1e-4, is reached 2^29 times sooner.
constexpr double min_rcond = 1e-12;
template <class T>
constexpr double min_rcond_of = std::is_same_v<T, float> ? min_rcond* double(1 << 29) : min_rcond;
// Power-iteration products when the norm bound is >= 1 (stop_contraction): 30 products of a
// nonnegative matrix bring the estimate within ~(lambda_2 / lambda_1)^30 of the radius, and
// cost 30 of the ~hundreds of products a stiff solve needs.
constexpr int power_steps = 30;

double max_abs_emission(const System& s) {
    double m = 0.0;
    for (const Rgb& e : s.emission)
        m = std::max(m, max_component(vabs(e)));
    return m;
}

/// Southwell's shot into receiver i: add = rho_i F_ik dB_k onto B_i and the unshot dB_i, in T.
/// Each value is an operation's result in T, never a bare double-to-float-to-double round trip:
/// GCC 12.2's SLP vectoriser drops that round trip for two of three lanes at -O2 (measured).
template <class T> void shoot_into(const Rgb& rho, const Rgb& shot, double f, Rgb& b, Rgb& unshot) {
    const Vec3T<T> add = Vec3T<T>(rho) * Vec3T<T>(shot) * T(f);
    b = Rgb(Vec3T<T>(b) + add);
    unshot = Rgb(Vec3T<T>(unshot) + add);
}

bool all_finite(const std::vector<Rgb>& B) {
    for (const Rgb& b : B)
        if (!is_finite(b)) return false;
    return true;
}

/// Checks the observed rate every window; returns true to stop (status set in r).
bool rate_says_stop(const SolveOptions& o, int64_t window, int64_t k,
                    const std::vector<double>& monitored, double target, double floor,
                    SolveResult& r) {
    if (k < window + rate_warmup || (k - rate_warmup) % window != 0) return false;
    const double now = monitored[size_t(k)], then = monitored[size_t(k - window)];
    if (!(then > 0.0)) return false;
    const double q = std::pow(now / then, 1.0 / double(window));
    r.rate = q;
    if (q >= 1.0 - stall_margin) {
        r.status = SolveStatus::singular;
        r.message = now < floor
                        ? fmt::format("residual stalled at {:.3g}, the rounding floor: "
                                      "tolerance {:.3g} (residual {:.3g}) cannot be reached",
                                      now, o.tolerance, target)
                        : fmt::format("residual does not decrease (ratio {:.12f} per iteration "
                                      "over {} iterations, residual {:.3g}): spectral radius "
                                      ">= 1, the system is singular (albedo 1 in a closed "
                                      "enclosure) or divergent",
                                      q, window, now);
        return true;
    }
    const double predicted = double(k) + std::log(target / now) / std::log(q);
    if (predicted > double(o.max_iterations)) {
        r.status = SolveStatus::max_iterations;
        r.predicted_iterations = predicted;
        r.message = fmt::format("will not converge within max_iterations = {}: residual {:.3g} "
                                "after {} iterations falls by {:.9f} per iteration, predicted "
                                "total {:.4g} iterations",
                                o.max_iterations, now, k, q, predicted);
        return true;
    }
    return false;
}

double max_abs(const std::vector<Rgb>& B) {
    double m = 0.0;
    for (const Rgb& b : B)
        m = std::max(m, max_component(vabs(b)));
    return m;
}

/// The relative residual at which the error bound of B reaches the tolerance (solver.h):
/// r_rel e_max / ((1 - q) max|B|) <= tol  <=>  r_rel <= tol (1 - q) max|B| / e_max.
double stop_residual(const SolveOptions& o, double q, const std::vector<Rgb>& B, double e_max) {
    return o.tolerance * (1.0 - q) * max_abs(B) / e_max;
}

/// The stop residual once B has grown to its limit, for predicting the iteration count: max|B|
/// replaced by its bound max|B| + r e_max / (1 - q) (exact in the closed box, solver.h), i.e.
/// stop_residual + tol r.
double predicted_target(const SolveOptions& o, double target, double residual) {
    return target + o.tolerance * residual;
}

void finish(const System& s, SolveResult& r) {
    r.residual = relative_residual(s, r.B);
    if (!all_finite(r.B)) {
        r.status = SolveStatus::non_finite;
        r.message = "the solution has NaN or Inf values";
    }
    if (r.status == SolveStatus::converged && r.ambient_display.empty())
        r.ambient_display.assign(size_t(s.n), Rgb(0.0));
    if (r.ambient_display.empty()) r.ambient_display.assign(size_t(s.n), Rgb(0.0));
}

void iterate_jacobi(const System& s, const SolveOptions& o, SolveResult& r, double e_max,
                    double q) {
    r.B = s.emission;
    std::vector<Rgb> next(size_t(s.n));
    for (int64_t k = 0;; ++k) {
        double res = 0.0;
        for (int i = 0; i < s.n; ++i) {
            next[size_t(i)] = updated(s, i, r.B);
            res = std::max(res, max_component(vabs(next[size_t(i)] - r.B[size_t(i)])));
        }
        res /= e_max;
        r.history.push_back(res);
        r.iterations = k;
        if (!std::isfinite(res)) return;
        const double target = stop_residual(o, q, r.B, e_max);
        if (res <= target) return;
        if (k >= o.max_iterations) {
            r.status = SolveStatus::max_iterations;
            r.message =
                fmt::format("max_iterations = {} reached, residual {:.3g}", o.max_iterations, res);
            return;
        }
        if (rate_says_stop(o, rate_window, k, r.history, predicted_target(o, target, res),
                           rounding_floor_of(s.precision), r))
            return;
        r.B.swap(next);
    }
}

void iterate_gauss_seidel(const System& s, const SolveOptions& o, SolveResult& r, double e_max,
                          double q) {
    r.B = s.emission;
    r.history.push_back(relative_residual(s, r.B));
    for (int64_t k = 0;; ++k) {
        const double res = r.history.back();
        r.iterations = k;
        const double target = stop_residual(o, q, r.B, e_max);
        if (!std::isfinite(res) || res <= target) return;
        if (k >= o.max_iterations) {
            r.status = SolveStatus::max_iterations;
            r.message =
                fmt::format("max_iterations = {} reached, residual {:.3g}", o.max_iterations, res);
            return;
        }
        if (rate_says_stop(o, rate_window, k, r.history, predicted_target(o, target, res),
                           rounding_floor_of(s.precision), r))
            return;
        for (int i = 0; i < s.n; ++i)
            r.B[size_t(i)] = updated(s, i, r.B);
        r.history.push_back(relative_residual(s, r.B));
    }
}

/// Southwell's shooter: the patch with the most unshot power (sum over channels of A |dB|).
size_t most_unshot_patch(const System& s, const std::vector<Rgb>& unshot) {
    size_t shooter = 0;
    double best = -1.0;
    for (size_t i = 0; i < unshot.size(); ++i) {
        const Rgb u = vabs(unshot[i]);
        const double unshot_power = s.area[i] * (u.x + u.y + u.z);
        if (unshot_power > best) {
            best = unshot_power;
            shooter = i;
        }
    }
    return shooter;
}

/// Shoots patch k's unshot radiosity dB_k: receiver i gets rho_i F_ik dB_k, the gathering form of
/// row i, column k (F_ik is the matrix entry itself, no reciprocity assumed).
void shoot_patch(const System& s, size_t k, std::vector<Rgb>& B, std::vector<Rgb>& unshot) {
    const size_t n = size_t(s.n);
    const Rgb shot = unshot[k];
    unshot[k] = Rgb(0.0);
    for (size_t i = 0; i < n; ++i) {
        const double f = s.F[i * n + k];
        if (f == 0.0) continue;
        if (s.precision == Precision::f32)
            shoot_into<float>(s.rho[i], shot, f, B[i], unshot[i]);
        else
            shoot_into<double>(s.rho[i], shot, f, B[i], unshot[i]);
    }
}

/// The ambient term for display (Cohen et al. 1988): the energy still unshot, spread uniformly
/// and reflected by the scene's area-weighted albedo.
std::vector<Rgb> ambient_display_term(const System& s, const std::vector<Rgb>& unshot) {
    const size_t n = unshot.size();
    double total_area = 0.0, rho_area = 0.0;
    Rgb unshot_area(0.0);
    for (size_t i = 0; i < n; ++i) {
        total_area += s.area[i];
        rho_area += s.area[i] * max_component(s.rho[i]);
        unshot_area += unshot[i] * s.area[i];
    }
    std::vector<Rgb> ambient_display(n, Rgb(0.0));
    if (total_area > 0.0 && rho_area < total_area) {
        const double reflection_factor = 1.0 / (1.0 - rho_area / total_area);
        const Rgb ambient = unshot_area * (reflection_factor / total_area);
        for (size_t i = 0; i < n; ++i)
            ambient_display[i] = s.rho[i] * ambient;
    }
    return ambient_display;
}

void iterate_southwell(const System& s, const SolveOptions& o, SolveResult& r, double e_max,
                       double q) {
    const size_t n = size_t(s.n);
    r.B = s.emission;
    std::vector<Rgb> unshot = s.emission; // = E + rho F B - B, the residual (invariant)
    const int64_t window = std::max<int64_t>(rate_window, southwell_window_per_patch * s.n);
    auto residual_now = [&] {
        double m = 0.0;
        for (const Rgb& u : unshot)
            m = std::max(m, max_component(vabs(u)));
        return m / e_max;
    };
    // The rate is watched on the total unshot power sum A_i |dB_i| (relative to its start),
    // not on the max residual: shooting k changes it by -A_k dB_k (1 - rho_k sum_i F_ki) (with
    // reciprocity), so it never grows while rho F is a contraction and stays put when rho = 1
    // in a closed box, whereas the max residual rises while the first shots spread energy.
    auto power_now = [&] {
        double p = 0.0;
        for (size_t i = 0; i < n; ++i)
            p += s.area[i] * max_component(vabs(unshot[i]));
        return p;
    };
    const double power0 = power_now();
    std::vector<double> power{1.0};
    r.history.push_back(residual_now());
    for (int64_t k = 0;; ++k) {
        const double res = r.history.back();
        r.iterations = k;
        const double target = stop_residual(o, q, r.B, e_max);
        if (!std::isfinite(res) || res <= target) break;
        if (k >= o.max_iterations) {
            r.status = SolveStatus::max_iterations;
            r.message = fmt::format("max_iterations = {} shots reached, residual {:.3g}",
                                    o.max_iterations, res);
            break;
        }
        // The power sum is relative to its start: its target is the residual's, relative.
        if (rate_says_stop(o, window, k, power, predicted_target(o, target, res) / r.history[0],
                           rounding_floor_of(s.precision), r))
            break;
        shoot_patch(s, most_unshot_patch(s, unshot), r.B, unshot);
        r.history.push_back(residual_now());
        power.push_back(power_now() / power0);
    }
    r.ambient_display = ambient_display_term(s, unshot);
}

/// The LU solve in T (double, or float under precision float).
template <class T> void solve_direct(const System& s, SolveResult& r) {
    using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic>;
    using Vector = Eigen::Matrix<T, Eigen::Dynamic, 1>;
    const int n = s.n;
    r.B.assign(size_t(n), Rgb(0.0));
    for (int c = 0; c < 3; ++c) {
        Matrix K(n, n);
        Vector e(n);
        for (int i = 0; i < n; ++i) {
            const T rho = T(s.rho[size_t(i)][c]);
            for (int j = 0; j < n; ++j)
                K(i, j) = T(i == j ? 1.0 : 0.0) - rho * T(s.F[size_t(i) * size_t(n) + size_t(j)]);
            e(i) = T(s.emission[size_t(i)][c]);
        }
        const Eigen::PartialPivLU<Matrix> lu(K);
        const double rcond = double(lu.rcond());
        if (!(rcond >= min_rcond_of<T>)) {
            r.status = SolveStatus::singular;
            r.message = fmt::format("I - rho F is singular in channel {} (reciprocal condition "
                                    "{:.3g} < {:.0e}): albedo 1 in a closed enclosure has no "
                                    "unique finite solution",
                                    c, rcond, min_rcond_of<T>);
            return;
        }
        const Vector b = lu.solve(e);
        for (int i = 0; i < n; ++i)
            r.B[size_t(i)][c] = double(b(i));
    }
    r.iterations = 1;
}

} // namespace

namespace {

template <class T> Rgb row_product_in(const System& s, int i, const std::vector<Rgb>& B) {
    const double* row = &s.F[size_t(i) * size_t(s.n)];
    Vec3T<T> acc(T(0));
    for (int j = 0; j < s.n; ++j)
        acc += Vec3T<T>(B[size_t(j)]) * T(row[j]);
    return Rgb(acc);
}

template <class T> Rgb updated_in(const System& s, int i, const std::vector<Rgb>& B) {
    return Rgb(Vec3T<T>(s.emission[size_t(i)]) +
               Vec3T<T>(s.rho[size_t(i)]) * Vec3T<T>(row_product_in<T>(s, i, B)));
}

} // namespace

Rgb row_product(const System& s, int i, const std::vector<Rgb>& B) {
    return s.precision == Precision::f32 ? row_product_in<float>(s, i, B)
                                         : row_product_in<double>(s, i, B);
}

Rgb updated(const System& s, int i, const std::vector<Rgb>& B) {
    return s.precision == Precision::f32 ? updated_in<float>(s, i, B) : updated_in<double>(s, i, B);
}

double relative_residual(const System& s, const std::vector<Rgb>& B) {
    double res = 0.0;
    for (int i = 0; i < s.n; ++i) {
        const Rgb g = s.emission[size_t(i)] + s.rho[size_t(i)] * row_product(s, i, B);
        res = std::max(res, max_component(vabs(g - B[size_t(i)])));
    }
    const double e_max = max_abs_emission(s);
    if (e_max == 0.0) return res == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
    return res / e_max;
}

double spectral_radius_bound(const System& s) {
    double m = 0.0;
    for (int i = 0; i < s.n; ++i) {
        double sum = 0.0;
        for (int j = 0; j < s.n; ++j)
            sum += s.F[size_t(i) * size_t(s.n) + size_t(j)];
        m = std::max(m, sum * max_component(s.rho[size_t(i)]));
    }
    return m;
}

double spectral_radius_power(const System& s, int steps) {
    // Power iteration from the all-ones vector (positive, so it has a component along the
    // Perron vector of the nonnegative matrix); the estimate is the growth of the max norm.
    std::vector<double> x(size_t(s.n), 1.0), y(size_t(s.n));
    double lambda = 0.0;
    for (int k = 0; k < steps; ++k) {
        double norm = 0.0;
        for (int i = 0; i < s.n; ++i) {
            const double* row = &s.F[size_t(i) * size_t(s.n)];
            double acc = 0.0;
            for (int j = 0; j < s.n; ++j)
                acc += row[j] * x[size_t(j)];
            y[size_t(i)] = max_component(s.rho[size_t(i)]) * acc;
            norm = std::max(norm, std::abs(y[size_t(i)]));
        }
        lambda = norm; // x has max norm 1
        if (!(norm > 0.0)) return 0.0;
        for (int i = 0; i < s.n; ++i)
            x[size_t(i)] = y[size_t(i)] / norm;
    }
    return lambda;
}

SolveResult solve(const System& s, const SolveOptions& o) {
    SolveResult r;
    const double e_max = max_abs_emission(s);
    if (s.n == 0 || e_max == 0.0) { // no light: B = 0 exactly
        r.B.assign(size_t(s.n), Rgb(0.0));
        r.ambient_display.assign(size_t(s.n), Rgb(0.0));
        r.history.push_back(0.0);
        return r;
    }
    // Collatz-Wielandt with x = 1: for a nonnegative matrix, min_i (A 1)_i <= spectral radius.
    // If every row of rho F (in some channel) sums to >= 1 - stall_margin, the system is
    // singular or divergent before a single iteration (RAD-9: rho = 1, closed enclosure).
    if (o.kind != SolverKind::direct) {
        for (int c = 0; c < 3; ++c) {
            double lower = std::numeric_limits<double>::infinity();
            for (int i = 0; i < s.n; ++i) {
                double sum = 0.0;
                for (int j = 0; j < s.n; ++j)
                    sum += s.F[size_t(i) * size_t(s.n) + size_t(j)];
                lower = std::min(lower, s.rho[size_t(i)][c] * sum);
            }
            if (lower >= 1.0 - stall_margin) {
                r.status = SolveStatus::singular;
                r.B = s.emission;
                r.history.push_back(relative_residual(s, r.B));
                r.message = fmt::format(
                    "every row of rho F sums to at least {:.15f} in channel {}: the spectral "
                    "radius is >= 1 (Collatz-Wielandt bound), the system is singular (albedo 1 "
                    "in a closed enclosure) and no iteration can converge",
                    lower, c);
                finish(s, r);
                return r;
            }
        }
    }
    r.contraction = stop_contraction(s);
    switch (o.kind) {
    case SolverKind::jacobi:
        iterate_jacobi(s, o, r, e_max, r.contraction);
        break;
    case SolverKind::gauss_seidel:
        iterate_gauss_seidel(s, o, r, e_max, r.contraction);
        break;
    case SolverKind::southwell:
        iterate_southwell(s, o, r, e_max, r.contraction);
        break;
    case SolverKind::direct:
        if (s.precision == Precision::f32)
            solve_direct<float>(s, r);
        else
            solve_direct<double>(s, r);
        break;
    }
    if (r.status == SolveStatus::converged && !r.history.empty() && r.history.size() > 8) {
        // Observed rate over the last quarter of the run (at least one step).
        const size_t last = r.history.size() - 1, span = std::max<size_t>(1, last / 4);
        const double a = r.history[last - span], b = r.history[last];
        if (a > 0.0 && b > 0.0) r.rate = std::pow(b / a, 1.0 / double(span));
    }
    finish(s, r);
    const double bmax = max_abs(r.B);
    r.error_bound = bmax > 0.0 && r.contraction < 1.0
                        ? r.residual * e_max / ((1.0 - r.contraction) * bmax)
                        : std::numeric_limits<double>::infinity();
    return r;
}

double stop_contraction(const System& s) {
    const double bound = spectral_radius_bound(s);
    if (bound < 1.0) return bound;
    return spectral_radius_power(s, power_steps);
}

const char* solver_name(SolverKind k) {
    switch (k) {
    case SolverKind::jacobi:
        return "jacobi";
    case SolverKind::gauss_seidel:
        return "gauss-seidel";
    case SolverKind::southwell:
        return "southwell";
    case SolverKind::direct:
        return "direct";
    }
    return "?";
}

const char* status_name(SolveStatus s) {
    switch (s) {
    case SolveStatus::converged:
        return "converged";
    case SolveStatus::max_iterations:
        return "max_iterations";
    case SolveStatus::singular:
        return "singular";
    case SolveStatus::non_finite:
        return "non_finite";
    }
    return "?";
}

} // namespace cl::radiosity
