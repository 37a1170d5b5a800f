// Shadow-map bias and filter cases SM-1 ... SM-6 of scenes/stress/STIFF-CASES.md, on maps filled with
// the exact depths of analytic planes, half-planes and boxes (analytic_fill.h). Each expected
// value is derived below from the geometry; each tolerance says where it comes from.

#include "core/shadows/shadow_map.h"

#include "analytic_fill.h"

#include "core/base/parallel.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <numbers>

using namespace cl;
using namespace cl::shadows;
using namespace cl::shadows::testing;

namespace {

double radians(double d) {
    return d * std::numbers::pi / 180.0;
}

// ---- SM-1 / SM-3 set-up: an unoccluded plane tilted by theta about the light's up axis ---------

constexpr int k_sm1_size = 1024;
constexpr double k_sm1_half = 5.0; // s = 10 / 1024, as SM-1 specifies
// Eye 100 m before the plane's centre: at 85° the plane's depth spans 100 ± 57 m over the map.
constexpr double k_sm1_back = 100.0, k_sm1_near = 0.5, k_sm1_far = 200.0;
// Midpoint-stratified receivers: M positions per texel along the tilt. The acne indicator of
// one texel is a single threshold in the sub-texel position, so the counted fraction is within
// 1/M of the exact fraction.
constexpr int k_sub = 256;

struct TiltedPlane {
    LightView view;
    Vec3 normal;
    ShadowMap map;
};

TiltedPlane make_tilted_plane(double theta_deg) {
    const Vec3 d = normalize(Vec3(0.3, -1.0, 0.2)); // oblique in world on purpose
    LightView v = orthographic_view(d, {0, 0, 0}, k_sm1_half, k_sm1_back, k_sm1_near, k_sm1_far);
    const LightFace& f = v.faces[0];
    // Normal at theta from the direction to the light, tilted toward the face's right axis:
    // depth then changes by s tan(theta) per texel column and not at all along a column.
    const Vec3 n =
        normalize(-d * std::cos(radians(theta_deg)) + f.right * std::sin(radians(theta_deg)));
    ShadowMap map(v, k_sm1_size);
    fill_map(map, [&](const Ray3& r) { return hit_plane(r, n, 0.0); });
    return {v, n, map};
}

struct Fraction {
    double value;
    long samples;
};

/// Fraction of receivers on the tilted plane with visibility < 1 (acne), over texel columns
/// [x0, x1) with k_sub stratified positions each, on three rows.
Fraction acne_fraction(const TiltedPlane& tp, const BiasSettings& bias,
                       const FilterSettings& filter, int x0, int x1, int step = 4) {
    const LightFace& f = tp.view.faces[0];
    long acne = 0, n = 0;
    for (int row : {300, 513, 700})
        for (int x = x0; x < x1; x += step)
            for (int m = 0; m < k_sub; ++m) {
                const Ray3 r = texel_ray(f, x + (m + 0.5) / k_sub, row + 0.37, k_sm1_size);
                const Vec3 p = r.origin + r.direction * hit_plane(r, tp.normal, 0.0);
                const ShadowSample s = shadow_visibility(tp.map, p, tp.normal, bias, filter);
                EXPECT_EQ(s.status, LookupStatus::inside);
                acne += s.visibility < 1.0;
                ++n;
            }
    return {double(acne) / double(n), n};
}

/// Stored float depth rounds by at most half an ulp of the largest depth: as a fraction of the
/// per-texel depth change, the acne fraction can move by that much (SM-1 tolerance term).
double rounding_fraction(double slope_per_texel) {
    return 0.5 * std::ldexp(k_sm1_far, -23) / slope_per_texel;
}

BiasSettings constant_bias(double b) {
    BiasSettings s;
    s.model = BiasModel::constant;
    s.constant = b;
    return s;
}

} // namespace

// SM-1: nearest lookup on an unoccluded plane at angle theta. Within a texel the receiver's
// depth minus the texel-centre depth is uniform on [-s tan(theta)/2, +s tan(theta)/2], so the
// fraction above the bias b is f = max(0, 1/2 - b / (s tan theta)).
TEST(ShadowMap, SM1_AcneFractionMatchesTheClosedForm) {
    const double s = 2.0 * k_sm1_half / k_sm1_size;
    // The required constant bias (1/2) s tan(theta) of scenes/stress/STIFF-CASES.md SM-1: checks our s.
    EXPECT_NEAR(0.5 * s * std::tan(radians(30)), 0.00282, 5e-6);
    EXPECT_NEAR(0.5 * s * std::tan(radians(80)), 0.02769, 5e-6);
    for (double theta : {30.0, 60.0, 85.0}) {
        const TiltedPlane tp = make_tilted_plane(theta);
        const double slope = s * std::tan(radians(theta));
        const double tol = 1.0 / k_sub + rounding_fraction(slope);
        for (double k : {0.0, 0.25, 0.5}) {
            const double b = k * slope;
            const double expected = std::max(0.0, 0.5 - b / slope);
            const Fraction f = acne_fraction(tp, constant_bias(b), {}, 128, 896);
            std::printf(
                "[SM-1] theta %4.1f  b = %.2f s tan: acne %.4f, closed form %.4f (%ld samples)\n",
                theta, k, f.value, expected, f.samples);
            EXPECT_NEAR(f.value, expected, tol) << "theta " << theta << " k " << k;
        }
        // The tolerance can fail: b = 0.30 s tan(theta) is 5% of acne away from the 0.25 form.
        const Fraction wrong = acne_fraction(tp, constant_bias(0.30 * slope), {}, 128, 896);
        EXPECT_GT(std::abs(wrong.value - 0.25), tol);
    }
}

// SM-1 consequence: slope-scaled bias 1/2 (D3D SlopeScaledDepthBias on MaxDepthSlope) removes
// nearest-lookup acne at every angle; a 3x3 tap kernel needs 1.5 (its outer taps are 1.5 texels
// of depth slope away from the receiver).
TEST(ShadowMap, SM1_SlopeScaledBiasNeedsHalfASlopePerTexelPlusTheKernel) {
    for (double theta : {30.0, 80.0, 89.0}) {
        const TiltedPlane tp = make_tilted_plane(theta);
        const double s = 2.0 * k_sm1_half / k_sm1_size;
        // The constant covers float rounding of the stored depth only: 1 ulp at the far plane.
        BiasSettings slope;
        slope.model = BiasModel::slope;
        slope.constant = std::ldexp(k_sm1_far, -23);
        slope.slope_scale = 0.5;
        const int half_cols = theta > 85 ? 40 : 384; // keep the plane's depth inside [near, far]
        const Fraction f = acne_fraction(tp, slope, {}, 512 - half_cols, 512 + half_cols);
        EXPECT_EQ(f.value, 0.0) << theta;
        EXPECT_NEAR(max_depth_slope(tp.view.faces[0], k_sm1_size, {0, 0, 0}, tp.normal),
                    s * std::tan(radians(theta)), 1e-9 * s * std::tan(radians(theta)));
        FilterSettings taps3;
        taps3.kind = FilterKind::pcf_taps;
        taps3.width = 3;
        EXPECT_GT(acne_fraction(tp, slope, taps3, 512 - half_cols, 512 + half_cols, 16).value, 0.1);
        slope.slope_scale = 1.5;
        EXPECT_EQ(acne_fraction(tp, slope, taps3, 512 - half_cols, 512 + half_cols, 16).value, 0.0);
    }
}

// ---- SM-2 / SM-3: a wall on a floor under an orthographic light at elevation alpha ----------

namespace {
constexpr int k_wall_size = 1024;
constexpr double k_wall_half = 0.5; // s = 1 / 1024 = 9.8e-4 m

struct WallScene {
    LightView view;
    ShadowMap map;
    double s;
};

/// Light travelling along (cos a, -sin a, 0); floor y = 0; a thin wall (a quad, zero thickness)
/// x = 0, y in [0, 1], facing the light: the depth map sees its lit side, as SM-2 assumes.
WallScene make_wall(double alpha_deg) {
    const Vec3 d(std::cos(radians(alpha_deg)), -std::sin(radians(alpha_deg)), 0.0);
    LightView v = orthographic_view(d, {0.0, 0.0, 0.0}, k_wall_half, 5.0, 0.1, 10.0);
    ShadowMap map(v, k_wall_size);
    fill_map(map, [](const Ray3& r) {
        const double t = hit_plane(r, {1, 0, 0}, 0.0);
        const double wall = t < k_no_hit && (r.origin + r.direction * t).y >= 0 &&
                                    (r.origin + r.direction * t).y <= 1
                                ? t
                                : k_no_hit;
        return std::min(hit_plane(r, {0, 1, 0}, 0.0), wall);
    });
    return {v, map, 2.0 * k_wall_half / k_wall_size};
}

/// Length of floor x in [0, x_max] with visibility >= 1/2 (the lit strip at the wall's base),
/// scanned in steps of dx at z = 0.123.
double lit_gap(const WallScene& w, const BiasSettings& bias, const FilterSettings& filter,
               double x_max, double dx) {
    double lit = 0;
    for (double x = 0.5 * dx; x < x_max; x += dx)
        if (shadow_visibility(w.map, {x, 0.0, 0.123}, {0, 1, 0}, bias, filter).visibility >= 0.5)
            lit += dx;
    return lit;
}
} // namespace

// SM-2: a floor point at x sees the wall along the light at light-depth distance x / cos(alpha)
// (the ray back to the light climbs x tan(alpha) while travelling x / cos(alpha)), so with a
// constant bias b it is lit until x = b cos(alpha): the peter-panning gap.
TEST(ShadowMap, SM2_PeterPanningGapIsBiasTimesCosAlpha) {
    struct Case {
        double b, alpha;
    };
    for (const Case c : {Case{0.01, 15}, Case{0.01, 30}, Case{0.01, 60}, Case{0.05, 30}}) {
        const WallScene w = make_wall(c.alpha);
        const double expected = c.b * std::cos(radians(c.alpha));
        // The stored wall depth is the one at the texel centre, at most half a texel (laterally)
        // from the receiver's ray; the wall's depth changes by tan(alpha) per unit of lateral
        // offset and the threshold in x moves by cos(alpha) per unit of depth:
        // |gap - b cos a| <= (s/2) tan(a) cos(a) = (s/2) sin(a), plus the scan step.
        const double dx = w.s / 64;
        const double tol = 0.5 * w.s * std::sin(radians(c.alpha)) + dx;
        const double gap = lit_gap(w, constant_bias(c.b), {}, 0.2, dx);
        std::printf("[SM-2] b %.2f alpha %2.0f: gap %.6f, b cos(alpha) %.6f (tol %.1e)\n", c.b,
                    c.alpha, gap, expected, tol);
        EXPECT_NEAR(gap, expected, tol);
        // The tolerance can fail: the naive "gap = b" is farther off than tol.
        EXPECT_GT(std::abs(gap - c.b), tol);
    }
}

// SM-3: grazing light (theta = 85 ... 89.9° from the floor normal) and a 5x5 tap kernel.
// Receiver-plane depth (each tap compared with the receiver plane's own depth at that texel)
// leaves no acne with only a rounding-sized constant and keeps the contact gap under one texel
// footprint; slope-scaled bias must reach 2.5 s tan(theta) and then detaches the shadow.
TEST(ShadowMap, SM3_ReceiverPlaneBiasAtGrazingLight) {
    FilterSettings taps5;
    taps5.kind = FilterKind::pcf_taps;
    taps5.width = 5;
    BiasSettings receiver;
    receiver.model = BiasModel::receiver;
    // Rounding only: stored depths are floats of depths <= far: 1 ulp at the far plane.
    receiver.constant = std::ldexp(k_sm1_far, -23);
    for (double theta : {85.0, 89.0, 89.9}) {
        const TiltedPlane tp = make_tilted_plane(theta);
        const int half_cols = theta > 89.5 ? 8 : (theta > 86 ? 40 : 384);
        const Fraction rp = acne_fraction(tp, receiver, taps5, 512 - half_cols, 512 + half_cols, 2);
        EXPECT_EQ(rp.value, 0.0) << theta;
        BiasSettings slope = receiver;
        slope.model = BiasModel::slope;
        slope.slope_scale = 1.0; // less than the 2.5 the kernel needs: acne
        const Fraction sl = acne_fraction(tp, slope, taps5, 512 - half_cols, 512 + half_cols, 2);
        std::printf("[SM-3] theta %4.1f: acne receiver-plane %.4f, slope-scaled 1.0: %.4f\n", theta,
                    rp.value, sl.value);
        EXPECT_GT(sl.value, 0.1);
    }
    for (double alpha : {5.0, 1.0}) {
        const WallScene w = make_wall(alpha);
        const double footprint = w.s / std::sin(radians(alpha)); // one texel on the floor
        BiasSettings rp = receiver;
        rp.constant = std::ldexp(10.0, -23);
        const double gap_rp = lit_gap(w, rp, taps5, 20 * footprint, footprint / 16);
        BiasSettings slope = rp;
        slope.model = BiasModel::slope;
        slope.slope_scale = 2.5;
        const double gap_slope = lit_gap(w, slope, taps5, 20 * footprint, footprint / 16);
        std::printf(
            "[SM-3] alpha %.1f: contact gap receiver-plane %.3f texels, slope 2.5: %.3f texels\n",
            alpha, gap_rp / footprint, gap_slope / footprint);
        EXPECT_LE(gap_rp, footprint);
        EXPECT_GT(gap_slope, footprint); // the detachment SM-3 describes
    }
}

// ---- SM-4: PCF response to a straight occluder edge -----------------------------------------

namespace {
constexpr int k_edge_size = 256;
constexpr double k_edge_s = 0.01; // texel, metres: half extent 1.28 over 256 texels

/// Light straight down; receiver y = 0 (depth 10); half-plane occluder y = 5, x < e (depth 5).
/// The light's texel rows run along world x, with boundaries at multiples of 0.01.
ShadowMap make_edge_map(double e) {
    LightView v =
        orthographic_view({0, -1, 0}, {0, 0, 0}, 0.5 * k_edge_s * k_edge_size, 10.0, 1.0, 20.0);
    ShadowMap map(v, k_edge_size);
    fill_map(map, [e](const Ray3& r) {
        const double t = hit_plane(r, {0, 1, 0}, -5.0);
        if (t < k_no_hit && (r.origin + r.direction * t).x < e) return t;
        return hit_plane(r, {0, 1, 0}, 0.0);
    });
    return map;
}

double ramp(double x, double e, double width) {
    return std::clamp(0.5 + (x - e) / width, 0.0, 1.0);
}

struct EdgeError {
    double max_error = 0;
    bool monotone = true;
};

EdgeError edge_response(const ShadowMap& map, double e, const FilterSettings& filter,
                        double width) {
    EdgeError r;
    double prev = -1;
    for (double dx = -3 * width; dx <= 3 * width; dx += k_edge_s / 16) {
        const double v =
            shadow_visibility(map, {e + dx, 0, 0.0037}, {0, 1, 0}, constant_bias(1e-3), filter)
                .visibility;
        r.max_error = std::max(r.max_error, std::abs(v - ramp(e + dx, e, width)));
        r.monotone = r.monotone && v >= prev - 1e-12; // box weights round at 1e-16 each
        prev = v;
    }
    return r;
}
} // namespace

// SM-4. Area-weighted box PCF of width k texels over the nearest-texel compare results: the
// compares step at a texel boundary e' (within half a texel of the edge e), and a box of width
// k s over a step is exactly clamp(0.5 + (x - e') / (k s)). With e on a boundary the response
// is that ramp to rounding, symmetric, 0.5 at the edge; for any phase within 1/(2k) of it.
TEST(ShadowMap, SM4_PcfOfAStraightEdgeIsTheClampedRamp) {
    for (int k : {1, 3, 5}) {
        FilterSettings pcf;
        pcf.kind = FilterKind::pcf;
        pcf.width = k;
        const double width = k * k_edge_s;
        const ShadowMap on_boundary = make_edge_map(0.0);
        // Weights are sums of k products of texel-fraction overlaps: 1e-12 is rounding.
        constexpr double k_exact = 1e-12;
        const EdgeError exact = edge_response(on_boundary, 0.0, pcf, width);
        EXPECT_LT(exact.max_error, k_exact) << k;
        EXPECT_TRUE(exact.monotone);
        auto vis = [&](double x) {
            return shadow_visibility(on_boundary, {x, 0, 0.0037}, {0, 1, 0}, constant_bias(1e-3),
                                     pcf)
                .visibility;
        };
        EXPECT_NEAR(vis(0.0), 0.5, k_exact);
        for (double x : {0.3, 0.77, 1.9})
            EXPECT_NEAR(vis(x * width) + vis(-x * width), 1.0, k_exact);
        double worst = 0;
        for (double phase : {0.1, 0.25, 0.49, 0.51, 0.75, 0.9}) {
            const double e = phase * k_edge_s;
            const EdgeError r = edge_response(make_edge_map(e), e, pcf, width);
            EXPECT_TRUE(r.monotone);
            EXPECT_LE(r.max_error, 0.5 / k + k_exact) << k << " " << phase;
            worst = std::max(worst, r.max_error);
        }
        std::printf(
            "[SM-4] pcf %d: |V - ramp| %.2e on a texel boundary, %.4f over phases (bound %.4f)\n",
            k, exact.max_error, worst, 0.5 / k);
        // Can fail: an edge one texel off the assumed position is off by 1/k > 1/(2k).
        EXPECT_GT(edge_response(make_edge_map(k_edge_s), 0.0, pcf, width).max_error,
                  0.5 / k + k_exact);
    }
}

// SM-4, classic kernels: k x k point taps give a monotone staircase within 1/k of the ramp
// (1/(2k) for the steps, 1/(2k) for the edge phase); a Poisson disk is fully lit / shadowed
// beyond its radius and is reported, not bounded (its taps are irregular by design).
TEST(ShadowMap, SM4_TapKernelsAreStaircasesAroundTheRamp) {
    for (double phase : {0.0, 0.3}) {
        const double e = phase * k_edge_s;
        const ShadowMap map = make_edge_map(e);
        FilterSettings taps;
        taps.kind = FilterKind::pcf_taps;
        taps.width = 5;
        const EdgeError t = edge_response(map, e, taps, 5 * k_edge_s);
        EXPECT_TRUE(t.monotone);
        EXPECT_LE(t.max_error, 1.0 / 5 + 1e-12);
        FilterSettings poisson;
        poisson.kind = FilterKind::poisson;
        poisson.width = 5;
        const EdgeError p = edge_response(map, e, poisson, 5 * k_edge_s);
        std::printf("[SM-4] phase %.1f: 5x5 taps |V - ramp| %.4f; Poisson-16 d=5 %.4f\n", phase,
                    t.max_error, p.max_error);
        EXPECT_EQ(shadow_visibility(map, {e - 4 * k_edge_s, 0, 0}, {0, 1, 0}, constant_bias(1e-3),
                                    poisson)
                      .visibility,
                  0.0);
        EXPECT_EQ(shadow_visibility(map, {e + 4 * k_edge_s, 0, 0}, {0, 1, 0}, constant_bias(1e-3),
                                    poisson)
                      .visibility,
                  1.0);
    }
}

// ---- SM-5: PCSS against the exact disk-light penumbra ---------------------------------------

namespace {
/// Visible fraction of a unit disk beyond a chord at signed offset u (radii) from its centre:
/// the circular segment's area over pi, v(u) = [acos(u) - u sqrt(1 - u^2)] / pi.
double disk_visible(double u) {
    if (u <= -1) return 1;
    if (u >= 1) return 0;
    return (std::acos(u) - u * std::sqrt(1 - u * u)) / std::numbers::pi;
}

constexpr int k_pcss_size = 512;
/// Light centre (0, 10, 0) looking down; floor y = 0 (depth 10); half-plane occluder at depth
/// d_b covering x < 0.
ShadowMap make_pcss_map(double d_b) {
    LightView v = perspective_view({0, 10, 0}, {0, -1, 0}, 60.0, 0.5, 20.0);
    ShadowMap map(v, k_pcss_size);
    fill_map(map, [d_b](const Ray3& r) {
        const double t = hit_plane(r, {0, 1, 0}, -(10.0 - d_b));
        if (t < k_no_hit && (r.origin + r.direction * t).x < 0.0) return t;
        return hit_plane(r, {0, 1, 0}, 0.0);
    });
    return map;
}
} // namespace

TEST(ShadowMap, SM5_PenumbraWidthFormula) {
    // w = (d_r - d_b) w_light / d_b, scenes/stress/STIFF-CASES.md SM-5 (w_light = 1, d_r = 10).
    EXPECT_DOUBLE_EQ(pcss_penumbra_width(10, 5, 1), 1.0);
    EXPECT_NEAR(pcss_penumbra_width(10, 9.9, 1), 0.1 / 9.9, 1e-15); // the table's 0.0101, unrounded
    EXPECT_DOUBLE_EQ(pcss_penumbra_width(10, 1, 1), 9.0);
    EXPECT_NEAR(pcss_penumbra_width(10, 0.01, 1), 999.0, 1e-9);
    EXPECT_TRUE(std::isinf(pcss_penumbra_width(10, 0, 1)));
}

// SM-5. Disk light of diameter 1 at depth 0, straight edge at d_b = 5, floor at d_r = 10. A
// floor point at lateral X sees the edge projected onto the light at -X (through the edge at
// depth 5, halfway), so it sees the part of the disk beyond u = -X / R: v(-X/R), R = 0.5.
// PCSS finds d_b = 5 exactly, estimates w = 1.0 and filters a linear ramp of that width: its
// error against v is the shape error of the ramp, max |(1 - u)/2 - v(u)|, derived here.
TEST(ShadowMap, SM5_PcssAgainstTheExactDiskPenumbra) {
    const double R = 0.5, d_b = 5.0, d_r = 10.0;
    const double w_expected = pcss_penumbra_width(d_r, d_b, 2 * R);
    double shape_error = 0;
    for (double u = -1; u <= 1; u += 1e-5)
        shape_error = std::max(shape_error, std::abs(0.5 * (1 - u) - disk_visible(u)));
    const ShadowMap map = make_pcss_map(d_b);
    FilterSettings pcss;
    pcss.kind = FilterKind::pcss;
    pcss.light_width = 2 * R;
    const double texel_at_receiver = texel_world_size(map.face(0), d_r, k_pcss_size);
    double max_vs_ramp = 0, max_vs_exact = 0, sum_sq = 0;
    int n = 0;
    for (double X = -0.7; X <= 0.7; X += 0.005) {
        const ShadowSample s =
            shadow_visibility(map, {X, 0, 0.01}, {0, 1, 0}, constant_bias(1e-3), pcss);
        const double exact = disk_visible(-X / R);
        if (s.blocker_depth > 0) {
            // Every blocker is the half-plane at depth exactly 5 (stored as float: 5 is exact).
            EXPECT_DOUBLE_EQ(s.blocker_depth, d_b);
            EXPECT_NEAR(s.filter_width * texel_at_receiver, w_expected, 1e-12 * w_expected);
        }
        max_vs_ramp = std::max(max_vs_ramp, std::abs(s.visibility - ramp(X, 0.0, w_expected)));
        max_vs_exact = std::max(max_vs_exact, std::abs(s.visibility - exact));
        sum_sq += (s.visibility - exact) * (s.visibility - exact);
        ++n;
    }
    std::printf("[SM-5] PCSS: |V - ramp| %.2e, |V - exact disk| max %.4f rms %.4f (ramp shape "
                "bound %.4f)\n",
                max_vs_ramp, max_vs_exact, std::sqrt(sum_sq / n), shape_error);
    // The edge lies on a texel boundary (NDC 0) and the area-weighted box is exact on a step:
    // what remains is rounding in the box weights.
    EXPECT_LT(max_vs_ramp, 1e-9);
    EXPECT_LE(max_vs_exact, shape_error + 1e-9);
    // Can fail: a 1% larger light widens the ramp by 1%, visible at X = 0.25 (0.0025 > 1e-9).
    FilterSettings wider = pcss;
    wider.light_width = 1.01 * 2 * R;
    const double v =
        shadow_visibility(map, {0.25, 0, 0.01}, {0, 1, 0}, constant_bias(1e-3), wider).visibility;
    EXPECT_GT(std::abs(v - ramp(0.25, 0.0, w_expected)), 1e-9);
}

// SM-5 stiff end: a blocker near the light (d_b = 1: w = 9 m = 399 texels) is clamped to the
// kernel limit, and the result stays a finite visibility.
TEST(ShadowMap, SM5_PcssClampsTheKernelForBlockersNearTheLight) {
    const ShadowMap map = make_pcss_map(1.0);
    FilterSettings pcss;
    pcss.kind = FilterKind::pcss;
    pcss.light_width = 1.0;
    pcss.max_width = 64;
    const ShadowSample s =
        shadow_visibility(map, {0.05, 0, 0.01}, {0, 1, 0}, constant_bias(1e-3), pcss);
    EXPECT_NEAR(s.blocker_depth, 1.0, 1e-6);
    EXPECT_EQ(s.filter_width, 64.0);
    EXPECT_TRUE(s.visibility > 0 && s.visibility < 1);
}

// ---- SM-6: depth precision of a perspective (spot) light -----------------------------------

// Standard depth z_w = f (d - n) / ((f - n) d) has dz_w/dd = f n / ((f - n) d^2), so one step of
// a b-bit buffer is Δd ≈ d^2 2^-b (f - n) / (f n): 1.49e-2 at d = 50 with 24 bits, 3.8 with 16.
TEST(ShadowMap, SM6_DepthResolutionOfAPerspectiveLight) {
    const double n = 0.01, f = 100.0, z = 50.0;
    const LightView v = perspective_view({0, 0, 0}, {0, 0, -1}, 60.0, n, f);
    for (auto [storage, bits] : {std::pair{DepthStorage::standard_unorm24, 24},
                                 std::pair{DepthStorage::standard_unorm16, 16}}) {
        const double predicted = z * z * std::ldexp(1.0, -bits) * (f - n) / (f * n);
        // The exact step at z: decode the two codes around it.
        const double scale = std::ldexp(1.0, bits) - 1;
        const double code = std::floor(standard_window_depth(v.faces[0], z) * scale);
        const double step = linear_from_standard(v.faces[0], (code + 1) / scale) -
                            linear_from_standard(v.faces[0], code / scale);
        std::printf(
            "[SM-6] %d-bit standard depth at z = 50: step %.4g, d^2 2^-b (f-n)/(fn) = %.4g\n", bits,
            step, predicted);
        // The linearised step differs from the exact one by the curvature over one step, about
        // 2 step / z relative (and 2^-b / (1 - 2^-b) for the 2^b - 1 scale).
        EXPECT_NEAR(step, predicted, predicted * (2 * step / z + std::ldexp(2.0, -bits)));
        ShadowMap map(v, 1, storage);
        map.store(0, 0, 0, z);
        EXPECT_LE(std::abs(map.depth(0, 0, 0) - z), 0.5 * step * (1 + 1e-9));
    }
}

// SM-6: acne on a plane at depth ~50 with bias 1e-3. Receivers at depths uniform on
// [49.5, 50.5], each compared with its own texel: 24-bit standard depth rounds by e uniform on
// [-Δ/2, Δ/2], acne iff e < -b: fraction 1/2 - b/Δ (0.433 at Δ = 1.49e-2); linear float and
// reversed float keep Δ/z ≈ 2^-24 and show none.
TEST(ShadowMap, SM6_NoAcneWithLinearOrReversedFloatDepth) {
    const double n = 0.01, f = 100.0, b = 1e-3;
    const LightView v = perspective_view({0, 0, 0}, {0, 0, -1}, 60.0, n, f);
    constexpr int k_side = 256; // 65536 receivers, one per texel
    auto acne = [&](DepthStorage storage) {
        ShadowMap map(v, k_side, storage);
        long count = 0;
        for (int i = 0; i < k_side * k_side; ++i) {
            const double z = 49.5 + (i + 0.5) / (k_side * k_side);
            map.store(0, i % k_side, i / k_side, z);
            count += z - b > map.depth(0, i % k_side, i / k_side);
        }
        return double(count) / (k_side * k_side);
    };
    EXPECT_EQ(acne(DepthStorage::linear_float), 0.0);
    EXPECT_EQ(acne(DepthStorage::reversed_float), 0.0);
    double expected = 0; // mean of 1/2 - b/Δ(z) over [49.5, 50.5] (Δ varies as z^2), midpoint rule
    for (int i = 0; i < 1000; ++i) {
        const double z = 49.5 + (i + 0.5) / 1000;
        expected +=
            std::max(0.0, 0.5 - b / (z * z * std::ldexp(1.0, -24) * (f - n) / (f * n))) / 1000;
    }
    const double measured = acne(DepthStorage::standard_unorm24);
    std::printf("[SM-6] 24-bit standard: acne %.4f, closed form %.4f; linear/reversed float: 0\n",
                measured, expected);
    // ~67 rounding periods over 65536 stratified receivers: the count is off by at most about
    // one receiver per period edge (2 x 67 / 65536 = 2e-3); 0.01 leaves room for the step's
    // linearisation (SM6_DepthResolution: < 0.1%).
    EXPECT_NEAR(measured, expected, 0.01);
    // Can fail: the closed form for twice the bias (0.366) is 0.067 away.
    EXPECT_GT(std::abs(measured - (0.5 - 2 * b / 1.49e-2)), 0.01);
    // standard float is no better than 24 bits near z_w = 1 (float spacing 6e-8 there).
    EXPECT_GT(acne(DepthStorage::standard_float), 0.2);
}

// ---- cube maps: PCF across face seams -------------------------------------------------------

// Point light at (0, 1, 0), floor y = 0, a small box whose shadow straddles the seam of the -Y
// and +X faces (directions with |x| = |y|). Every floor point whose exact shadow state is the
// same one texel footprint around it must match the map, with PCF taps continuing across faces.
TEST(ShadowMap, CubeMapShadowsAreContinuousAcrossFaceSeams) {
    const Vec3 L{0, 1, 0};
    const Vec3 lo{0.45, 0.45, -0.08}, hi{0.55, 0.55, 0.08};
    LightView v = cube_view(L, 0.01, 10.0);
    constexpr int k_cube = 256;
    ShadowMap map(v, k_cube);
    fill_map(map, [&](const Ray3& r) {
        return std::min(hit_plane(r, {0, 1, 0}, 0.0), hit_box(r, lo, hi));
    });
    auto truth = [&](const Vec3& p) {
        const Vec3 d = L - p;
        const double t = hit_box({p, normalize(d)}, lo, hi);
        return t < length(d) ? 0.0 : 1.0;
    };
    BiasSettings rp;
    rp.model = BiasModel::receiver;
    rp.constant = std::ldexp(10.0, -23);
    FilterSettings pcf;
    pcf.kind = FilterKind::pcf;
    pcf.width = 3;
    long interior = 0, mismatches = 0, shadowed_on[6] = {};
    for (double x = 0.6; x <= 1.4; x += 0.01)
        for (double z = -0.3; z <= 0.3; z += 0.01) {
            const Vec3 p{x, 0, z};
            const ShadowCoord c = light_space_coord(v, p, k_cube);
            // A texel subtends at most 2/N radians (at a face centre), so its floor footprint at p
            // is at most (2/N) |L - p| / cos(incidence); the 3-texel kernel plus the texel
            // holding p reach 2.5 of them: points whose exact state is the same within 3
            // footprints in 8 directions are interior.
            const double cos_i = std::abs(normalize(L - p).y);
            const double reach = 3.0 * (2.0 / k_cube) * length(L - p) / cos_i;
            const double t0 = truth(p);
            bool stable = true;
            for (int k = 0; k < 8; ++k) {
                const double a = k * std::numbers::pi / 4;
                stable = stable && truth(p + Vec3(std::cos(a), 0, std::sin(a)) * reach) == t0;
            }
            if (!stable) continue;
            ++interior;
            const ShadowSample s = shadow_visibility(map, p, {0, 1, 0}, rp, pcf);
            if (s.visibility != t0 && mismatches++ < 5)
                std::printf(
                    "  mismatch p (%g, %g) face %d truth %g vis %g nearest %g\n", x, z, c.face, t0,
                    s.visibility,
                    shadow_visibility(map, p, {0, 1, 0}, constant_bias(1e-4), {}).visibility);
            if (t0 == 0.0) ++shadowed_on[c.face];
        }
    std::printf("[cube] %ld interior floor points, %ld mismatches\n", interior, mismatches);
    EXPECT_GT(interior, 3000);
    EXPECT_EQ(mismatches, 0);
    // The shadow really straddles the seam: interior shadowed points on both faces.
    EXPECT_GT(shadowed_on[0], 10); // +X
    EXPECT_GT(shadowed_on[3], 10); // -Y
}

// The reference depth pass runs in parallel over rows; every texel is computed on its own, so
// the map is bit-identical for 1 and 2 threads.
TEST(ShadowMap, ReferenceDepthPassIsIdenticalForOneAndTwoThreads) {
    const TriangleMesh box = [] {
        TriangleMesh m;
        m.positions = {{-1, 0, -1}, {1, 0, -1}, {1, 0, 1}, {-1, 0, 1}, {0, 1, 0}};
        m.indices = {0, 2, 1, 0, 3, 2, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4};
        return m;
    }();
    auto render = [&](int threads) {
        set_thread_count(threads);
        ShadowMap map(cube_view({0.3, 2.0, 0.2}, 0.01, 10.0), 64);
        fill_by_ray_casting(map, {box});
        set_thread_count(0);
        std::vector<double> d;
        for (int f = 0; f < 6; ++f)
            for (int y = 0; y < 64; ++y)
                for (int x = 0; x < 64; ++x)
                    d.push_back(map.depth(f, x, y));
        return d;
    };
    const std::vector<double> one = render(1), two = render(2);
    ASSERT_EQ(one.size(), two.size());
    int finite = 0;
    for (size_t i = 0; i < one.size(); ++i) {
        EXPECT_EQ(std::bit_cast<uint64_t>(one[i]), std::bit_cast<uint64_t>(two[i])) << i;
        finite += std::isfinite(one[i]);
    }
    EXPECT_GT(finite, 1000); // the pyramid is really in the map
}
