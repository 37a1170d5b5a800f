// Perspective-correct interpolation (RZ-3), window depth and z-buffer resolution standard vs
// reversed (RZ-4), the viewport mapping of the window stage, and the vectorised weights of a row
// (simd_rows.cpp) against the per-sample definitions, bit for bit.

#include "core/math/transform.h"
#include "core/raster/pipeline.h"

#include "core/base/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace cl::raster {
namespace {

// Double evaluation of a handful of products and one division: relative error ~1e-15; 1e-12
// leaves room for the conditioning of the 1/w weights at z1/z0 = 1e8.
constexpr double interp_rounding = 1e-12;

/// Projects a view-space point with a 90-degree GL perspective on a 2 x 2 raster.
WindowVertex project(const Vec3& view, double near, double far, DepthMode m = DepthMode::standard) {
    const Vec4 c = perspective(90.0, 1.0, near, far) * Vec4(view, 1.0);
    return to_window(c, viewport(2, 2), m);
}

TEST(Interpolation, RowWeightsEqualThePerSampleDefinitionsBitForBit) {
    // Random triangles (some far from the origin, some with a vertex behind the horizon:
    // inv_w < 0 makes the weights' sum fail for part of the row, some of zero area) and rows of
    // every length 1 .. 64: interpolation_weights_row against screen_barycentrics then
    // perspective_weights per sample, 1/3 each where they fail. ~0.3M samples, milliseconds.
    int64_t checked = 0, fallbacks = 0;
    for (uint32_t k = 0; k < 160; ++k) {
        Rng r = Rng::for_sample(k, 0, 0, 13);
        const double off = k % 4 == 0 ? 5000.0 : 0.0;
        WindowVertex v[3];
        for (WindowVertex& w : v) {
            w.x = off + r.next_double() * 50.0;
            w.y = off + r.next_double() * 50.0;
            w.inv_w = k % 3 == 0 ? r.next_double() * 2.0 - 0.5 : 0.1 + r.next_double();
        }
        if (k % 10 == 0) v[2] = v[1]; // zero area: every sample falls back
        const double inv_w[3] = {v[0].inv_w, v[1].inv_w, v[2].inv_w};
        double w0[64], w1[64], w2[64];
        for (int n = 1; n <= 64; ++n) {
            const int y = int(off) + int(r.next_u32() % 50), xa = int(off) + int(r.next_u32() % 40);
            interpolation_weights_row(v[0], v[1], v[2], y, xa, xa + n - 1, w0, w1, w2);
            for (int i = 0; i < n; ++i) {
                double bary[3], want[3] = {1.0 / 3, 1.0 / 3, 1.0 / 3};
                if (!screen_barycentrics(v[0], v[1], v[2], xa + i + 0.5, y + 0.5, bary) ||
                    !perspective_weights(bary, inv_w, want))
                    ++fallbacks;
                const double got[3] = {w0[i], w1[i], w2[i]};
                ASSERT_EQ(std::memcmp(got, want, sizeof got), 0) << k << " " << n << " " << i;
                ++checked;
            }
        }
    }
    EXPECT_GT(checked, 100000);
    EXPECT_GT(fallbacks, 1000); // the fallback lanes were exercised
}

TEST(Interpolation, RZ3PerspectiveCorrectAlongADeepSpan) {
    // A triangle with u = 0 at depth z0 (two vertices) and u = 1 at depth z1. At a screen
    // point, the exact u is the one of the 3D point the eye ray hits (ray-plane intersection,
    // derived below independently of the rasterizer's formula).
    struct Case {
        double z0, z1, near;
    };
    for (const Case c : {Case{1, 100, 0.1}, Case{1, 1e4, 0.1}, Case{1e-4, 1e4, 1e-4}}) {
        // View space: the two u = 0 vertices at depth z0 project to NDC (-1/2, -1/2) and
        // (1/2, -1/2), the u = 1 vertex at depth z1 to (0, 1/2).
        const Vec3 P0(-0.5 * c.z0, -0.5 * c.z0, -c.z0), P1(0.5 * c.z0, -0.5 * c.z0, -c.z0),
            P2(0.0, 0.5 * c.z1, -c.z1);
        const WindowVertex a = project(P0, c.near, 1e5), b = project(P1, c.near, 1e5),
                           v = project(P2, c.near, 1e5);
        for (double s : {0.25, 0.5, 0.75}) {
            // Screen point on the segment from the midpoint of a-b to v at screen parameter s.
            const double px = (1 - s) * 0.5 * (a.x + b.x) + s * v.x;
            const double py = (1 - s) * 0.5 * (a.y + b.y) + s * v.y;
            double bary[3], w[3];
            ASSERT_TRUE(screen_barycentrics(a, b, v, px, py, bary));
            const double inv_w[3] = {a.inv_w, b.inv_w, v.inv_w};
            ASSERT_TRUE(perspective_weights(bary, inv_w, w));
            for (double x : w)
                EXPECT_TRUE(std::isfinite(x));
            const double u = w[2];
            // Exact: the screen midpoint of a-b is the 3D midpoint M (same depth z0). On the 3D
            // segment M -> P2 (u = t) the projection is x_s = x(t) / z(t); solving for t at
            // screen parameter s gives 1/z affine in s and t = (s/z1) / ((1-s)/z0 + s/z1)
            // (Heckbert 1989).
            const double exact = (s / c.z1) / ((1 - s) / c.z0 + s / c.z1);
            EXPECT_NEAR(u / exact, 1.0, interp_rounding) << c.z0 << " " << c.z1 << " s " << s;
            // The check can fail: affine (screen-space) interpolation gives u = s.
            EXPECT_GT(std::abs(bary[2] / exact - 1.0), 1.0);
        }
    }
}

TEST(Interpolation, PointBeyondTheHorizonIsRejectedNotDivided) {
    const double bary[3] = {2.0, -1.0, 0.0}, inv_w[3] = {1.0, 2.0, 1.0};
    double w[3];
    EXPECT_FALSE(perspective_weights(bary, inv_w, w)); // sum of b/w = 0
}

TEST(Window, ViewportMatchesTheSceneFormatPixelConvention) {
    // NDC (-1, 1) is the top-left corner of pixel (0, 0); NDC (1, -1) the bottom-right corner.
    const Mat4 vp = viewport(8, 4);
    const WindowVertex tl = to_window(Vec4(-1, 1, -1, 1), vp, DepthMode::standard);
    const WindowVertex br = to_window(Vec4(2, -2, 2, 2), vp, DepthMode::standard);
    EXPECT_EQ(tl.x, 0.0);
    EXPECT_EQ(tl.y, 0.0);
    EXPECT_EQ(tl.depth, 0.0);
    EXPECT_EQ(br.x, 8.0);
    EXPECT_EQ(br.y, 4.0);
    EXPECT_EQ(br.depth, 1.0);
    EXPECT_EQ(br.fx, 8 * 256);
    // Reversed: near -> 1, far -> 0.
    EXPECT_EQ(to_window(Vec4(0, 0, -1, 1), vp, DepthMode::reversed).depth, 1.0);
    EXPECT_EQ(to_window(Vec4(0, 0, 1, 1), vp, DepthMode::reversed).depth, 0.0);
}

TEST(Depth, ReversedIsTheClosedFormOfRZ4) {
    // d_rev = n (f - z) / ((f - n) z) for eye distance z (scenes/stress/STIFF-CASES.md RZ-4).
    const double n = 0.1, f = 1000;
    for (double z : {0.1, 1.0, 10.0, 900.0, 1000.0}) {
        const double d = project({0, 0, -z}, n, f, DepthMode::reversed).depth;
        EXPECT_NEAR(d, n * (f - z) / ((f - n) * z), 1e-15 + interp_rounding * d);
    }
}

/// Fraction of pairs (z, z + sep), z in [z_lo, z_lo + 1), whose stored float depths tie or invert.
double fight_fraction(DepthMode m, double z_lo, double sep) {
    const int pairs = 2000;
    int bad = 0;
    for (int i = 0; i < pairs; ++i) {
        const double z = z_lo + double(i) / pairs;
        const float d0 = float(project({0, 0, -z}, 0.1, 1000, m).depth);
        const float d1 = float(project({0, 0, -(z + sep)}, 0.1, 1000, m).depth);
        const bool nearer_wins = m == DepthMode::standard ? d0 < d1 : d0 > d1;
        bad += nearer_wins ? 0 : 1;
    }
    return double(bad) / pairs;
}

TEST(Depth, RZ4ReversedFloatNeverFightsAtZ900) {
    // n = 0.1, f = 1000, planes 0.001 apart at z = 900.
    // Standard: d ~ 1 - 1.1e-4, float spacing there 2^-24 = 5.96e-8; the separation moves d by
    // fn/((f-n) z^2) * sep = 1.23e-10, i.e. 0.2% of a spacing: nearly every pair ties.
    // Reversed: d = 1.11e-5 in the binade [2^-17, 2^-16), spacing 2^-40 = 9.1e-13; the pair
    // differs by 1.23e-10 = 135 spacings: never a tie.
    EXPECT_EQ(fight_fraction(DepthMode::reversed, 900.0, 0.001), 0.0);
    EXPECT_GT(fight_fraction(DepthMode::standard, 900.0, 0.001), 0.95);
    // z = 100, sep = 0.001: reversed d = 9.0e-4 (spacing 2^-34 = 5.8e-11, separation 1e-8: 170
    // spacings, never a tie); standard separation 1e-8 = 17% of 5.96e-8: ~83% tie.
    EXPECT_EQ(fight_fraction(DepthMode::reversed, 100.0, 0.001), 0.0);
    EXPECT_GT(fight_fraction(DepthMode::standard, 100.0, 0.001), 0.5);
}

} // namespace
} // namespace cl::raster
