// Form factors against Howell's catalogue (scenes/stress/STIFF-CASES.md RAD-1 .. RAD-5): Lambert's contour
// formula at a point, the analytic and ray-cast patch-to-patch factors, reciprocity and the
// row sums of a closed cube. Every expected value is computed here from the closed form.

#include "core/radiosity/form_factor.h"
#include "core/radiosity/hemicube.h"
#include "tests/radiosity/howell.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numbers>
#include <vector>

namespace cl {
namespace {

using namespace cl::radiosity;
using namespace cl::testing;

/// Unit-normal +z rectangle a x b at z = 0, and the opposed one at z = c facing -z.
Polygon floor_rect(double a, double b) {
    return make_parallelogram({0, 0, 0}, {a, 0, 0}, {0, b, 0});
}
Polygon ceiling_rect(double a, double b, double c) {
    return make_parallelogram({0, 0, c}, {0, b, 0}, {a, 0, 0});
}
/// Perpendicular pair with the common edge [0, l] on the x axis: plate 1 in z = 0 (y in
/// [0, w], facing +z), plate 2 in y = 0 (z in [0, h], facing +y).
Polygon plate1(double l, double w) {
    return make_parallelogram({0, 0, 0}, {l, 0, 0}, {0, w, 0});
}
Polygon plate2(double l, double h) {
    return make_parallelogram({0, 0, 0}, {0, 0, h}, {l, 0, 0});
}

double ff(const Polygon& a, const Polygon& b, FormFactorKind kind, int samples) {
    int64_t rays = 0;
    return patch_form_factor(a, sample_points(a, samples), b, sample_points(b, samples), kind,
                             Visibility{}, rays);
}

double rel(double ours, long double exact) {
    return double(std::fabs(ours - exact) / exact);
}

// ---- Lambert's contour formula at a point --------------------------------------------

// RAD-4: a differential area on the axis of a disk, F = r^2/(r^2 + h^2). The disk is a
// regular N-gon inscribed in it; the N-gon contains the disk of its inradius r cos(pi/N), and
// F grows with the target set, so F(N-gon) lies in [F(r cos(pi/N)), F(r)], a rigorous
// bracket. Widened by rounding: the contour sum has ~4N terms of size <= 2 pi/N each, so its
// rounding is below 4N * 2^-53 * (sum of |terms|) <= 1e-13 relative for N = 256.
constexpr double contour_rounding = 1e-13;

double point_to_ngon(const Vec3& x, const Vec3& n, double r, double z, int sides) {
    // F is additive over the N triangles of a fan from the centre (a partition of the N-gon).
    double sum = 0.0;
    const Vec3 c(0, 0, z);
    for (int k = 0; k < sides; ++k) {
        const double a0 = 2.0 * std::numbers::pi * k / sides;
        const double a1 = 2.0 * std::numbers::pi * (k + 1) / sides;
        // Clockwise seen from above = counter-clockwise seen from below (front faces -z).
        const Polygon t = make_triangle(c, {r * std::cos(a1), r * std::sin(a1), z},
                                        {r * std::cos(a0), r * std::sin(a0), z});
        sum += point_to_polygon(x, n, t);
    }
    return sum;
}

TEST(ContourFormula, PointToDiskOnAxisIsBracketedByTheInscribedPolygon) {
    constexpr int sides = 256;
    for (double h : {0.01, 1.0, 1e4}) {
        const double f = point_to_ngon({0, 0, 0}, {0, 0, 1}, 1.0, h, sides);
        const double lo = double(point_to_disk(std::cos(std::numbers::pi / sides), h));
        const double hi = double(point_to_disk(1.0, h));
        EXPECT_GE(f, lo * (1 - contour_rounding)) << "h = " << h;
        EXPECT_LE(f, hi * (1 + contour_rounding)) << "h = " << h;
    }
    // Can fail: a disk 1% larger is outside the bracket (F changes by ~2% r^2/(r^2+h^2)... at
    // h = 1: 0.5 -> 0.50497, far beyond the bracket width 0.5 * (pi/256)^2 = 7.5e-5).
    const double f = point_to_ngon({0, 0, 0}, {0, 0, 1}, 1.01, 1.0, sides);
    EXPECT_GT(f, double(point_to_disk(1.0, 1.0)) * (1 + contour_rounding));
}

// RAD-1: far squares, where the closed form loses all digits in double (X = 1e-4 gives 0).
// The contour formula at the centre point of a unit square at distance c = 1/X, compared
// with the series of the on-axis point-to-square factor: F = (1/pi) 4 atan(...) expands as
// A/(pi c^2) (1 - ...); for the point the leading term is X^2/pi and the next is O(X^4):
// at X = 1e-4, X^4/X^2 = 1e-8, so 1e-7 relative holds the truncation with margin and a 1%
// error (the hemicube-style failure of the closed form) is 1e5 times larger.
constexpr double far_series_tolerance = 1e-7;

TEST(ContourFormula, FarSquareKeepsItsDigits) {
    const double X = 1e-4, c = 1.0 / X;
    const Polygon sq = make_parallelogram({-0.5, -0.5, c}, {0, 1, 0}, {1, 0, 0});
    const double f = point_to_polygon({0, 0, 0}, {0, 0, 1}, sq);
    const double series = X * X / std::numbers::pi;
    EXPECT_NEAR(f / series, 1.0, far_series_tolerance);
    EXPECT_GT(std::fabs(f * 1.01 / series - 1.0), far_series_tolerance); // can fail
}

TEST(ContourFormula, BackFacingAndBelowHorizonGiveZero) {
    const Polygon up = floor_rect(1, 1);                             // faces +z at z = 0
    EXPECT_EQ(point_to_polygon({0.5, 0.5, -1}, {0, 0, 1}, up), 0.0); // seen from behind
    const Polygon below = make_parallelogram({0, 0, -2}, {0, 1, 0}, {1, 0, 0});
    EXPECT_EQ(point_to_polygon({0.5, 0.5, 0}, {0, 0, 1}, below), 0.0);
}

// ---- patch to patch: the analytic method ---------------------------------------------
// The outer integral is the midpoint rule on an m x m grid: error O(m^-2) (measured: 5.9e-4
// at m = 16 and 1.47e-4 at m = 32 on the opposed unit squares, the factor 4 of a second-order
// rule). Two tolerances at m = 32:
// - separated patches (separation or width >= half the size): measured <= 3.1e-4, allowed
//   5e-4; a 1% change of the geometry (separation 1.01) moves F by ~1e-2 and fails;
// - near patches (separation 0.1, strips of width 0.1 and 0.01 along the common edge, the
//   RAD-5 cases): the integrand varies on the scale of the gap, so the rule is coarser there:
//   measured <= 2.6e-3, allowed 5e-3 (RAD-5 asks for 1% of C-14); a factor 1% too large fails.
constexpr int fine_samples = 1024;
constexpr double analytic_tolerance = 5e-4;
constexpr double analytic_near_tolerance = 5e-3;

TEST(AnalyticFormFactor, ParallelOpposedRectanglesMatchC11) {
    struct Case {
        double a, b, c, tol;
    };
    for (const Case k : {Case{1, 1, 1, analytic_tolerance}, Case{1, 1, 0.5, analytic_tolerance},
                         Case{1, 1, 0.1, analytic_near_tolerance},
                         Case{2, 1, 1, analytic_tolerance}, Case{1, 1, 2, analytic_tolerance}}) {
        const double f = ff(floor_rect(k.a, k.b), ceiling_rect(k.a, k.b, k.c),
                            FormFactorKind::analytic, fine_samples);
        const long double exact = howell_c11(k.a, k.b, k.c);
        std::printf("C-11 a=%g b=%g c=%g: exact %.12Lf analytic %.12f rel %.2e\n", k.a, k.b, k.c,
                    exact, f, rel(f, exact));
        EXPECT_LT(rel(f, exact), k.tol);
        if (k.tol == analytic_near_tolerance) { // can fail: 1% too large
            EXPECT_GT(rel(1.01 * f, exact), k.tol);
        }
    }
    // Can fail: separation 1.01 against the C-11 value at 1.
    const double moved =
        ff(floor_rect(1, 1), ceiling_rect(1, 1, 1.01), FormFactorKind::analytic, fine_samples);
    EXPECT_GT(rel(moved, howell_c11(1, 1, 1)), analytic_tolerance);
}

TEST(AnalyticFormFactor, PerpendicularRectanglesMatchC14) {
    struct Case {
        double l, w, h, tol;
    };
    for (const Case k :
         {Case{1, 1, 1, analytic_tolerance}, Case{1, 0.1, 1, analytic_near_tolerance},
          Case{1, 0.01, 1, analytic_near_tolerance}, Case{2, 1, 0.5, analytic_tolerance}}) {
        const double f =
            ff(plate1(k.l, k.w), plate2(k.l, k.h), FormFactorKind::analytic, fine_samples);
        const long double exact = howell_c14(k.l, k.w, k.h);
        std::printf("C-14 l=%g w=%g h=%g: exact %.12Lf analytic %.12f rel %.2e\n", k.l, k.w, k.h,
                    exact, f, rel(f, exact));
        EXPECT_LT(rel(f, exact), k.tol);
        if (k.tol == analytic_near_tolerance) {
            EXPECT_GT(rel(1.01 * f, exact), k.tol); // can fail
        }
    }
    const double wider = ff(plate1(1, 1.01), plate2(1, 1), FormFactorKind::analytic, fine_samples);
    EXPECT_GT(rel(wider, howell_c14(1, 1, 1)), analytic_tolerance); // can fail
}

// C-41 coaxial disks: the outer integral over disk 1 by a polar midpoint rule (nr rings x
// na sectors, each point weighted by its cell area), the inner by the contour formula to a
// 256-gon inscribed in disk 2. Bracket as in the point test: the result lies between C-41
// with r2 cos(pi/256) and with r2, widened by the quadrature error (measured 3e-6 relative
// at nr = na = 64; 5e-5 allowed).
constexpr double disk_quadrature_tolerance = 5e-5;

TEST(AnalyticFormFactor, CoaxialDisksMatchC41) {
    constexpr int sides = 256, nr = 64, na = 64;
    struct Case {
        double r1, r2, h;
    };
    for (const Case k : {Case{1, 1, 1}, Case{0.5, 1, 0.5}, Case{1, 2, 3}}) {
        double sum = 0.0;
        for (int i = 0; i < nr; ++i)
            for (int j = 0; j < na; ++j) {
                const double r = k.r1 * (i + 0.5) / nr;
                const double a = 2 * std::numbers::pi * (j + 0.5) / na;
                const double cell = k.r1 / nr * r * 2 * std::numbers::pi / na;
                sum += cell * point_to_ngon({r * std::cos(a), r * std::sin(a), 0}, {0, 0, 1}, k.r2,
                                            k.h, sides);
            }
        const double f = sum / (std::numbers::pi * k.r1 * k.r1);
        const double lo = double(howell_c41(k.r1, k.r2 * std::cos(std::numbers::pi / sides), k.h));
        const double hi = double(howell_c41(k.r1, k.r2, k.h));
        std::printf("C-41 r1=%g r2=%g h=%g: exact %.12f ours %.12f rel %.2e\n", k.r1, k.r2, k.h, hi,
                    f, rel(f, hi));
        EXPECT_GE(f, lo * (1 - disk_quadrature_tolerance));
        EXPECT_LE(f, hi * (1 + disk_quadrature_tolerance));
    }
}

// ---- reciprocity and the closed cube (RAD-3) ---------------------------------------------

/// The six inner faces of the unit cube [0,1]^3, normals pointing in.
std::vector<Polygon> cube_faces() {
    return {
        make_parallelogram({0, 0, 0}, {0, 0, 1}, {1, 0, 0}), // floor, +y
        make_parallelogram({0, 1, 0}, {1, 0, 0}, {0, 0, 1}), // ceiling, -y
        make_parallelogram({0, 0, 0}, {0, 1, 0}, {0, 0, 1}), // x = 0, +x
        make_parallelogram({1, 0, 0}, {0, 0, 1}, {0, 1, 0}), // x = 1, -x
        make_parallelogram({0, 0, 0}, {1, 0, 0}, {0, 1, 0}), // z = 0, +z
        make_parallelogram({0, 0, 1}, {0, 1, 0}, {1, 0, 0}), // z = 1, -z
    };
}

TEST(AnalyticFormFactor, CubeRowSumsAreOne) {
    // RAD-3: F_o + 4 F_a = 1 to 15 digits in the closed forms; each of our 5 nonzero terms
    // carries the midpoint error above (<= 5e-4 relative of ~0.2), so the row sum is within
    // 5 * 0.2 * 5e-4 = 5e-4 of 1; RAD-5 asks for 1e-3 of a hemicube.
    const auto faces = cube_faces();
    for (size_t i = 0; i < faces.size(); ++i) {
        double sum = 0.0;
        for (size_t j = 0; j < faces.size(); ++j)
            if (i != j) sum += ff(faces[i], faces[j], FormFactorKind::analytic, fine_samples);
        EXPECT_NEAR(sum, 1.0, 5 * 0.2 * analytic_tolerance) << "face " << i;
    }
    const long double closed = cube_opposite() + 4 * cube_adjacent();
    EXPECT_NEAR(double(closed), 1.0, 1e-14); // the closed forms themselves (RAD-3: 15 digits)
}

TEST(AnalyticFormFactor, ReciprocityOfUnequalPatches) {
    // A_1 F_12 = A_2 F_21 for a thin strip next to a square (RAD-5's strip w = 0.1): both
    // directions are computed independently. From the strip the 32 x 32 points resolve the
    // square well (error 1e-3, above); from the square the points (spacing 1/32) are coarse
    // next to the 0.1-wide strip: measured 5.5e-3. RAD-5 asks for reciprocity within 1%,
    // which is the tolerance; a 2% area error breaks it.
    const Polygon strip = plate1(1, 0.1), square = plate2(1, 1);
    const double f12 = ff(strip, square, FormFactorKind::analytic, fine_samples);
    const double f21 = ff(square, strip, FormFactorKind::analytic, fine_samples);
    const double t12 = strip.area * f12, t21 = square.area * f21;
    constexpr double reciprocity_tolerance = 1e-2;
    EXPECT_NEAR(t12 / t21, 1.0, reciprocity_tolerance);
    EXPECT_GT(std::fabs(1.02 * t12 / t21 - 1.0), reciprocity_tolerance); // can fail
}

// ---- patch to patch: the ray-cast method (Wallace disk kernel) ------------------------------
// Its bias for well-separated patches: each of the n source points stands for a disk of area
// dA = A_j/n, and dA/(pi r^2 + dA) underestimates dA/(pi r^2) by the factor
// 1/(1 + dA/(pi r^2)), i.e. relatively by about dA/(pi r^2) <= (1/n)/(pi c^2) for unit squares
// at separation c >= 1 (r >= c): 1.2e-3 at n = 256. With the midpoint error of the double
// sum (measured 1e-5) a tolerance of 2e-3 holds; the perpendicular pair (touching) is the
// RAD-5 case where the kernel is biased by far more, reported (printed), not hidden.
constexpr int raycast_samples = 256;
constexpr double raycast_far_tolerance = 2e-3;

TEST(RaycastFormFactor, SeparatedSquaresWithinTheDiskKernelBias) {
    for (double c : {1.0, 2.0}) {
        const double f =
            ff(floor_rect(1, 1), ceiling_rect(1, 1, c), FormFactorKind::raycast, raycast_samples);
        const long double exact = howell_c11(1, 1, c);
        std::printf("raycast C-11 c=%g: exact %.9Lf raycast %.9f rel %.2e\n", c, exact, f,
                    rel(f, exact));
        EXPECT_LT(rel(f, exact), raycast_far_tolerance);
    }
    const double moved =
        ff(floor_rect(1, 1), ceiling_rect(1, 1, 1.01), FormFactorKind::raycast, raycast_samples);
    EXPECT_GT(rel(moved, howell_c11(1, 1, 1)), raycast_far_tolerance); // can fail
}

TEST(RaycastFormFactor, ErrorsAgainstClosedFormsPerSampleCount) {
    // The figures of the report: relative error of each method against C-11 / C-14 at the
    // unit cube's two configurations, per sample count. Asserted: from 4 samples on, the
    // analytic method is more accurate than the ray-cast one on the touching pair (RAD-5).
    // (At 1 sample both are one-point rules and their errors are incomparable accidents.)
    for (int n : {1, 4, 16, 64, 256}) {
        const double ro = ff(floor_rect(1, 1), ceiling_rect(1, 1, 1), FormFactorKind::raycast, n);
        const double ra = ff(plate1(1, 1), plate2(1, 1), FormFactorKind::raycast, n);
        const double ao = ff(floor_rect(1, 1), ceiling_rect(1, 1, 1), FormFactorKind::analytic, n);
        const double aa = ff(plate1(1, 1), plate2(1, 1), FormFactorKind::analytic, n);
        const double e_ro = rel(ro, cube_opposite()), e_ra = rel(ra, cube_adjacent());
        const double e_ao = rel(ao, cube_opposite()), e_aa = rel(aa, cube_adjacent());
        std::printf("samples %4d: opposite raycast %.2e analytic %.2e | adjacent raycast %.2e "
                    "analytic %.2e\n",
                    n, e_ro, e_ao, e_ra, e_aa);
        if (n >= 4) {
            EXPECT_LE(e_aa, e_ra) << n;
        }
    }
}

// ---- hemicube ------------------------------------------------------------------------------

/// Hemicube F from point x (normal n) to polygon p alone.
double hemicube_point(int res, const Vec3& x, const Vec3& n, const Polygon& p) {
    Hemicube hc(res);
    std::vector<double> row(1, 0.0);
    hc.accumulate(x, n, {p}, {0}, -1, {1}, 1.0, row);
    return row[0];
}

TEST(HemicubeFormFactor, DeltaTableSumsToOne) {
    // The table is a midpoint rule of the hemisphere's projected solid angle (exactly 1):
    // second order, measured sum - 1 = 1.32e-4 at res 64 and 8.3e-6 at 256 (x 1/16 for x4
    // res). Allowed: 2e-4 at 64 and 1.5e-5 at 256; the 64 table fails the 256 bound.
    const double s64 = Hemicube(64).table_sum(), s256 = Hemicube(256).table_sum();
    std::printf("hemicube table sums: 64 -> %.9f, 256 -> %.9f\n", s64, s256);
    EXPECT_NEAR(s64, 1.0, 2e-4);
    EXPECT_NEAR(s256, 1.0, 1.5e-5);
    EXPECT_GT(std::fabs(s64 - 1.0), 1.5e-5); // can fail: the coarse table misses the fine bound
}

TEST(HemicubeFormFactor, PointFactorsAgainstTheContourFormula) {
    // The contour formula is exact at a point; the hemicube's error is aliasing at the
    // polygon's projected edges: pixels whose centres fall inside count whole. The error is
    // at most the delta factors of the edge pixels: a polygon k pixels across has ~4k edge
    // pixels of k^2, each off by up to half its area, so the relative error is up to ~2/k.
    // Large polygons (k ~ 100 at res 256: the square above, the touching perpendicular
    // square): measured <= 1.6e-3, allowed 5e-3, and a 1% error fails. The small far square
    // (0.5 m at 3.7 m, k ~ 17): measured 3.6e-2, bound 2/k = 0.12, allowed 0.1, and a 20%
    // error fails. The error falls with resolution (res 64 is worse in every case).
    struct Case {
        Vec3 x, n;
        Polygon p;
        const char* what;
        double tol, fail;
    };
    const Case cases[] = {
        {{0.5, 0.5, 0}, {0, 0, 1}, ceiling_rect(1, 1, 1), "opposed square, c = 1", 5e-3, 1.01},
        {{0.5, 0.5, 0},
         {0, 0, 1},
         plate2(1, 1),
         "perpendicular square sharing an edge",
         5e-3,
         1.01},
        {{0.37, 0.61, 0},
         {0, 0, 1},
         make_parallelogram({2, 1, 3}, {0, 0.5, 0}, {0.5, 0, 0}),
         "small square off axis",
         0.1,
         1.2},
    };
    for (const Case& c : cases) {
        const double exact = point_to_polygon(c.x, c.n, c.p);
        const double h256 = hemicube_point(256, c.x, c.n, c.p);
        const double h64 = hemicube_point(64, c.x, c.n, c.p);
        std::printf("hemicube %-38s exact %.6f res64 %.2e res256 %.2e\n", c.what, exact,
                    rel(h64, exact), rel(h256, exact));
        EXPECT_LT(rel(h256, exact), c.tol) << c.what;
        EXPECT_LT(rel(h256, exact), rel(h64, exact)) << c.what;
        EXPECT_GT(rel(c.fail * h256, exact), c.tol) << c.what; // can fail
    }
}

TEST(HemicubeFormFactor, OccluderHidesWhatIsBehindIt) {
    // A large square between x and the target takes every pixel of the target: F = 0 (no
    // tolerance needed: depth decides per pixel), and the occluder gets the target's factor
    // plus its own excess. A back-facing occluder hides too but receives nothing.
    Hemicube hc(64);
    const Polygon target = ceiling_rect(1, 1, 2);
    const Polygon blocker = make_parallelogram({-1, -1, 1}, {0, 3, 0}, {3, 0, 0}); // faces -z
    std::vector<double> row(2, 0.0);
    hc.accumulate({0.5, 0.5, 0}, {0, 0, 1}, {target, blocker}, {0, 1}, -1, {1, 2}, 1.0, row);
    EXPECT_EQ(row[0], 0.0);
    EXPECT_GT(row[1], hemicube_point(64, {0.5, 0.5, 0}, {0, 0, 1}, target));
    const Polygon back = make_parallelogram({-1, -1, 1}, {3, 0, 0}, {0, 3, 0}); // faces +z
    std::vector<double> row2(2, 0.0);
    hc.accumulate({0.5, 0.5, 0}, {0, 0, 1}, {target, back}, {0, 1}, -1, {1, 2}, 1.0, row2);
    EXPECT_EQ(row2[0], 0.0);
    EXPECT_EQ(row2[1], 0.0);
}

TEST(HemicubeFormFactor, PatchFactorsAgainstHowell) {
    // Area average by hemicubes at 8 x 8 midpoint points of patch 1, res 128: the printed
    // errors are the report's hemicube figures. Bound: midpoint error at 64 points
    // (2.4e-3 opposed, measured above for analytic) plus aliasing at res 128 (~4e-3): 1e-2.
    for (int which = 0; which < 2; ++which) {
        const Polygon a = which == 0 ? floor_rect(1, 1) : plate1(1, 1);
        const Polygon b = which == 0 ? ceiling_rect(1, 1, 1) : plate2(1, 1);
        const long double exact = which == 0 ? cube_opposite() : cube_adjacent();
        Hemicube hc(128);
        std::vector<double> row(1, 0.0);
        const auto pts = sample_points(a, 64);
        for (const Vec3& x : pts)
            hc.accumulate(x, a.normal, {b}, {0}, -1, {1}, 1.0 / double(pts.size()), row);
        std::printf("hemicube 128 x 64 points, %s: rel %.2e\n",
                    which == 0 ? "opposite" : "adjacent", rel(row[0], exact));
        EXPECT_LT(rel(row[0], exact), 1e-2);
        EXPECT_GT(rel(1.02 * row[0], exact), 1e-2); // can fail: 2% off
    }
}

} // namespace
} // namespace cl
