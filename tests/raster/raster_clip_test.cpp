// Homogeneous clipping (pipeline.h clip stage): each plane on its own, the shared-edge
// property, and scenes/stress/STIFF-CASES.md RZ-1 (vertex behind the eye) and RZ-2 (w = 0, w = -1e-30).

#include "core/math/transform.h"
#include "core/raster/pipeline.h"

#include <gtest/gtest.h>

#include <cmath>

namespace cl::raster {
namespace {

// Rounding of one clip-space interpolation in double: a few ulps of the coordinates (~1e1).
constexpr double clip_rounding = 1e-12;

ClipVertex cv(double x, double y, double z, double w, double a = 0) {
    ClipVertex v;
    v.clip = Vec4(x, y, z, w);
    v.attr[0] = a;
    return v;
}

TEST(Clip, EachPlaneCutsAtTheRightPlaceAndInterpolatesAttributes) {
    // A triangle with one vertex 1 unit beyond each plane in turn, the others inside.
    for (int p = 0; p < clip_plane_count; ++p) {
        std::vector<ClipVertex> poly = {cv(0, 0, 0, 1, 0), cv(0.5, 0.5, 0.5, 1, 0),
                                        cv(0, 0, 0, 1, 1)};
        Vec4& out = poly[2].clip;
        // Move vertex 2 to distance -1 from plane p (inside distance of vertex 0 is 1).
        switch (ClipPlane(p)) {
        case ClipPlane::near_:
            out.z = -2;
            break;
        case ClipPlane::far_:
            out.z = 2;
            break;
        case ClipPlane::left:
            out.x = -2;
            break;
        case ClipPlane::right:
            out.x = 2;
            break;
        case ClipPlane::bottom:
            out.y = -2;
            break;
        case ClipPlane::top:
            out.y = 2;
            break;
        }
        std::vector<ClipVertex> scratch;
        clip_against_plane(poly, ClipPlane(p), 1, scratch);
        ASSERT_EQ(poly.size(), 4u) << "plane " << p;
        for (const ClipVertex& v : poly)
            EXPECT_GE(plane_distance(v.clip, ClipPlane(p)), -clip_rounding);
        // Edge 2 -> 0: distances -1 and 1, cut at t = 1/2 from vertex 0: attribute 0.5.
        bool found = false;
        for (const ClipVertex& v : poly)
            if (std::abs(plane_distance(v.clip, ClipPlane(p))) < clip_rounding &&
                std::abs(v.attr[0] - 0.5) < clip_rounding)
                found = true;
        EXPECT_TRUE(found) << "plane " << p;
    }
}

TEST(Clip, SharedEdgeIsCutAtBitIdenticalPointsInBothDirections) {
    // The clipper computes from the inside vertex, so the two triangles of a shared edge
    // (traversed a->b in one and b->a in the other) get the same new vertex, bit for bit.
    const ClipVertex a = cv(0.3, 0.1, 0.2, 1.0), b = cv(0.7, -0.2, -3.1, 0.9),
                     c1 = cv(-0.4, 0.5, 0.3, 1.1), c2 = cv(0.9, 0.6, 0.1, 1.2);
    std::vector<ClipVertex> t1 = {a, b, c1}, t2 = {b, a, c2}, scratch;
    clip_polygon(t1, 1, scratch);
    clip_polygon(t2, 1, scratch);
    int shared = 0;
    for (const auto& p : t1)
        for (const auto& q : t2)
            if (p.clip == q.clip) ++shared;
    EXPECT_EQ(shared, 2); // vertex a and the cut point on the near plane
}

TEST(Clip, FullyInsideIsUnchangedAndFullyOutsideIsEmpty) {
    std::vector<ClipVertex> in = {cv(0, 0, 0, 1), cv(0.5, 0, 0, 1), cv(0, 0.5, 0, 1)}, scratch;
    const auto copy = in;
    clip_polygon(in, 1, scratch);
    ASSERT_EQ(in.size(), 3u);
    for (int i = 0; i < 3; ++i)
        EXPECT_EQ(in[size_t(i)].clip, copy[size_t(i)].clip);
    std::vector<ClipVertex> out = {cv(2, 0, 0, 1), cv(3, 0, 0, 1), cv(2, 1, 0, 1)};
    EXPECT_NE(outcode(out[0].clip) & outcode(out[1].clip) & outcode(out[2].clip), 0u);
    clip_polygon(out, 1, scratch);
    EXPECT_TRUE(out.empty());
}

// RZ-1 setup: GL perspective, 90 degree fov, aspect 1, n = 0.1, f = 100.
Vec4 rz1_clip(const Vec3& view) {
    return perspective(90.0, 1.0, 0.1, 100.0) * Vec4(view, 1.0);
}

TEST(Clip, RZ1VertexBehindTheEyeIsClippedNotDivided) {
    std::vector<ClipVertex> poly = {{rz1_clip({-1, -1, -2}), {}},
                                    {rz1_clip({1, -1, -2}), {}},
                                    {rz1_clip({0, -1, 1}), {}}},
                            scratch;
    // Near distances z_c + w_c: v2 has w = -1 (behind the eye).
    EXPECT_LT(poly[2].clip.w, 0.0);
    // The near plane alone gives RZ-1's quad (the side planes would cut it further).
    clip_against_plane(poly, ClipPlane::near_, 0, scratch);
    ASSERT_EQ(poly.size(), 4u);
    // Derivation: near-plane distance d = z_c + w_c is affine along an edge; for view z_e,
    // z_c = -(f+n)/(f-n) z_e - 2fn/(f-n), w_c = -z_e, so d = 0 exactly at z_e = -n: the new
    // vertices lie on view z = -0.1, where NDC z = -1 and w = n. On edge v1 -> v2 that point is
    // x = 1 - t, t = (2 - 0.1)/3; NDC x = x / 0.1, y = -1 / 0.1 = -10.
    const double t = (2.0 - 0.1) / 3.0;
    int on_near = 0;
    for (const ClipVertex& v : poly) {
        EXPECT_GT(v.clip.w, 0.0);
        const double xn = v.clip.x / v.clip.w, yn = v.clip.y / v.clip.w, zn = v.clip.z / v.clip.w;
        if (std::abs(zn + 1.0) < clip_rounding) {
            ++on_near;
            EXPECT_NEAR(v.clip.w, 0.1, clip_rounding);
            EXPECT_NEAR(yn, -10.0, 1e-10);
            EXPECT_NEAR(std::abs(xn), (1.0 - t) / 0.1, 1e-10);
        } else {
            EXPECT_NEAR(yn, -0.5, clip_rounding);
            EXPECT_NEAR(std::abs(xn), 0.5, clip_rounding);
        }
    }
    EXPECT_EQ(on_near, 2);
}

/// Rows with a covered pixel centre for a clipped polygon on a 64 x 64 raster.
std::vector<int> covered_rows(const std::vector<ClipVertex>& poly) {
    const int n = 64;
    const Mat4 vp = viewport(n, n);
    std::vector<int> rows(n, 0);
    for (size_t k = 1; k + 1 < poly.size(); ++k) {
        WindowVertex a = to_window(poly[0].clip, vp, DepthMode::standard),
                     b = to_window(poly[k].clip, vp, DepthMode::standard),
                     c = to_window(poly[k + 1].clip, vp, DepthMode::standard);
        if (fixed_area2(a, b, c) < 0) std::swap(b, c);
        const EdgeSetup e = setup_edges(a, b, c, n, n);
        for_each_covered(e, 0, 0, n - 1, n - 1, [&](int, int y) { rows[size_t(y)]++; });
    }
    return rows;
}

TEST(Clip, RZ1NoCoveredPixelAboveNdcMinusHalf) {
    std::vector<ClipVertex> poly = {{rz1_clip({-1, -1, -2}), {}},
                                    {rz1_clip({1, -1, -2}), {}},
                                    {rz1_clip({0, -1, 1}), {}}},
                            scratch;
    const auto naive = poly;
    clip_polygon(poly, 0, scratch);
    // y_ndc = 1 - 2 (j + 1/2) / 64 > -1/2  <=>  j <= 47: rows 0..47 must stay empty.
    const std::vector<int> rows = covered_rows(poly);
    int upper = 0, lower = 0;
    for (int j = 0; j < 64; ++j)
        (j <= 47 ? upper : lower) += rows[size_t(j)];
    EXPECT_EQ(upper, 0);
    EXPECT_GT(lower, 0);
    // The check can fail: dividing first puts v2 at NDC y = +1 (the top edge) and the naive
    // triangle covers the upper rows.
    const std::vector<int> bad = covered_rows(naive);
    int bad_upper = 0;
    for (int j = 0; j <= 47; ++j)
        bad_upper += bad[size_t(j)];
    EXPECT_GT(bad_upper, 0);
}

TEST(Clip, RZ2VertexOnTheEyePlaneAndJustBehindIt) {
    for (const double z2 : {0.0, 1e-30}) {
        std::vector<ClipVertex> poly = {{rz1_clip({-1, -1, -2}), {}},
                                        {rz1_clip({1, -1, -2}), {}},
                                        {rz1_clip({0, -1, z2}), {}}},
                                scratch;
        EXPECT_LE(poly[2].clip.w, 0.0);
        EXPECT_LT(plane_distance(poly[2].clip, ClipPlane::near_), 0.0);
        clip_polygon(poly, 0, scratch);
        ASSERT_EQ(poly.size(), 4u);
        for (const ClipVertex& v : poly) {
            // Every output vertex is finite with w >= n = 0.1 (up to one rounding).
            EXPECT_TRUE(std::isfinite(v.clip.x) && std::isfinite(v.clip.y) &&
                        std::isfinite(v.clip.z) && std::isfinite(v.clip.w));
            EXPECT_GE(v.clip.w, 0.1 * (1.0 - clip_rounding));
        }
        const std::vector<int> rows = covered_rows(poly);
        int upper = 0, lower = 0;
        for (int j = 0; j < 64; ++j)
            (j <= 47 ? upper : lower) += rows[size_t(j)];
        EXPECT_EQ(upper, 0) << "z2 = " << z2;
        EXPECT_GT(lower, 0) << "z2 = " << z2;
    }
}

} // namespace
} // namespace cl::raster
