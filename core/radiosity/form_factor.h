#pragma once
/// Form factors between planar convex polygons (patches), in double.
///
/// F_ij = (1/A_i) int_Ai int_Aj cos(t_i) cos(t_j) V / (pi r^2) dA_j dA_i: the fraction of the
/// radiosity leaving patch i that arrives at patch j. Patches are ONE-SIDED: they send and
/// receive on the side their unit normal points to; a patch seen from behind gets 0. (A
/// two-sided surface is two patches of opposite normals, radiosity.cpp.)
///
/// - point_to_polygon: the differential area at x (unit normal n) to a polygon, exact by
///   Lambert's contour formula (Lambert 1760; in this form Baum, Rushmeier, Winget, SIGGRAPH
///   1989, eq. 3; Cohen & Wallace 1993, eq. 4.16):
///       F_dx->P = (1/2pi) | sum_k beta_k  n . unit(R_k x R_k+1) |,   R_k = v_k - x,
///   beta_k = angle(R_k, R_k+1) = atan2(|R_k x R_k+1|, R_k . R_k+1). The polygon is first
///   clipped to the hemisphere above x (n . (p - x) >= 0; the formula is only valid there).
///   Unoccluded; visibility is the caller's.
/// - analytic (patch to patch): the outer integral over A_i by the midpoint rule on an m x m
///   grid (sample_points), each point's contour value times the visibility of one ray from it
///   to the matching sample point of j: (1/n) sum_k F_dxk->Pj V(x_k, y_k).
/// - raycast: both integrals by the midpoint rule, n x n point pairs, one ray each, with
///   Wallace's disk regularisation of the point kernel (Wallace, Elmquist, Haines, "A Ray
///   Tracing Algorithm for Progressive Radiosity", SIGGRAPH 1989, eq. 5):
///       F_ij = (1/n) sum_k sum_l cos cos (A_j/n) / (pi r^2 + A_j/n) V(x_k, y_l).
///   It stays bounded where patches touch (the plain point kernel diverges, RAD-5), at the
///   price of a bias there, measured in the tests.
/// - hemisphere (the radiosity method's default, radiosity.cpp hemisphere_row; it needs the
///   scene's patches to name what a ray hits, so it lives there): from each of patch i's
///   sample points, cosine-distributed rays over the hemisphere (jittered strata, seeded by
///   patch, point and stratum); F_ij = the fraction whose first hit is on patch j. Why it is
///   the default: each ray lands somewhere exactly once, so a row sums to exactly 1 minus the
///   fraction that escapes (or meets a side without patches). The other kinds estimate each
///   F_ij separately and their row sums miss 1 by 1e-4 .. 1e-2; in a closed scene of albedo rho
///   that deficit d is amplified to an error ~rho d / (1 - rho) of the solution (-29% at
///   rho = 0.99 for raycast, scenes/stress/closed-box-99.toml). The hemisphere's price is
///   noise in single entries (a few rays a pair) and reciprocity only on average; the noise
///   is spatial (the image is blotchy at low `rays`), never a loss of energy.

#include "core/math/vec.h"

#include <array>
#include <functional>
#include <vector>

namespace cl::radiosity {

/// A planar convex polygon, counter-clockwise seen from the side `normal` points to.
struct Polygon {
    std::array<Vec3, 8> v{}; ///< 3..8 vertices (clipping a quad adds at most one)
    int count = 0;
    Vec3 normal; ///< unit, front side
    double area = 0;
    Vec3 centroid;
};

Polygon make_triangle(const Vec3& p0, const Vec3& p1, const Vec3& p2);
/// o, o + a, o + a + b, o + b; front along a x b.
Polygon make_parallelogram(const Vec3& o, const Vec3& a, const Vec3& b);
/// General convex polygon (3..8 vertices, CCW about normalize(sum of fan cross products)).
Polygon make_polygon(const std::vector<Vec3>& vertices);

/// Lambert's contour formula for the differential area (x, unit n) to P; 0 when P is seen
/// from behind or lies wholly below x's horizon.
double point_to_polygon(const Vec3& x, const Vec3& n, const Polygon& p);

/// m x m midpoint-rule points (m = ceil(sqrt(samples))): parallelograms, cell centres of the
/// (a, b) grid; triangles, centroids of the m^2 congruent sub-triangles of the lattice
/// subdivision; other polygons, a fan of triangles, points in proportion (approximately) to
/// area. Each point stands for area/size() of the polygon.
std::vector<Vec3> sample_points(const Polygon& p, int samples);

enum class FormFactorKind { analytic, raycast };

/// Visibility of the segment between two surface points (each with its unit normal). An
/// empty function means "everything visible" (closed forms, tests).
using Visibility =
    std::function<bool(const Vec3& x, const Vec3& nx, const Vec3& y, const Vec3& ny)>;

/// True when no point of j is above i's plane or no point of i above j's: F_ij = F_ji = 0.
bool facing_away(const Polygon& i, const Polygon& j);

/// F_ij with precomputed sample points of both patches. `rays` is incremented per ray cast.
double patch_form_factor(const Polygon& pi, const std::vector<Vec3>& xi, const Polygon& pj,
                         const std::vector<Vec3>& yj, FormFactorKind kind,
                         const Visibility& visible, int64_t& rays);

} // namespace cl::radiosity
