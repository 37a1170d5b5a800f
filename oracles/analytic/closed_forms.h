#pragma once
/// Closed forms used by the analytic oracle, each with its derivation and source. Written
/// independently of core/shading (same physics, separate code), all in double.

#include "core/math/vec.h"

namespace cl::analytic {

/// Exact unpolarised Fresnel reflectance from medium n1 into n2 at incidence cosine cos_i
/// (Born and Wolf, "Principles of Optics", section 1.5.2, eqs. 21a/21b squared and averaged):
///   sin t = (n1/n2) sin i;  sin t >= 1: total internal reflection, R = 1;
///   R_s = ((n1 cos i - n2 cos t)/(n1 cos i + n2 cos t))^2,
///   R_p = ((n2 cos i - n1 cos t)/(n2 cos i + n1 cos t))^2,   R = (R_s + R_p)/2.
double fresnel_unpolarised(double cos_i, double n1, double n2);

/// Irradiance from a point light of intensity I at height h above a plane, at horizontal
/// distance x from the foot point: E = I cos(theta)/r^2 = I h / (h^2 + x^2)^(3/2)
/// (inverse-square law with Lambert's cosine; scenes/stress/STIFF-CASES.md RT-11).
double point_irradiance_on_plane(double intensity, double h, double x);

/// GLSL smoothstep on [0, 1]: t^2 (3 - 2t) with t clamped.
double smoothstep01(double t);

/// Spot profile of scenes/FORMAT.md: 0 for cos_alpha < cos(cone); otherwise smoothstep(t)
/// with t = (cos_alpha - cos cone)/((1 - cos cone) blend). cone in degrees.
double spot_factor(double cos_alpha, double cone_degrees, double blend);

/// Glass slab with parallel faces, unpolarised Fresnel F at both faces (equal by Stokes
/// reciprocity), transmission factor `tint` per refraction, all internal reflections summed:
///   T = tint^2 (1-F)^2 (1 + F^2 + F^4 + ...) = tint^2 (1-F)^2 / (1-F^2) = tint^2 (1-F)/(1+F)
///   R_back (leaving through the entry face after >= 1 internal reflection)
///     = tint^2 (1-F)^2 F (1 + F^2 + ...) = tint^2 F (1-F)/(1+F)
///   R_front (the first, external reflection) = F.
/// For tint = 1: T + F + R_back = (1-F)/(1+F) + 2F/(1+F) - F + F = 1 (energy conserved).
/// oracles/CONVENTIONS.md "POV-Ray finishes" measures POV-Ray against (1-F)/(1+F). This per-interface
/// unpolarised sum is what every Whitted tracer computes; for real (polarised) light the
/// series is summed per polarisation, which differs off normal incidence.
double slab_transmittance(double f, double tint);
double slab_back_reflectance(double f, double tint);

/// Closed box of uniform albedo rho and uniform emitted radiance E on every inner face:
/// L = E + rho L (every direction sees the same radiance) => L = E / (1 - rho).
/// (Furnace test; scenes/stress/STIFF-CASES.md RAD-6. Exact for path tracing and radiosity, not Whitted.)
double furnace_radiance(double emission, double rho);

/// The same furnace seen by a method that stops after b bounces (b reflections after the first
/// hit): L_b = E sum_{i=0..b} rho^i = E (1 - rho^(b+1)) / (1 - rho), summed term by term here
/// (b is small where it matters; the geometric form loses digits as rho -> 1).
double furnace_radiance_truncated(double emission, double rho, int bounces);

/// View factor from a differential area to a parallel rectangle [0, X] x [0, Y] whose corner
/// lies straight above it at height h (both facing each other): Howell, "A Catalog of Radiation
/// Heat Transfer Configuration Factors", case B-3, with A = X/h, B = Y/h:
///   F = 1/(2 pi) [ A/sqrt(1+A^2) atan(B/sqrt(1+A^2)) + B/sqrt(1+B^2) atan(A/sqrt(1+B^2)) ].
/// It is F = integral over the rectangle of cos(theta) cos(theta') / (pi r^2) dA with
/// cos = h/r on both sides, and the formula is odd in X and in Y (as that integral is when
/// X or Y changes sign), so negative X, Y give the signed integral.
double corner_view_factor(double x, double y, double h);

/// View factor to the parallel rectangle [x0, x1] x [y0, y1], coordinates in the emitter plane
/// measured from the foot of the receiving point, height h > 0: the corner form summed over
/// four signed sub-rectangles (inclusion-exclusion, valid inside and outside the footprint):
///   F = G(x1, y1) - G(x0, y1) - G(x1, y0) + G(x0, y0),  G = corner_view_factor.
/// A Lambertian emitter of radiance L_e gives the irradiance E = pi L_e F, and a Lambertian
/// receiver of albedo rho the radiance rho E / pi = rho L_e F.
double parallel_rectangle_view_factor(double x0, double x1, double y0, double y1, double h);

// ---- ambient occlusion (scenes/FORMAT.md [ambient_occlusion]) -------------------------------
//
// The quantity: A(p) = (1/pi) int_{H(n)} V(w) cos(theta) dw, the cosine-weighted unoccluded
// fraction of the hemisphere about n. Every form below is a cosine-weighted (projected) solid
// angle divided by pi, the fraction of the hemisphere's projected solid angle pi that a set of
// directions covers. Malley's map (Nusselt's analogue) makes this a plane-area question: the
// projected solid angle of a set of directions is the area of its orthographic projection
// onto the unit disk of the tangent plane, so fraction = (area in the unit disk) / pi.

/// Cosine-weighted fraction of the hemisphere whose directions have a tangent-plane component
/// along a unit tangent e greater than c (c in [0, 1]): the disk segment {u > c} of the unit
/// disk, area acos(c) - c sqrt(1 - c^2), over pi. Meaning: a plane perpendicular to the
/// receiving one at distance x (an infinite wall, normal -e) is met by w after t = x / (w.e),
/// so within the distance d exactly when w.e > x / d: the wall occludes segment(x / d).
/// c = 0 (no distance limit): 1/2, the floor at the foot of an infinite wall.
double ao_segment(double c);

/// Cosine-weighted fraction of {u > a, v > b} in the unit disk (u, v along two orthogonal
/// tangents, a, b >= 0): the overlap of two walls' segments at a corner. Zero when
/// a^2 + b^2 >= 1; else the integral over u from a to sqrt(1 - b^2) of (sqrt(1 - u^2) - b),
/// with G(u) = (u sqrt(1 - u^2) + asin u) / 2 the antiderivative of sqrt(1 - u^2):
///   [G(sqrt(1 - b^2)) - G(a) - b (sqrt(1 - b^2) - a)] / pi.
/// Two perpendicular walls at distances x1, x2 with limit d occlude
/// segment(x1/d) + segment(x2/d) - quadrant(x1/d, x2/d) (inclusion-exclusion); with no limit
/// 1/2 + 1/2 - 1/4 = 3/4 (a = b = 0: a quarter disk), so a point in the corner of two
/// infinite walls is 1/4 unoccluded.
double ao_quadrant(double a, double b);

/// Cosine-weighted fraction of the directions within theta_max of the normal, cos theta_max =
/// c: the disk of radius sin theta_max, 1 - c^2. Meaning: a parallel plane at height h above
/// the point (a ceiling, or a disk of radius R centred on the normal) is met within distance d
/// when cos theta > h / d (c = h / d); a disk of radius R at height h, no limit, occludes
/// R^2 / (R^2 + h^2) (c = h / sqrt(R^2 + h^2)), leaving h^2 / (R^2 + h^2) unoccluded on its axis.
double ao_cap(double c);

/// Cosine-weighted fraction of the hemisphere about unit n at p that the planar polygon
/// `v[0..count)` covers, entirely on the side n points to (or in the tangent plane): Lambert's
/// contour integral (Lambert 1760; Arvo, "Irradiance Tensors", SIGGRAPH 1995, eq. 7):
///   F = (1 / 2pi) | sum_i gamma_i n . (r_i x r_{i+1}) / |r_i x r_{i+1}| |,
/// r_i = v_i - p, gamma_i the angle between r_i and r_{i+1}. An edge whose line passes
/// through p (p at the foot of a wall) subtends no solid angle: its cross product is 0 and it
/// is skipped. It is the differential-area-to-polygon view factor, so the parallel
/// rectangle agrees with parallel_rectangle_view_factor (Howell B-3), an independent form.
double ao_polygon(const Vec3& p, const Vec3& n, const Vec3* v, int count);

} // namespace cl::analytic
