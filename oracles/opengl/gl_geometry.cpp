#include "oracles/opengl/gl_geometry.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <map>
#include <numbers>

namespace cl::glo {

namespace {

double tan_half(double fov_degrees) {
    return std::tan(fov_degrees * (std::numbers::pi / 360.0));
}

/// The view matrix of an orthonormal frame: rows right, up, -forward, then -eye.
Mat4 frame_view(const Vec3& eye, const Vec3& right, const Vec3& up, const Vec3& forward) {
    Mat4 v = Mat4::identity();
    const Vec3 rows[3] = {right, up, -forward};
    for (int r = 0; r < 3; ++r) {
        v(r, 0) = rows[r].x;
        v(r, 1) = rows[r].y;
        v(r, 2) = rows[r].z;
        v(r, 3) = -dot(rows[r], eye);
    }
    return v;
}

} // namespace

Vec3 view_forward(const Vec3& eye, const Vec3& target) {
    return normalize(target - eye);
}

Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up) {
    const Vec3 f = view_forward(eye, target);
    const Vec3 s = normalize(cross(f, up));
    return frame_view(eye, s, cross(s, f), f);
}

Mat4 perspective(double fov_y_degrees, double aspect, double near, double far) {
    const double f = 1.0 / tan_half(fov_y_degrees);
    Mat4 p; // zero
    p(0, 0) = f / aspect;
    p(1, 1) = f;
    p(2, 2) = (far + near) / (near - far);
    p(2, 3) = 2.0 * far * near / (near - far);
    p(3, 2) = -1.0;
    return p;
}

Mat4 orthographic(double height, double aspect, double near, double far) {
    const double t = 0.5 * height, r = t * aspect;
    Mat4 p = Mat4::identity();
    p(0, 0) = 1.0 / r;
    p(1, 1) = 1.0 / t;
    p(2, 2) = -2.0 / (far - near);
    p(2, 3) = -(far + near) / (far - near);
    return p;
}

Mat4 infinite_perspective(double fov_y_degrees, double aspect, double near) {
    const double f = 1.0 / tan_half(fov_y_degrees);
    Mat4 p;
    p(0, 0) = f / aspect;
    p(1, 1) = f;
    p(2, 2) = -1.0;
    p(2, 3) = -2.0 * near;
    p(3, 2) = -1.0;
    return p;
}

Mat4 reversal() {
    Mat4 r = Mat4::identity();
    r(2, 2) = -0.5;
    r(2, 3) = 0.5;
    return r;
}

bool culls_back_faces(const Camera& camera, const Shape& shape, const TriangleMesh& mesh) {
    if (!std::holds_alternative<Sphere>(shape) && !std::holds_alternative<Box>(shape)) return false;
    const Vec3 f = view_forward(camera.position, camera.look_at);
    return std::all_of(mesh.positions.begin(), mesh.positions.end(), [&](const Vec3f& p) {
        return dot(Vec3(p) - camera.position, f) > camera.near;
    });
}

// ---- shadow maps --------------------------------------------------------------------------

namespace {

// The fit rules of the map frusta (the contract with raster's maps: same texel grid).
// Fitted ranges and windows widen by 1e-3 of their size so a receiver exactly on the bounds is
// not clipped by the fit's own rounding.
constexpr double fit_margin = 1e-3;
// near >= far * 1e-4: a perspective map's depth stays usable however close the bounds come.
constexpr double min_near_of_far = 1e-4;
// Every bias model's constant: 2^-20 of the far depth, 8 float ulps there.
constexpr double constant_bias_of_far = 0x1p-20;

/// Up hint of a face looking along unit d: +Y unless d is within ~26° of it, then +X.
Vec3 up_hint(const Vec3& d) {
    return std::abs(d.y) < 0.9 ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
}

MapFace make_face(bool persp, const Vec3& eye, const Vec3& forward, const Vec3& hint, double half,
                  double near, double far) {
    MapFace f;
    f.perspective = persp;
    f.eye = eye;
    f.forward = normalize(forward);
    f.right = normalize(cross(f.forward, hint));
    f.up = cross(f.right, f.forward);
    f.half_width = half;
    f.near = near;
    f.far = far;
    Mat4 proj; // the window [-half, half]^2 (at unit depth when perspective) -> NDC
    if (persp) {
        proj(0, 0) = proj(1, 1) = 1.0 / half;
        proj(2, 2) = (far + near) / (near - far);
        proj(2, 3) = 2.0 * far * near / (near - far);
        proj(3, 2) = -1.0;
    } else {
        proj = orthographic(2.0 * half, 1.0, near, far);
    }
    f.view_proj = proj * frame_view(f.eye, f.right, f.up, f.forward);
    return f;
}

Vec3 corner(const Box3& b, int i) {
    return {i & 1 ? b.hi.x : b.lo.x, i & 2 ? b.hi.y : b.lo.y, i & 4 ? b.hi.z : b.lo.z};
}

MapFrustum directional_frustum(const Vec3& direction, const Box3& b) {
    const Vec3 d = normalize(direction);
    const Vec3 mid = (b.lo + b.hi) * 0.5;
    const MapFace probe = make_face(false, mid, d, up_hint(d), 1, 1, 2);
    double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
    for (int i = 0; i < 8; ++i) {
        const Vec3 q = corner(b, i) - mid;
        const double c[3] = {dot(q, probe.right), dot(q, probe.up), dot(q, d)};
        for (int k = 0; k < 3; ++k)
            lo[k] = std::min(lo[k], c[k]), hi[k] = std::max(hi[k], c[k]);
    }
    const Vec3 centre =
        mid + probe.right * (0.5 * (lo[0] + hi[0])) + probe.up * (0.5 * (lo[1] + hi[1]));
    const double half = 0.5 * std::max(hi[0] - lo[0], hi[1] - lo[1]) * (1.0 + fit_margin);
    const double depth = hi[2] - lo[2];
    const double pad = std::max(depth, 2.0 * half) * fit_margin;
    // The eye plane two pads before the nearest corner: near = pad, far = depth + 3 pad.
    const Vec3 eye = centre - d * (2.0 * pad - lo[2]);
    MapFrustum m;
    m.faces.push_back(
        make_face(false, eye, d, up_hint(d), std::max(half, pad), pad, depth + 3.0 * pad));
    m.position = eye;
    return m;
}

/// [near, far] of the corners' depths from `eye` (along `axis`, or radial), widened, near no
/// smaller than far * min_near_of_far (radial: exactly that, the light may be inside).
std::pair<double, double> depth_range(const Vec3& eye, const Vec3* axis, const Box3& b) {
    double lo = 1e300, hi = 0;
    for (int i = 0; i < 8; ++i) {
        const Vec3 q = corner(b, i) - eye;
        const double z = axis ? dot(q, *axis) : length(q);
        lo = std::min(lo, z);
        hi = std::max(hi, z);
    }
    double far = std::max(hi, 0.0) * (1.0 + fit_margin);
    if (!(far > 0)) far = 1.0;
    const double floor_near = far * min_near_of_far;
    const double near = axis ? std::max(floor_near, lo * (1.0 - fit_margin)) : floor_near;
    return {near, std::max(far, 2.0 * near)};
}

} // namespace

Box3 bounds_of(const std::vector<TriangleMesh>& meshes) {
    Box3 b;
    for (const TriangleMesh& m : meshes)
        for (const Vec3f& p : m.positions) {
            b.lo = vmin(b.lo, Vec3(p));
            b.hi = vmax(b.hi, Vec3(p));
        }
    return b;
}

std::optional<MapFrustum> map_frustum(const Light& light, const Box3& b) {
    if (b.empty()) return std::nullopt;
    if (const auto* d = std::get_if<DirectionalLight>(&light.shape))
        return directional_frustum(d->direction, b);
    if (const auto* s = std::get_if<SpotLight>(&light.shape)) {
        const Vec3 axis = normalize(s->direction);
        const auto [near, far] = depth_range(s->position, &axis, b);
        MapFrustum m;
        m.faces.push_back(
            make_face(true, s->position, axis, up_hint(axis), tan_half(2.0 * s->cone), near, far));
        m.position = s->position;
        return m;
    }
    if (const auto* p = std::get_if<PointLight>(&light.shape)) {
        const auto [near, far] = depth_range(p->position, nullptr, b);
        // The GL cube-map faces and their up vectors (OpenGL 4.6 table 8.19).
        // clang-format off
        static const Vec3 forward[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
        static const Vec3 up[6] =      {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};
        // clang-format on
        MapFrustum m;
        m.cube = true;
        m.position = p->position;
        for (int i = 0; i < 6; ++i) // tan 45° = 1 exactly
            m.faces.push_back(make_face(true, p->position, forward[i], up[i], 1.0, near, far));
        return m;
    }
    return std::nullopt; // area lights: the oracle draws none
}

double constant_bias(const MapFrustum& frustum) {
    return constant_bias_of_far * frustum.faces.front().far;
}

double slope_scale(int pcf) {
    // A box of pcf texels reaches taps up to (pcf + 1) / 2 texels away per axis.
    return pcf > 1 ? double(pcf) + 1.0 : 1.0;
}

// ---- stencil volumes ----------------------------------------------------------------------

Vec4 homogeneous_light(const Light& light) {
    if (const auto* d = std::get_if<DirectionalLight>(&light.shape))
        return Vec4(-normalize(d->direction), 0.0);
    if (const auto* p = std::get_if<PointLight>(&light.shape)) return Vec4(p->position, 1.0);
    if (const auto* s = std::get_if<SpotLight>(&light.shape)) return Vec4(s->position, 1.0);
    return Vec4(std::get<AreaLight>(light.shape).position, 1.0);
}

namespace {

using Tri = std::array<uint32_t, 3>;

/// Welds bit-identical positions (the tessellator repeats seam and pole vertices with other
/// uvs) and drops triangles with two equal corners afterwards.
void weld(const TriangleMesh& mesh, std::vector<Vec3>& points, std::vector<Tri>& tris) {
    std::map<std::array<uint32_t, 3>, uint32_t> index;
    std::vector<uint32_t> remap(mesh.positions.size());
    for (size_t i = 0; i < mesh.positions.size(); ++i) {
        const Vec3f& p = mesh.positions[i];
        const std::array<uint32_t, 3> bits = {std::bit_cast<uint32_t>(p.x),
                                              std::bit_cast<uint32_t>(p.y),
                                              std::bit_cast<uint32_t>(p.z)};
        const auto [it, added] = index.emplace(bits, uint32_t(points.size()));
        if (added) points.push_back(Vec3(p));
        remap[i] = it->second;
    }
    for (size_t t = 0; t + 2 < mesh.indices.size(); t += 3) {
        const Tri tri = {remap[mesh.indices[t]], remap[mesh.indices[t + 1]],
                         remap[mesh.indices[t + 2]]};
        if (tri[0] != tri[1] && tri[1] != tri[2] && tri[2] != tri[0]) tris.push_back(tri);
    }
}

/// Directed edge (a, b) -> the one triangle that runs a -> b; empty when some directed edge
/// occurs twice or lacks its reverse (not a closed, consistently wound 2-manifold).
std::map<std::pair<uint32_t, uint32_t>, uint32_t> closed_edges(const std::vector<Tri>& tris) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> owner;
    for (uint32_t t = 0; t < tris.size(); ++t)
        for (int k = 0; k < 3; ++k)
            if (!owner.emplace(std::pair{tris[t][k], tris[t][(k + 1) % 3]}, t).second) return {};
    for (const auto& [e, t] : owner)
        if (!owner.count({e.second, e.first})) return {};
    return owner;
}

/// Facing (SV-6, inclusive): n . (L - p0) >= 0 for a point light, n . L >= 0 for a
/// directional one, n = (p1 - p0) x (p2 - p0); a light exactly at a corner is edge-on (lit).
bool faces_light(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec4& light) {
    const Vec3 L = light.xyz();
    if (light.w != 0.0 && (p0 == L || p1 == L || p2 == L)) return true;
    const Vec3 n = cross(p1 - p0, p2 - p0);
    return (light.w != 0.0 ? dot(n, L - p0) : dot(n, L)) >= 0.0;
}

/// Builds the triangles of a volume; a vertex exactly at a point light has no direction to
/// infinity (SV-7), so the triangles that would need it are left out (they are edge-on).
struct VolumeWriter {
    const Vec4& light;
    std::vector<Vec4>& out;
    bool point() const { return light.w != 0.0; }
    /// x pushed to infinity away from the light; false when x is the light itself.
    bool to_infinity(const Vec3& x, Vec4& h) const {
        if (!point()) {
            h = Vec4(-light.xyz(), 0.0);
            return true;
        }
        if (x == light.xyz()) return false;
        h = Vec4(x - light.xyz(), 0.0);
        return true;
    }
    void tri(const Vec4& a, const Vec4& b, const Vec4& c) { out.insert(out.end(), {a, b, c}); }
    /// The side of edge a -> b as it runs in the lit face: quad (b, a, a_inf, b_inf).
    void side(const Vec3& a, const Vec3& b) {
        Vec4 ai, bi;
        const bool ha = to_infinity(a, ai), hb = to_infinity(b, bi);
        if (!point()) return tri(Vec4(b, 1), Vec4(a, 1), ai); // one point at infinity
        if (ha) tri(Vec4(b, 1), Vec4(a, 1), ai);
        if (hb) tri(Vec4(b, 1), ha ? ai : Vec4(a, 1), bi);
    }
    /// The dark cap: the unlit face (a, b, c) at infinity (point lights only).
    void dark(const Vec3& a, const Vec3& b, const Vec3& c) {
        Vec4 h[3];
        if (point() && to_infinity(a, h[0]) && to_infinity(b, h[1]) && to_infinity(c, h[2]))
            tri(h[0], h[1], h[2]);
    }
};

} // namespace

Volume shadow_volume(const TriangleMesh& mesh, const Vec4& light) {
    std::vector<Vec3> p;
    std::vector<Tri> tris;
    weld(mesh, p, tris);
    const auto owner = closed_edges(tris);
    Volume vol;
    VolumeWriter w{light, vol.vertices};
    vol.closed = !owner.empty() || tris.empty();
    if (vol.closed) {
        std::vector<bool> lit(tris.size());
        for (size_t t = 0; t < tris.size(); ++t)
            lit[t] = faces_light(p[tris[t][0]], p[tris[t][1]], p[tris[t][2]], light);
        for (size_t t = 0; t < tris.size(); ++t) {
            const Tri& f = tris[t];
            if (!lit[t]) {
                w.dark(p[f[0]], p[f[1]], p[f[2]]);
                continue;
            }
            w.tri(Vec4(p[f[0]], 1), Vec4(p[f[1]], 1), Vec4(p[f[2]], 1)); // light cap
            for (int k = 0; k < 3; ++k) { // a silhouette: the neighbour across a -> b is unlit
                const uint32_t a = f[k], b = f[(k + 1) % 3];
                if (!lit[owner.at({b, a})]) w.side(p[a], p[b]);
            }
        }
        return vol;
    }
    // Open mesh: each triangle, turned toward the light, is a closed volume of its own.
    for (const Tri& f : tris) {
        Vec3 q[3] = {p[f[0]], p[f[1]], p[f[2]]};
        const Vec3 n = cross(q[1] - q[0], q[2] - q[0]);
        const double s = light.w != 0.0 ? dot(n, light.xyz() - q[0]) : dot(n, light.xyz());
        if (s == 0.0) continue; // edge-on: encloses nothing
        if (s < 0.0) std::swap(q[1], q[2]);
        w.tri(Vec4(q[0], 1), Vec4(q[1], 1), Vec4(q[2], 1));
        for (int k = 0; k < 3; ++k)
            w.side(q[k], q[(k + 1) % 3]);
        w.dark(q[0], q[2], q[1]);
    }
    return vol;
}

// ---- planar shadows -------------------------------------------------------------------------

Mat4 plane_projection(const Plane& plane, const Vec4& L) {
    const double pi[4] = {plane.n.x, plane.n.y, plane.n.z, plane.d};
    const double pl = plane.at(L);
    Mat4 m;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c)
            m(r, c) = (r == c ? pl : 0.0) - L[r] * pi[c];
    return m;
}

namespace {

// A point light's occluders are kept this fraction of its height below its level: a point at
// the light's level projects to infinity (w = 0); 1e-6 keeps the projection within ~1e6 light
// heights, finite in float.
constexpr double below_light_margin = 1e-6;

/// Sutherland-Hodgman: the part of a convex polygon where g(x) >= 0 (g affine).
template <class G> std::vector<Vec3> keep(const std::vector<Vec3>& poly, G&& g) {
    std::vector<Vec3> out;
    for (size_t i = 0; i < poly.size(); ++i) {
        const Vec3& a = poly[i];
        const Vec3& b = poly[(i + 1) % poly.size()];
        const double ga = g(a), gb = g(b);
        if (ga >= 0) out.push_back(a);
        if ((ga >= 0) == (gb >= 0)) continue;
        // Interpolated from the kept end toward the other, as a clipper does.
        const Vec3& in = ga >= 0 ? a : b;
        const Vec3& away = ga >= 0 ? b : a;
        const double gi = ga >= 0 ? ga : gb, go = ga >= 0 ? gb : ga;
        out.push_back(in + (away - in) * (gi / (gi - go)));
    }
    return out;
}

} // namespace

std::vector<Vec3> planar_shadow(const std::array<Vec3, 3>& tri, const Plane& plane,
                                const Vec4& light) {
    const double pl = plane.at(light);
    if (!(pl > 0)) return {};
    auto height = [&](const Vec3& x) { return plane.at(Vec4(x, 1.0)); };
    std::vector<Vec3> poly = keep({tri.begin(), tri.end()}, height);
    if (light.w != 0.0 && !poly.empty())
        poly =
            keep(poly, [&](const Vec3& x) { return pl * (1.0 - below_light_margin) - height(x); });
    const Mat4 m = plane_projection(plane, light);
    std::vector<Vec3> out;
    for (const Vec3& x : poly)
        if (const Vec4 h = m * Vec4(x, 1.0); h.w > 0) out.push_back(h.xyz() / h.w);
    return out.size() >= 3 ? out : std::vector<Vec3>{};
}

} // namespace cl::glo
