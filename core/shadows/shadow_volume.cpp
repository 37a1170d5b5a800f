#include "core/shadows/shadow_volume.h"
#include "core/math/position_key.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>
#include <map>
#include <unordered_map>

namespace cl::shadows {

namespace {

std::string fmt_point(const Vec3& p) {
    return fmt::format("({:g}, {:g}, {:g})", p.x, p.y, p.z);
}

/// det[c0 c1 c2 c3] of four homogeneous columns.
double det4(const Vec4& c0, const Vec4& c1, const Vec4& c2, const Vec4& c3) {
    // Laplace expansion by 2x2 minors of rows (0,1) and (2,3).
    const double s0 = c0.x * c1.y - c1.x * c0.y, s1 = c0.x * c2.y - c2.x * c0.y;
    const double s2 = c0.x * c3.y - c3.x * c0.y, s3 = c1.x * c2.y - c2.x * c1.y;
    const double s4 = c1.x * c3.y - c3.x * c1.y, s5 = c2.x * c3.y - c3.x * c2.y;
    const double t5 = c2.z * c3.w - c3.z * c2.w, t4 = c1.z * c3.w - c3.z * c1.w;
    const double t3 = c1.z * c2.w - c2.z * c1.w, t2 = c0.z * c3.w - c3.z * c0.w;
    const double t1 = c0.z * c2.w - c2.z * c0.w, t0 = c0.z * c1.w - c1.z * c0.w;
    return s0 * t5 - s1 * t4 + s2 * t3 + s3 * t2 - s4 * t1 + s5 * t0;
}

double det3(const Vec3& a, const Vec3& b, const Vec3& c) {
    return dot(a, cross(b, c));
}

} // namespace

Expected<AdjacencyMesh> build_adjacency(const TriangleMesh& mesh, const SourceLoc& loc) {
    AdjacencyMesh out;
    std::unordered_map<PositionKey, uint32_t, PositionHash> weld;
    std::vector<uint32_t> remap(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const auto [it, inserted] =
            weld.try_emplace(key_of(mesh.positions[i]), uint32_t(out.positions.size()));
        if (inserted) out.positions.push_back(Vec3(mesh.positions[i]));
        remap[i] = it->second;
    }
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        const std::array<uint32_t, 3> tri = {remap[mesh.indices[3 * t]],
                                             remap[mesh.indices[3 * t + 1]],
                                             remap[mesh.indices[3 * t + 2]]};
        if (tri[0] == tri[1] || tri[1] == tri[2] || tri[2] == tri[0]) {
            ++out.dropped_degenerate;
            continue;
        }
        out.triangles.push_back(tri);
    }
    // Directed edge -> the triangles that contain it.
    std::map<std::pair<uint32_t, uint32_t>, std::vector<uint32_t>> directed;
    for (uint32_t t = 0; t < out.triangles.size(); ++t)
        for (int k = 0; k < 3; ++k)
            directed[{out.triangles[t][size_t(k)], out.triangles[t][size_t((k + 1) % 3)]}]
                .push_back(t);
    size_t boundary = 0, nonmanifold = 0;
    std::string first_problem;
    auto note = [&](const char* what, uint32_t a, uint32_t b) {
        if (first_problem.empty())
            first_problem = fmt::format("{} edge {} - {}", what, fmt_point(out.positions[a]),
                                        fmt_point(out.positions[b]));
    };
    for (const auto& [e, tris] : directed) {
        const auto [a, b] = e;
        const auto rev = directed.find({b, a});
        const size_t n_rev = rev == directed.end() ? 0 : rev->second.size();
        if (tris.size() > 1 || n_rev > 1) {
            if (a < b) ++nonmanifold, note("non-manifold", a, b);
            continue;
        }
        if (n_rev == 0) {
            // Reversed winding shows up as the same directed edge twice (caught above) or as a
            // boundary here; both leak.
            ++boundary;
            note("boundary", a, b);
            continue;
        }
        if (a < b) out.edges.push_back({a, b, tris[0], rev->second[0]});
    }
    if (boundary > 0 || nonmanifold > 0) {
        Diagnostic d = make_error(
            loc, fmt::format("shadow volume: the occluder is not a closed 2-manifold ({} boundary "
                             "edge(s), {} non-manifold edge(s)); stencil counts would leak",
                             boundary, nonmanifold));
        d.notes.push_back("first: " + first_problem);
        d.notes.push_back("fallback: use shadows = map for this light, or close the mesh");
        return d;
    }
    return out;
}

Vec4 point_light_h(const Vec3& position) {
    return Vec4(position, 1.0);
}
Vec4 directional_light_h(const Vec3& direction) {
    return Vec4(-normalize(direction), 0.0);
}

std::vector<uint8_t> lit_faces(const AdjacencyMesh& m, const Vec4& light, FacingRule rule) {
    std::vector<uint8_t> lit(m.triangles.size());
    const Vec3 L = light.xyz();
    for (size_t t = 0; t < m.triangles.size(); ++t) {
        const Vec3& p0 = m.positions[m.triangles[t][0]];
        const Vec3& p1 = m.positions[m.triangles[t][1]];
        const Vec3& p2 = m.positions[m.triangles[t][2]];
        const Vec3 n = cross(p1 - p0, p2 - p0);
        // Plane (n, -n.p0) against the homogeneous light: n.(L - p0) for a point light, n.(-d)
        // for a directional one. A light exactly at a corner is exactly edge-on (0), not the
        // rounding residue of n.(L - p0).
        const bool corner = light.w != 0.0 && (p0 == L || p1 == L || p2 == L);
        const double side = corner ? 0.0 : (light.w != 0.0 ? dot(n, L - p0) : dot(n, L));
        lit[t] = (rule == FacingRule::inclusive ? side >= 0.0 : side > 0.0) ? 1 : 0;
    }
    return lit;
}

std::vector<uint32_t> silhouette_edges(const AdjacencyMesh& m, const std::vector<uint8_t>& lit) {
    std::vector<uint32_t> out;
    for (uint32_t e = 0; e < m.edges.size(); ++e)
        if (lit[m.edges[e].left] != lit[m.edges[e].right]) out.push_back(e);
    return out;
}

std::vector<HTriangle> ShadowVolume::all() const {
    std::vector<HTriangle> out = sides;
    out.insert(out.end(), light_cap.begin(), light_cap.end());
    out.insert(out.end(), dark_cap.begin(), dark_cap.end());
    return out;
}

ShadowVolume build_shadow_volume(const AdjacencyMesh& m, const Vec4& light, FacingRule rule) {
    ShadowVolume vol;
    const std::vector<uint8_t> lit = lit_faces(m, light, rule);
    const bool point = light.w != 0.0;
    const Vec3 L = light.xyz();
    auto finite = [&](uint32_t i) { return Vec4(m.positions[i], 1.0); };
    // Extrusion of vertex i to infinity; false when it sits exactly on the light (SV-7).
    auto extruded = [&](uint32_t i, Vec4& out) {
        if (!point) {
            out = Vec4(-L, 0.0); // every point goes to the light's antipode at infinity
            return true;
        }
        const Vec3 d = m.positions[i] - L;
        if (d == Vec3(0, 0, 0)) return false;
        out = Vec4(d, 0.0);
        return true;
    };
    std::vector<uint8_t> at_light(m.positions.size(), 0);
    if (point)
        for (size_t i = 0; i < m.positions.size(); ++i)
            if (m.positions[i] == L) at_light[i] = 1, ++vol.dropped_extrusions;

    for (uint32_t e : silhouette_edges(m, lit)) {
        const AdjacencyMesh::Edge& edge = m.edges[e];
        // Orient the edge as it runs in the lit triangle.
        const bool left_lit = lit[edge.left] != 0;
        const uint32_t a = left_lit ? edge.a : edge.b, b = left_lit ? edge.b : edge.a;
        Vec4 ai, bi;
        const bool ha = extruded(a, ai), hb = extruded(b, bi);
        if (!point) {
            vol.sides.push_back({{finite(b), finite(a), ai}});
            continue;
        }
        if (ha) vol.sides.push_back({{finite(b), finite(a), ai}});
        if (hb) vol.sides.push_back({{finite(b), ha ? ai : finite(a), bi}});
    }
    for (size_t t = 0; t < m.triangles.size(); ++t) {
        const auto& tri = m.triangles[t];
        if (lit[t]) {
            vol.light_cap.push_back({{finite(tri[0]), finite(tri[1]), finite(tri[2])}});
        } else if (point) {
            HTriangle h;
            bool ok = true;
            for (int k = 0; k < 3; ++k)
                ok = ok && extruded(tri[size_t(k)], h.v[size_t(k)]);
            if (ok) vol.dark_cap.push_back(h);
        }
    }
    return vol;
}

ShadowVolume build_triangle_volumes(const TriangleMesh& mesh, const Vec4& light) {
    ShadowVolume vol;
    const bool point = light.w != 0.0;
    const Vec3 L = light.xyz();
    for (size_t t = 0; t < mesh.triangle_count(); ++t) {
        Vec3 p[3];
        for (int k = 0; k < 3; ++k)
            p[k] = Vec3(mesh.positions[mesh.indices[3 * t + size_t(k)]]);
        const Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
        const double side = point ? dot(n, L - p[0]) : dot(n, L);
        if (side == 0.0) continue;             // edge-on (or degenerate): encloses nothing
        if (side < 0.0) std::swap(p[1], p[2]); // turn the lit side toward the light
        auto inf = [&](const Vec3& x, Vec4& out) {
            out = point ? Vec4(x - L, 0.0) : Vec4(-L, 0.0);
            return !(point && x == L);
        };
        vol.light_cap.push_back({{Vec4(p[0], 1.0), Vec4(p[1], 1.0), Vec4(p[2], 1.0)}});
        for (int k = 0; k < 3; ++k) {
            const Vec3& a = p[k];
            const Vec3& b = p[(k + 1) % 3];
            Vec4 ai, bi;
            const bool ha = inf(a, ai), hb = inf(b, bi);
            if (!point) {
                vol.sides.push_back({{Vec4(b, 1.0), Vec4(a, 1.0), ai}});
                continue;
            }
            if (ha) vol.sides.push_back({{Vec4(b, 1.0), Vec4(a, 1.0), ai}});
            if (hb) vol.sides.push_back({{Vec4(b, 1.0), ha ? ai : Vec4(a, 1.0), bi}});
        }
        if (point) {
            HTriangle dark;
            const Vec3 rev[3] = {p[0], p[2], p[1]};
            bool ok = true;
            for (int k = 0; k < 3; ++k)
                ok = inf(rev[k], dark.v[size_t(k)]) && ok;
            if (ok) vol.dark_cap.push_back(dark);
        }
    }
    return vol;
}

Mat4 infinite_perspective(double fov_y_degrees, double aspect, double near) {
    const double f = 1.0 / std::tan(fov_y_degrees * (3.14159265358979323846 / 180.0) * 0.5);
    Mat4 p;
    p(0, 0) = f / aspect;
    p(1, 1) = f;
    p(2, 2) = -1.0;
    p(2, 3) = -2.0 * near;
    p(3, 2) = -1.0;
    return p;
}

uint8_t stencil_step(uint8_t v, int delta, StencilOps ops) {
    if (ops == StencilOps::wrap) return uint8_t(v + delta); // modulo 256
    if (delta > 0) return v == 255 ? v : uint8_t(v + 1);
    return v == 0 ? v : uint8_t(v - 1);
}

uint8_t stencil_after(int increments, int decrements, StencilOps ops) {
    uint8_t s = 0;
    for (int i = 0; i < increments; ++i)
        s = stencil_step(s, +1, ops);
    for (int i = 0; i < decrements; ++i)
        s = stencil_step(s, -1, ops);
    return s;
}

std::vector<Crossing> volume_crossings(const ShadowVolume& vol, const Vec3& o, const Vec3& d) {
    std::vector<Crossing> out;
    const Vec4 origin(o, 1.0), dir(d, 0.0);
    auto visit = [&](const HTriangle& h) {
        // Side of the ray origin: det[V0 V1 V2 (o,1)] < 0 means outside (for a finite triangle
        // it is -n.(o - p0)), so a crossing enters the volume. Zero: the ray lies in the plane.
        const double side = det4(h.v[0], h.v[1], h.v[2], origin);
        if (side == 0.0) return;
        const int enter = side < 0 ? +1 : -1;
        if (h.v[0].w == 0 && h.v[1].w == 0 && h.v[2].w == 0) {
            // A triangle on the plane at infinity: the ray reaches it at t = inf in direction d,
            // inside iff d = sum a_i V_i with every a_i >= 0 (Cramer's rule, signs only).
            const Vec3 A = h.v[0].xyz(), B = h.v[1].xyz(), C = h.v[2].xyz();
            const double D = det3(A, B, C);
            if (D == 0.0) return;
            const double a = det3(d, B, C) / D, b = det3(A, d, C) / D, c = det3(A, B, d) / D;
            if (a >= 0 && b >= 0 && c >= 0)
                out.push_back({std::numeric_limits<double>::infinity(), enter});
            return;
        }
        // Finite crossing: (o + t d, 1) = sum a_i V_i, a_i >= 0. The ray's line is spanned by
        // (o,1) and (d,0); a_i is proportional to the determinant with V_i replaced by the
        // point, and the point's t follows from the plane equation of the triangle.
        const double denom = det4(h.v[0], h.v[1], h.v[2], dir);
        if (denom == 0.0) return; // parallel to the plane
        const double t = -side / denom;
        if (!(t > 0)) return;
        const Vec4 x(o + d * t, 1.0);
        // Barycentric signs: with X in the plane, X = sum a_i V_i; a_0 has the sign of
        // det[X V1 V2 W] / det[V0 V1 V2 W] for any W off the plane; W = (o,1) (side != 0).
        const double a0 = det4(x, h.v[1], h.v[2], origin) / side;
        const double a1 = det4(h.v[0], x, h.v[2], origin) / side;
        const double a2 = det4(h.v[0], h.v[1], x, origin) / side;
        if (a0 >= 0 && a1 >= 0 && a2 >= 0) out.push_back({t, enter});
    };
    for (const HTriangle& h : vol.sides)
        visit(h);
    for (const HTriangle& h : vol.light_cap)
        visit(h);
    for (const HTriangle& h : vol.dark_cap)
        visit(h);
    std::sort(out.begin(), out.end(),
              [](const Crossing& a, const Crossing& b) { return a.t < b.t; });
    return out;
}

StencilCount stencil_count(const std::vector<Crossing>& crossings, const Vec3& dir,
                           double t_visible, StencilMode mode, const StencilCamera& cam) {
    StencilCount s;
    const double axial = dot(dir, cam.forward); // view depth per unit t
    for (const Crossing& c : crossings) {
        if (std::isinf(c.t)) {
            // The dark cap at infinity: visible only in front of the eye and with the far plane
            // at infinity (z_ndc = 1 exactly, kept by the inclusive clip, SV-3); it always
            // fails the depth test against any finite surface.
            if (!(axial > 0) || !cam.infinite_far) continue;
        } else if (c.t * axial < cam.near) {
            continue; // clipped by the near plane
        }
        const bool depth_pass = c.t < t_visible;
        if (mode == StencilMode::zpass && depth_pass) (c.enter > 0 ? s.increments : s.decrements)++;
        if (mode == StencilMode::zfail && !depth_pass)
            (c.enter < 0 ? s.increments : s.decrements)++;
    }
    return s;
}

} // namespace cl::shadows
