#include "core/radiosity/form_factor.h"

#include "core/base/check.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cl::radiosity {

namespace {

constexpr double inv_two_pi = 0.5 / std::numbers::pi;

Polygon finish(Polygon p) {
    // Area vector by the fan from v0 (exact for planar convex polygons).
    Vec3 an(0.0), c(0.0);
    for (int k = 1; k + 1 < p.count; ++k) {
        const Vec3 t = cross(p.v[size_t(k)] - p.v[0], p.v[size_t(k + 1)] - p.v[0]);
        const double ta = 0.5 * length(t);
        an += t;
        c += (p.v[0] + p.v[size_t(k)] + p.v[size_t(k + 1)]) * (ta / 3.0);
    }
    const double len = length(an);
    p.area = 0.5 * len;
    p.normal = len > 0.0 ? an / len : Vec3(0.0);
    p.centroid = p.area > 0.0 ? c / p.area : p.v[0];
    return p;
}

/// Sutherland-Hodgman against the half-space n . (p - x) >= 0.
Polygon clip_above(const Polygon& in, const Vec3& x, const Vec3& n) {
    Polygon out;
    out.normal = in.normal;
    for (int k = 0; k < in.count; ++k) {
        const Vec3& a = in.v[size_t(k)];
        const Vec3& b = in.v[size_t((k + 1) % in.count)];
        const double da = dot(n, a - x), db = dot(n, b - x);
        if (da >= 0.0 && out.count < 8) out.v[size_t(out.count++)] = a;
        if ((da >= 0.0) != (db >= 0.0) && out.count < 8) {
            const double t = da / (da - db);
            out.v[size_t(out.count++)] = a + (b - a) * t;
        }
    }
    return out;
}

} // namespace

Polygon make_triangle(const Vec3& p0, const Vec3& p1, const Vec3& p2) {
    Polygon p;
    p.v[0] = p0;
    p.v[1] = p1;
    p.v[2] = p2;
    p.count = 3;
    return finish(p);
}

Polygon make_parallelogram(const Vec3& o, const Vec3& a, const Vec3& b) {
    Polygon p;
    p.v[0] = o;
    p.v[1] = o + a;
    p.v[2] = o + a + b;
    p.v[3] = o + b;
    p.count = 4;
    return finish(p);
}

Polygon make_polygon(const std::vector<Vec3>& vertices) {
    CL_CHECK(vertices.size() >= 3 && vertices.size() <= 8);
    Polygon p;
    for (const Vec3& v : vertices)
        p.v[size_t(p.count++)] = v;
    return finish(p);
}

double point_to_polygon(const Vec3& x, const Vec3& n, const Polygon& poly) {
    if (poly.count < 3) return 0.0;
    // One-sided: x must be on the front side of the polygon's plane.
    if (!(dot(poly.normal, x - poly.v[0]) > 0.0)) return 0.0;
    const Polygon p = clip_above(poly, x, n);
    if (p.count < 3) return 0.0;
    double sum = 0.0;
    for (int k = 0; k < p.count; ++k) {
        const Vec3 r0 = p.v[size_t(k)] - x, r1 = p.v[size_t((k + 1) % p.count)] - x;
        const Vec3 c = cross(r0, r1);
        const double cl = length(c);
        if (!(cl > 0.0)) continue; // collinear with x: the edge subtends no angle
        const double beta = std::atan2(cl, dot(r0, r1));
        sum += beta * dot(n, c) / cl;
    }
    return std::abs(sum) * inv_two_pi;
}

std::vector<Vec3> sample_points(const Polygon& p, int samples) {
    const int m = std::max(1, int(std::ceil(std::sqrt(double(std::max(1, samples))))));
    std::vector<Vec3> pts;
    auto triangle = [&](const Vec3& o, const Vec3& a, const Vec3& b, int mm) {
        // Lattice subdivision into mm^2 congruent triangles; centroids of up and down cells.
        for (int j = 0; j < mm; ++j)
            for (int i = 0; i + j < mm; ++i) {
                pts.push_back(o + a * ((i + 1.0 / 3.0) / mm) + b * ((j + 1.0 / 3.0) / mm));
                if (i + j + 1 < mm)
                    pts.push_back(o + a * ((i + 2.0 / 3.0) / mm) + b * ((j + 2.0 / 3.0) / mm));
            }
    };
    if (p.count == 4) {
        const Vec3 a = p.v[1] - p.v[0], b = p.v[3] - p.v[0];
        if (length(p.v[2] - (p.v[0] + a + b)) <= 1e-9 * (length(a) + length(b))) {
            for (int j = 0; j < m; ++j)
                for (int i = 0; i < m; ++i)
                    pts.push_back(p.v[0] + a * ((i + 0.5) / m) + b * ((j + 0.5) / m));
            return pts;
        }
    }
    if (p.count == 3) {
        triangle(p.v[0], p.v[1] - p.v[0], p.v[2] - p.v[0], m);
        return pts;
    }
    // Fan: each triangle gets a lattice resolution so that point density is about uniform.
    for (int k = 1; k + 1 < p.count; ++k) {
        const Vec3 a = p.v[size_t(k)] - p.v[0], b = p.v[size_t(k + 1)] - p.v[0];
        const double frac = 0.5 * length(cross(a, b)) / p.area;
        triangle(p.v[0], a, b, std::max(1, int(std::lround(m * std::sqrt(frac)))));
    }
    return pts;
}

bool facing_away(const Polygon& i, const Polygon& j) {
    // Fixed slack relative to the patch size: vertices within rounding of a plane count as
    // on it (coplanar neighbours have exactly zero form factor).
    auto any_above = [](const Polygon& base, const Polygon& other) {
        const double scale = std::sqrt(std::max(base.area, other.area));
        const double slack = 1e-12 * scale; // ~1e4 ulps of the coordinates: rounding only
        for (int k = 0; k < other.count; ++k)
            if (dot(base.normal, other.v[size_t(k)] - base.centroid) > slack) return true;
        return false;
    };
    return !any_above(i, j) || !any_above(j, i);
}

double patch_form_factor(const Polygon& pi, const std::vector<Vec3>& xi, const Polygon& pj,
                         const std::vector<Vec3>& yj, FormFactorKind kind,
                         const Visibility& visible, int64_t& rays) {
    if (xi.empty() || yj.empty() || facing_away(pi, pj)) return 0.0;
    double sum = 0.0;
    if (kind == FormFactorKind::analytic) {
        for (size_t k = 0; k < xi.size(); ++k) {
            const double f = point_to_polygon(xi[k], pi.normal, pj);
            if (f == 0.0) continue;
            if (visible) {
                ++rays;
                if (!visible(xi[k], pi.normal, yj[k % yj.size()], pj.normal)) continue;
            }
            sum += f;
        }
        return sum / double(xi.size());
    }
    const double dA = pj.area / double(yj.size());
    for (const Vec3& x : xi)
        for (const Vec3& y : yj) {
            const Vec3 d = y - x;
            const double r2 = dot(d, d);
            if (!(r2 > 0.0)) continue;
            const double r = std::sqrt(r2);
            const double ci = dot(pi.normal, d) / r, cj = -dot(pj.normal, d) / r;
            if (ci <= 0.0 || cj <= 0.0) continue;
            if (visible) {
                ++rays;
                if (!visible(x, pi.normal, y, pj.normal)) continue;
            }
            sum += ci * cj * dA / (std::numbers::pi * r2 + dA);
        }
    return sum / double(xi.size());
}

} // namespace cl::radiosity
