#pragma once
/// The stages of the `raster` method, each a unit with its own tests (tests/raster). The
/// definitions both our rasterizer and the OpenGL twin follow are in core/raster/shading.h.
///
///   vertex    world -> clip with view = look_at, projection = perspective / orthographic
///             (core/math/transform.h: GL clip space, -w <= x, y, z <= w)
///   clip      Sutherland-Hodgman against the six planes in clip space (no divide before it)
///   window    perspective divide + viewport; window depth (standard or reversed)
///   setup     8 sub-pixel bit fixed point, orientation, back-face and degenerate culling,
///             edge functions with the top-left rule, bounding box
///   coverage  integer edge functions stepped per sample row, branch-free, several samples at
///             once with the window depth (simd_rows.cpp, Highway)
///   interp    screen-space barycentrics from the unsnapped window positions (relative to a
///             vertex), perspective-correct weights from 1/w; a row of them at once (simd_rows)
///   lines     Bresenham lines for the wireframe AOV

#include "core/math/mat.h"
#include "core/math/vec.h"

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

namespace cl::raster {

/// GL-style sub-pixel precision: window positions are snapped to 1/256 of a sample.
constexpr int subpixel_bits = 8;
constexpr int64_t subpixel_one = int64_t(1) << subpixel_bits;

/// Attributes carried through clipping: world position (3), world normal (3), uv (2) and, for
/// Gouraud, the front and back colours D, S (12). One vertex = clip position + this many.
constexpr int max_attributes = 20;

struct ClipVertex {
    Vec4 clip;
    std::array<double, max_attributes> attr{};
};

/// The six frustum planes, in the order the clipper visits them.
enum class ClipPlane { near_, far_, left, right, bottom, top };
constexpr int clip_plane_count = 6;

/// Signed distance of a clip-space point to a plane; >= 0 is inside. near: z + w, far: w - z,
/// left: x + w, right: w - x, bottom: y + w, top: w - y (Blinn & Newell 1978).
double plane_distance(const Vec4& c, ClipPlane p);

/// Bit mask of the planes a point is outside of (bit i = plane i), 0 when inside all.
unsigned outcode(const Vec4& c);

/// Sutherland-Hodgman clipping of a convex polygon against one plane, in place. The
/// intersection of an edge is always computed from its inside vertex toward its outside vertex,
/// so an edge shared by two triangles is cut at bit-identical points whatever its direction.
/// Attributes are interpolated linearly in clip space with the same t. `n_attr` of them.
void clip_against_plane(std::vector<ClipVertex>& poly, ClipPlane plane, int n_attr,
                        std::vector<ClipVertex>& scratch);

/// Clips against all six planes; the result is empty or a convex polygon with >= 3 vertices,
/// every one with w > 0 (a vertex behind the eye is clipped, never divided).
void clip_polygon(std::vector<ClipVertex>& poly, int n_attr, std::vector<ClipVertex>& scratch);

/// Depth formats of the z-buffer (see shading.h for the exact definitions).
enum class DepthMode { standard, reversed };

/// A vertex after the perspective divide and viewport, in the (supersampled) sample raster.
struct WindowVertex {
    double x = 0, y = 0;    ///< window position, samples; y = 0 at the top
    int64_t fx = 0, fy = 0; ///< snapped: round-to-nearest-even(x * 256)
    double inv_w = 1;       ///< 1 / w_clip
    double depth = 0;       ///< window depth in the selected format, double (stored as float)
};

/// Perspective divide and viewport (`viewport` = transform.h viewport(width, height) of the
/// sample raster), and window depth: standard d = (z/w + 1)/2 (the viewport's z row),
/// reversed d = (w - z)/(2 w), both in double.
WindowVertex to_window(const Vec4& clip, const Mat4& viewport, DepthMode depth);

/// Twice the signed area (b - a) x (c - a) in fixed point (1/65536 sample^2). Window y points
/// down, so a triangle counter-clockwise in NDC (GL front face) has a NEGATIVE value here.
int64_t fixed_area2(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c);

/// A triangle ready for coverage: vertices reordered so that fixed_area2 > 0.
struct EdgeSetup {
    int64_t fx[3], fy[3];
    int64_t area2 = 0;
    bool top_left[3] = {};                ///< edge k runs from vertex k to vertex (k+1) % 3
    int x0 = 0, y0 = 0, x1 = -1, y1 = -1; ///< sample bounding box, inclusive; empty if x1 < x0
};

/// Top-left rule for an edge a -> b of a triangle with positive fixed_area2 (clockwise on the
/// y-down screen): a top edge is horizontal and runs to the right (dy == 0, dx > 0), a left
/// edge runs up the screen (dy < 0). D3D10 / GL rasterization rules.
bool is_top_left(int64_t dx, int64_t dy);

/// Edge setup of three window vertices (already in positive order) clipped to the raster.
EdgeSetup setup_edges(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c,
                      int width, int height);

/// Edge function of edge k at the centre of sample (x, y): (b - a) x (p - a), p = centre, in
/// fixed point, minus 1 for edges that are not top-left, so that "covered" is value >= 0.
int64_t edge_value(const EdgeSetup& e, int k, int x, int y);

/// Covered samples of row y inside [xa, xb] (clipped to the bounding box): writes a 0/1 mask
/// per sample into mask[0 .. xb - xa]. Returns the number covered. Several samples at once
/// (simd_rows.cpp, Highway), equal to edge_value(...) >= 0 for all three edges, exactly.
int cover_row(const EdgeSetup& e, int y, int xa, int xb, uint8_t* mask);

/// The window-depth plane of a triangle from its unsnapped positions:
/// d(px, py) = d0 + gx (px - x0) + gy (py - y0), (x0, y0, d0) = vertex a; gx = gy = 0 when the
/// unsnapped area is 0.
struct DepthPlane {
    double d0 = 0, x0 = 0, y0 = 0, gx = 0, gy = 0;
};
DepthPlane depth_plane(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c);

/// The float depth of sample (x, y): float((d0 + gx ((x + 0.5) - x0)) + gy ((y + 0.5) - y0)),
/// in that order (the definition cover_depth_row's lanes follow bit for bit).
inline float depth_at(const DepthPlane& p, int x, int y) {
    return float(p.d0 + p.gx * (x + 0.5 - p.x0) + p.gy * (y + 0.5 - p.y0));
}

/// cover_row, and depth[i] = depth_at(plane, xa + i, y) for every sample of [xa, xb] (covered
/// or not), several samples at once.
int cover_depth_row(const EdgeSetup& e, const DepthPlane& plane, int y, int xa, int xb,
                    uint8_t* mask, float* depth);

/// Calls f(x, y) for every covered sample in the bounding box clipped to [cx0, cx1] x [cy0, cy1].
template <class F>
int64_t for_each_covered(const EdgeSetup& e, int cx0, int cy0, int cx1, int cy1, F&& f) {
    const int xa = std::max(e.x0, cx0), xb = std::min(e.x1, cx1);
    const int ya = std::max(e.y0, cy0), yb = std::min(e.y1, cy1);
    if (xa > xb || ya > yb) return 0;
    constexpr int span = 64; // samples per mask segment (stack buffer, no allocation)
    uint8_t mask[span];
    int64_t n = 0;
    for (int y = ya; y <= yb; ++y)
        for (int s0 = xa; s0 <= xb; s0 += span) {
            const int s1 = std::min(xb, s0 + span - 1);
            if (cover_row(e, y, s0, s1, mask) == 0) continue;
            for (int x = s0; x <= s1; ++x)
                if (mask[x - s0]) {
                    f(x, y);
                    ++n;
                }
        }
    return n;
}

/// Screen-space barycentrics of the point (px, py) (sample units) in the triangle a, b, c,
/// each edge function evaluated relative to one of its own vertices (scenes/stress/STIFF-CASES.md RZ-6), in
/// double from the unsnapped positions. Returns false for a zero area.
bool screen_barycentrics(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c,
                         double px, double py, double out[3]);

/// Perspective-correct weights from screen-space barycentrics: w_i = (b_i / w_i) / sum_j
/// (b_j / w_j) (Heckbert 1989). The interpolated attribute is sum_i w_i a_i. Returns false if
/// the denominator is not positive and finite (a point beyond the plane's horizon).
bool perspective_weights(const double bary[3], const double inv_w[3], double out[3]);

/// For the samples xa .. xb of row y (centres x + 0.5, y + 0.5) of triangle a, b, c: w0[i],
/// w1[i], w2[i] = screen_barycentrics then perspective_weights, bit for bit, or 1/3 each where
/// either fails (zero area, a point beyond the horizon: the centroid stands in). Several samples
/// at once (simd_rows.cpp).
void interpolation_weights_row(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c,
                               int y, int xa, int xb, double* w0, double* w1, double* w2);

/// Window depth interpolated in screen space (depth is affine in window x, y).
inline double interpolate_depth(const double bary[3], const double depth[3]) {
    return bary[0] * depth[0] + bary[1] * depth[1] + bary[2] * depth[2];
}

/// Depth test of a fragment of (float) depth d against the stored value: standard LESS,
/// reversed GREATER. The clear value is 1 (standard) or 0 (reversed).
inline bool depth_passes(float d, float stored, DepthMode m) {
    return m == DepthMode::standard ? d < stored : d > stored;
}
inline float depth_clear(DepthMode m) {
    return m == DepthMode::standard ? 1.0f : 0.0f;
}

/// Pixels of a Bresenham line between the pixels containing the two endpoints (x, y in pixel
/// units, y down), both endpoints included, one pixel per step of the major axis.
void bresenham(double x0, double y0, double x1, double y1, std::vector<std::array<int, 2>>& out);

} // namespace cl::raster
