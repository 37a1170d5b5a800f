#include "core/scene/tessellate.h"
#include "core/math/position_key.h"

#include "core/math/transform.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <numbers>
#include <unordered_map>

// Conventions of the tessellations (object space, before the object's transform):
//   sphere  UV sphere, `segments` around +Y and max(2, segments/2) rings. A point at polar
//           angle theta (from +Y) and azimuth phi is center + r (sin t cos p, cos t, -sin t sin p):
//           phi runs counter-clockwise seen from +Y, starting at +X. uv = (phi / 2pi, 1 -
//           theta/pi), so v = 1 at the north pole (+Y). Triangles are CCW seen from outside.
//           Watertight by position: every vertex is computed once per (ring, segment) and
//           shared by index with its neighbours; the uv seam (u = 0 and u = 1) and the poles
//           (one copy per segment, u at the segment's centre) repeat a vertex with bit-identical
//           position and normal and a different uv, because one index carries all attributes.
//   quad    4 vertices, uv (0,0) at position - u/2 - v/2, (1,0) at +u/2 - v/2, (1,1), (0,1);
//           triangles (0,1,2), (0,2,3): counter-clockwise seen from the side u x v points to.
//   box     24 vertices (4 per face, so each face has its own normal and uv 0..1) and 12
//           triangles, CCW seen from outside; corners are exactly min/max per component, so
//           faces meet at bit-identical positions.
//   mesh    smooth = false: face normals, vertices split per triangle. smooth = true: the file's
//           normals, or when it has none, area-weighted vertex normals accumulated over every
//           vertex at the same position (so uv seams do not crease the shading). Triangles of
//           zero area are dropped: they cover nothing and have no normal.

namespace cl {

namespace {

Vec3 to_double(const Vec3f& v) {
    return Vec3(v);
}

/// Twice the area times the unit normal of triangle t (0 for a degenerate one), in double.
Vec3 area_normal(const TriangleMesh& m, size_t t) {
    const Vec3 p0 = to_double(m.positions[m.indices[3 * t]]);
    const Vec3 p1 = to_double(m.positions[m.indices[3 * t + 1]]);
    const Vec3 p2 = to_double(m.positions[m.indices[3 * t + 2]]);
    return cross(p1 - p0, p2 - p0);
}

/// The same mesh without its zero-area triangles.
TriangleMesh drop_degenerate(const TriangleMesh& m) {
    TriangleMesh out = m;
    out.indices.clear();
    for (size_t t = 0; t < m.triangle_count(); ++t)
        if (length_squared(area_normal(m, t)) > 0)
            out.indices.insert(out.indices.end(), m.indices.begin() + std::ptrdiff_t(3 * t),
                               m.indices.begin() + std::ptrdiff_t(3 * t + 3));
    return out;
}

/// Face normals: three vertices per triangle, each with its triangle's normal.
TriangleMesh faceted(const TriangleMesh& m) {
    TriangleMesh out;
    const bool uvs = !m.uvs.empty();
    for (size_t t = 0; t < m.triangle_count(); ++t) {
        const Vec3f n(normalize(area_normal(m, t)));
        for (int k = 0; k < 3; ++k) {
            const uint32_t i = m.indices[3 * t + size_t(k)];
            out.indices.push_back(uint32_t(out.positions.size()));
            out.positions.push_back(m.positions[i]);
            out.normals.push_back(n);
            if (uvs) out.uvs.push_back(m.uvs[i]);
        }
    }
    return out;
}

/// Area-weighted vertex normals, summed over all vertices that share a position.
TriangleMesh smoothed(const TriangleMesh& m) {
    TriangleMesh out = m;
    std::unordered_map<PositionKey, Vec3, PositionHash> sum;
    std::unordered_map<PositionKey, Vec3, PositionHash> first; // fallback when the sum cancels
    for (size_t t = 0; t < m.triangle_count(); ++t) {
        const Vec3 an = area_normal(m, t);
        for (int k = 0; k < 3; ++k) {
            const PositionKey key = key_of(m.positions[m.indices[3 * t + size_t(k)]]);
            sum[key] += an;
            first.try_emplace(key, an);
        }
    }
    out.normals.assign(m.positions.size(), Vec3f(0, 1, 0));
    for (size_t i = 0; i < m.positions.size(); ++i) {
        const auto it = sum.find(key_of(m.positions[i]));
        if (it == sum.end()) continue; // unreferenced vertex: any unit normal will do
        // Opposite faces sharing vertices (a two-sided sheet) can cancel exactly; then the
        // first face's normal is the only meaningful choice.
        const Vec3 n = length_squared(it->second) > 0 ? it->second : first.at(it->first);
        out.normals[i] = Vec3f(normalize(n));
    }
    return out;
}

double determinant3(const Mat4& m) {
    return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
           m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
           m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

} // namespace

TriangleMesh tessellate_sphere(const Sphere& s) {
    const int seg = std::max(3, s.segments);
    // Two rings at least: with one, the mesh would be the two poles and nothing between.
    const int rings = std::max(2, seg / 2);
    TriangleMesh m;
    // Rows: the north pole (seg copies), rings - 1 latitude rows of seg + 1 vertices (the last
    // repeats the first at u = 1), the south pole (seg copies).
    auto index = [&](int i, int j) -> uint32_t {
        if (i == 0) return uint32_t(j);
        if (i == rings) return uint32_t(seg + (rings - 1) * (seg + 1) + j);
        return uint32_t(seg + (i - 1) * (seg + 1) + j);
    };
    auto add = [&](const Vec3& n, double u, double v) {
        m.positions.push_back(Vec3f(s.center + n * s.radius));
        m.normals.push_back(Vec3f(n));
        m.uvs.push_back(Vec2f(float(u), float(v)));
    };
    for (int j = 0; j < seg; ++j)
        add(Vec3(0, 1, 0), (j + 0.5) / seg, 1.0);
    for (int i = 1; i < rings; ++i) {
        const double theta = std::numbers::pi * i / rings;
        const double st = std::sin(theta), ct = std::cos(theta);
        for (int j = 0; j <= seg; ++j) {
            // j = seg takes phi of j = 0, so the seam vertices are bit-identical copies.
            const double phi = 2.0 * std::numbers::pi * (j % seg) / seg;
            add(Vec3(st * std::cos(phi), ct, -st * std::sin(phi)), double(j) / seg,
                1.0 - double(i) / rings);
        }
    }
    for (int j = 0; j < seg; ++j)
        add(Vec3(0, -1, 0), (j + 0.5) / seg, 0.0);

    for (int i = 0; i < rings; ++i)
        for (int j = 0; j < seg; ++j) {
            // a--d   row i          (a, b, c) and (a, c, d) are CCW seen from outside;
            // |  |                  next to a pole the quad is a triangle whose pole corner
            // b--c   row i + 1      is the pole copy of segment j
            if (i == 0) {
                m.indices.insert(m.indices.end(), {index(0, j), index(1, j), index(1, j + 1)});
            } else if (i + 1 == rings) {
                m.indices.insert(m.indices.end(), {index(i, j), index(rings, j), index(i, j + 1)});
            } else {
                const uint32_t a = index(i, j), b = index(i + 1, j), c = index(i + 1, j + 1),
                               d = index(i, j + 1);
                m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
            }
        }
    return m;
}

TriangleMesh tessellate_quad(const Quad& q) {
    TriangleMesh m;
    const Vec3 hu = q.u * 0.5, hv = q.v * 0.5;
    const Vec3f n(normalize(cross(q.u, q.v)));
    const Vec3 corners[4] = {q.position - hu - hv, q.position + hu - hv, q.position + hu + hv,
                             q.position - hu + hv};
    const Vec2f uvs[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    for (int k = 0; k < 4; ++k) {
        m.positions.push_back(Vec3f(corners[k]));
        m.normals.push_back(n);
        m.uvs.push_back(uvs[k]);
    }
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
}

TriangleMesh tessellate_box(const Box& b) {
    TriangleMesh m;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) { // 0: the min face (normal -axis), 1: the max face
            // Tangents with e_s x e_t = the outward normal: cyclic (axis+1, axis+2) for +axis.
            const int s = side == 1 ? (axis + 1) % 3 : (axis + 2) % 3;
            const int t = side == 1 ? (axis + 2) % 3 : (axis + 1) % 3;
            Vec3f n(0, 0, 0);
            n[axis] = side == 1 ? 1.0f : -1.0f;
            const uint32_t base = uint32_t(m.positions.size());
            const int corner_s[4] = {0, 1, 1, 0}, corner_t[4] = {0, 0, 1, 1};
            for (int k = 0; k < 4; ++k) {
                Vec3 p;
                p[axis] = side == 1 ? b.max[axis] : b.min[axis];
                p[s] = corner_s[k] ? b.max[s] : b.min[s];
                p[t] = corner_t[k] ? b.max[t] : b.min[t];
                m.positions.push_back(Vec3f(p));
                m.normals.push_back(n);
                m.uvs.push_back(Vec2f(float(corner_s[k]), float(corner_t[k])));
            }
            m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        }
    return m;
}

Expected<TriangleMesh> transformed(const TriangleMesh& mesh, const Mat4& m) {
    Mat4 nm;
    if (!normal_matrix(m, nm))
        return make_error(SourceLoc{}, "transform is singular (a zero scale?)");
    TriangleMesh out = mesh;
    for (auto& p : out.positions) {
        p = Vec3f(m.point(Vec3(p)));
        if (!is_finite(p))
            return make_error(SourceLoc{}, "transformed position is not finite in float");
    }
    for (auto& n : out.normals)
        n = Vec3f(normalize(nm.vector(Vec3(n))));
    // A mirroring transform turns counter-clockwise into clockwise; swapping two corners keeps
    // front faces counter-clockwise (and matching the normals, which the normal matrix keeps
    // on the outside).
    if (determinant3(m) < 0)
        for (size_t t = 0; t < out.triangle_count(); ++t)
            std::swap(out.indices[3 * t + 1], out.indices[3 * t + 2]);
    return out;
}

Expected<TriangleMesh> tessellate(const Object& object) {
    struct Visitor {
        Expected<TriangleMesh> operator()(const Sphere& s) const { return tessellate_sphere(s); }
        Expected<TriangleMesh> operator()(const Quad& q) const { return tessellate_quad(q); }
        Expected<TriangleMesh> operator()(const Box& b) const { return tessellate_box(b); }
        Expected<TriangleMesh> operator()(const Mesh& m) const {
            if (!m.data)
                return make_error(SourceLoc{}, fmt::format("mesh '{}' is not loaded", m.file));
            const TriangleMesh clean = drop_degenerate(*m.data);
            if (!m.smooth) return faceted(clean);
            if (!clean.normals.empty()) return clean;
            return smoothed(clean);
        }
        Expected<TriangleMesh> operator()(const Csg&) const {
            return make_error(SourceLoc{},
                              "CSG has no tessellation: only exact ray tracing renders it");
        }
    };
    Expected<TriangleMesh> local = std::visit(Visitor{}, object.shape);
    if (!local) return make_error(object.loc, local.error().message);
    if (object.transform.is_identity()) return local;
    Expected<TriangleMesh> world = transformed(*local, object.transform.matrix());
    if (!world) return make_error(object.loc, world.error().message);
    return world;
}

} // namespace cl
