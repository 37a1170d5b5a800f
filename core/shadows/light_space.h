#pragma once
/// Light-space setup for shadow maps: one view per map face (orthographic for directional
/// lights, perspective with fov = 2 * cone for spot lights, six 90-degree faces for point
/// lights, a perspective view from the centre for area lights used by PCSS), and the lookup
/// world point -> (face, texel position, light depth) with the out-of-frustum rules of SM-7.
///
/// Conventions (shared with the raster method, which renders the maps):
///   - Each face is a GL-style camera: view = look_at(eye, eye + forward, up), proj = GL clip
///     space, so `view_proj` is exactly what the rasterizer's vertex stage takes.
///   - Texel (x, y) of an N x N face covers window [x, x+1) x [y, y+1) of viewport(N, N): row 0
///     is the TOP (NDC y = +1), as core/math/transform.h viewport() says. Texel centres are at
///     (x + 0.5, y + 0.5).
///   - "Light depth" is linear: the distance along the face's forward axis, dot(p - eye, forward),
///     in metres (= -z of the light's eye space). Biases are in these units.

#include "core/base/diagnostics.h"
#include "core/math/mat.h"
#include "core/math/vec.h"
#include "core/scene/scene.h"

#include <vector>

namespace cl::shadows {

/// Axis-aligned bounds of the receivers (and casters) a light's maps must cover.
struct Bounds3 {
    Vec3 lo{1e300, 1e300, 1e300};
    Vec3 hi{-1e300, -1e300, -1e300};
    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    void extend(const Vec3& p) {
        lo = vmin(lo, p);
        hi = vmax(hi, p);
    }
    Vec3 corner(int i) const {
        return {i & 1 ? hi.x : lo.x, i & 2 ? hi.y : lo.y, i & 4 ? hi.z : lo.z};
    }
};
Bounds3 bounds_of(const std::vector<TriangleMesh>& meshes);

enum class LightProjection { orthographic, perspective };

/// One face of a light's shadow map.
struct LightFace {
    LightProjection projection = LightProjection::orthographic;
    Vec3 eye;                      ///< perspective: the light; ortho: centre of the eye plane
    Vec3 right, up, forward;       ///< orthonormal, right = forward x up
    double half_width = 1;         ///< ortho: world half extent; perspective: tan(half angle)
    double near = 0.01, far = 100; ///< linear light depth range of the depth buffer
    Mat4 view, proj, view_proj;    ///< for the rasterizer (GL clip space)
};

/// Every face of one light: 1 (directional, spot, area) or 6 (point: +X, -X, +Y, -Y, +Z, -Z).
struct LightView {
    std::vector<LightFace> faces;
    bool cube = false;
    Vec3 position; ///< perspective and cube: the light position (the eye of every face)
};

/// Orthographic face looking along `direction` (where the light travels) from the eye
/// `centre - direction * back`: a square window of half extent `half_extent` centred on the
/// light's line through `centre`, depth range [near, far] measured from that eye.
LightView orthographic_view(const Vec3& direction, const Vec3& centre, double half_extent,
                            double back, double near, double far);

/// Perspective face at `position` looking along `direction`, full fov (degrees), [near, far].
LightView perspective_view(const Vec3& position, const Vec3& direction, double fov_degrees,
                           double near, double far);

/// Six 90-degree faces at `position` (cube map), [near, far].
LightView cube_view(const Vec3& position, double near, double far);

/// Directional light: orthographic, the window fitted to the receivers' bounds seen along the
/// light (tight x/y extent of the 8 corners in light space, square), depth range enclosing them.
LightView directional_light_view(const Vec3& direction, const Bounds3& receivers);

/// Spot light: perspective with fov = 2 * cone; near/far fitted to the receivers' depth range
/// along the axis (near no smaller than far * k_min_near_ratio).
LightView spot_light_view(const Vec3& position, const Vec3& direction, double cone_degrees,
                          const Bounds3& receivers);

/// Point light: cube map; far = farthest corner of the bounds, near as for spot lights.
LightView point_light_view(const Vec3& position, const Bounds3& receivers);

/// Any scene light. Area lights get a perspective view from their centre along their normal
/// with the fov fitted to the bounds (for PCSS); fails (bad_input, at the light's SourceLoc)
/// when the bounds are empty or need more than k_max_area_fov degrees.
Expected<LightView> light_view_for(const Light& light, const Bounds3& receivers);

/// Where a lookup landed.
enum class LookupStatus {
    inside,       ///< inside the face's frustum: use the map
    behind_light, ///< perspective w <= 0 (at or behind the light's eye plane): lit, never divided
    outside_frustum, ///< uv outside [0,1]^2 or depth outside [near, far]: lit
};

/// A world point in a light's map.
struct ShadowCoord {
    LookupStatus status = LookupStatus::outside_frustum;
    int face = 0;
    Vec2 texel;       ///< continuous texel position (x right, y down); centres at +0.5
    double depth = 0; ///< linear light depth, metres
};

/// Face that a point light's cube map uses for p (largest |component| of p - position; ties go
/// to X before Y before Z, positive before negative).
int cube_face_of(const Vec3& direction_from_light);

/// The lookup world point -> (face, texel, depth) in a map of `size` x `size` texels per face.
/// For perspective faces the point is rejected BEFORE any divide when its depth (= clip w) is
/// <= 0 (SM-7). Directions computed from the face frame in double, not from view_proj.
ShadowCoord light_space_coord(const LightView& view, const Vec3& p, int size);

/// Same for a given face (no face selection); used for taps that leave a cube face.
ShadowCoord face_coord(const LightFace& face, int face_index, const Vec3& p, int size);

/// World-space ray through continuous texel position (tx, ty) of a face: origin on the eye
/// (perspective) or on the eye plane (ortho), unit direction. For filling maps analytically.
struct Ray3 {
    Vec3 origin, direction;
};
Ray3 texel_ray(const LightFace& face, double tx, double ty, int size);

/// World size of one texel at light depth `depth` (ortho: constant).
double texel_world_size(const LightFace& face, double depth, int size);

} // namespace cl::shadows
