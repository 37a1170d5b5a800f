// Triangle setup and coverage (pipeline.h): 8-bit fixed point, the top-left rule (RZ-5),
// slivers at large coordinates (RZ-6), degenerate triangles (RZ-7), Bresenham lines; the
// vectorised rows (simd_rows.cpp) against the per-sample definitions, bit for bit.

#include "core/base/rng.h"
#include "core/raster/pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

namespace cl::raster {
namespace {

WindowVertex wv(double x, double y) {
    WindowVertex v;
    v.x = x;
    v.y = y;
    v.fx = int64_t(std::nearbyint(x * double(subpixel_one)));
    v.fy = int64_t(std::nearbyint(y * double(subpixel_one)));
    return v;
}

/// Positive-orientation setup, as the method does it (the orientation swap is part of setup).
EdgeSetup setup(WindowVertex a, WindowVertex b, WindowVertex c, int w, int h) {
    if (fixed_area2(a, b, c) < 0) std::swap(b, c);
    return setup_edges(a, b, c, w, h);
}

/// Coverage count per pixel of a list of triangles on a w x h raster.
std::vector<int> coverage(const std::vector<std::array<WindowVertex, 3>>& tris, int w, int h) {
    std::vector<int> n(size_t(w * h), 0);
    for (const auto& t : tris) {
        if (fixed_area2(t[0], t[1], t[2]) == 0) continue;
        const EdgeSetup e = setup(t[0], t[1], t[2], w, h);
        for_each_covered(e, 0, 0, w - 1, h - 1, [&](int x, int y) { n[size_t(y * w + x)]++; });
    }
    return n;
}

TEST(Setup, TopLeftClassification) {
    // Positive fixed area = clockwise on the y-down screen: a top edge runs right, a left edge
    // runs up (dy < 0).
    EXPECT_TRUE(is_top_left(5, 0));
    EXPECT_FALSE(is_top_left(-5, 0));
    EXPECT_TRUE(is_top_left(-3, -4));
    EXPECT_TRUE(is_top_left(3, -4));
    EXPECT_FALSE(is_top_left(3, 4));
    EXPECT_FALSE(is_top_left(0, 4));
}

TEST(Setup, RZ5SharedDiagonalGoesToExactlyOneTriangle) {
    // tri1 = (0,0),(5,0),(5,5), tri2 = (0,5),(0,0),(5,5) on 8 x 8. Pixel centres (i+1/2, j+1/2):
    // strictly above the diagonal (x > y) 4+3+2+1 = 10, on it 5, below 10. The diagonal is a
    // left edge of tri1 (it runs up from (5,5) to (0,0) in tri1's clockwise order) and a
    // right edge of tri2, so tri1 = 15, tri2 = 10, union 25, overlap 0.
    const auto c1 = coverage({{wv(0, 0), wv(5, 0), wv(5, 5)}}, 8, 8);
    const auto c2 = coverage({{wv(0, 5), wv(0, 0), wv(5, 5)}}, 8, 8);
    int n1 = 0, n2 = 0, both = 0, any = 0;
    for (size_t i = 0; i < c1.size(); ++i) {
        n1 += c1[i];
        n2 += c2[i];
        both += (c1[i] && c2[i]) ? 1 : 0;
        any += (c1[i] || c2[i]) ? 1 : 0;
    }
    EXPECT_EQ(n1, 15);
    EXPECT_EQ(n2, 10);
    EXPECT_EQ(both, 0);
    EXPECT_EQ(any, 25);
}

TEST(Setup, RZ5WithoutTheRuleTheDiagonalIsDrawnTwiceOrDropped) {
    // The test above can fail: with ">= 0" on every edge (all edges treated as top-left) the 5
    // diagonal pixels are drawn twice.
    WindowVertex a = wv(0, 0), b = wv(5, 0), c = wv(5, 5);
    EdgeSetup e1 = setup(a, b, c, 8, 8), e2 = setup(wv(0, 5), wv(0, 0), wv(5, 5), 8, 8);
    for (auto* e : {&e1, &e2})
        for (bool& tl : e->top_left)
            tl = true;
    std::vector<int> n(64, 0);
    for (auto* e : {&e1, &e2})
        for_each_covered(*e, 0, 0, 7, 7, [&](int x, int y) { n[size_t(y * 8 + x)]++; });
    int twice = 0;
    for (int v : n)
        twice += v == 2 ? 1 : 0;
    EXPECT_EQ(twice, 5);
}

TEST(Setup, RZ5FanOfTwelveCoversEverySquarePixelOnce) {
    // 12 triangles around (7.3, 8.1) over the square [1/3, 47/3]^2: boundary points are the 4
    // corners and the two third-points of each side, counter-clockwise. Enclosed centres:
    // i + 1/2 in [1/3, 47/3] <=> i = 0..15: 256 pixels, each exactly once.
    const double lo = 1.0 / 3.0, hi = 47.0 / 3.0, d = (hi - lo) / 3.0;
    std::vector<Vec2> ring;
    for (int k = 0; k < 3; ++k)
        ring.push_back({lo + k * d, lo});
    for (int k = 0; k < 3; ++k)
        ring.push_back({hi, lo + k * d});
    for (int k = 0; k < 3; ++k)
        ring.push_back({hi - k * d, hi});
    for (int k = 0; k < 3; ++k)
        ring.push_back({lo, hi - k * d});
    std::vector<std::array<WindowVertex, 3>> tris;
    for (size_t k = 0; k < ring.size(); ++k) {
        const Vec2 p = ring[k], q = ring[(k + 1) % ring.size()];
        tris.push_back({wv(7.3, 8.1), wv(p.x, p.y), wv(q.x, q.y)});
    }
    const auto n = coverage(tris, 17, 17);
    for (int y = 0; y < 17; ++y)
        for (int x = 0; x < 17; ++x)
            EXPECT_EQ(n[size_t(y * 17 + x)], (x < 16 && y < 16) ? 1 : 0) << x << "," << y;
}

TEST(Setup, RandomSharedEdgeMeshCoversEachPixelExactlyOnce) {
    // A jittered grid triangulated with random diagonals; boundary points on the square
    // [0, 48]^2 edges so every centre inside is covered by exactly one triangle. Jitter <= 0.8
    // per axis keeps every cell convex (a corner moves < 1.13, the opposite diagonal < 1.13, half
    // diagonal 2.83), so no triangle folds over its neighbour.
    const int g = 12, n = 48;
    std::vector<Vec2> p(size_t((g + 1) * (g + 1)));
    for (int j = 0; j <= g; ++j)
        for (int i = 0; i <= g; ++i) {
            Rng r = Rng::for_sample(uint32_t(i), uint32_t(j), 0, 7);
            const double jx = (i == 0 || i == g) ? 0 : (r.next_double() - 0.5) * 1.6;
            const double jy = (j == 0 || j == g) ? 0 : (r.next_double() - 0.5) * 1.6;
            p[size_t(j * (g + 1) + i)] = {i * 4.0 + jx, j * 4.0 + jy};
        }
    std::vector<std::array<WindowVertex, 3>> tris;
    for (int j = 0; j < g; ++j)
        for (int i = 0; i < g; ++i) {
            auto at = [&](int a, int b) {
                const Vec2 q = p[size_t(b * (g + 1) + a)];
                return wv(q.x, q.y);
            };
            Rng r = Rng::for_sample(uint32_t(i), uint32_t(j), 1, 7);
            if (r.next_u32() & 1) {
                tris.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
                tris.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
            } else {
                tris.push_back({at(i, j), at(i + 1, j), at(i, j + 1)});
                tris.push_back({at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)});
            }
        }
    const auto c = coverage(tris, n, n);
    for (int v : c)
        EXPECT_EQ(v, 1);
}

TEST(Setup, RZ6SliverBarycentricsStayAccurateAtLargeCoordinates) {
    // Triangle (o,o), (o+1,o), (o+1/2, o+h): at its centroid each barycentric is exactly 1/3.
    // RZ-6 bound for a robust evaluation: 3e-8 (scenes/stress/STIFF-CASES.md, relative-to-vertex form).
    constexpr double rz6_bound = 3e-8;
    struct Case {
        double o, h;
    };
    for (const Case c : {Case{1000, 0.01}, Case{4096, 0.1}, Case{1000, 0.001}}) {
        const WindowVertex a = wv(c.o, c.o), b = wv(c.o + 1, c.o), v = wv(c.o + 0.5, c.o + c.h);
        double bary[3];
        ASSERT_TRUE(
            screen_barycentrics(a, b, v, (a.x + b.x + v.x) / 3, (a.y + b.y + v.y) / 3, bary));
        for (double l : bary)
            EXPECT_NEAR(l, 1.0 / 3.0, rz6_bound) << c.o << " " << c.h;
        // The check can fail: the naive float32 absolute plane form collapses (RZ-6), e.g. a
        // sum of the three edge values far from 2 * area.
        const float ox = float(c.o), hx = float(c.h);
        const float ax = ox, ay = ox, bx = ox + 1, by = ox, vx = ox + 0.5f, vy = ox + hx;
        const float px = (ax + bx + vx) / 3, py = (ay + by + vy) / 3;
        auto naive = [](float x0, float y0, float x1, float y1, float x, float y) {
            const float A = y0 - y1, B = x1 - x0, C = x0 * y1 - y0 * x1;
            return A * x + B * y + C;
        };
        const float sum = naive(ax, ay, bx, by, px, py) + naive(bx, by, vx, vy, px, py) +
                          naive(vx, vy, ax, ay, px, py);
        const double area2 = c.h; // (b - a) x (v - a) = 1 * h
        EXPECT_GT(std::abs(sum - area2), rz6_bound * area2 * 1e3);
    }
}

TEST(Setup, RZ6SliverCoversTheOneCentreInsideIt) {
    // (4096,4096), (4097,4096), (4096.5, 4096.6): at y = 4096.5 the edges are at x = 4096 +
    // 0.5 * 0.5/0.6 = 4096.4167 and 4096.5833, so the centre (4096.5, 4096.5) is inside; no
    // other centre is (the triangle spans y < 4096.6 and x in (4096, 4097)).
    const EdgeSetup e = setup(wv(4096, 4096), wv(4097, 4096), wv(4096.5, 4096.6), 8192, 8192);
    int n = 0, cx = -1, cy = -1;
    for_each_covered(e, 0, 0, 8191, 8191, [&](int x, int y) { ++n, cx = x, cy = y; });
    EXPECT_EQ(n, 1);
    EXPECT_EQ(cx, 4096);
    EXPECT_EQ(cy, 4096);
}

TEST(Setup, RZ7DegenerateTrianglesProduceNoFragments) {
    // Repeated vertex: snapped area exactly 0, the method drops it (never divides by it).
    EXPECT_EQ(fixed_area2(wv(1, 1), wv(1, 1), wv(5, 7)), 0);
    EXPECT_EQ(fixed_area2(wv(3, 3), wv(3, 3), wv(3, 3)), 0);
    double bary[3];
    EXPECT_FALSE(screen_barycentrics(wv(1, 1), wv(1, 1), wv(5, 7), 2, 2, bary));
    // Collinear (0,0), (1000,0.001), (2000,0.002): snapped y = 0, 0 (0.256 -> 0), 1 (0.512 ->
    // 1), a sliver of height 1/256 below y = 0.004: no centre (y = j + 1/2) is inside.
    const WindowVertex a = wv(0, 0), b = wv(1000, 0.001), c = wv(2000, 0.002);
    EXPECT_EQ(b.fy, 0);
    EXPECT_EQ(c.fy, 1);
    const auto n = coverage({{a, b, c}}, 2048, 4);
    int total = 0;
    for (int v : n)
        total += v;
    EXPECT_EQ(total, 0);
}

TEST(Setup, VectorRowsEqualThePerSampleDefinitionsBitForBit) {
    // Random triangles (large, slivers, far from the origin) and depths: every row segment of
    // every length 1 .. 64 from every start in the box, against edge_value and depth_at one
    // sample at a time. Covers the scalar short rows, full vectors and every tail length of
    // any vector width. 120 triangles x <= 8 rows x 64 lengths: ~2M samples, ~0.1 s.
    int64_t checked = 0;
    for (uint32_t k = 0; k < 120; ++k) {
        Rng r = Rng::for_sample(k, 0, 0, 11);
        const double scale = k % 3 == 0 ? 4.0 : 60.0, off = k % 5 == 0 ? 3000.0 : 0.0;
        WindowVertex v[3];
        for (WindowVertex& w : v) {
            w = wv(off + r.next_double() * scale, off + r.next_double() * scale);
            w.depth = r.next_double();
        }
        if (fixed_area2(v[0], v[1], v[2]) == 0) continue;
        if (fixed_area2(v[0], v[1], v[2]) < 0) std::swap(v[1], v[2]);
        const EdgeSetup e = setup_edges(v[0], v[1], v[2], 4096, 4096);
        const DepthPlane p = depth_plane(v[0], v[1], v[2]);
        uint8_t mask[64], mask2[64];
        float depth[64];
        for (int y = e.y0; y <= std::min(e.y1, e.y0 + 7); ++y)
            for (int n = 1; n <= 64; ++n) {
                const int xa = e.x0 + int(r.next_u32() % 8);
                const int covered = cover_depth_row(e, p, y, xa, xa + n - 1, mask, depth);
                ASSERT_EQ(cover_row(e, y, xa, xa + n - 1, mask2), covered);
                int want = 0;
                for (int i = 0; i < n; ++i) {
                    const int x = xa + i;
                    const bool in = edge_value(e, 0, x, y) >= 0 && edge_value(e, 1, x, y) >= 0 &&
                                    edge_value(e, 2, x, y) >= 0;
                    want += in;
                    ASSERT_EQ(mask[i], in ? 1 : 0) << k << " " << x << " " << y;
                    ASSERT_EQ(mask2[i], mask[i]);
                    const float d = depth_at(p, x, y);
                    ASSERT_EQ(std::memcmp(&depth[i], &d, sizeof d), 0) << k << " " << x << " " << y;
                    ++checked;
                }
                ASSERT_EQ(covered, want);
            }
    }
    EXPECT_GT(checked, 100000);
}

TEST(Setup, BoundingBoxIsClippedToTheRaster) {
    const EdgeSetup e = setup(wv(-10, -10), wv(100, -10), wv(-10, 100), 16, 8);
    EXPECT_EQ(e.x0, 0);
    EXPECT_EQ(e.y0, 0);
    EXPECT_EQ(e.x1, 15);
    EXPECT_EQ(e.y1, 7);
}

TEST(Lines, BresenhamIsConnectedWithOnePixelPerMajorStep) {
    for (const auto& [x1, y1] :
         std::vector<std::pair<double, double>>{{7.5, 3.5}, {2.5, 9.5}, {-4.5, -6.5}, {6.5, 0.5}}) {
        std::vector<std::array<int, 2>> px;
        bresenham(0.5, 0.5, x1, y1, px);
        const int dx = int(std::floor(x1)), dy = int(std::floor(y1));
        ASSERT_EQ(int(px.size()), std::max(std::abs(dx), std::abs(dy)) + 1);
        EXPECT_EQ(px.front(), (std::array<int, 2>{0, 0}));
        EXPECT_EQ(px.back(), (std::array<int, 2>{dx, dy}));
        for (size_t k = 1; k < px.size(); ++k) {
            EXPECT_LE(std::abs(px[k][0] - px[k - 1][0]), 1);
            EXPECT_LE(std::abs(px[k][1] - px[k - 1][1]), 1);
        }
    }
}

} // namespace
} // namespace cl::raster
