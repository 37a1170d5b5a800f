#pragma once
/// The discrete radiosity system and its four solvers.
///
/// System (Goral, Torrance, Greenberg, Battaile, SIGGRAPH 1984; Cohen & Wallace, "Radiosity
/// and Realistic Image Synthesis", 1993, ch. 5), per colour channel c:
///     B_i = E_i + rho_i sum_j F_ij B_j,   i.e.  (I - diag(rho) F) B = E,
/// B radiosity and E emitted exitance in W/m^2, F_ij the form factor from patch i to patch j
/// (row-major, F_ii = 0 for planar patches), rho_i the patch albedo.
///
/// Stopping test, the same for every iterative solver: the ERROR, not just the residual.
/// With the relative residual
///     r(B) = max_{i,c} |E + rho F B - B|_{i,c} / max_{i,c} |E|_{i,c}
/// the error is B* - B = (I - rho F)^-1 (E + rho F B - B), and for q = ||rho F||_inf < 1 the
/// Neumann series gives ||(I - rho F)^-1||_inf <= 1 / (1 - q), so the relative error
///     ||B* - B||_inf / ||B||_inf <= r(B) max|E| / ((1 - q) max|B|) =: error_bound
/// and the solvers stop when error_bound <= tolerance. q (stop_contraction) is that norm
/// bound, max_i max_c rho_ic sum_j F_ij; where it is >= 1 (row sums above 1, analytic or
/// hemicube form factors) the power-iteration estimate of the spectral radius stands in: an
/// estimate of the asymptotic amplification, not a bound.
/// Closed box, uniform rho and E (scenes/stress/STIFF-CASES.md RAD-6), row sums 1, so q = rho: Jacobi from
/// B^0 = E has B^k = E (1 - rho^(k+1)) / (1 - rho) and r(B^k) = rho^(k+1), so
///     error_bound = rho^(k+1) / (1 - rho^(k+1)) = |B* - B^k| / B^k   (the bound is exact),
/// and it stops after k = ceil(ln(tol / (1 + tol)) / ln rho) - 1 updates. The residual alone
/// would be 1 - rho times smaller than the error relative to E (1e-3 at rho = 0.999): a
/// residual test says nothing about the error unless scaled by 1 / (1 - q). `iterations`
/// counts updates (Jacobi), sweeps (Gauss-Seidel) or shots (Southwell), never the initial
/// guess. Southwell's residual is its unshot radiosity, so its test is the same bound.
///
/// - jacobi: B^{k+1} = E + rho F B^k. Its residual is B^{k+1} - B^k, so each iteration costs
///   one matrix-vector product.
/// - gauss-seidel: in-place sweeps i = 0..N-1 with the newest B_j. The residual needs one
///   extra matrix-vector product per sweep (2 products per sweep in all).
/// - southwell: progressive refinement (Cohen, Chen, Wallace, Greenberg, SIGGRAPH 1988):
///   shoot the patch with the most unshot power A_k |dB_k|; the unshot radiosity dB IS the
///   residual E + rho F B - B (invariant), so the test is exact and O(N) per shot. The
///   ambient term for display (same paper, section 4): ambient = R sum_j A_j dB_j / sum A,
///   R = 1 / (1 - sum_j A_j rho_j / sum A); shown as B_i + rho_i ambient.
/// - direct: Eigen's partial-pivot LU of I - diag(rho) F per channel: the exact answer of
///   the discrete system to rounding; singular when the reciprocal condition estimate is
///   below min_rcond.
///
/// Non-convergence is detected, never looped on (RAD-9): every `window` iterations the
/// observed per-iteration residual ratio q = (r_k / r_{k-window})^(1/window) is checked:
/// q >= 1 - stall_margin means the residual does not decrease (spectral radius >= 1: rho = 1
/// in a closed enclosure is singular) -> singular; a predicted total k + ln(tol/r_k)/ln q
/// beyond max_iterations -> max_iterations (stopped early, the prediction reported); any
/// non-finite B -> non_finite. Accumulation is in double throughout, unless the system's
/// `precision` is float (the radiosity knob, core/math/precision.h): then every product with F,
/// every update of B and the direct solver's LU run in float32, B is held in float32, and only
/// the stopping test's bookkeeping (residual norms, error bound) stays in double.

#include "core/math/precision.h"
#include "core/math/vec.h"

#include <cstdint>
#include <string>
#include <vector>

namespace cl::radiosity {

enum class SolverKind { jacobi, gauss_seidel, southwell, direct };

struct System {
    int n = 0;
    std::vector<double> F; ///< n x n, row-major, F[i*n + j]
    std::vector<double> area;
    std::vector<Rgb> rho;
    std::vector<Rgb> emission;            ///< exitance E, W/m^2
    Precision precision = Precision::f64; ///< of the products with F and the updates of B
};

struct SolveOptions {
    SolverKind kind = SolverKind::gauss_seidel;
    double tolerance = 1e-6;
    int64_t max_iterations = 100000;
};

enum class SolveStatus { converged, max_iterations, singular, non_finite };

struct SolveResult {
    std::vector<Rgb> B;
    std::vector<Rgb> ambient_display; ///< southwell: rho_i * ambient per patch; else zeros
    SolveStatus status = SolveStatus::converged;
    int64_t iterations = 0;
    double residual = 0.0;       ///< relative residual r(B) of the returned B (recomputed)
    std::vector<double> history; ///< r after each iteration (history[0]: the initial guess)
    double rate = 0.0;           ///< observed residual ratio per iteration at the end (0: n.a.)
    double predicted_iterations = 0.0; ///< when stopped early: the predicted total
    double contraction = 0.0;          ///< q of the stopping test (stop_contraction)
    double error_bound = 0.0;          ///< relative error bound of B: r max|E| / ((1 - q) max|B|)
    std::string message;               ///< why it did not converge, in words
};

/// (F B)_i: row i of the form factors applied to B, summed in j order (in sys.precision).
Rgb row_product(const System& sys, int i, const std::vector<Rgb>& B);

/// E_i + rho_i (F B)_i: patch i's update (Jacobi, Gauss-Seidel, bounce k), in sys.precision.
Rgb updated(const System& sys, int i, const std::vector<Rgb>& B);

/// The relative residual r(B) defined above (0 when E = 0 and B = 0).
double relative_residual(const System& sys, const std::vector<Rgb>& B);

/// ||diag(rho) F||_inf = max_i max_c rho_ic sum_j F_ij: an upper bound of the spectral radius.
double spectral_radius_bound(const System& sys);

/// Power-iteration estimate of the spectral radius of diag(max_c rho) F (`steps` products).
double spectral_radius_power(const System& sys, int steps);

/// q of the stopping test: ||diag(rho) F||_inf when it is < 1, else spectral_radius_power.
double stop_contraction(const System& sys);

SolveResult solve(const System& sys, const SolveOptions& options);

const char* solver_name(SolverKind kind);
const char* status_name(SolveStatus status);

} // namespace cl::radiosity
