#pragma once
/// The OpenGL oracle's own geometry (issue 14: an independent oracle). Everything here is
/// written again from the definitions (core/raster/shading.h and core/raster/shadow_pass.h
/// FIXED DEFINITIONS, the GL and GLU man pages, the papers cited) and deliberately shares no
/// code with core/math/transform, core/raster or core/shadows: a raster-vs-opengl pass can then
/// catch a bug in our camera matrices, culling decision, light frustum, bias, silhouettes or
/// planar projection. crosslight-gl links none of cl_raster, cl_shadows, cl_shading
/// (oracles/opengl/CMakeLists.txt checks it). What it shares with us is only input: the
/// tessellated triangles and the scene's parameters (scene_to_json).
///
/// Conventions: GL's (right-handed eye space, the eye looking down -Z, clip w = -z_eye, NDC
/// depth -1 at the near plane), all in double; the drawing program converts to float once.

#include "core/math/mat.h"
#include "core/math/vec.h"
#include "core/scene/scene.h"

#include <array>
#include <optional>
#include <vector>

namespace cl::glo {

/// gluLookAt: f = normalize(target - eye), s = normalize(f x up), u = s x f; rows s, u, -f,
/// translated by -eye.
Mat4 look_at(const Vec3& eye, const Vec3& target, const Vec3& up);
/// The unit viewing direction normalize(target - eye) (gluLookAt's f).
Vec3 view_forward(const Vec3& eye, const Vec3& target);
/// gluPerspective: f = cot(fov_y / 2); diag(f / aspect, f), z row ((f + n) / (n - f),
/// 2 f n / (n - f)), w row -z.
Mat4 perspective(double fov_y_degrees, double aspect, double near, double far);
/// glOrtho(-r, r, -t, t, n, f) with t = height / 2, r = t aspect.
Mat4 orthographic(double height, double aspect, double near, double far);
/// gluPerspective with f -> infinity (Everitt & Kilgard 2002): z row (-1, -2 n), w row -z.
Mat4 infinite_perspective(double fov_y_degrees, double aspect, double near);
/// z' = (w - z) / 2: NDC depth -1 (near) -> 1, +1 (far) -> 0 under GL_ZERO_TO_ONE (reversed
/// depth, core/raster/shading.h).
Mat4 reversal();

/// Back faces are culled only for closed shapes (sphere, box) whose every vertex lies strictly
/// beyond the near plane along the viewing direction (shading.h "Culling").
bool culls_back_faces(const Camera& camera, const Shape& shape, const TriangleMesh& world_mesh);

// ---- shadow maps (shadow_pass.h "shadows = map") ------------------------------------------

/// One face of a light's map: its frame, window half extent (ortho: metres; perspective:
/// tan of the half angle), linear depth range and the GL matrices of the depth pass.
struct MapFace {
    bool perspective = false;
    Vec3 eye, right, up, forward; ///< orthonormal, right = forward x up
    double half_width = 1, near = 0.01, far = 100;
    Mat4 view_proj; ///< GL clip space, NDC depth -1 at near
};

/// Every face of one light's map: 1 (directional, spot) or 6 (point: +X, -X, +Y, -Y, +Z, -Z).
struct MapFrustum {
    std::vector<MapFace> faces;
    bool cube = false;
    Vec3 position; ///< the eye of every face (perspective), the ortho face's eye otherwise
};

/// Axis-aligned bounds of every vertex of every mesh.
struct Box3 {
    Vec3 lo{1e300, 1e300, 1e300}, hi{-1e300, -1e300, -1e300};
    bool empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
};
Box3 bounds_of(const std::vector<TriangleMesh>& meshes);

/// The light's map frustum fitted to `bounds` (directional: orthographic, square window around
/// the bounds seen along the light; spot: perspective, fov = 2 cone; point: 6 faces of 90°);
/// nullopt for an area light (the oracle draws none) or empty bounds.
std::optional<MapFrustum> map_frustum(const Light& light, const Box3& bounds);

/// The constant every bias model adds: 2^-20 of the light's far depth (8 float ulps there).
double constant_bias(const MapFrustum& frustum);
/// Slope-scaled bias factor k: 1 for pcf = 1, pcf + 1 for a box of pcf > 1 texels.
double slope_scale(int pcf);

// ---- stencil volumes (shadow_pass.h "shadows = volume", Everitt & Kilgard 2002) -------------

/// A light as a homogeneous point: (position, 1), or (-normalize(direction), 0) for a
/// directional light travelling along `direction`.
Vec4 homogeneous_light(const Light& light);

/// The closed shadow volume of one mesh as homogeneous triangles (3 Vec4 each, w = 0 at
/// infinity), every triangle counter-clockwise seen from outside. A closed 2-manifold (after
/// welding bit-identical positions) gives silhouette sides + light cap + dark cap; any other
/// mesh one closed volume per triangle (`closed` = false).
struct Volume {
    std::vector<Vec4> vertices;
    bool closed = true;
};
Volume shadow_volume(const TriangleMesh& mesh, const Vec4& light);

// ---- planar shadows (Blinn 1988) ------------------------------------------------------------

/// n . x + d = 0, n unit; the lit side is n . x + d > 0.
struct Plane {
    Vec3 n;
    double d = 0;
    double at(const Vec4& x) const { return dot(n, x.xyz()) + d * x.w; }
};

/// Blinn's projection onto `plane` from the homogeneous light L: M = (pi . L) I - L pi^T.
Mat4 plane_projection(const Plane& plane, const Vec4& light);

/// The part of `tri` in front of the plane and (point light) below the light's level, projected
/// by plane_projection: a convex polygon (0 or >= 3 vertices, world space).
std::vector<Vec3> planar_shadow(const std::array<Vec3, 3>& tri, const Plane& plane,
                                const Vec4& light);

} // namespace cl::glo
