// The four solvers on systems with closed-form answers (scenes/stress/STIFF-CASES.md RAD-6 .. RAD-9): the
// furnace box B = E/(1 - rho), the cube with only its top emitting (solved here exactly
// from the C-11 / C-14 factors), iteration counts against the spectral radius, the open
// two-square system, and rho = 1 reported as singular in bounded time.

#include "core/base/timing.h"
#include "core/radiosity/form_factor.h"
#include "core/radiosity/solver.h"
#include "tests/radiosity/howell.h"

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

namespace cl {
namespace {

using namespace cl::radiosity;
using namespace cl::testing;

constexpr SolverKind all_solvers[] = {SolverKind::jacobi, SolverKind::gauss_seidel,
                                      SolverKind::southwell, SolverKind::direct};

/// The unit cube with the exact factors: faces (0,1), (2,3), (4,5) are opposite pairs.
System cube_system(double rho, const Rgb& e_top, const Rgb& e_rest) {
    System s;
    s.n = 6;
    s.F.assign(36, 0.0);
    const double fo = double(cube_opposite()), fa = double(cube_adjacent());
    for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j)
            if (i != j) s.F[size_t(i * 6 + j)] = (i / 2 == j / 2) ? fo : fa;
    s.area.assign(6, 1.0);
    s.rho.assign(6, Rgb(rho));
    s.emission.assign(6, e_rest);
    s.emission[0] = e_top; // face 0 is "the top"
    return s;
}

SolveResult run(const System& s, SolverKind k, double tol, int64_t max_it = 100000) {
    SolveOptions o;
    o.kind = k;
    o.tolerance = tol;
    o.max_iterations = max_it;
    return solve(s, o);
}

// Error bound used by the furnace and top-emitter tests. For B = E + rho F B with row sums of
// F equal to 1 (to 1e-15), ||(I - rho F)^-1||_inf = 1/(1 - rho), so the returned B (relative
// residual r <= tol, i.e. |E + rho F B - B| <= tol max|E|) is within tol max|E| / (1 - rho)
// of the exact solution. Rounding adds ~n eps |B| per product, compounded over the iterations
// by 1/(1 - rho): 64 * 2^-53 |B| / (1 - rho) covers it with margin for n = 6.
double solver_bound(double tol, double e_max, double rho, double b_max) {
    return (tol * e_max + 64 * 1.1e-16 * b_max) / (1.0 - rho);
}
constexpr double solve_tolerance = 1e-10;

TEST(Furnace, ClosedBoxGivesEOverOneMinusRho) {
    // RAD-6: every face emits E = 1 and has albedo rho; F rows sum to 1, so B = E/(1 - rho).
    for (double rho : {0.5, 0.9, 0.99, 0.999}) {
        const System s = cube_system(rho, Rgb(1.0), Rgb(1.0));
        const double exact = 1.0 / (1.0 - rho);
        const double bound = solver_bound(solve_tolerance, 1.0, rho, exact);
        for (SolverKind k : all_solvers) {
            const SolveResult r = run(s, k, solve_tolerance);
            ASSERT_EQ(r.status, SolveStatus::converged) << solver_name(k) << " " << r.message;
            for (const Rgb& b : r.B)
                EXPECT_NEAR(b.x, exact, bound) << solver_name(k) << " rho " << rho;
            EXPECT_LE(r.residual, solve_tolerance * 1.0001) << solver_name(k);
        }
        // Can fail: a 1% brighter emission is far outside the bound.
        System brighter = cube_system(rho, Rgb(1.01), Rgb(1.01));
        const SolveResult r = run(brighter, SolverKind::direct, solve_tolerance);
        EXPECT_GT(std::fabs(r.B[0].x - exact), bound);
    }
}

TEST(Furnace, JacobiIterationsMatchTheSpectralRadius) {
    // RAD-6: Jacobi from B0 = E has relative residual rho^(k+1) after k updates and error
    // bound rho^(k+1) / (1 - rho^(k+1)) (solver.h, exact here), so it stops at
    // k = ceil(ln(tol / (1 + tol)) / ln rho) - 1: 19, 131, 1374, 13808 for tol = 1e-6. Exact
    // equality: that quotient is not within 1e-3 of an integer for these rho (checked), so
    // rounding of the residual (1e-15 relative) cannot move the count.
    constexpr double tol = 1e-6;
    for (double rho : {0.5, 0.9, 0.99, 0.999}) {
        const double q = std::log(tol / (1.0 + tol)) / std::log(rho);
        ASSERT_GT(std::fabs(q - std::round(q)), 1e-3);
        const int64_t predicted = int64_t(std::ceil(q)) - 1;
        const SolveResult r = run(cube_system(rho, Rgb(1.0), Rgb(1.0)), SolverKind::jacobi, tol);
        EXPECT_EQ(r.iterations, predicted) << "rho " << rho;
        // The observed rate is the spectral radius rho (F row-stochastic): to rounding.
        EXPECT_NEAR(r.rate, rho, 1e-9) << "rho " << rho;
        // Can fail: the prediction for a 1% larger albedo is a different count.
        const double q2 = std::log(tol / (1.0 + tol)) / std::log(std::min(0.9999, rho * 1.01));
        EXPECT_NE(int64_t(std::ceil(q2)) - 1, r.iterations);
    }
}

TEST(StopRule, ErrorNotResidualIsBelowTheTolerance) {
    // A dark emitter (rho 0, E = 1) whose light reaches a 99.9% pair of plates through a small
    // factor: B_1, B_2 ~ 0.5 while max|B| = 1, and the pair's contraction q = 0.999 * 0.999 ~
    // 0.998 amplifies a residual r into an error ~ r / (1 - q) = 500 r. A residual test at 1e-6
    // stops with an error ~5e-4 (checked below by plain Jacobi); the error-bound test
    // (solver.h) must give |B - B*| / max|B*| <= tol for every iterative solver.
    System s;
    s.n = 3;
    s.F = {0.0,  1.0,   0.0,   // the emitter sees plate 1 only
           1e-3, 0.0,   0.999, // plate 1: a little back to the emitter, the rest to plate 2
           0.0,  0.999, 0.0};  // plate 2: plate 1 (0.001 escapes)
    s.area = {1.0, 1.0, 1.0};
    s.rho = {Rgb(0.0), Rgb(0.999), Rgb(0.999)};
    s.emission = {Rgb(1.0), Rgb(0.0), Rgb(0.0)};
    constexpr double tol = 1e-6;
    const SolveResult exact = run(s, SolverKind::direct, tol);
    double bmax = 0;
    for (const Rgb& b : exact.B)
        bmax = std::max(bmax, b.x);
    auto error_of = [&](const std::vector<Rgb>& B) {
        double e = 0;
        for (size_t i = 0; i < B.size(); ++i)
            e = std::max(e, std::fabs(B[i].x - exact.B[i].x));
        return e / bmax;
    };
    for (SolverKind k : {SolverKind::jacobi, SolverKind::gauss_seidel, SolverKind::southwell}) {
        const SolveResult r = run(s, k, tol);
        ASSERT_EQ(r.status, SolveStatus::converged) << solver_name(k) << " " << r.message;
        std::printf("%-12s %6lld iterations, residual %.2e, error bound %.2e, error %.2e, q %.6f\n",
                    solver_name(k), (long long)r.iterations, r.residual, r.error_bound,
                    error_of(r.B), r.contraction);
        EXPECT_LE(error_of(r.B), tol) << solver_name(k);
        EXPECT_LE(error_of(r.B), r.error_bound * 1.0001) << solver_name(k); // it is a bound
        EXPECT_LE(r.error_bound, tol) << solver_name(k);
    }
    // Can fail: Jacobi stopped by the residual alone misses the tolerance by ~500x.
    std::vector<Rgb> B = s.emission, next(3);
    for (int it = 0; it < 1000000; ++it) {
        double res = 0;
        for (int i = 0; i < 3; ++i) {
            Rgb g(0.0);
            for (int j = 0; j < 3; ++j)
                g += B[size_t(j)] * s.F[size_t(i * 3 + j)];
            next[size_t(i)] = s.emission[size_t(i)] + s.rho[size_t(i)] * g;
            res = std::max(res, std::fabs(next[size_t(i)].x - B[size_t(i)].x));
        }
        if (res <= tol) break;
        B.swap(next);
    }
    EXPECT_GT(error_of(B), 100 * tol);
}

TEST(Furnace, GaussSeidelRateMatchesItsIterationMatrix) {
    // Gauss-Seidel's error obeys e_{k+1} = M e_k with M = (I - L)^-1 U, rho F = L + U (strict
    // lower / upper parts). The observed residual ratio per sweep tends to the spectral radius
    // of M, computed here with Eigen. Tolerance 1%: the ratio is measured over the last
    // quarter of the run, where the second eigenvalue's share has decayed below 1%; a 1%
    // different radius (that of rho * 1.01) fails it. GS needs fewer sweeps than Jacobi.
    for (double rho : {0.5, 0.9, 0.99}) {
        const System s = cube_system(rho, Rgb(1.0), Rgb(1.0));
        Eigen::MatrixXd L = Eigen::MatrixXd::Zero(6, 6), U = Eigen::MatrixXd::Zero(6, 6);
        for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 6; ++j)
                (j < i ? L : U)(i, j) = rho * s.F[size_t(i * 6 + j)];
        const Eigen::MatrixXd M = (Eigen::MatrixXd::Identity(6, 6) - L).inverse() * U;
        const double radius = M.eigenvalues().cwiseAbs().maxCoeff();
        const SolveResult gs = run(s, SolverKind::gauss_seidel, 1e-12);
        const SolveResult jac = run(s, SolverKind::jacobi, 1e-12);
        std::printf("rho %.3f: GS radius %.6f observed %.6f sweeps %lld, Jacobi %lld\n", rho,
                    radius, gs.rate, (long long)gs.iterations, (long long)jac.iterations);
        EXPECT_NEAR(gs.rate / radius, 1.0, 1e-2) << "rho " << rho;
        EXPECT_LT(gs.iterations, jac.iterations);
        const Eigen::MatrixXd M2 =
            (Eigen::MatrixXd::Identity(6, 6) - 1.01 * L).inverse() * (1.01 * U);
        const double radius2 = M2.eigenvalues().cwiseAbs().maxCoeff();
        if (rho * 1.01 < 1.0) { // can fail: a 1% larger rho moves the rate off the radius
            EXPECT_GT(std::fabs(gs.rate / radius2 - 1.0), 1e-2);
        }
    }
}

/// RAD-7 exact: with only face 0 (top) emitting E = 1 and uniform rho, symmetry leaves three
/// unknowns, top T, bottom D (face 1) and side S (faces 2..5):
///   T = 1 + rho (Fo D + 4 Fa S)
///   D =     rho (Fo T + 4 Fa S)
///   S =     rho (Fa T + Fa D + Fo S + 2 Fa S)
/// solved by Cramer's rule in long double.
struct TopExact {
    long double T, D, S;
};
TopExact top_emitter_exact(long double rho) {
    const long double fo = cube_opposite(), fa = cube_adjacent();
    const long double a[3][3] = {{1, -rho * fo, -4 * rho * fa},
                                 {-rho * fo, 1, -4 * rho * fa},
                                 {-rho * fa, -rho * fa, 1 - rho * fo - 2 * rho * fa}};
    const long double b[3] = {1, 0, 0};
    auto det = [](const long double m[3][3]) {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    };
    const long double d = det(a);
    long double x[3];
    for (int c = 0; c < 3; ++c) {
        long double m[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                m[i][j] = j == c ? b[i] : a[i][j];
        x[c] = det(m) / d;
    }
    return {x[0], x[1], x[2]};
}

TEST(TopEmitter, EverySolverMatchesTheExactSixBySix) {
    for (double rho : {0.5, 0.9, 0.99}) {
        const TopExact ex = top_emitter_exact(rho);
        // Energy check of the derivation: sum A B (1 - rho) = sum A E = 1.
        EXPECT_NEAR(double((ex.T + ex.D + 4 * ex.S) * (1 - rho)), 1.0, 1e-14);
        const System s = cube_system(rho, Rgb(1.0), Rgb(0.0));
        const double bound = solver_bound(solve_tolerance, 1.0, rho, double(ex.T));
        for (SolverKind k : all_solvers) {
            const SolveResult r = run(s, k, solve_tolerance);
            ASSERT_EQ(r.status, SolveStatus::converged) << solver_name(k);
            EXPECT_NEAR(r.B[0].x, double(ex.T), bound) << solver_name(k) << " rho " << rho;
            EXPECT_NEAR(r.B[1].x, double(ex.D), bound) << solver_name(k) << " rho " << rho;
            for (int i = 2; i < 6; ++i)
                EXPECT_NEAR(r.B[size_t(i)].x, double(ex.S), bound) << solver_name(k);
            // The bottom-side difference (1e-4 relative at rho = 0.9, RAD-7) is resolved:
            // its sign and size agree with the exact solution to within 2 bounds.
            EXPECT_NEAR(r.B[1].x - r.B[2].x, double(ex.D - ex.S), 2 * bound) << solver_name(k);
        }
        // Can fail: a 1% brighter top moves every value by ~1%.
        const SolveResult r = run(cube_system(rho, Rgb(1.01), Rgb(0.0)), SolverKind::direct, 1e-12);
        EXPECT_GT(std::fabs(r.B[1].x - double(ex.D)), bound);
    }
}

TEST(OpenSystem, TwoFacingSquaresConvergeEvenAtAlbedoOne) {
    // RAD-8: B1 = E1 / (1 - rho^2 F^2), B2 = rho F B1, F = C-11(1, 1, 1); spectral radius
    // rho F < 0.2, so rho = 1 converges. Bound as above with 1/(1 - rho F) for 1/(1 - rho).
    const double F = double(cube_opposite());
    for (double rho : {0.5, 1.0}) {
        System s;
        s.n = 2;
        s.F = {0.0, F, F, 0.0};
        s.area = {1.0, 1.0};
        s.rho = {Rgb(rho), Rgb(rho)};
        s.emission = {Rgb(1.0), Rgb(0.0)};
        const double b1 = 1.0 / (1.0 - rho * rho * F * F), b2 = rho * F * b1;
        const double bound = (solve_tolerance + 64 * 1.1e-16 * b1) / (1.0 - rho * F);
        for (SolverKind k : all_solvers) {
            const SolveResult r = run(s, k, solve_tolerance);
            ASSERT_EQ(r.status, SolveStatus::converged) << solver_name(k);
            EXPECT_NEAR(r.B[0].x, b1, bound) << solver_name(k);
            EXPECT_NEAR(r.B[1].x, b2, bound) << solver_name(k);
            EXPECT_GT(std::fabs(1.01 * r.B[1].x - b2), bound); // can fail: 1% off
        }
    }
}

TEST(Singular, AlbedoOneInAClosedBoxIsReportedNotLooped) {
    // RAD-9: I - F is singular (Jacobi from B = E would grow as B_k = k + 1 forever). Every
    // row of rho F sums to 1 - O(1e-16), so the Collatz-Wielandt lower bound of the spectral
    // radius is >= 1 - 1e-9 and the iterative solvers refuse before iterating; the direct
    // solver sees a reciprocal condition ~1e-16 < 1e-12.
    const System s = cube_system(1.0, Rgb(1.0), Rgb(1.0));
    for (SolverKind k : all_solvers) {
        const SolveResult r = run(s, k, 1e-6);
        EXPECT_EQ(r.status, SolveStatus::singular) << solver_name(k) << ": " << r.message;
        EXPECT_LE(r.iterations, 1) << solver_name(k);
        EXPECT_FALSE(r.message.empty());
    }
    // Can fail: rho = 0.999 is not singular and converges.
    EXPECT_EQ(run(cube_system(0.999, Rgb(1.0), Rgb(1.0)), SolverKind::jacobi, 1e-6).status,
              SolveStatus::converged);
}

TEST(Singular, SlowConvergencePredictedBeyondTheCapStopsEarly) {
    // rho = 0.999 needs 13808 Jacobi updates (RAD-6); with max_iterations = 1000 the solver
    // stops at the first rate check (k = 72) and predicts the total: k + ln(tol/r_k)/ln q
    // with q = rho exactly gives ln(tol)/ln(rho) - 1 = 13807.6. Tolerance 1e-6 relative: q
    // is rho to ~1e-15, amplified by 1/ln(rho) ~ 1e3 in the prediction.
    const SolveResult r =
        run(cube_system(0.999, Rgb(1.0), Rgb(1.0)), SolverKind::jacobi, 1e-6, 1000);
    EXPECT_EQ(r.status, SolveStatus::max_iterations);
    EXPECT_EQ(r.iterations, 72); // the first rate check: 8 warm-up + one 64-wide window
    const double predicted = std::log(1e-6) / std::log(0.999) - 1.0;
    EXPECT_NEAR(r.predicted_iterations / predicted, 1.0, 1e-6);
    EXPECT_GT(std::fabs(r.predicted_iterations / (predicted * 1.01) - 1.0), 1e-6); // can fail
}

TEST(SolverTiming, TimeToOnePercentOnASmallClosedBox) {
    // Figures for the report (printed): a closed unit cube, 8 x 8 patches per face (384),
    // analytic form factors (no visibility needed inside a convex box), rho = 0.9, only the
    // top face emitting. The reference is the direct solve; each iterative solver is run
    // with tolerances 1e-1, 1e-2, ... until its max relative error is below 1%.
    constexpr int m = 8;
    std::vector<Polygon> patches;
    const Vec3 o[6] = {{0, 1, 0}, {0, 0, 0}, {0, 0, 0}, {1, 0, 0}, {0, 0, 0}, {0, 0, 1}};
    const Vec3 a[6] = {{1, 0, 0}, {0, 0, 1}, {0, 1, 0}, {0, 0, 1}, {1, 0, 0}, {0, 1, 0}};
    const Vec3 b[6] = {{0, 0, 1}, {1, 0, 0}, {0, 0, 1}, {0, 1, 0}, {0, 1, 0}, {1, 0, 0}};
    std::vector<int> face_of;
    for (int f = 0; f < 6; ++f)
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i) {
                patches.push_back(
                    make_parallelogram(o[f] + a[f] * (double(i) / m) + b[f] * (double(j) / m),
                                       a[f] * (1.0 / m), b[f] * (1.0 / m)));
                face_of.push_back(f);
            }
    System s;
    s.n = int(patches.size());
    s.F.assign(size_t(s.n) * size_t(s.n), 0.0);
    int64_t rays = 0;
    std::vector<std::vector<Vec3>> pts;
    for (const Polygon& p : patches)
        pts.push_back(sample_points(p, 4));
    for (int i = 0; i < s.n; ++i)
        for (int j = 0; j < s.n; ++j)
            if (face_of[size_t(i)] != face_of[size_t(j)])
                s.F[size_t(i * s.n + j)] =
                    patch_form_factor(patches[size_t(i)], pts[size_t(i)], patches[size_t(j)],
                                      pts[size_t(j)], FormFactorKind::analytic, {}, rays);
    s.area.assign(size_t(s.n), 1.0 / (m * m));
    s.rho.assign(size_t(s.n), Rgb(0.9));
    s.emission.assign(size_t(s.n), Rgb(0.0));
    for (int i = 0; i < m * m; ++i)
        s.emission[size_t(i)] = Rgb(1.0);
    Stopwatch clock;
    const SolveResult ref = run(s, SolverKind::direct, 1e-12);
    std::printf("direct: %.4f s (exact discrete answer)\n", clock.wall_seconds());
    ASSERT_EQ(ref.status, SolveStatus::converged);
    for (SolverKind k : {SolverKind::jacobi, SolverKind::gauss_seidel, SolverKind::southwell}) {
        bool reached = false;
        for (double tol = 1e-1; tol > 1e-9 && !reached; tol /= 10) {
            clock.restart();
            const SolveResult r = run(s, k, tol);
            const double t = clock.wall_seconds();
            double err = 0.0;
            for (int i = 0; i < s.n; ++i)
                err = std::max(err, std::fabs(r.B[size_t(i)].x - ref.B[size_t(i)].x) /
                                        ref.B[size_t(i)].x);
            if (err <= 1e-2) {
                reached = true;
                std::printf("%-12s 1%% reached at tolerance %.0e: %lld iterations, %.5f s, max rel "
                            "error %.2e\n",
                            solver_name(k), tol, (long long)r.iterations, t, err);
            }
        }
        EXPECT_TRUE(reached) << solver_name(k);
    }
}

} // namespace
} // namespace cl

namespace cl {
namespace {

using namespace cl::radiosity;

// The `precision` knob's solver (solver.h): under float every product with F, every update of B
// and the direct LU run in float32. At rho = 0.5 the furnace box still converges to float32's
// accuracy; at rho = 0.999 the error bound asks a residual of tol (1 - rho) = 1e-13, 1e6 times
// below float32's rounding of B (2^-24 = 6e-8): the iterative solvers must say they stalled,
// never claim convergence, while double converges.
TEST(Precision, FloatSolverConvergesToFloatAccuracyAndReportsItsFloor) {
    constexpr double u_float = 5.96e-8; // 2^-24
    for (SolverKind k : all_solvers) {
        System s = cube_system(0.5, Rgb(1.0), Rgb(1.0));
        s.precision = Precision::f32;
        const SolveResult r = run(s, k, 1e-5);
        ASSERT_EQ(r.status, SolveStatus::converged) << solver_name(k) << " " << r.message;
        // As solver_bound, with float32's unit roundoff for double's: 64 u |B| / (1 - rho).
        const double bound = (1e-5 + 64 * u_float * 2.0) / 0.5;
        for (const Rgb& b : r.B)
            EXPECT_NEAR(b.x, 2.0, bound) << solver_name(k);
        // Bit for bit float32 values: B is held in float.
        EXPECT_EQ(r.B[0].x, double(float(r.B[0].x))) << solver_name(k);
    }
    for (SolverKind k : {SolverKind::jacobi, SolverKind::gauss_seidel}) {
        System s = cube_system(0.999, Rgb(1.0), Rgb(1.0));
        EXPECT_EQ(run(s, k, 1e-10).status, SolveStatus::converged) << solver_name(k);
        s.precision = Precision::f32;
        const SolveResult r = run(s, k, 1e-10);
        EXPECT_NE(r.status, SolveStatus::converged) << solver_name(k) << " " << r.message;
        EXPECT_FALSE(r.message.empty()) << solver_name(k);
    }
}

} // namespace
} // namespace cl
