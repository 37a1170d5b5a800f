#include "core/raster/pipeline.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace cl::raster {

namespace {

/// floor(a / b) for b > 0 and any sign of a.
int64_t floor_div(int64_t a, int64_t b) {
    const int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

/// The point of edge (inside, outside) on the plane; t from the inside vertex (see header).
ClipVertex intersect(const ClipVertex& in, double d_in, const ClipVertex& out, double d_out,
                     int n_attr) {
    const double t = d_in / (d_in - d_out);
    ClipVertex r;
    r.clip = in.clip + (out.clip - in.clip) * t;
    for (int k = 0; k < n_attr; ++k)
        r.attr[size_t(k)] = in.attr[size_t(k)] + (out.attr[size_t(k)] - in.attr[size_t(k)]) * t;
    return r;
}

} // namespace

double plane_distance(const Vec4& c, ClipPlane p) {
    switch (p) {
    case ClipPlane::near_:
        return c.z + c.w;
    case ClipPlane::far_:
        return c.w - c.z;
    case ClipPlane::left:
        return c.x + c.w;
    case ClipPlane::right:
        return c.w - c.x;
    case ClipPlane::bottom:
        return c.y + c.w;
    case ClipPlane::top:
        return c.w - c.y;
    }
    return 0.0;
}

unsigned outcode(const Vec4& c) {
    unsigned code = 0;
    for (int p = 0; p < clip_plane_count; ++p)
        // !(d >= 0) also marks a NaN coordinate as outside.
        if (!(plane_distance(c, ClipPlane(p)) >= 0.0)) code |= 1u << p;
    return code;
}

void clip_against_plane(std::vector<ClipVertex>& poly, ClipPlane plane, int n_attr,
                        std::vector<ClipVertex>& scratch) {
    scratch.clear();
    const size_t n = poly.size();
    for (size_t i = 0; i < n; ++i) {
        const ClipVertex& prev = poly[(i + n - 1) % n];
        const ClipVertex& cur = poly[i];
        const double dp = plane_distance(prev.clip, plane), dc = plane_distance(cur.clip, plane);
        const bool prev_in = dp >= 0.0, cur_in = dc >= 0.0;
        if (cur_in) {
            if (!prev_in) scratch.push_back(intersect(cur, dc, prev, dp, n_attr));
            scratch.push_back(cur);
        } else if (prev_in) {
            scratch.push_back(intersect(prev, dp, cur, dc, n_attr));
        }
    }
    poly.swap(scratch);
}

void clip_polygon(std::vector<ClipVertex>& poly, int n_attr, std::vector<ClipVertex>& scratch) {
    for (int p = 0; p < clip_plane_count && poly.size() >= 3; ++p)
        clip_against_plane(poly, ClipPlane(p), n_attr, scratch);
    if (poly.size() < 3) poly.clear();
}

WindowVertex to_window(const Vec4& clip, const Mat4& viewport, DepthMode depth) {
    WindowVertex v;
    v.inv_w = 1.0 / clip.w;
    const Vec4 ndc(clip.x * v.inv_w, clip.y * v.inv_w, clip.z * v.inv_w, 1.0);
    const Vec4 win = viewport * ndc;
    v.x = win.x;
    v.y = win.y;
    // Reversed: (w - z) / (2w) = n (f - z_dist) / ((f - n) z_dist) for the GL perspective
    // matrix; computed from w - z directly, so no 1 - d cancellation near the far plane.
    v.depth = depth == DepthMode::standard ? win.z : 0.5 * (clip.w - clip.z) * v.inv_w;
    v.fx = int64_t(std::nearbyint(v.x * double(subpixel_one)));
    v.fy = int64_t(std::nearbyint(v.y * double(subpixel_one)));
    return v;
}

int64_t fixed_area2(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c) {
    return (b.fx - a.fx) * (c.fy - a.fy) - (b.fy - a.fy) * (c.fx - a.fx);
}

bool is_top_left(int64_t dx, int64_t dy) {
    return (dy == 0 && dx > 0) || dy < 0;
}

EdgeSetup setup_edges(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c,
                      int width, int height) {
    EdgeSetup e;
    const WindowVertex* v[3] = {&a, &b, &c};
    for (int k = 0; k < 3; ++k) {
        e.fx[k] = v[k]->fx;
        e.fy[k] = v[k]->fy;
    }
    e.area2 = fixed_area2(a, b, c);
    for (int k = 0; k < 3; ++k) {
        const int n = (k + 1) % 3;
        e.top_left[k] = is_top_left(e.fx[n] - e.fx[k], e.fy[n] - e.fy[k]);
    }
    // Sample (x, y) has its centre at x * 256 + 128 in fixed point.
    const int64_t half = subpixel_one / 2;
    const int64_t minx = std::min({e.fx[0], e.fx[1], e.fx[2]});
    const int64_t maxx = std::max({e.fx[0], e.fx[1], e.fx[2]});
    const int64_t miny = std::min({e.fy[0], e.fy[1], e.fy[2]});
    const int64_t maxy = std::max({e.fy[0], e.fy[1], e.fy[2]});
    e.x0 = int(std::max<int64_t>(0, -floor_div(-(minx - half), subpixel_one)));
    e.y0 = int(std::max<int64_t>(0, -floor_div(-(miny - half), subpixel_one)));
    e.x1 = int(std::min<int64_t>(width - 1, floor_div(maxx - half, subpixel_one)));
    e.y1 = int(std::min<int64_t>(height - 1, floor_div(maxy - half, subpixel_one)));
    return e;
}

int64_t edge_value(const EdgeSetup& e, int k, int x, int y) {
    const int n = (k + 1) % 3;
    const int64_t px = int64_t(x) * subpixel_one + subpixel_one / 2;
    const int64_t py = int64_t(y) * subpixel_one + subpixel_one / 2;
    const int64_t v = (e.fx[n] - e.fx[k]) * (py - e.fy[k]) - (e.fy[n] - e.fy[k]) * (px - e.fx[k]);
    return e.top_left[k] ? v : v - 1;
}

DepthPlane depth_plane(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c) {
    DepthPlane p{a.depth, a.x, a.y, 0, 0};
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area != 0.0) {
        p.gx = ((b.depth - a.depth) * (c.y - a.y) - (c.depth - a.depth) * (b.y - a.y)) / area;
        p.gy = ((c.depth - a.depth) * (b.x - a.x) - (b.depth - a.depth) * (c.x - a.x)) / area;
    }
    return p;
}

bool screen_barycentrics(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c,
                         double px, double py, double out[3]) {
    // Each edge function relative to its own first vertex: no large absolute products.
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (area == 0.0 || !std::isfinite(area)) return false;
    const double e_bc = (c.x - b.x) * (py - b.y) - (c.y - b.y) * (px - b.x);
    const double e_ca = (a.x - c.x) * (py - c.y) - (a.y - c.y) * (px - c.x);
    const double e_ab = (b.x - a.x) * (py - a.y) - (b.y - a.y) * (px - a.x);
    out[0] = e_bc / area;
    out[1] = e_ca / area;
    out[2] = e_ab / area;
    return true;
}

bool perspective_weights(const double bary[3], const double inv_w[3], double out[3]) {
    const double q0 = bary[0] * inv_w[0], q1 = bary[1] * inv_w[1], q2 = bary[2] * inv_w[2];
    const double sum = q0 + q1 + q2;
    if (!(sum > 0.0) || !std::isfinite(sum)) return false;
    out[0] = q0 / sum;
    out[1] = q1 / sum;
    out[2] = q2 / sum;
    return true;
}

void bresenham(double x0, double y0, double x1, double y1, std::vector<std::array<int, 2>>& out) {
    // Integer Bresenham (Bresenham 1965) between the endpoint pixels; all octants.
    int ax = int(std::floor(x0)), ay = int(std::floor(y0));
    const int bx = int(std::floor(x1)), by = int(std::floor(y1));
    const int dx = std::abs(bx - ax), dy = -std::abs(by - ay);
    const int sx = ax < bx ? 1 : -1, sy = ay < by ? 1 : -1;
    int err = dx + dy;
    for (;;) {
        out.push_back({ax, ay});
        if (ax == bx && ay == by) break;
        const int e2 = 2 * err;
        if (e2 >= dy) {
            err += dy;
            ax += sx;
        }
        if (e2 <= dx) {
            err += dx;
            ay += sy;
        }
    }
}

} // namespace cl::raster
