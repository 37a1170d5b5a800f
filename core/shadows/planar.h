#pragma once
/// Planar projection shadows (Blinn, "Me and my (fake) shadow", IEEE CG&A 1988): every
/// occluder triangle is flattened onto the receiver plane along the light's rays and drawn
/// darkened there. The projection is the 4x4 matrix M = (pi . L) I - L pi^T for the plane
/// pi = (n, d) (n . x + d = 0) and the homogeneous light L = (p, 1) or (-dir, 0): M x lies on
/// the plane and on the line through L and x.
///
/// False shadows: M also flattens geometry BEHIND the plane (pi . x < 0) and geometry beyond
/// the light (pi . x > pi . L, w < 0: an "anti-shadow" mirrored through the light). The guard
/// clips every occluder to the region that can really shadow the plane's lit side before
/// projecting.

#include "core/math/mat.h"
#include "core/math/vec.h"

#include <array>
#include <vector>

namespace cl::shadows {

/// n . x + d = 0 with unit n; the receiver's lit side is n . x + d > 0.
struct Plane {
    Vec3 n{0, 1, 0};
    double d = 0;
    double eval(const Vec3& x) const { return dot(n, x) + d; }
    double eval(const Vec4& x) const { return dot(n, x.xyz()) + d * x.w; }
};
Plane plane_through(const Vec3& point, const Vec3& normal);

/// Blinn's projection matrix onto `plane` from the homogeneous light (see point_light_h /
/// directional_light_h in shadow_volume.h).
Mat4 planar_shadow_matrix(const Plane& plane, const Vec4& light);

/// The part of triangle `tri` that can shadow the plane's lit side, projected onto the plane:
/// a convex polygon (0 or 3..5 vertices) in world space. With guard = false the whole triangle
/// is projected (the naive method, false shadows included; points with w <= 0 are dropped so
/// nothing is divided by zero). Empty when the light is not on the lit side of the plane.
std::vector<Vec3> planar_shadow_polygon(const std::array<Vec3, 3>& tri, const Plane& plane,
                                        const Vec4& light, bool guard);

/// Is the world point q on the plane inside the true shadow of a triangle? (ray q -> light
/// against the triangle, exact in double; for tests and reports). Points exactly on an edge count.
bool point_in_true_shadow(const Vec3& q, const std::array<Vec3, 3>& tri, const Vec4& light);

} // namespace cl::shadows
