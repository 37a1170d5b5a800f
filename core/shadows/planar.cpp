#include "core/shadows/planar.h"

#include <cmath>

namespace cl::shadows {

namespace {
// The guard keeps occluder points at most this fraction of the light's height closer to the
// light's level than the light itself: a point AT the light's level projects to infinity
// (w = 0). 1e-6 bounds the projected distance to ~1e6 times the light height, finite in float.
constexpr double k_light_level_margin = 1e-6;

/// Sutherland-Hodgman against the half-space f(x) >= 0 (f linear in x).
template <class F> std::vector<Vec3> clip(const std::vector<Vec3>& poly, F&& f) {
    std::vector<Vec3> out;
    for (size_t i = 0; i < poly.size(); ++i) {
        const Vec3& a = poly[i];
        const Vec3& b = poly[(i + 1) % poly.size()];
        const double fa = f(a), fb = f(b);
        if (fa >= 0) out.push_back(a);
        if ((fa >= 0) != (fb >= 0)) {
            // From the inside vertex toward the outside one, as the rasterizer's clipper does.
            const bool a_in = fa >= 0;
            const Vec3& in = a_in ? a : b;
            const Vec3& outside = a_in ? b : a;
            const double fi = a_in ? fa : fb, fo = a_in ? fb : fa;
            out.push_back(in + (outside - in) * (fi / (fi - fo)));
        }
    }
    return out;
}
} // namespace

Plane plane_through(const Vec3& point, const Vec3& normal) {
    const Vec3 n = normalize(normal);
    return {n, -dot(n, point)};
}

Mat4 planar_shadow_matrix(const Plane& plane, const Vec4& L) {
    // Blinn 1988: M = (pi . L) I - L pi^T. Then pi . (M x) = (pi.L)(pi.x) - (pi.L)(pi.x) = 0,
    // and M x = (pi.L) x - (pi.x) L is on the line through x and L.
    const double pi[4] = {plane.n.x, plane.n.y, plane.n.z, plane.d};
    const double l[4] = {L.x, L.y, L.z, L.w};
    const double pl = plane.eval(L);
    Mat4 m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m(r, c) = (r == c ? pl : 0.0) - l[r] * pi[c];
    return m;
}

std::vector<Vec3> planar_shadow_polygon(const std::array<Vec3, 3>& tri, const Plane& plane,
                                        const Vec4& light, bool guard) {
    const double pl = plane.eval(light);
    if (!(pl > 0)) return {}; // the light is not on the receiver's lit side: no shadow at all
    std::vector<Vec3> poly(tri.begin(), tri.end());
    if (guard) {
        // 1. Only what is in front of the plane can shadow its front (behind it: false shadow).
        poly = clip(poly, [&](const Vec3& x) { return plane.eval(x); });
        // 2. Point light: only what is below the light's level (w = pi.L - pi.x > 0); beyond it
        //    the projection goes through infinity and comes back mirrored (anti-shadow).
        if (light.w != 0.0 && !poly.empty())
            poly = clip(poly, [&](const Vec3& x) {
                return pl * (1.0 - k_light_level_margin) - plane.eval(x);
            });
    }
    const Mat4 m = planar_shadow_matrix(plane, light);
    std::vector<Vec3> out;
    for (const Vec3& x : poly) {
        const Vec4 h = m * Vec4(x, 1.0);
        if (!(h.w > 0)) continue; // never divide by w <= 0 (only reachable with guard = false)
        out.push_back(h.xyz() / h.w);
    }
    return out.size() >= 3 ? out : std::vector<Vec3>{};
}

bool point_in_true_shadow(const Vec3& q, const std::array<Vec3, 3>& tri, const Vec4& light) {
    // Segment q -> light (point) or ray q -> -dir (directional) against the triangle.
    const Vec3 dir = light.w != 0.0 ? light.xyz() - q : light.xyz();
    const Vec3 e1 = tri[1] - tri[0], e2 = tri[2] - tri[0];
    const Vec3 pv = cross(dir, e2);
    const double det = dot(e1, pv);
    if (det == 0.0) return false;
    const Vec3 tv = q - tri[0];
    const double u = dot(tv, pv) / det;
    const Vec3 qv = cross(tv, e1);
    const double v = dot(dir, qv) / det;
    const double t = dot(e2, qv) / det;
    if (u < 0 || v < 0 || u + v > 1) return false;
    return t > 0 && (light.w == 0.0 || t < 1.0);
}

} // namespace cl::shadows
