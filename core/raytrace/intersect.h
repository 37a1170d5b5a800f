#pragma once
/// Exact analytic ray intersections, in double unless a test asks for float: sphere (the
/// stable form of Ray Tracing Gems ch. 7), parallelogram (quad), axis-aligned box (slab), all
/// returning the parameter interval along the whole line so CSG can classify intervals.
///
/// Parameter block
/// | function          | returns                                         | source |
/// |-------------------|-------------------------------------------------|--------|
/// | intersect_sphere  | both roots t0 <= t1 of |o + t d - c| = r, or miss | Haines, Guenther, Akenine-Moeller, "Precision Improvements for Ray/Sphere Intersection", Ray Tracing Gems (2019) ch. 7, method 6; factored c as pbrt-v4 Sphere::BasicIntersect |
/// | intersect_quad    | t of the plane hit inside the parallelogram      | plane equation + dual-basis coordinates |
/// | intersect_box     | entry/exit t and faces of an axis-aligned box    | Kay and Kajiya slabs (SIGGRAPH 1986), with d_i = 0 handled exactly |
///
/// The sphere quadratic (d need not be unit): with f = o - c, a = d.d, b' = -f.d,
///   l  = f + (b'/a) d                   the vector from c to the closest point of the line
///   D  = a (r - |l|)(r + |l|)           = b'^2 - a c, without b'^2 - a c's cancellation: |l|
///                                         is small where the line passes near the centre and
///                                         r - |l| is exact (Sterbenz) where it grazes (RT-5)
///   c  = (|f| - r)(|f| + r)             = |f|^2 - r^2 without cancellation for an eye just
///                                         above a huge sphere (RT-3)
///   q  = b' + sign(b') sqrt(D),  t0 = c / q,  t1 = q / a      (Press et al.: no b' - sqrt(D))
/// A miss is D < 0; D = 0 is a tangent hit with t0 = t1.

#include "core/math/vec.h"

#include <cmath>
#include <utility>

namespace cl {

template <class T> struct SphereRoots {
    bool hit = false;
    T t0 = 0, t1 = 0; ///< t0 <= t1
};

template <class T>
SphereRoots<T> intersect_sphere(const Vec3T<T>& o, const Vec3T<T>& d, const Vec3T<T>& c, T r) {
    const Vec3T<T> f = o - c;
    const T a = dot(d, d);
    const T b = -dot(f, d);
    const Vec3T<T> l = f + d * (b / a);
    const T ll = std::sqrt(dot(l, l));
    const T disc = a * ((r - ll) * (r + ll));
    if (!(disc >= T(0))) return {}; // also rejects NaN from a degenerate ray
    const T ff = std::sqrt(dot(f, f));
    const T cc = (ff - r) * (ff + r);
    const T q = b + std::copysign(std::sqrt(disc), b);
    SphereRoots<T> out;
    out.hit = true;
    if (q == T(0)) {
        // b' = 0 and D = 0: the origin is the tangent point (then c = 0 too, since here
        // D = -a c exactly): the double root is t = 0.
        out.t0 = out.t1 = T(0);
        return out;
    }
    out.t0 = cc / q;
    out.t1 = q / a;
    if (out.t0 > out.t1) std::swap(out.t0, out.t1);
    return out;
}

/// A parallelogram: corner p0, edges u, v; n = u x v (front face), |n|^2 precomputed.
struct QuadGeometry {
    Vec3 p0, u, v, n;
    double inv_nn = 0.0; ///< 1 / |u x v|^2
    static QuadGeometry from_centre(const Vec3& centre, const Vec3& u, const Vec3& v);
};

/// Hit parameter in (t_min, t_max) or nothing. A ray parallel to the plane (n.d = 0, -0, or
/// so small that t overflows or leaves the range) is a miss; t is never inf or NaN (RT-14).
/// uv receives the parallelogram coordinates in [0,1]^2 (edges included: a ray through a
/// shared edge hits both neighbours, never neither).
bool intersect_quad(const QuadGeometry& q, const Vec3& o, const Vec3& d, double t_min, double t_max,
                    double& t, Vec2* uv = nullptr);

/// Box faces: 2*axis + (0 for the min face, 1 for the max face).
struct BoxSpan {
    bool hit = false;
    double t_in = 0, t_out = 0; ///< along the whole line; t_in <= t_out
    int face_in = -1, face_out = -1;
};
BoxSpan intersect_box(const Vec3& bmin, const Vec3& bmax, const Vec3& o, const Vec3& d);
/// Outward unit normal of a box face.
Vec3 box_face_normal(int face);

} // namespace cl
