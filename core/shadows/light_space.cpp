#include "core/shadows/light_space.h"

#include "core/math/transform.h"

#include <fmt/format.h>

#include <cmath>
#include <numbers>

namespace cl::shadows {

namespace {

// Fitted depth ranges are widened by this fraction of their length on both sides, so that
// receivers exactly on the bounds (a floor at the bounds' bottom) are not clipped by the
// rounding of the fit itself. 1e-3 is ~1e10 ulps of double: only a safety margin, no physics.
constexpr double k_fit_margin = 1e-3;
// near >= far * this: keeps a perspective map's standard depth usable (SM-6: with 24-bit
// standard depth, Δz ≈ z² 2^-24 (f-n)/(f n); f/n = 1e4 gives Δz/z ≈ 6e-4 at z = f). The
// crosslight default storage is linear float, for which near hardly matters.
constexpr double k_min_near_ratio = 1e-4;
// Largest field of view of the single perspective map of an area light (PCSS): tan(85°) = 11.4,
// beyond that the texels at the rim are > 100x larger than at the centre.
constexpr double k_max_area_fov = 170.0;

double radians(double d) {
    return d * (std::numbers::pi / 180.0);
}

/// Any unit vector not parallel to d, for look_at.
Vec3 any_up(const Vec3& d) {
    return std::abs(d.y) < 0.9 ? Vec3(0, 1, 0) : Vec3(1, 0, 0);
}

void set_frame(LightFace& f, const Vec3& eye, const Vec3& forward, const Vec3& up_hint) {
    f.eye = eye;
    f.forward = normalize(forward);
    f.right = normalize(cross(f.forward, up_hint));
    f.up = cross(f.right, f.forward);
    f.view = look_at(eye, eye + f.forward, f.up);
}

} // namespace

Bounds3 bounds_of(const std::vector<TriangleMesh>& meshes) {
    Bounds3 b;
    for (const TriangleMesh& m : meshes)
        for (const Vec3f& p : m.positions)
            b.extend(Vec3(p));
    return b;
}

LightView orthographic_view(const Vec3& direction, const Vec3& centre, double half_extent,
                            double back, double near, double far) {
    LightFace f;
    f.projection = LightProjection::orthographic;
    set_frame(f, centre - normalize(direction) * back, direction, any_up(normalize(direction)));
    f.half_width = half_extent;
    f.near = near;
    f.far = far;
    f.proj = orthographic(2.0 * half_extent, 1.0, near, far);
    f.view_proj = f.proj * f.view;
    LightView v;
    v.faces.push_back(f);
    v.position = f.eye;
    return v;
}

LightView perspective_view(const Vec3& position, const Vec3& direction, double fov_degrees,
                           double near, double far) {
    LightFace f;
    f.projection = LightProjection::perspective;
    set_frame(f, position, direction, any_up(normalize(direction)));
    f.half_width = std::tan(radians(fov_degrees) * 0.5);
    f.near = near;
    f.far = far;
    f.proj = perspective(fov_degrees, 1.0, near, far);
    f.view_proj = f.proj * f.view;
    LightView v;
    v.faces.push_back(f);
    v.position = position;
    return v;
}

LightView cube_view(const Vec3& position, double near, double far) {
    // The GL cube-map face order and up vectors (OpenGL 4.6 table 8.19): +X, -X, +Y, -Y, +Z, -Z.
    const Vec3 forward[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const Vec3 up[6] = {{0, -1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}, {0, -1, 0}, {0, -1, 0}};
    LightView v;
    v.cube = true;
    v.position = position;
    for (int i = 0; i < 6; ++i) {
        LightFace f;
        f.projection = LightProjection::perspective;
        set_frame(f, position, forward[i], up[i]);
        f.half_width = 1.0; // tan(45°), exactly
        f.near = near;
        f.far = far;
        f.proj = perspective(90.0, 1.0, near, far);
        f.view_proj = f.proj * f.view;
        v.faces.push_back(f);
    }
    return v;
}

LightView directional_light_view(const Vec3& direction, const Bounds3& receivers) {
    const Vec3 d = normalize(direction);
    const Vec3 mid = (receivers.lo + receivers.hi) * 0.5;
    // Light-space extents of the 8 corners, relative to `mid`.
    LightFace probe;
    set_frame(probe, mid, d, any_up(d));
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, z0 = 1e300, z1 = -1e300;
    for (int i = 0; i < 8; ++i) {
        const Vec3 q = receivers.corner(i) - mid;
        x0 = std::min(x0, dot(q, probe.right)), x1 = std::max(x1, dot(q, probe.right));
        y0 = std::min(y0, dot(q, probe.up)), y1 = std::max(y1, dot(q, probe.up));
        z0 = std::min(z0, dot(q, d)), z1 = std::max(z1, dot(q, d));
    }
    const Vec3 centre = mid + probe.right * (0.5 * (x0 + x1)) + probe.up * (0.5 * (y0 + y1));
    const double half = 0.5 * std::max(x1 - x0, y1 - y0) * (1.0 + k_fit_margin);
    const double depth = z1 - z0;
    const double pad = std::max(depth, 2.0 * half) * k_fit_margin;
    // Eye plane one pad before the nearest corner: near = pad, far = depth + 2 pad.
    const double back = -z0 + 2.0 * pad;
    return orthographic_view(d, centre, std::max(half, pad), back, pad, depth + 3.0 * pad);
}

namespace {
/// Depth range [near, far] along `axis` from `eye` of the bounds' corners, widened and with
/// near >= far * k_min_near_ratio.
std::pair<double, double> fitted_range(const Vec3& eye, const Vec3& axis, const Bounds3& b,
                                       bool radial) {
    double lo = 1e300, hi = 0;
    for (int i = 0; i < 8; ++i) {
        const Vec3 q = b.corner(i) - eye;
        const double z = radial ? length(q) : dot(q, axis);
        lo = std::min(lo, z);
        hi = std::max(hi, z);
    }
    // A cube face's far plane must reach the farthest corner whatever the face: radial distance
    // bounds every face's depth. The near plane cannot be fitted per face from corners (the
    // light may be inside the bounds), so the ratio rule decides it.
    const double far = std::max(hi, 0.0) * (1.0 + k_fit_margin);
    const double fallback_far = far > 0 ? far : 1.0;
    const double min_near = fallback_far * k_min_near_ratio;
    const double near = radial ? min_near : std::max(min_near, lo * (1.0 - k_fit_margin));
    return {near, std::max(fallback_far, near * 2.0)};
}
} // namespace

LightView spot_light_view(const Vec3& position, const Vec3& direction, double cone_degrees,
                          const Bounds3& receivers) {
    const auto [near, far] = fitted_range(position, normalize(direction), receivers, false);
    return perspective_view(position, direction, 2.0 * cone_degrees, near, far);
}

LightView point_light_view(const Vec3& position, const Bounds3& receivers) {
    const auto [near, far] = fitted_range(position, Vec3(0, 0, 0), receivers, true);
    return cube_view(position, near, far);
}

Expected<LightView> light_view_for(const Light& light, const Bounds3& receivers) {
    if (receivers.empty())
        return make_error(light.loc, "shadow map: the scene has no geometry to cover");
    struct Visitor {
        const Bounds3& b;
        const Light& light;
        Expected<LightView> operator()(const PointLight& l) const {
            return point_light_view(l.position, b);
        }
        Expected<LightView> operator()(const DirectionalLight& l) const {
            return directional_light_view(l.direction, b);
        }
        Expected<LightView> operator()(const SpotLight& l) const {
            return spot_light_view(l.position, l.direction, l.cone, b);
        }
        Expected<LightView> operator()(const AreaLight& l) const {
            const Vec3 n = normalize(cross(l.u, l.v));
            double max_angle = 0;
            for (int i = 0; i < 8; ++i) {
                const Vec3 q = b.corner(i) - l.position;
                const double len = length(q);
                if (len == 0) continue;
                max_angle = std::max(max_angle, std::acos(std::clamp(dot(q, n) / len, -1.0, 1.0)));
            }
            const double fov = 2.0 * max_angle * (180.0 / std::numbers::pi) * (1.0 + k_fit_margin);
            if (fov > k_max_area_fov)
                return make_error(light.loc,
                                  fmt::format("shadow map: area light would need a {:.1f}° "
                                              "perspective map (limit {}°); the geometry "
                                              "surrounds the light",
                                              fov, k_max_area_fov));
            const auto [near, far] = fitted_range(l.position, n, b, false);
            return perspective_view(l.position, n, std::max(fov, 1.0), near, far);
        }
    };
    return std::visit(Visitor{receivers, light}, light.shape);
}

int cube_face_of(const Vec3& d) {
    const double ax = std::abs(d.x), ay = std::abs(d.y), az = std::abs(d.z);
    if (ax >= ay && ax >= az) return d.x >= 0 ? 0 : 1;
    if (ay >= az) return d.y >= 0 ? 2 : 3;
    return d.z >= 0 ? 4 : 5;
}

ShadowCoord face_coord(const LightFace& f, int face_index, const Vec3& p, int size) {
    ShadowCoord c;
    c.face = face_index;
    const Vec3 q = p - f.eye;
    c.depth = dot(q, f.forward);
    double x = dot(q, f.right), y = dot(q, f.up);
    if (f.projection == LightProjection::perspective) {
        // SM-7: clip w = depth. Reject w <= 0 before dividing: dividing would mirror the point
        // into the frustum and shadow it with whatever lies in front of the light.
        if (!(c.depth > 0)) {
            c.status = LookupStatus::behind_light;
            return c;
        }
        x /= c.depth;
        y /= c.depth;
    }
    const double u = 0.5 + 0.5 * x / f.half_width; // NDC x -> [0, 1]
    const double v = 0.5 - 0.5 * y / f.half_width; // NDC y = +1 is row 0 (top)
    c.texel = Vec2(u * size, v * size);
    const bool in_uv = u >= 0 && u <= 1 && v >= 0 && v <= 1;
    const bool in_depth = c.depth >= f.near && c.depth <= f.far;
    c.status = in_uv && in_depth ? LookupStatus::inside : LookupStatus::outside_frustum;
    return c;
}

ShadowCoord light_space_coord(const LightView& view, const Vec3& p, int size) {
    const int face = view.cube ? cube_face_of(p - view.position) : 0;
    return face_coord(view.faces[size_t(face)], face, p, size);
}

Ray3 texel_ray(const LightFace& f, double tx, double ty, int size) {
    const double ndc_x = 2.0 * tx / size - 1.0;
    const double ndc_y = 1.0 - 2.0 * ty / size;
    if (f.projection == LightProjection::orthographic)
        return {f.eye + f.right * (ndc_x * f.half_width) + f.up * (ndc_y * f.half_width),
                f.forward};
    const Vec3 d = f.forward + f.right * (ndc_x * f.half_width) + f.up * (ndc_y * f.half_width);
    return {f.eye, normalize(d)};
}

double texel_world_size(const LightFace& f, double depth, int size) {
    const double extent = 2.0 * f.half_width / size;
    return f.projection == LightProjection::orthographic ? extent : extent * depth;
}

} // namespace cl::shadows
