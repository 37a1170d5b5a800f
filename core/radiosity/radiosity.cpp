/// The `radiosity` method (Goral, Torrance, Greenberg, Battaile, SIGGRAPH 1984; Cohen &
/// Wallace, "Radiosity and Realistic Image Synthesis", 1993).
///
/// Parameter block (knob names are CLI contract, ARCHITECTURE.md "Methods and knobs"; samples, subdivide,
/// subdivide_threshold, direct, light_samples and bounces are added here):
/// - patch_size (metres, "scene"): largest patch edge; a face edge of length l gets
///   ceil(l / patch_size) cells along it. "scene" (the default) is the longest side of the
///   bounding box of every face (objects and area lights) / patches_per_extent, so the mesh
///   of a scene does not depend on its unit: the same at 1e-4 and 1e4 scale (issue 12; an
///   absolute 0.25 m asked a 1e3-scaled calibration scene for 1e9 patches).
/// - form_factor (hemisphere): hemisphere (cosine-distributed rays from each sample point,
///   F_ij = the fraction that first hits patch j: rows sum to exactly 1 where the scene is
///   closed, form_factor.h says why it is the default), raycast (Wallace disk kernel, n x n
///   point pairs, Embree visibility), analytic (Lambert contour per point, one Embree
///   visibility ray per point), hemicube (hemicube.h: item buffers drawn by core/raster's
///   depth stage; one hemicube per sample point).
/// - rays (64): hemisphere rays per sample point, g x g jittered strata (g = ceil(sqrt)).
/// - hemicube_res (256): hemicube face resolution in pixels (sides res x res/2).
/// - samples (9): points per patch for form factors and the first gather, rounded up to m x m.
/// - solver (gauss-seidel): jacobi, gauss-seidel, southwell, direct (solver.h).
/// - tolerance (1e-6): bound of the relative error of B, residual / (1 - q) with q the
///   contraction of rho F (solver.h). max_iterations (100000).
/// - display (gouraud): gouraud, vertex values (area-weighted average of the elements around
///   each vertex of a face) interpolated; flat, the element values.
/// - subdivide (off) / subdivide_threshold (0.1): second pass splitting every patch whose
///   radiosity differs from a neighbour's by more than the threshold (relative) into 4
///   elements, each gathering from all patches.
/// - direct (gather): gather, the direct light of every light is evaluated per displayed pixel
///   sample exactly as raytrace does it for lambert (below), the patches supply only the rest;
///   patches, everything comes from the interpolated patch radiosity (the classic result).
/// - light_samples (16): area-light points per displayed sample with direct = gather
///   (stratified, jittered, lights.h strata_grid: the raytrace knob of the same name).
/// - bounces ("all"): "all" solves the full series (solver knob); an integer k >= 0 stops
///   after exactly k indirect bounces (k Jacobi updates from the direct source, the solver
///   knob unused; k = 0: direct light only): pathtrace's meaning, bounces = k = direct + k
///   indirect (declared in knobs() as in pathtrace: one meaning in both).
///
/// The direct / indirect split (direct = gather). Per patch i (non-light), with E_i the
/// material exitance pi L_e, H_i the delta-light irradiance of the first gather and L the
/// set of area-light patches (rho 0, exitance E_l):
///     D_i = rho_i (H_i + sum_{l in L} F_il E_l)        direct reflected exitance
///     S_i = E_i + D_i                                   the source of the solve
///     B'  = S + diag(rho) F B'   (B'_l = 0 on light patches: their column is carried by D)
/// which is exactly the classic system B = E + rho H + rho F B with B = B' + E_L (the light
/// patches have rho = 0, so B_l = E_l). The radiosity splits as B'_i = E_i + D_i + R_i with
///     R_i = rho_i sum_j F_ij B'_j                       (light arriving from non-light patches)
/// computed as that product (not by subtraction, no cancellation). direct = patches displays
/// B'/pi interpolated. direct = gather displays, per pixel sample at point x,
///     L(x) = E(x)/pi + L_direct(x) + interp(R)(x)/pi,
/// L_direct = sum over lights and their samples of reflected_radiance() times one shadow ray
/// (the raytrace path: sample_light, offset_ray_origin, EmbreeScene::occluded), the exact
/// pointwise value of the term whose patch average is D_i. Each of E, D, R is counted once.
/// With bounces = k the solve is B'^(0) = S, B'^(m+1) = S + rho F B'^(m); patches shows
/// B'^(k), gather shows R = rho F B'^(k-1) (light after 2..k+1 reflections, emission after
/// 1..k), so the gathered image is direct + k indirect bounces, the pathtrace count.
/// The Southwell ambient term is indirect light and goes with R.
///
/// Hierarchy: face (a quad, a box face, a mesh triangle, an area light) > patch (the unknowns
/// of the system: a cell of the face's grid) > element (what is displayed: the patch itself,
/// or its 4 children after the subdivision pass; element radiosity = E_e + rho sum_j F_ej B_j
/// gathered from the solved patches, Cohen, Greenberg, Immel, Brock, "An efficient radiosity
/// approach for realistic image synthesis", IEEE CG&A 1986).
///
/// Light units: a patch's emitted exitance is pi L_e (material emission radiance L_e, front
/// face only); radiosity B in W/m^2; displayed radiance B / pi. Lambertian patches with
/// rho = the material albedo (only `lambert` materials: other models are unsupported, a
/// radiosity patch cannot reflect specularly or view-dependently).
/// Lights: area lights are one-sided emitting patches (rho 0, exitance pi L); as in raytrace
/// they are not geometry for rays (camera rays do not see them, they occlude nothing; with
/// form_factor = hemicube they do occlude, as every polygon in the item buffer does).
/// Point, spot and directional lights enter through a first gather: each element's
/// irradiance H from shadow rays at its sample points (lights.h E_perp times cos), and the
/// element's emission term becomes pi L_e + rho H.
/// Two-sided surfaces, as every method shades them (core/shading/brdf.h: the normal turned
/// toward the viewer; raytrace and pathtrace flip it at each hit, raster on a back face): a
/// patch is one-sided (form_factor.h), so the back side of an object's face (a quad, a box
/// face, a mesh triangle) is a face of its own, the same surface with a and b swapped (normal
/// reversed), the same albedo and no emission (emission is front-only). It is meshed when light
/// reaches it directly: a delta light's irradiance at a sample point of one of its patches, or
/// an emitting patch (area light, emissive face) in view of one (directly_lit_back_sides). Its
/// patches come after every front patch, so a scene whose back sides are all dark solves the
/// same system, bit for bit, as with one-sided patches. A back side that only inter-reflected
/// light reaches gets no patches: it displays the direct term alone (0) and reflects nothing,
/// where pathtrace would show that light. Not meshing those keeps closed solids closed: a box
/// or a Cornell block standing on a floor would otherwise exchange light with the floor patch
/// across its edge through the sample points under it (a leak into the solid's inside).
/// A camera ray that hits a back face shows that side's patches (if any) and its direct term
/// with the normals turned toward the viewer, as raytrace computes it.
///
/// Memory: the form-factor matrix is N x N doubles (all four solvers use it); the direct
/// solver adds one N x N LU. Above max_matrix_bytes the render is refused (bad_input at
/// patch_size) before anything is allocated.
///
/// Energy counters (energy_balance, issue 12): energy_deficit_mean / _max / _sigma (the
/// closure deficit d of the rows, measured by each patch's hemisphere rays, which every kind
/// casts: rays_closure for the kinds that do not use them as their rows), escaped_fraction,
/// predicted_energy_error (-rho d / (1 - q)); above 1% it is also a warning of the render.
/// error_bound and stop_contraction: the solver's stopping test (solver.h).
/// Counters: patches, elements, elements_subdivided, form_factor_seconds, solve_seconds,
/// rays_form_factor, rays_shadow (first gather), rays_shadow_display (direct = gather),
/// rays_camera, solver_iterations, final_residual, bounces,
/// converged (1/0), spectral_radius_bound (||rho F||_inf), spectral_radius_estimate (power
/// iteration), convergence_rate (observed residual ratio per iteration), row_sum_min,
/// row_sum_max (over patches), reciprocity_error (max over pairs with A_i F_ij >= 1e-6 max_area
/// of |A_i F_ij - A_j F_ji| / max(A_i F_ij, A_j F_ji)), matrix_bytes, nan_samples, triangles,
/// back_patches (patches of back sides, included in patches), rays_back_side (the rays that
/// decided which back sides light reaches).

#include "core/radiosity/radiosity.h"

#include "core/base/parallel.h"
#include "core/base/rng.h"
#include "core/base/timing.h"
#include "core/math/robust.h"
#include "core/radiosity/form_factor.h"
#include "core/radiosity/hemicube.h"
#include "core/radiosity/solver.h"
#include "core/raytrace/camera.h"
#include "core/raytrace/embree_scene.h"
#include "core/raytrace/pathtrace.h"
#include "core/scene/knob.h"
#include "core/shading/brdf.h"
#include "core/shading/lights.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <optional>

namespace cl {

namespace {

using radiosity::FormFactorKind;
using radiosity::Polygon;
using radiosity::SolverKind;

// patch_size = "scene": 8 patches along the scene's longest side: the former 0.25 m on the 2 m
// furnace boxes (384 patches, 0.1 s), 0.5 m on the 4 m calibration floors (whose display is
// the gathered direct light alone: the patch size does not change their image).
constexpr double patches_per_extent = 8.0;
// The knob's range is the scene format's extent range (limits.h: coordinates within 1e12 m);
// too fine a patch for the scene is caught by the matrix limit, with the count.
constexpr double min_patch_size = 1e-12, max_patch_size = 1e12;
constexpr int default_hemicube_res = 256;
// Hemisphere rays per sample point: 64 x 9 points = 576 a patch. A row sums to 1 in a closed
// scene whatever the count; the count sets the noise of single entries (F_ij ~ 1/N_patches:
// a 384-patch box gets ~1.5 rays a pair, averaged out over the row by the solve).
constexpr int default_directions = 64;
// The energy warning fires when the predicted error of the solution is above 1%: the tightest
// radiosity tolerance of the suite is 1.5% (furnace-box.toml), so a prediction above 1% is
// an error the comparisons may or may not catch. And only where the deficit is 4 standard
// errors of the closure rays' sampling (false alarms 6e-5), so noise does not warn.
constexpr double energy_warning_limit = 1e-2;
constexpr double energy_warning_sigmas = 4.0;
constexpr int default_samples = 9;
constexpr double default_tolerance = 1e-6;
constexpr int64_t default_max_iterations = 100000;
constexpr double default_subdivide_threshold = 0.1;
constexpr int default_light_samples = 16; // as raytrace's light_samples
// Lattice vertices of coplanar mesh triangles closer than this (metres) are one vertex for
// Gouraud: far below any patch edge a scene can afford (1e-4 m patches already exceed the
// matrix limit for a 1 m^2 scene), far above the rounding of p = o + (i/n) a + (j/n) b
// (~1e-16 m per metre of coordinate).
constexpr double vertex_merge_quantum = 1e-7;
// Unit normals equal to this (per component) are coplanar for that pooling: the two
// triangles of a planar quad agree to rounding (~1e-16); a crease of 1e-6 rad stays apart.
constexpr double normal_merge_quantum = 1e-6;
constexpr int max_light_samples = 1 << 16;
// 1 GiB of matrix: 11585 patches in double, the ARCHITECTURE.md "Performance" budget (2 GiB at 20k patches)
// with room for the LU copy of the direct solver at half that count.
constexpr double max_matrix_bytes = double(1u << 30);
constexpr int tile_size = 16;
// Near pairs (centroids closer than 2 patch diameters, RAD-5's "r < ~2x the patch size") get
// 16x the receiver points (analytic; raycast 4x at each end), so the midpoint rule resolves
// the kernel next to a common edge: reciprocity of touching patches 1.7e-2 -> 4.6e-3 in the
// furnace box. The price: a row no longer uses one point set, so the analytic row sums of a
// closed box are 1 to ~5e-4 instead of exactly (RAD-5 asks for 1e-3).
constexpr double near_pair_reach = 2.0;
constexpr int near_refinement = 16;
// Pairs whose transfer A_i F_ij is below this fraction of the largest patch area are left
// out of the reciprocity figure: their relative error is sampling noise of a negligible term.
constexpr double reciprocity_floor = 1e-6;
// A hit point belongs to a face when it lies within this distance of the face's plane,
// relative to the face size (the double hit of embree_scene.h is exact to ~1e-15 relative).
constexpr double face_plane_slack = 1e-7;
// Parameter slack for "inside the face" (s, t in [-slack, 1 + slack]).
constexpr double face_param_slack = 1e-6;

struct Face {
    bool triangle = false;
    Vec3 o, a, b; ///< parallelogram o + s a + t b, s,t in [0,1]; triangle s,t >= 0, s + t <= 1
    Vec3 normal;
    int object = -1;   ///< scene object, -1 for an area light
    int twin = -1;     ///< the other side of the same surface (back <-> front), -1 if none
    bool back = false; ///< the back side of an object's face (back_side())
    Rgb rho{0.0};
    Rgb exitance{0.0};  ///< pi L_e
    int nu = 1, nv = 1; ///< patch grid (triangles: nu = nv = n)
    int scale = 1;      ///< lattice refinement of elements (2 when subdivision is on)
    int first_patch = 0, patch_count = 0;
    std::vector<int> cell_element; ///< fine cell -> element
    std::vector<Rgb> vertex_sum;   ///< sum A_e B_e over elements with this lattice corner
    std::vector<double> vertex_area;
    int lattice_u() const { return nu * scale; }
    int lattice_v() const { return nv * scale; }
    int vertex_index(int i, int j) const { return j * (lattice_u() + 1) + i; }
};

/// A fine cell of a face lattice: (i, j) and, for triangles, up (false) or down (true).
struct Cell {
    int i = 0, j = 0;
    bool down = false;
};

struct Element {
    int patch = 0;
    Polygon poly;
    std::array<int, 4> corner{};   ///< lattice vertices (3 for triangles)
    std::array<Vec2, 4> lattice{}; ///< their lattice coordinates
    int corners = 4;
    Rgb emission{0.0}; ///< pi L_e + rho H
    Rgb B{0.0};
};

struct Patch {
    int face = 0;
    Cell cell; ///< at the patch resolution
    Polygon poly;
    int first_element = 0, element_count = 1;
};

struct Model {
    std::vector<Face> faces;
    std::vector<Patch> patches;
    std::vector<Element> elements;
    std::vector<std::vector<int>> object_faces; ///< per scene object
};

bool mirrors(const Mat4& m) {
    const double d = m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
                     m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
                     m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
    return d < 0.0;
}

Face parallelogram_face(const Vec3& o, Vec3 a, Vec3 b, bool flip) {
    Face f;
    if (flip) { // a mirroring transform: keep the front face (as embree_scene.cpp does)
        f.o = o;
        f.a = b;
        f.b = a;
    } else {
        f.o = o;
        f.a = a;
        f.b = b;
    }
    const Vec3 n = cross(f.a, f.b);
    f.normal = length(n) > 0.0 ? normalize(n) : Vec3(0.0);
    return f;
}

/// The faces of one object, world space, front faces outward (boxes) or along u x v (quads).
std::vector<Face> object_faces(const Object& obj) {
    std::vector<Face> out;
    const Mat4 m = obj.transform.matrix();
    const bool flip = mirrors(m);
    if (const auto* q = std::get_if<Quad>(&obj.shape)) {
        const Vec3 o = q->position - q->u * 0.5 - q->v * 0.5;
        out.push_back(parallelogram_face(m.point(o), m.vector(q->u), m.vector(q->v), flip));
    } else if (const auto* bx = std::get_if<Box>(&obj.shape)) {
        const Vec3 lo = vmin(bx->min, bx->max), hi = vmax(bx->min, bx->max);
        const Vec3 d = hi - lo;
        const Vec3 dx(d.x, 0, 0), dy(0, d.y, 0), dz(0, 0, d.z);
        // (origin, a, b) with a x b outward, object space.
        const Vec3 faces[6][3] = {
            {lo, dz, dy}, {Vec3(hi.x, lo.y, lo.z), dy, dz}, // -X, +X
            {lo, dx, dz}, {Vec3(lo.x, hi.y, lo.z), dz, dx}, // -Y, +Y
            {lo, dy, dx}, {Vec3(lo.x, lo.y, hi.z), dx, dy}, // -Z, +Z
        };
        for (const auto& f : faces)
            out.push_back(parallelogram_face(m.point(f[0]), m.vector(f[1]), m.vector(f[2]), flip));
    } else if (const auto* mesh = std::get_if<Mesh>(&obj.shape)) {
        // One face per triangle of the loaded data, in Embree's primitive order (prim id).
        const TriangleMesh& tm = *mesh->data;
        for (size_t t = 0; t < tm.triangle_count(); ++t) {
            Vec3 p0 = m.point(Vec3(tm.positions[tm.indices[3 * t]]));
            Vec3 p1 = m.point(Vec3(tm.positions[tm.indices[3 * t + 1]]));
            Vec3 p2 = m.point(Vec3(tm.positions[tm.indices[3 * t + 2]]));
            if (flip) std::swap(p1, p2);
            Face f;
            f.triangle = true;
            f.o = p0;
            f.a = p1 - p0;
            f.b = p2 - p0;
            const Vec3 n = cross(f.a, f.b);
            f.normal = length(n) > 0.0 ? normalize(n) : Vec3(0.0);
            out.push_back(f);
        }
    }
    return out;
}

/// The polygon of a fine cell at lattice resolution (ru, rv), and its lattice corners.
Polygon cell_polygon(const Face& f, const Cell& c, int ru, int rv, std::array<Vec2, 4>& lat,
                     int& corners) {
    auto at = [&](double i, double j) { return f.o + f.a * (i / ru) + f.b * (j / rv); };
    if (!f.triangle) {
        lat = {Vec2(c.i, c.j), Vec2(c.i + 1, c.j), Vec2(c.i + 1, c.j + 1), Vec2(c.i, c.j + 1)};
        corners = 4;
        return radiosity::make_parallelogram(at(c.i, c.j), f.a * (1.0 / ru), f.b * (1.0 / rv));
    }
    corners = 3;
    if (!c.down)
        lat = {Vec2(c.i, c.j), Vec2(c.i + 1, c.j), Vec2(c.i, c.j + 1), Vec2()};
    else
        lat = {Vec2(c.i + 1, c.j), Vec2(c.i + 1, c.j + 1), Vec2(c.i, c.j + 1), Vec2()};
    return radiosity::make_triangle(at(lat[0].x, lat[0].y), at(lat[1].x, lat[1].y),
                                    at(lat[2].x, lat[2].y));
}

/// The fine cells (lattice scale 2) covered by a patch cell.
std::array<Cell, 4> children(const Face& f, const Cell& c) {
    const int i = 2 * c.i, j = 2 * c.j;
    if (!f.triangle) return {Cell{i, j}, Cell{i + 1, j}, Cell{i + 1, j + 1}, Cell{i, j + 1}};
    if (!c.down) return {Cell{i, j}, Cell{i + 1, j}, Cell{i, j + 1}, Cell{i, j, true}};
    return {Cell{i + 1, j, true}, Cell{i, j + 1, true}, Cell{i + 1, j + 1, true},
            Cell{i + 1, j + 1, false}};
}

int fine_cell_index(const Face& f, const Cell& c) {
    return f.triangle ? 2 * (c.j * f.lattice_u() + c.i) + (c.down ? 1 : 0)
                      : c.j * f.lattice_u() + c.i;
}

/// Element covering a whole patch (or one fine cell, when `fine` is set).
Element make_element(const Face& f, int patch, const Cell& c, bool fine) {
    Element e;
    e.patch = patch;
    const int s = fine ? 1 : f.scale;
    const int ru = f.lattice_u() / s, rv = f.lattice_v() / s;
    e.poly = cell_polygon(f, c, ru, rv, e.lattice, e.corners);
    for (int k = 0; k < e.corners; ++k) {
        e.lattice[size_t(k)] = e.lattice[size_t(k)] * double(s);
        e.corner[size_t(k)] =
            f.vertex_index(int(e.lattice[size_t(k)].x), int(e.lattice[size_t(k)].y));
    }
    return e;
}

/// The longest side of the bounding box of the faces' corners (0 without faces).
double scene_extent(const std::vector<Face>& faces) {
    if (faces.empty()) return 0.0;
    Vec3 lo(std::numeric_limits<double>::infinity()), hi(-std::numeric_limits<double>::infinity());
    for (const Face& f : faces)
        for (const Vec3& p : {f.o, f.o + f.a, f.o + f.b, f.triangle ? f.o : f.o + f.a + f.b}) {
            lo = vmin(lo, p);
            hi = vmax(hi, p);
        }
    const Vec3 d = hi - lo;
    return std::max({d.x, d.y, d.z});
}

/// Patches a face will get (the same rule as add_patches), without building them.
double patch_count_of(const Face& f, double patch_size) {
    if (!(length(cross(f.a, f.b)) > 0.0)) return 0.0;
    if (f.triangle) {
        const double longest = std::max({length(f.a), length(f.b), length(f.b - f.a)});
        const double k = std::max(1.0, std::ceil(longest / patch_size));
        return k * k;
    }
    return std::max(1.0, std::ceil(length(f.a) / patch_size)) *
           std::max(1.0, std::ceil(length(f.b) / patch_size));
}

/// The other side of an object's face: the same surface with a and b swapped (normal
/// reversed, the same lattice transposed), the same albedo and no emission (emission is
/// one-sided, on the front face).
Face back_side(const Face& front) {
    Face f;
    f.triangle = front.triangle;
    f.o = front.o;
    f.a = front.b;
    f.b = front.a;
    f.normal = -front.normal;
    f.object = front.object;
    f.rho = front.rho;
    f.back = true;
    return f;
}

/// Sets the patch grid of a face (nu, nv); false for a degenerate face, which owns nothing.
bool set_patch_grid(Face& f, double patch_size) {
    const double la = length(f.a), lb = length(f.b);
    f.nu = f.nv = 1;
    if (!(length(cross(f.a, f.b)) > 0.0)) return false;
    if (f.triangle) {
        const double longest = std::max({la, lb, length(f.b - f.a)});
        f.nu = f.nv = std::max(1, int(std::ceil(longest / patch_size)));
    } else {
        f.nu = std::max(1, int(std::ceil(la / patch_size)));
        f.nv = std::max(1, int(std::ceil(lb / patch_size)));
    }
    return true;
}

/// The patch cells of a face with its grid set, in patch order.
std::vector<Cell> patch_cells(const Face& f) {
    std::vector<Cell> cells;
    for (int j = 0; j < f.nv; ++j)
        for (int i = 0; i < f.nu; ++i) {
            if (f.triangle && i + j >= f.nu) continue;
            for (int down = 0; down < (f.triangle ? 2 : 1); ++down) {
                if (down && i + j + 1 >= f.nu) continue;
                cells.push_back(Cell{i, j, down == 1});
            }
        }
    return cells;
}

Polygon patch_polygon(const Face& f, const Cell& c) {
    std::array<Vec2, 4> lat;
    int corners = 0;
    return cell_polygon(f, c, f.nu, f.nv, lat, corners);
}

void add_patches(Model& m, Face f, double patch_size) {
    const int fi = int(m.faces.size());
    f.first_patch = int(m.patches.size());
    if (set_patch_grid(f, patch_size))
        for (const Cell& c : patch_cells(f)) {
            Patch p;
            p.face = fi;
            p.cell = c;
            p.poly = patch_polygon(f, c);
            m.patches.push_back(p);
        }
    f.patch_count = int(m.patches.size()) - f.first_patch;
    m.faces.push_back(std::move(f));
}

/// Rebuilds the element list: one element per patch, or 4 for the flagged patches.
void build_elements(Model& m, const std::vector<bool>& split) {
    m.elements.clear();
    for (Face& f : m.faces) {
        const int cells =
            f.triangle ? 2 * f.lattice_u() * f.lattice_v() : f.lattice_u() * f.lattice_v();
        f.cell_element.assign(size_t(cells), -1);
        const int nvert = (f.lattice_u() + 1) * (f.lattice_v() + 1);
        f.vertex_sum.assign(size_t(nvert), Rgb(0.0));
        f.vertex_area.assign(size_t(nvert), 0.0);
    }
    for (size_t pi = 0; pi < m.patches.size(); ++pi) {
        Patch& p = m.patches[pi];
        Face& f = m.faces[size_t(p.face)];
        p.first_element = int(m.elements.size());
        const bool sub = f.scale == 2 && !split.empty() && split[pi];
        std::array<Cell, 4> cover{};
        int ncover = 1;
        if (f.scale == 2) {
            cover = children(f, p.cell);
            ncover = 4;
        } else {
            cover[0] = p.cell;
        }
        if (sub) {
            for (int k = 0; k < 4; ++k) {
                f.cell_element[size_t(fine_cell_index(f, cover[size_t(k)]))] =
                    int(m.elements.size());
                m.elements.push_back(make_element(f, int(pi), cover[size_t(k)], true));
            }
        } else {
            for (int k = 0; k < ncover; ++k)
                f.cell_element[size_t(fine_cell_index(f, cover[size_t(k)]))] =
                    int(m.elements.size());
            m.elements.push_back(make_element(f, int(pi), p.cell, false));
        }
        p.element_count = int(m.elements.size()) - p.first_element;
    }
}

/// Shadow-ray visibility between two surface points: both ends moved off their surfaces by
/// offset_ray_origin, the ray stopped one float short of the far end.
struct Visibility {
    const EmbreeScene& rt;
    bool operator()(const Vec3& x, const Vec3& nx, const Vec3& y, const Vec3& ny) const {
        const Vec3f o = offset_ray_origin(Vec3f(x), Vec3f(nx), Vec3f(y - x), rt.ray_offset());
        const Vec3f e = offset_ray_origin(Vec3f(y), Vec3f(ny), Vec3f(x - y), rt.ray_offset());
        const Vec3f d = e - o;
        const float dist = length(d);
        if (!(dist > 0.0f)) return true;
        RtRay r{o, d / dist, 0.0f, next_float_down(dist)};
        return !rt.occluded(r, false);
    }
};

/// Direct radiance toward wo at a displayed front-face hit s, every light, as raytrace's
/// Tracer::lights() computes it for a lambert model: delta lights one sample, area lights the
/// stratified grid with one jitter pair per stratum from the sample's stream, one shadow ray
/// per contributing sample of a shadow-casting light.
Rgb direct_radiance(const Scene& scene, const EmbreeScene& rt, const MaterialModel& model,
                    const SurfaceHit& s, const Vec3& wo, const StrataGrid& area_grid, Rng& rng,
                    int64_t& rays) {
    Rgb L(0.0);
    for (const Light& light : scene.lights) {
        const bool delta = is_delta_light(light.shape);
        const StrataGrid grid = delta ? StrataGrid{} : area_grid;
        for (int k = 0; k < grid.count(); ++k) {
            double jx = 0.5, jy = 0.5;
            if (!delta) {
                jx = rng.next_double();
                jy = rng.next_double();
            }
            const LightSample ls = sample_light(light.shape, s.p, grid, k, jx, jy);
            if (ls.e_perp == Rgb(0.0) || !(dot(s.ns, ls.wi) > 0.0)) continue;
            if (light.shadows) {
                ++rays;
                if (rt.occluded(shadow_ray_to(s.p, s.ng, ls, rt.ray_offset()), true)) continue;
            }
            L += reflected_radiance(model, s.ns, wo, ls.wi, ls.e_perp);
        }
    }
    return L;
}

/// Irradiance H at element e from the delta lights (first gather), averaged over its points.
Rgb direct_irradiance(const Scene& scene, const EmbreeScene& rt, const Polygon& poly, int samples,
                      int64_t& rays) {
    Rgb sum(0.0);
    const std::vector<Vec3> pts = radiosity::sample_points(poly, samples);
    for (const Vec3& p : pts)
        for (const Light& light : scene.lights) {
            if (!is_delta_light(light.shape)) continue;
            const LightSample ls = sample_light(light.shape, p, StrataGrid{}, 0, 0.5, 0.5);
            const double c = dot(poly.normal, ls.wi);
            if (c <= 0.0 || ls.e_perp == Rgb(0.0)) continue;
            if (light.shadows) {
                ++rays;
                if (rt.occluded(shadow_ray_to(p, poly.normal, ls, rt.ray_offset()), false))
                    continue;
            }
            sum += ls.e_perp * c;
        }
    return sum / double(pts.size());
}

/// The object faces (indices into m.faces, all fronts) whose back side light reaches directly:
/// a delta light's irradiance at a sample point of one of the back side's patches (the first
/// gather's shadow rays), or an emitting front patch (an area light, an emissive face) in view
/// of one: the raycast kernel, whatever the form_factor knob, because it casts a ray only
/// between point pairs above both horizons (the analytic kernel aims its one ray per point at
/// the emitter's matching sample point even where that lies below the point's horizon, and
/// such a ray can leave a closed block through the face the point is on: the Cornell blocks'
/// insides were found lit that way). `rays` counts the rays cast.
std::vector<int> directly_lit_back_sides(const Model& m, const Scene& scene, const EmbreeScene& rt,
                                         double patch_size, int samples,
                                         const radiosity::Visibility& visible, int64_t& rays) {
    std::vector<const Patch*> emitters;
    std::vector<std::vector<Vec3>> emitter_points;
    for (const Patch& p : m.patches)
        if (max_component(m.faces[size_t(p.face)].exitance) > 0.0) {
            emitters.push_back(&p);
            emitter_points.push_back(radiosity::sample_points(p.poly, samples));
        }
    const int64_t count = int64_t(m.faces.size());
    std::vector<uint8_t> lit(size_t(count), 0);
    std::vector<int64_t> face_rays(size_t(count), 0);
    parallel_for(count, 1, [&](int64_t b, int64_t e) {
        for (int64_t fi = b; fi < e; ++fi) {
            const Face& front = m.faces[size_t(fi)];
            if (front.object < 0 || front.patch_count == 0) continue;
            Face back = back_side(front);
            set_patch_grid(back, patch_size);
            int64_t& r = face_rays[size_t(fi)];
            for (const Cell& c : patch_cells(back)) {
                const Polygon poly = patch_polygon(back, c);
                bool any = max_component(direct_irradiance(scene, rt, poly, samples, r)) > 0.0;
                const std::vector<Vec3> pts = radiosity::sample_points(poly, samples);
                for (size_t k = 0; k < emitters.size() && !any; ++k)
                    any = radiosity::patch_form_factor(poly, pts, emitters[k]->poly,
                                                       emitter_points[k], FormFactorKind::raycast,
                                                       visible, r) > 0.0;
                if (any) {
                    lit[size_t(fi)] = 1;
                    break;
                }
            }
        }
    });
    std::vector<int> out;
    for (int64_t fi = 0; fi < count; ++fi) {
        rays += face_rays[size_t(fi)];
        if (lit[size_t(fi)]) out.push_back(int(fi));
    }
    return out;
}

/// (s, t) of p in the face's (a, b) frame and its distance from the face plane.
bool face_params(const Face& f, const Vec3& p, double& s, double& t, double& plane) {
    const Vec3 d = p - f.o;
    const double aa = dot(f.a, f.a), ab = dot(f.a, f.b), bb = dot(f.b, f.b);
    const double det = aa * bb - ab * ab;
    if (!(det > 0.0)) return false;
    const double da = dot(d, f.a), db = dot(d, f.b);
    s = (bb * da - ab * db) / det;
    t = (aa * db - ab * da) / det;
    plane = std::abs(dot(d, f.normal));
    return true;
}

/// The radiosity shown at (s, t) of face f: the element's value (flat) or its vertex values
/// interpolated (Gouraud: bilinear over parallelograms, barycentric over triangles); nothing
/// when the point maps to no element.
std::optional<Rgb> displayed_radiosity(const Model& model, const Face& f, double bs, double bt,
                                       bool gouraud) {
    const int ru = f.lattice_u(), rv = f.lattice_v();
    const double x = std::clamp(bs, 0.0, 1.0) * ru, y = std::clamp(bt, 0.0, 1.0) * rv;
    Cell c{std::min(int(x), ru - 1), std::min(int(y), rv - 1), false};
    if (f.triangle) {
        if (c.i + c.j >= ru) { // rounding past the hypotenuse: the last up cell of the row
            c.i = std::max(0, ru - 1 - c.j);
        }
        c.down = (x - c.i) + (y - c.j) > 1.0 && c.i + c.j + 1 < ru;
    }
    const int ei = f.cell_element[size_t(fine_cell_index(f, c))];
    if (ei < 0) return std::nullopt;
    const Element& el = model.elements[size_t(ei)];
    Rgb B = el.B;
    if (gouraud) {
        auto vtx = [&](int k) { return f.vertex_sum[size_t(el.corner[size_t(k)])]; };
        if (el.corners == 4) {
            const double u =
                std::clamp((x - el.lattice[0].x) / (el.lattice[1].x - el.lattice[0].x), 0.0, 1.0);
            const double v =
                std::clamp((y - el.lattice[0].y) / (el.lattice[3].y - el.lattice[0].y), 0.0, 1.0);
            B = vtx(0) * ((1 - u) * (1 - v)) + vtx(1) * (u * (1 - v)) + vtx(2) * (u * v) +
                vtx(3) * ((1 - u) * v);
        } else {
            // Barycentrics in lattice space.
            const Vec2 p0 = el.lattice[0], p1 = el.lattice[1], p2 = el.lattice[2];
            const double det = (p1.x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (p1.y - p0.y);
            double w1 = ((x - p0.x) * (p2.y - p0.y) - (p2.x - p0.x) * (y - p0.y)) / det;
            double w2 = ((p1.x - p0.x) * (y - p0.y) - (x - p0.x) * (p1.y - p0.y)) / det;
            w1 = std::clamp(w1, 0.0, 1.0);
            w2 = std::clamp(w2, 0.0, 1.0 - w1);
            B = vtx(0) * (1 - w1 - w2) + vtx(1) * w1 + vtx(2) * w2;
        }
    }
    return B;
}

/// The front face of the object hit at p (a mesh: its triangle; otherwise the face whose plane
/// p lies on, the nearest within face_plane_slack), with p's parameters (s, t) on it; -1 when
/// p is on none of them.
int hit_face(const Model& model, const Scene& scene, const RtHit& h, const Vec3& p, double& bs,
             double& bt) {
    const auto& obj_faces = model.object_faces[size_t(h.object)];
    if (std::holds_alternative<Mesh>(scene.objects[size_t(h.object)].shape)) {
        if (h.prim < 0 || size_t(h.prim) >= obj_faces.size()) return -1;
        const int fi = obj_faces[size_t(h.prim)];
        double plane = 0;
        return face_params(model.faces[size_t(fi)], p, bs, bt, plane) ? fi : -1;
    }
    int best = -1;
    double best_plane = std::numeric_limits<double>::infinity();
    for (int fi : obj_faces) {
        const Face& f = model.faces[size_t(fi)];
        double fs = 0, ft = 0, plane = 0;
        if (!face_params(f, p, fs, ft, plane)) continue;
        const double size = std::sqrt(length(f.a) * length(f.b));
        if (plane > face_plane_slack * size) continue;
        if (fs < -face_param_slack || ft < -face_param_slack || fs > 1 + face_param_slack ||
            ft > 1 + face_param_slack)
            continue;
        if (plane < best_plane) {
            best_plane = plane;
            best = fi;
            bs = fs;
            bt = ft;
        }
    }
    return best;
}

/// The patch of face f at its parameters (s, t), in add_patches' order (patch_cells): row j of
/// a triangle's grid holds 2 (nu - j) - 1 cells, up and down alternating, so the cells before
/// row j number 2 nu j - j^2. -1 for a face without patches.
int patch_at(const Face& f, double bs, double bt) {
    if (f.patch_count == 0) return -1;
    const double x = std::clamp(bs, 0.0, 1.0) * f.nu, y = std::clamp(bt, 0.0, 1.0) * f.nv;
    int i = std::min(int(x), f.nu - 1);
    const int j = std::min(int(y), f.nv - 1);
    if (!f.triangle) return f.first_patch + j * f.nu + i;
    i = std::min(i, f.nu - 1 - j); // rounding past the hypotenuse: the last up cell of the row
    const bool down = (x - i) + (y - j) > 1.0 && i + j + 1 < f.nu;
    return f.first_patch + 2 * f.nu * j - j * j + 2 * i + (down ? 1 : 0);
}

/// The patch a ray travelling along d sees at p on face `front` (hit_face): the front's patch,
/// or from behind its back side's (two-sided surfaces), -1 when that side has no patches.
int seen_patch(const Model& model, int front, const Vec3& d, double bs, double bt) {
    const Face& f = model.faces[size_t(front)];
    if (dot(d, f.normal) < 0.0) return patch_at(f, bs, bt);
    if (f.twin < 0) return -1;
    return patch_at(model.faces[size_t(f.twin)], bt, bs); // a and b swapped, so are s and t
}

/// What the hemisphere rays of one patch met (rows of hemisphere_row).
struct HemisphereCount {
    int64_t rays = 0;
    int64_t escaped = 0; ///< met nothing: light that leaves the scene
    int64_t lost = 0;    ///< met a surface side without patches (or the patch's own face)
};

/// Row i of F by hemisphere ray casting (form_factor = hemisphere, the default; form_factor.h):
/// from each sample point x_k of patch i, g x g jittered strata of the cosine-weighted
/// hemisphere (g = ceil(sqrt(directions))), one ray each; F_ij += 1 / (points g^2) for every
/// ray whose first hit is a point of patch j. Each ray is a sample of cos / pi over the
/// hemisphere, whose integral over the directions that reach j is the point factor, so the
/// row is an unbiased estimate of F_ij (midpoint rule over x), and it sums to exactly 1 minus
/// the escaped and lost fractions: a closed scene conserves energy whatever the noise.
/// Random numbers: Rng::for_sample(patch, point, stratum), deterministic and thread-free.
/// Area lights are not geometry (parameter block): their columns are left to the caller.
void hemisphere_row(const Model& model, const Scene& scene, const EmbreeScene& rt, size_t i,
                    const std::vector<Vec3>& pts, int directions, double* row,
                    HemisphereCount& count) {
    const Patch& pi = model.patches[i];
    const Face& own = model.faces[size_t(pi.face)];
    const int g = std::max(1, int(std::ceil(std::sqrt(double(directions)))));
    const double weight = 1.0 / (double(pts.size()) * g * g);
    const Vec3& n = pi.poly.normal;
    for (size_t k = 0; k < pts.size(); ++k)
        for (int d = 0; d < g * g; ++d) {
            Rng rng = Rng::for_sample(uint32_t(i), uint32_t(k), uint32_t(d));
            const double u1 = ((d % g) + rng.next_double()) / g;
            const double u2 = ((d / g) + rng.next_double()) / g;
            double cos_t = 0;
            const Vec3 wi = cosine_direction(n, u1, u2, cos_t);
            const rt::Ray ray{
                Vec3(offset_ray_origin(Vec3f(pts[k]), Vec3f(n), Vec3f(wi), rt.ray_offset())), wi};
            ++count.rays;
            const RtHit h = rt.intersect(ray.embree(), false);
            if (h.object < 0) {
                ++count.escaped;
                continue;
            }
            double bs = 0, bt = 0;
            const int face = hit_face(model, scene, h, rt.surface(ray.o, ray.d, h).p, bs, bt);
            const int j = face < 0 ? -1 : seen_patch(model, face, wi, bs, bt);
            if (j < 0 || model.patches[size_t(j)].face == pi.face ||
                model.patches[size_t(j)].face == own.twin) {
                ++count.lost;
                continue;
            }
            row[j] += weight;
        }
}

/// The energy balance of F (issue 12): per patch i, the closure deficit
///     d_i = 1 - (escaped_i + lost_i) / rays_i - sum_{j not a light} F_ij,
/// the light a row loses (d > 0) or invents (d < 0) beyond what leaves the scene, with the
/// closure measured by the patch's hemisphere rays (hemisphere_row; exact for
/// form_factor = hemisphere, where d = 0 up to rounding). Area lights are left out: they are
/// not geometry, their columns carry light the closure rays never see. A discrete solution
/// with uniform deficit d is B = E / (1 - rho (1 - d)) for E / (1 - rho): relative error
/// -rho d / (1 - q) to first order, q = rho (1 - d) the spectral radius; with k bounces the
/// amplification is (1 - q^k) / (1 - q) instead.
struct EnergyBalance {
    double mean = 0.0;      ///< area-weighted mean d
    double max_abs = 0.0;   ///< max |d_i|
    double sigma = 0.0;     ///< standard error of `mean` from the closure rays' sampling
    double escaped = 0.0;   ///< area-weighted fraction of closure rays that left the scene
    double rho = 0.0;       ///< area-weighted albedo (max channel)
    double predicted = 0.0; ///< predicted relative error of the solution
};

EnergyBalance energy_balance(const Model& model, const radiosity::System& sys,
                             const std::vector<HemisphereCount>& closure, double q,
                             int64_t bounces) {
    EnergyBalance e;
    const size_t n = size_t(sys.n);
    double area = 0.0, var = 0.0;
    for (size_t i = 0; i < n; ++i) {
        if (model.faces[size_t(model.patches[i].face)].object < 0 || closure[i].rays == 0) continue;
        double sum = 0.0;
        for (size_t j = 0; j < n; ++j)
            if (model.faces[size_t(model.patches[j].face)].object >= 0) sum += sys.F[i * n + j];
        const double open = double(closure[i].escaped + closure[i].lost) / double(closure[i].rays);
        const double d = 1.0 - open - sum, a = sys.area[i];
        e.mean += a * d;
        e.escaped += a * double(closure[i].escaped) / double(closure[i].rays);
        e.rho += a * max_component(sys.rho[i]);
        e.max_abs = std::max(e.max_abs, std::abs(d));
        var += a * a * open * (1.0 - open) / double(closure[i].rays);
        area += a;
    }
    if (!(area > 0.0)) return e;
    e.mean /= area;
    e.escaped /= area;
    e.rho /= area;
    e.sigma = std::sqrt(var) / area;
    const double amplification = !(q < 1.0) ? std::numeric_limits<double>::infinity()
                                 : bounces == all_bounces
                                     ? 1.0 / (1.0 - q)
                                     : (1.0 - std::pow(q, double(bounces))) / (1.0 - q);
    e.predicted = -e.rho * e.mean * amplification;
    return e;
}

/// The warning for an energy balance whose predicted error is above energy_warning_limit and
/// is not the closure rays' own noise (beyond energy_warning_sigmas standard errors).
std::optional<std::string> energy_warning(const EnergyBalance& e, const std::string& kind,
                                          double q) {
    if (!(std::abs(e.predicted) > energy_warning_limit) ||
        !(std::abs(e.mean) > energy_warning_sigmas * e.sigma))
        return std::nullopt;
    return fmt::format(
        "energy balance: the {} form factors {} {:.3g}% of the light at every bounce (area-"
        "weighted row-sum deficit d = {:.3g}, max |d| = {:.3g}, beyond the {:.3g}% that leaves "
        "the scene); with albedo {:.3g} and spectral radius q = {:.4g} that predicts the "
        "solution {:.3g}% too {} (rho d / (1 - q)), above the {:.0f}% this check allows; "
        "form_factor = hemisphere conserves energy",
        kind, e.mean > 0 ? "lose" : "invent", 100.0 * std::abs(e.mean), e.mean, e.max_abs,
        100.0 * e.escaped, e.rho, q, 100.0 * std::abs(e.predicted),
        e.predicted < 0 ? "dark" : "bright", 100.0 * energy_warning_limit);
}

/// The form-factor stage's settings (render's knobs).
struct FormFactorSetup {
    FormFactorKind kind = FormFactorKind::raycast; ///< raycast or analytic (pairwise kinds)
    bool hemisphere = true, hemicube = false;
    int hemicube_res = 0, nsamples = 0, directions = 0;
};

/// The form-factor stage's results: the sample points of every patch (the later stages gather
/// with them), F (row-major), form-factor rays per row and each row's closure rays.
struct FormFactorResult {
    std::vector<std::vector<Vec3>> points;
    std::vector<double> F;
    std::vector<int64_t> row_rays;
    std::vector<HemisphereCount> closure;
    std::vector<Polygon> all_polys; ///< hemicube inputs (also for the subdivision pass)
    std::vector<int> all_ids, all_faces;
    std::vector<uint8_t> two_sided;
};

/// One row of F by a pairwise kernel (raycast or analytic); near pairs refined (RAD-5).
void pairwise_row(const Model& model, const FormFactorSetup& o,
                  const std::vector<std::vector<Vec3>>& points,
                  const radiosity::Visibility& visible, size_t i, double* row, int64_t& rays) {
    const size_t n = model.patches.size();
    const FormFactorKind kind = o.kind;
    const int nsamples = o.nsamples;
    const Patch& pi = model.patches[i];
    std::vector<Vec3> fine_i; // built on the first near pair of the row
    for (size_t j = 0; j < n; ++j) {
        const Patch& pj = model.patches[j];
        // Coplanar (the same face, or its other side): F = 0.
        if (pj.face == pi.face || pj.face == model.faces[size_t(pi.face)].twin) continue;
        // RAD-5: where patches are closer than near_pair_reach patch diameters the
        // point kernel varies across the patch and the m x m rule is coarse (a
        // touching pair's reciprocity was 1.7e-2 at 16 points): refine that pair.
        const double diam = std::sqrt(2.0 * std::max(pi.poly.area, pj.poly.area));
        const bool near = length(pi.poly.centroid - pj.poly.centroid) < near_pair_reach * diam;
        if (near) {
            // analytic: 16x receiver points (the contour is exact at each, and the
            // far end only aims the visibility ray); raycast: 4x points at both ends
            // (16x point pairs, so the double sum's cost stays bounded).
            const int refine =
                kind == FormFactorKind::analytic ? near_refinement : near_refinement / 4;
            if (fine_i.empty()) fine_i = radiosity::sample_points(pi.poly, nsamples * refine);
            const std::vector<Vec3> fine_j =
                kind == FormFactorKind::analytic
                    ? points[j]
                    : radiosity::sample_points(pj.poly, nsamples * refine);
            row[j] =
                radiosity::patch_form_factor(pi.poly, fine_i, pj.poly, fine_j, kind, visible, rays);
            continue;
        }
        row[j] = radiosity::patch_form_factor(pi.poly, points[i], pj.poly, points[j], kind, visible,
                                              rays);
    }
}

/// The hemicube inputs: both sides of a surface share its id (the face a point lies on is not
/// drawn from it, neither side), and a two-sided patch is drawn only from its front.
void hemicube_inputs(const Model& model, FormFactorResult& out) {
    const size_t n = model.patches.size();
    out.all_polys.resize(n);
    out.all_ids.resize(n);
    out.all_faces.resize(n);
    out.two_sided.resize(n);
    for (size_t j = 0; j < n; ++j) {
        const Face& f = model.faces[size_t(model.patches[j].face)];
        out.all_polys[j] = model.patches[j].poly;
        out.all_ids[j] = int(j);
        out.all_faces[j] = f.back ? f.twin : model.patches[j].face;
        out.two_sided[j] = f.twin >= 0 ? 1 : 0;
    }
}

/// The "form factors" pass: F for every patch pair by the chosen kind, and every row's
/// closure by its hemisphere rays (the energy diagnostics).
FormFactorResult form_factors(const Model& model, const Scene& scene, const EmbreeScene& rt,
                              const radiosity::Visibility& visible, const FormFactorSetup& o) {
    const size_t n = model.patches.size();
    const bool hemisphere = o.hemisphere, hemicube = o.hemicube;
    FormFactorResult out;
    std::vector<std::vector<Vec3>>& points = out.points;
    points.resize(n);
    for (size_t i = 0; i < n; ++i)
        points[i] = radiosity::sample_points(model.patches[i].poly, o.nsamples);
    out.F.assign(n * n, 0.0);
    out.row_rays.assign(n, 0);
    std::vector<double>& F = out.F;
    std::vector<int64_t>& row_rays = out.row_rays;
    hemicube_inputs(model, out);
    out.closure.assign(n, HemisphereCount{});
    std::vector<HemisphereCount>& closure = out.closure;
    std::vector<size_t> light_columns;
    for (size_t j = 0; j < n; ++j)
        if (model.faces[size_t(model.patches[j].face)].object < 0) light_columns.push_back(j);
    parallel_for(int64_t(n), 1, [&](int64_t b, int64_t e) {
        std::unique_ptr<radiosity::Hemicube> hc;
        if (hemicube) hc = std::make_unique<radiosity::Hemicube>(o.hemicube_res);
        std::vector<double> row;
        std::vector<double> scratch;
        for (int64_t i = b; i < e; ++i) {
            const Patch& pi = model.patches[size_t(i)];
            // The closure of the row (escaped and lost rays), for the energy diagnostics; with
            // form_factor = hemisphere these rays are the row itself.
            double* hrow = F.data() + size_t(i) * n;
            if (!hemisphere) {
                scratch.assign(n, 0.0);
                hrow = scratch.data();
            }
            hemisphere_row(model, scene, rt, size_t(i), points[size_t(i)], o.directions, hrow,
                           closure[size_t(i)]);
            if (hemisphere) {
                // Area lights are not geometry: their columns by the raycast kernel.
                for (size_t j : light_columns)
                    F[size_t(i) * n + j] = radiosity::patch_form_factor(
                        pi.poly, points[size_t(i)], model.patches[j].poly, points[j],
                        FormFactorKind::raycast, visible, row_rays[size_t(i)]);
                row_rays[size_t(i)] += closure[size_t(i)].rays;
                continue;
            }
            if (hemicube) {
                // One hemicube per sample point, each weighted 1/n: the area average of the
                // point factors (the hemicube at the centre alone is the samples = 1 case).
                row.assign(n, 0.0);
                const auto& pts = points[size_t(i)];
                for (const Vec3& x : pts)
                    hc->accumulate(x, pi.poly.normal, out.all_polys, out.all_ids,
                                   out.all_faces[size_t(i)], out.all_faces,
                                   1.0 / double(pts.size()), row, out.two_sided);
                std::copy(row.begin(), row.end(), F.begin() + i * int64_t(n));
                continue;
            }
            pairwise_row(model, o, points, visible, size_t(i), F.data() + size_t(i) * n,
                         row_rays[size_t(i)]);
        }
    });
    return out;
}

/// The "solve" pass: with bounces = "all" the discrete system by the solver knob (its status
/// tells whether it converged); with k, exactly k Jacobi updates from B'^(0) = S (B'^(m) holds
/// m indirect bounces; k = 0: B' = S, direct light only). `feed` is the B' that the indirect
/// term R = rho F feed is gathered from (parameter block): the solution, or the (k-1)-th
/// iterate (zeros for k = 0).
radiosity::SolveResult solve_pass(const radiosity::System& sys, const radiosity::SolveOptions& so,
                                  int64_t bounce_cap, std::vector<Rgb>& feed) {
    const size_t n = size_t(sys.n);
    radiosity::SolveResult sol;
    if (bounce_cap == all_bounces) {
        sol = radiosity::solve(sys, so);
        feed = sol.B;
        return sol;
    }
    std::vector<Rgb> cur = sys.emission, next(n);
    feed.assign(n, Rgb(0.0));
    for (int64_t m = 0; m < bounce_cap; ++m) {
        parallel_for(int64_t(n), 16, [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i)
                next[size_t(i)] = radiosity::updated(sys, int(i), cur);
        });
        if (m + 1 == bounce_cap) feed = cur;
        std::swap(cur, next);
    }
    sol.B = std::move(cur);
    sol.ambient_display.assign(n, Rgb(0.0));
    sol.iterations = bounce_cap;
    sol.residual = radiosity::relative_residual(sys, sol.B);
    return sol;
}

SourceLoc knob_loc(const Options& o, const std::string& k, const Scene& scene) {
    auto it = o.values.find(k);
    if (it != o.values.end() && it->second.loc.known()) return it->second.loc;
    return SourceLoc{scene.file.string(), 0, 0};
}

/// The knobs as render's stages read them (parsed and checked by the declarations in knobs()).
struct RadiositySettings {
    bool scene_patch = false; ///< patch_size = "scene": resolved by meshing from the extent
    double patch_size = 0.0;
    std::string form_factor; ///< the knob's word (the energy warning names it)
    FormFactorKind kind = FormFactorKind::raycast;
    bool hemicube = false, hemisphere = false;
    int64_t directions = 0, hemicube_res = 0, light_samples = 0;
    int nsamples = 0;
    SolverKind solver = SolverKind::gauss_seidel;
    double tolerance = 0.0, threshold = 0.0;
    int64_t max_iterations = 0, bounce_cap = 0;
    bool gouraud = false, subdivide = false, gather = false;
    Precision precision = Precision::f64; ///< the solver's (solver.h)
};

RadiositySettings read_settings(const KnobValues& knob) {
    RadiositySettings s;
    s.scene_patch = knob.is_word("patch_size");
    s.patch_size = s.scene_patch ? 0.0 : knob.real("patch_size");
    s.form_factor = knob.choice("form_factor");
    s.kind = s.form_factor == "analytic" ? FormFactorKind::analytic : FormFactorKind::raycast;
    s.hemicube = s.form_factor == "hemicube";
    s.hemisphere = s.form_factor == "hemisphere";
    s.directions = knob.integer("rays");
    s.hemicube_res = knob.integer("hemicube_res");
    s.nsamples = int(knob.integer("samples"));
    const std::string solver = knob.choice("solver");
    s.solver = solver == "jacobi"      ? SolverKind::jacobi
               : solver == "southwell" ? SolverKind::southwell
               : solver == "direct"    ? SolverKind::direct
                                       : SolverKind::gauss_seidel;
    s.tolerance = knob.real("tolerance");
    s.max_iterations = knob.integer("max_iterations");
    s.gouraud = knob.choice("display") == "gouraud";
    s.subdivide = knob.choice("subdivide") == "on";
    s.threshold = knob.real("subdivide_threshold");
    s.gather = knob.choice("direct") == "gather";
    s.light_samples = knob.integer("light_samples");
    s.bounce_cap = knob.is_word("bounces") ? all_bounces : knob.integer("bounces");
    s.precision = precision_from(knob.choice("precision"));
    return s;
}

/// The form-factor matrix (and the LU copy of the direct solver) for `count` patches.
double matrix_bytes(const RadiositySettings& s, double count) {
    return count * count * sizeof(double) * (s.solver == SolverKind::direct ? 2.0 : 1.0);
}

Diagnostic over_budget(const Options& options, const Scene& scene, const RadiositySettings& s,
                       double count) {
    return make_error(knob_loc(options, "patch_size", scene),
                      fmt::format("patch_size = {} gives {:.0f} patches: the form-factor "
                                  "matrix {}needs {:.2f} GiB, above the {:.0f} GiB limit; use "
                                  "a larger patch_size",
                                  s.patch_size, count,
                                  s.solver == SolverKind::direct ? "and its LU " : "",
                                  matrix_bytes(s, count) / double(1u << 30),
                                  max_matrix_bytes / double(1u << 30)));
}

/// Every object face and area light as a face (not yet meshed).
std::vector<Face> scene_faces(const Scene& scene) {
    std::vector<Face> faces;
    for (size_t oi = 0; oi < scene.objects.size(); ++oi) {
        const Object& obj = scene.objects[oi];
        const Material& mat = scene.materials[size_t(scene.material_index_of(obj))];
        const Rgb rho = std::get<Lambert>(mat.model).albedo;
        for (Face f : object_faces(obj)) {
            f.object = int(oi);
            f.rho = rho;
            f.exitance = mat.emission * std::numbers::pi;
            faces.push_back(std::move(f));
        }
    }
    for (const Light& light : scene.lights)
        if (const auto* al = std::get_if<AreaLight>(&light.shape)) {
            Face f =
                parallelogram_face(al->position - al->u * 0.5 - al->v * 0.5, al->u, al->v, false);
            f.exitance = al->radiance * std::numbers::pi;
            faces.push_back(std::move(f));
        }
    return faces;
}

/// The "meshing" pass, front faces: resolves patch_size = "scene" and checks the patch count
/// against the memory limit before any patch is built (a tiny patch_size must fail fast, not
/// allocate). `planned` is the patch count so far.
Expected<Model> mesh_front_faces(const Scene& scene, const Options& options, RadiositySettings& s,
                                 double& planned) {
    std::vector<Face> faces = scene_faces(scene);
    if (s.scene_patch) s.patch_size = scene_extent(faces) / patches_per_extent;
    if (!(s.patch_size > 0.0)) s.patch_size = 1.0; // no face at all: nothing is meshed
    planned = 0.0;
    for (const Face& f : faces)
        planned += patch_count_of(f, s.patch_size);
    if (matrix_bytes(s, planned) > max_matrix_bytes) return over_budget(options, scene, s, planned);
    Model model;
    model.object_faces.resize(scene.objects.size());
    for (Face& f : faces) {
        f.scale = s.subdivide ? 2 : 1;
        if (f.object >= 0) model.object_faces[size_t(f.object)].push_back(int(model.faces.size()));
        add_patches(model, std::move(f), s.patch_size);
    }
    return model;
}

/// The "meshing" pass, back sides: those that light reaches directly get patches of their own,
/// after every front patch (parameter block: two-sided surfaces); then the elements.
Status mesh_back_sides(Model& model, const Scene& scene, const Options& options,
                       const EmbreeScene& rt, const radiosity::Visibility& visible,
                       const RadiositySettings& s, double planned, int64_t& back_test_rays) {
    const std::vector<int> backs = directly_lit_back_sides(model, scene, rt, s.patch_size,
                                                           s.nsamples, visible, back_test_rays);
    for (int fi : backs)
        planned += patch_count_of(model.faces[size_t(fi)], s.patch_size);
    if (matrix_bytes(s, planned) > max_matrix_bytes) return over_budget(options, scene, s, planned);
    for (int fi : backs) {
        Face b = back_side(model.faces[size_t(fi)]);
        b.scale = s.subdivide ? 2 : 1;
        b.twin = fi;
        model.faces[size_t(fi)].twin = int(model.faces.size());
        add_patches(model, std::move(b), s.patch_size);
    }
    build_elements(model, {});
    return Ok{};
}

FormFactorSetup form_factor_setup(const RadiositySettings& s) {
    FormFactorSetup ffs;
    ffs.kind = s.kind;
    ffs.hemisphere = s.hemisphere;
    ffs.hemicube = s.hemicube;
    ffs.hemicube_res = int(s.hemicube_res);
    ffs.nsamples = s.nsamples;
    ffs.directions = int(s.directions);
    return ffs;
}

/// The "first gather (delta lights)" pass: every element's emission E + rho H, H from shadow
/// rays to the delta lights at its sample points; `elem_rays` counts them per element.
void first_gather(Model& model, const Scene& scene, const EmbreeScene& rt, int nsamples,
                  std::vector<int64_t>& elem_rays) {
    elem_rays.resize(model.elements.size(), 0);
    parallel_for(int64_t(model.elements.size()), 4, [&](int64_t b, int64_t e) {
        for (int64_t k = b; k < e; ++k) {
            Element& el = model.elements[size_t(k)];
            const Face& f = model.faces[size_t(model.patches[size_t(el.patch)].face)];
            const Rgb H = direct_irradiance(scene, rt, el.poly, nsamples, elem_rays[size_t(k)]);
            el.emission = f.exitance + f.rho * H;
        }
    });
}

/// The light patches' exitance (area lights: rho 0, exitance E_l; zero elsewhere), and the
/// system's area, rho and source S. Light patches reach the other patches through the source D
/// (parameter block), so in the solve they emit nothing: B'_l = 0.
std::vector<Rgb> set_up_system(const Model& model, radiosity::System& sys) {
    const size_t n = model.patches.size();
    std::vector<int> light_patches;
    std::vector<Rgb> light_exitance(n, Rgb(0.0));
    for (size_t i = 0; i < n; ++i) {
        const Face& f = model.faces[size_t(model.patches[i].face)];
        if (f.object >= 0) continue;
        light_patches.push_back(int(i));
        light_exitance[i] = f.exitance;
    }
    std::vector<bool> is_light(n, false);
    for (int l : light_patches)
        is_light[size_t(l)] = true;
    sys.area.resize(n);
    sys.rho.resize(n);
    sys.emission.resize(n);
    for (size_t i = 0; i < n; ++i) {
        const Patch& p = model.patches[i];
        sys.area[i] = p.poly.area;
        sys.rho[i] = model.faces[size_t(p.face)].rho;
        if (is_light[i]) continue; // emission 0 (see above)
        Rgb arriving(0.0);         // sum_l F_il E_l
        for (int l : light_patches)
            arriving += light_exitance[size_t(l)] * sys.F[i * n + size_t(l)];
        // S_i = E_i + rho_i (H_i + sum_l F_il E_l); the element's emission holds E_i + rho H_i.
        sys.emission[i] = model.elements[size_t(p.first_element)].emission + sys.rho[i] * arriving;
    }
    return light_exitance;
}

/// What each patch displays after the solve: R_i = rho_i sum_j F_ij feed_j (+ the Southwell
/// ambient) with direct = gather, else B' (+ ambient); written into each patch's first element.
std::vector<Rgb> patch_display(Model& model, const radiosity::System& sys,
                               const radiosity::SolveResult& sol, const std::vector<Rgb>& feed,
                               bool gather) {
    const size_t n = model.patches.size();
    std::vector<Rgb> indirect(n, Rgb(0.0));
    if (gather)
        parallel_for(int64_t(n), 16, [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i)
                indirect[size_t(i)] = sys.rho[size_t(i)] * row_product(sys, int(i), feed) +
                                      sol.ambient_display[size_t(i)];
        });
    for (size_t i = 0; i < n; ++i)
        model.elements[size_t(model.patches[i].first_element)].B =
            gather ? indirect[i] : sol.B[i] + sol.ambient_display[i];
    return indirect;
}

/// The patches whose solved radiosity differs from a neighbour's (centroids closer than 1.5
/// patch diameters) by more than the threshold, relative to the brighter.
std::vector<bool> patches_to_split(const Model& model, const std::vector<Rgb>& B,
                                   double threshold) {
    std::vector<bool> split(model.patches.size(), false);
    for (const Face& f : model.faces)
        for (int a = f.first_patch; a < f.first_patch + f.patch_count; ++a)
            for (int b = a + 1; b < f.first_patch + f.patch_count; ++b) {
                const Patch& pa = model.patches[size_t(a)];
                const Patch& pb = model.patches[size_t(b)];
                // Neighbours: centroids closer than 1.5 patch diameters.
                const double reach = 1.5 * std::sqrt(2.0 * std::max(pa.poly.area, pb.poly.area));
                if (length(pa.poly.centroid - pb.poly.centroid) > reach) continue;
                const Rgb ba = B[size_t(a)], bb = B[size_t(b)];
                const double step = max_component(vabs(ba - bb));
                const double level = std::max(max_component(ba), max_component(bb));
                if (level > 0.0 && step > threshold * level)
                    split[size_t(a)] = split[size_t(b)] = true;
            }
    return split;
}

/// What the solve hands the subdivision pass.
struct SolvedPatches {
    const radiosity::SolveResult& sol;
    const std::vector<Rgb>& feed;           ///< B' the indirect term gathers from
    const std::vector<Rgb>& indirect;       ///< R per patch (direct = gather)
    const std::vector<Rgb>& light_exitance; ///< E_l on light patches
    const FormFactorResult& ffr;            ///< sample points and hemicube inputs
};

/// One subdivided element's radiosity: it gathers from every solved patch,
/// B_e = E_e + rho sum_j F_ej B_j (direct = gather: only the indirect part R).
Rgb element_radiosity(const Model& model, const Element& el, const SolvedPatches& in,
                      const radiosity::Visibility& visible, const RadiositySettings& s,
                      int64_t& rays) {
    const size_t n = model.patches.size();
    const Patch& own = model.patches[size_t(el.patch)];
    const std::vector<int>& all_faces = in.ffr.all_faces;
    const std::vector<Vec3> pts = radiosity::sample_points(el.poly, s.nsamples);
    // gathered = sum_j F_ej feed_j (light patches have feed 0), lit = sum_l F_el E_l.
    Rgb gathered(0.0), lit(0.0);
    if (s.hemicube) {
        radiosity::Hemicube hc{int(s.hemicube_res)};
        std::vector<double> row(n, 0.0);
        for (const Vec3& x : pts)
            hc.accumulate(x, el.poly.normal, in.ffr.all_polys, in.ffr.all_ids,
                          all_faces[size_t(el.patch)], all_faces, 1.0 / double(pts.size()), row,
                          in.ffr.two_sided);
        for (size_t j = 0; j < n; ++j) {
            gathered += in.feed[j] * row[j];
            lit += in.light_exitance[j] * row[j];
        }
    } else {
        for (size_t j = 0; j < n; ++j) {
            if (all_faces[j] == all_faces[size_t(el.patch)]) continue; // coplanar
            const double f = radiosity::patch_form_factor(el.poly, pts, model.patches[j].poly,
                                                          in.ffr.points[j], s.kind, visible, rays);
            gathered += in.feed[j] * f;
            lit += in.light_exitance[j] * f;
        }
    }
    const Face& face = model.faces[size_t(own.face)];
    const Rgb R = face.rho * gathered + in.sol.ambient_display[size_t(el.patch)];
    return s.gather ? R : el.emission + face.rho * lit + R;
}

/// The "subdivision pass" (subdivide = on): patches at high radiosity gradients split into 4
/// elements, each gathering from every solved patch. Returns the number of split patches;
/// `ff_rays` and `elem_rays` count the rays cast.
int64_t subdivision_pass(Model& model, const Scene& scene, const EmbreeScene& rt,
                         const radiosity::Visibility& visible, const RadiositySettings& s,
                         const SolvedPatches& in, std::vector<int64_t>& elem_rays,
                         int64_t& ff_rays) {
    const std::vector<bool> split = patches_to_split(model, in.sol.B, s.threshold);
    int64_t split_count = 0;
    for (bool b : split)
        split_count += b ? 1 : 0;
    build_elements(model, split);
    elem_rays.assign(model.elements.size(), 0);
    first_gather(model, scene, rt, s.nsamples, elem_rays);
    std::vector<int64_t> sub_rays(model.elements.size(), 0);
    parallel_for(int64_t(model.elements.size()), 4, [&](int64_t b, int64_t e) {
        for (int64_t k = b; k < e; ++k) {
            Element& el = model.elements[size_t(k)];
            const size_t p = size_t(el.patch);
            if (model.patches[p].element_count == 1) {
                el.B = s.gather ? in.indirect[p] : in.sol.B[p] + in.sol.ambient_display[p];
                continue;
            }
            el.B = element_radiosity(model, el, in, visible, s, sub_rays[size_t(k)]);
        }
    });
    for (int64_t r : sub_rays)
        ff_rays += r;
    return split_count;
}

/// Mesh triangles are faces of their own, so two coplanar triangles of one quad (the Cornell
/// box's blocks and walls) would each average only their own elements at the shared edge and
/// show a seam along the diagonal: lattice vertices at the same position (to
/// vertex_merge_quantum) on coplanar triangles (same unit normal to normal_merge_quantum) of
/// the same object pool their sums. Creases (different normals) are kept apart.
void pool_coplanar_vertices(Model& model) {
    using Key = std::array<int64_t, 7>;
    std::map<Key, std::pair<Rgb, double>> pooled;
    std::vector<std::pair<size_t, Key>> members; // (face * 2^32 + vertex, key)
    for (size_t fi = 0; fi < model.faces.size(); ++fi) {
        const Face& f = model.faces[fi];
        if (!f.triangle || f.object < 0 || f.patch_count == 0) continue;
        const int ru = f.lattice_u(), rv = f.lattice_v();
        for (int j = 0; j <= rv; ++j)
            for (int i = 0; i + j <= ru; ++i) {
                const size_t v = size_t(f.vertex_index(i, j));
                if (!(f.vertex_area[v] > 0.0)) continue;
                const Vec3 p = f.o + f.a * (double(i) / ru) + f.b * (double(j) / rv);
                const Key key{f.object,
                              std::llround(p.x / vertex_merge_quantum),
                              std::llround(p.y / vertex_merge_quantum),
                              std::llround(p.z / vertex_merge_quantum),
                              std::llround(f.normal.x / normal_merge_quantum),
                              std::llround(f.normal.y / normal_merge_quantum),
                              std::llround(f.normal.z / normal_merge_quantum)};
                auto& [sum, area] = pooled[key];
                sum += f.vertex_sum[v];
                area += f.vertex_area[v];
                members.push_back({(fi << 32) | v, key});
            }
    }
    for (const auto& [id, key] : members) {
        Face& f = model.faces[id >> 32];
        const size_t v = id & 0xffffffffu;
        f.vertex_sum[v] = pooled[key].first;
        f.vertex_area[v] = pooled[key].second;
    }
}

/// The vertex radiosities of every face (the Gouraud display's input): the area-weighted
/// average of the elements around each lattice vertex.
void vertex_radiosities(Model& model) {
    for (const Element& el : model.elements) {
        Face& f = model.faces[size_t(model.patches[size_t(el.patch)].face)];
        for (int k = 0; k < el.corners; ++k) {
            f.vertex_sum[size_t(el.corner[size_t(k)])] += el.B * el.poly.area;
            f.vertex_area[size_t(el.corner[size_t(k)])] += el.poly.area;
        }
    }
    pool_coplanar_vertices(model);
    for (Face& f : model.faces)
        for (size_t v = 0; v < f.vertex_sum.size(); ++v)
            if (f.vertex_area[v] > 0.0) f.vertex_sum[v] = f.vertex_sum[v] / f.vertex_area[v];
}

/// The radiance a camera ray sees at a hit: the displayed radiosity / pi, plus with
/// direct = gather the emission and the direct term of every light.
struct DisplayShader {
    const Model& model;
    const Scene& scene;
    const EmbreeScene& rt;
    const RadiositySettings& s;
    StrataGrid area_grid;
    std::vector<const MaterialModel*> object_model;

    DisplayShader(const Model& m, const Scene& sc, const EmbreeScene& r,
                  const RadiositySettings& st)
        : model(m), scene(sc), rt(r), s(st), area_grid(strata_grid(int(st.light_samples))),
          object_model(sc.objects.size()) {
        for (size_t oi = 0; oi < scene.objects.size(); ++oi)
            object_model[oi] =
                &scene.materials[size_t(scene.material_index_of(scene.objects[oi]))].model;
    }

    Rgb operator()(const RtHit& h, const SurfaceHit& sh, const Vec3& d, Rng& rng,
                   int64_t& shadow) const {
        double bs = 0, bt = 0;
        const int best = hit_face(model, scene, h, sh.p, bs, bt);
        if (best < 0) return Rgb(0.0);
        const Face& front = model.faces[size_t(best)];
        if (front.patch_count == 0) return Rgb(0.0);
        // Two-sided surfaces (parameter block): a back hit shows the back side's patches (a and
        // b swapped, so are s and t), none when light never reaches that side directly, and
        // its direct term uses the normals turned toward the viewer, as raytrace does.
        const bool back = dot(d, front.normal) >= 0.0;
        SurfaceHit seen = sh;
        if (back) {
            std::swap(bs, bt);
            seen.ng = -sh.ng;
            seen.ns = -sh.ns;
        }
        const Face* f = !back             ? &front
                        : front.twin >= 0 ? &model.faces[size_t(front.twin)]
                                          : nullptr;
        Rgb B(0.0);
        if (f) {
            const std::optional<Rgb> b = displayed_radiosity(model, *f, bs, bt, s.gouraud);
            if (!b) return Rgb(0.0);
            B = *b;
        }
        Rgb L = B / std::numbers::pi;
        if (s.gather) { // E/pi + direct + R/pi (parameter block); emission is front-only
            if (!back) L += front.exitance / std::numbers::pi;
            L += direct_radiance(scene, rt, *object_model[size_t(h.object)], seen, -d, area_grid,
                                 rng, shadow);
        }
        return L;
    }
};

/// The display pass's counters.
struct DisplayCounts {
    int64_t nan_samples = 0, camera_rays = 0, shadow_rays = 0;
};

/// The "display" pass (and "direct light at display"): camera rays, each pixel the mean of its
/// stratified samples, never clamped.
DisplayCounts display(const Model& model, const Scene& scene, const EmbreeScene& rt,
                      const RadiositySettings& s, Image& image) {
    const rt::CameraSetup cam(scene);
    const int W = scene.image.width, H = scene.image.height, N = std::max(1, scene.image.samples);
    const StrataGrid pixel_grid = strata_grid(N);
    image = Image(W, H, 3);
    std::atomic<int64_t> nan_count{0}, camera_rays{0}, display_shadow_rays{0};
    const DisplayShader radiance_at(model, scene, rt, s);
    parallel_tiles(W, H, tile_size, [&](int x0, int y0, int x1, int y1) {
        int64_t nans = 0, rays = 0, shadow = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                Rgb sum(0.0);
                for (int k = 0; k < N; ++k) {
                    double sx = 0.5, sy = 0.5;
                    // The raytrace stream: pixel jitter first, then the area-light jitter.
                    Rng rng = Rng::for_sample(uint32_t(x), uint32_t(y), uint32_t(k));
                    if (N > 1) {
                        sx = ((k % pixel_grid.nx) + rng.next_double()) / pixel_grid.nx;
                        sy = ((k / pixel_grid.nx) + rng.next_double()) / pixel_grid.ny;
                    }
                    const rt::Ray ray = cam.ray(x + sx, y + sy);
                    ++rays;
                    const RtHit h = rt.intersect(ray.embree(), true);
                    Rgb L = scene.world.background;
                    if (h.object >= 0)
                        L = radiance_at(h, rt.surface(ray.o, ray.d, h), ray.d, rng, shadow);
                    if (!is_finite(L)) ++nans;
                    sum += L; // never clamped
                }
                image.set_rgb(x, y, Vec3f(sum / double(N)));
            }
        nan_count += nans;
        camera_rays += rays;
        display_shadow_rays += shadow;
    });
    return {nan_count.load(), camera_rays.load(), display_shadow_rays.load()};
}

/// Row sums and reciprocity of F (parameter block: counters).
struct MatrixChecks {
    double row_min = std::numeric_limits<double>::infinity(), row_max = 0.0, reciprocity = 0.0;
};

MatrixChecks matrix_checks(const radiosity::System& sys) {
    const size_t n = size_t(sys.n);
    MatrixChecks c;
    double max_area = 0.0;
    for (double a : sys.area)
        max_area = std::max(max_area, a);
    for (size_t i = 0; i < n; ++i) {
        double sum = 0.0;
        for (size_t j = 0; j < n; ++j) {
            sum += sys.F[i * n + j];
            if (j <= i) continue;
            const double tij = sys.area[i] * sys.F[i * n + j], tji = sys.area[j] * sys.F[j * n + i];
            const double big = std::max(tij, tji);
            if (big >= reciprocity_floor * max_area)
                c.reciprocity = std::max(c.reciprocity, std::abs(tij - tji) / big);
        }
        c.row_min = std::min(c.row_min, sum);
        c.row_max = std::max(c.row_max, sum);
    }
    return c;
}

/// What the stages measured, for the counters.
struct RenderTally {
    double ff_seconds = 0.0, solve_seconds = 0.0;
    int64_t ff_rays = 0, closure_rays = 0, shadow_rays = 0, split_count = 0, back_test_rays = 0;
    DisplayCounts display;
};

/// The counters of a render (parameter block) and the energy warning.
void write_counters(RenderResult& res, const Model& model, const radiosity::System& sys,
                    const radiosity::SolveResult& sol, const FormFactorResult& ffr,
                    const RenderTally& t, const RadiositySettings& s, const EmbreeScene& rt) {
    const size_t n = size_t(sys.n);
    const MatrixChecks m = matrix_checks(sys);
    const int64_t bounce_cap = s.bounce_cap;
    const double radius = radiosity::spectral_radius_power(sys, 30);
    const EnergyBalance balance = energy_balance(model, sys, ffr.closure, radius, bounce_cap);
    if (auto w = energy_warning(balance, s.form_factor, radius)) res.warnings.push_back(*w);
    res.counters["energy_deficit_mean"] = balance.mean;
    res.counters["energy_deficit_max"] = balance.max_abs;
    res.counters["energy_deficit_sigma"] = balance.sigma;
    res.counters["escaped_fraction"] = balance.escaped;
    res.counters["predicted_energy_error"] = balance.predicted;
    res.counters["rays_closure"] = double(t.closure_rays);
    res.counters["patches"] = double(n);
    res.counters["elements"] = double(model.elements.size());
    res.counters["elements_subdivided"] = double(t.split_count);
    res.counters["form_factor_seconds"] = t.ff_seconds;
    res.counters["solve_seconds"] = t.solve_seconds;
    res.counters["rays_form_factor"] = double(t.ff_rays);
    res.counters["rays_shadow"] = double(t.shadow_rays);
    res.counters["rays_camera"] = double(t.display.camera_rays);
    res.counters["rays_shadow_display"] = double(t.display.shadow_rays);
    res.counters["solver_iterations"] = double(sol.iterations);
    res.counters["final_residual"] = sol.residual;
    if (bounce_cap == all_bounces) { // k bounces: truncated on purpose, no solver bound
        res.counters["error_bound"] = sol.error_bound;      // solver.h: residual / (1 - q)
        res.counters["stop_contraction"] = sol.contraction; // q of that bound
    }
    res.counters["converged"] = bounce_cap == all_bounces ? 1.0 : 0.0; // k: truncated on purpose
    res.counters["bounces"] = double(bounce_cap);                      // -1: "all"
    res.counters["spectral_radius_bound"] = radiosity::spectral_radius_bound(sys);
    res.counters["spectral_radius_estimate"] = radius;
    res.counters["convergence_rate"] = sol.rate;
    res.counters["row_sum_min"] = n ? m.row_min : 0.0;
    res.counters["row_sum_max"] = m.row_max;
    res.counters["reciprocity_error"] = m.reciprocity;
    res.counters["matrix_bytes"] = double(n * n * sizeof(double));
    res.counters["nan_samples"] = double(t.display.nan_samples);
    res.counters["triangles"] = double(rt.triangle_count());
    int64_t back_patches = 0;
    for (const Face& f : model.faces)
        back_patches += f.back ? f.patch_count : 0;
    res.counters["back_patches"] = double(back_patches);
    res.counters["rays_back_side"] = double(t.back_test_rays);
}

/// Every knob as declared and given, then the values resolved by the stages.
void write_settings(RenderResult& res, const KnobValues& knob, const RadiositySettings& s) {
    echo_knobs(knob, res.settings);
    res.settings["patch_size"] = fmt::format("{}", s.patch_size);
    res.settings["hemicube_res"] =
        fmt::format("{}{}", s.hemicube_res, s.hemicube ? "" : " (unused)");
    res.settings["samples"] = fmt::format("{}", s.nsamples);
    res.settings["light_samples"] =
        fmt::format("{}{}", s.light_samples, s.gather ? "" : " (unused: direct = patches)");
    res.settings["threads"] = fmt::format("{}", thread_count());
}

} // namespace

std::string RadiosityMethod::description() const {
    return "radiosity: patches and elements, form factors by Lambert's contour formula or ray "
           "casting with Embree visibility, Jacobi / Gauss-Seidel / Southwell / direct (Eigen) "
           "solvers, Gouraud display by camera rays; direct = gather adds every light's direct "
           "term per pixel sample as raytrace does, the patches carrying only the indirect light";
}

std::vector<Knob> RadiosityMethod::knobs() const {
    // Ranges: a patch edge within the format's length limits; rays, samples and light samples
    // capped where one patch's work stays bounded; the hemicube face from 8 texels (coarser is
    // meaningless) to 8192 (a face's memory); a tolerance above 1e-15 (double's resolution
    // with a margin) and at most 0.5 (a looser one is no solution).
    return {
        Knob::real("patch_size", min_patch_size, max_patch_size, "scene",
                   "largest patch edge; scene: the scene's longest side / 8")
            .or_word("scene")
            .with_unit("m"),
        Knob::choice(
            "form_factor", {"hemisphere", "raycast", "analytic", "hemicube"}, "hemisphere",
            "hemisphere (default: rows sum to 1 in closed scenes), raycast, analytic, hemicube"),
        Knob::integer(
            "rays", 1, 1 << 16, fmt::format("{}", default_directions),
            "hemisphere: cosine-distributed rays per sample point (rounded up to g x g strata)")
            .costly(),
        Knob::integer("hemicube_res", 8, 8192, fmt::format("{}", default_hemicube_res),
                      "hemicube face resolution")
            .costly()
            .with_unit("texels per side"),
        Knob::integer("samples", 1, 1 << 12, fmt::format("{}", default_samples),
                      "points per patch for form factors and direct light (rounded up to m x m)")
            .costly(),
        Knob::choice("solver", {"jacobi", "gauss-seidel", "southwell", "direct"}, "gauss-seidel",
                     "the linear solver (solver.h)"),
        Knob::real("tolerance", 1e-15, 0.5, fmt::format("{}", default_tolerance),
                   "relative error bound (residual / (1 - q), solver.h) at which the iterative "
                   "solvers stop"),
        Knob::integer("max_iterations", 1, int64_t(1) << 40,
                      fmt::format("{}", default_max_iterations),
                      "updates / sweeps / shots before giving up"),
        Knob::choice("display", {"gouraud", "flat"}, "gouraud",
                     "gouraud (vertex radiosities interpolated) or flat"),
        Knob::choice("subdivide", {"off", "on"}, "off",
                     "on: split patches at high radiosity gradients into 4 elements"),
        Knob::real("subdivide_threshold", 0.0, 1e6, fmt::format("{}", default_subdivide_threshold),
                   "relative radiosity step between neighbours that splits"),
        Knob::choice(
            "direct", {"gather", "patches"}, "gather",
            "gather: direct light per displayed sample as raytrace, patches only the indirect; "
            "patches: all light from the interpolated patches"),
        Knob::integer("light_samples", 1, max_light_samples,
                      fmt::format("{}", default_light_samples),
                      "area-light points per displayed sample (direct = gather)")
            .costly(),
        Knob::integer(
            "bounces", 0, 1 << 20, "all",
            "all: the converged solution; k: direct + exactly k indirect bounces (0: direct only)")
            .or_word("all")
            .costly(),
        precision_knob("the solver: products with F, the updates of B, the direct LU"),
    };
}

std::vector<std::string> RadiosityMethod::unsupported(const Scene& scene) const {
    std::vector<std::string> why = rt::unsupported_common(
        scene, "radiosity", [](const Material& m, std::vector<std::string>& w) {
            if (!std::holds_alternative<Lambert>(m.model))
                w.push_back(fmt::format("material '{}' is not lambert: radiosity patches are "
                                        "Lambertian (no specular or view-dependent reflection)",
                                        m.name));
            else if (m.texture)
                w.push_back(fmt::format("material '{}' is textured ('{}'): a radiosity patch "
                                        "carries one albedo, texture lookup is not written",
                                        m.name, m.texture->file));
        });
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Shape& s = scene.objects[i].shape;
        if (std::holds_alternative<Sphere>(s))
            why.push_back(fmt::format("object {} is a sphere: radiosity meshes quads, boxes and "
                                      "meshes only (sphere display lookup not written yet)",
                                      i));
        if (std::holds_alternative<Csg>(s))
            why.push_back(fmt::format("object {} is CSG: radiosity cannot mesh CSG", i));
    }
    if (!(scene.world.background == Rgb(0.0)))
        why.push_back("world.background is not black: radiosity does not model environment "
                      "light (escaping energy is lost)");
    return why;
}

std::vector<Pass> RadiosityMethod::passes(const Scene& scene) const {
    std::vector<Pass> p;
    p.push_back({"meshing", true,
                 "faces into patches of patch_size; the back sides that light reaches directly "
                 "too (two-sided surfaces)"});
    p.push_back({"form factors", true,
                 "N x N matrix, visibility by Embree shadow rays (raycast, analytic) or by the "
                 "raster depth stage (hemicube)"});
    bool delta = false, area = false;
    for (const Light& l : scene.lights) {
        delta = delta || is_delta_light(l.shape);
        area = area || std::holds_alternative<AreaLight>(l.shape);
    }
    p.push_back({"first gather (delta lights)", delta,
                 delta ? "point/spot/directional lights: shadow rays from every element"
                       : "no point, spot or directional light"});
    p.push_back({"area lights as patches", area,
                 area ? "area lights become one-sided emitting patches" : "no area lights"});
    p.push_back({"solve", true, "the discrete system, solver knob"});
    p.push_back({"subdivision pass", false, "only with subdivide = on"});
    p.push_back({"display", true, "camera rays, vertex radiosities interpolated"});
    p.push_back({"direct light at display", !scene.lights.empty(),
                 scene.lights.empty() ? "no lights"
                                      : "direct = gather: every light per pixel sample with "
                                        "shadow rays, as raytrace (off with direct = patches)"});
    return p;
}

Expected<RenderResult> RadiosityMethod::render(const Scene& scene, const Options& options) const {
    const Stopwatch clock;
    if (Status ok = check_renderable(*this, scene, options); !ok) return ok.error();
    const Expected<KnobValues> knob = knob_values(*this, options);
    if (!knob) return knob.error();
    RadiositySettings s = read_settings(*knob);
    if (scene.image.width < 1 || scene.image.height < 1)
        return make_error(scene.camera.loc, "image size must be at least 1 x 1");
    RenderTally tally;

    // The stages are those of passes(), in its order.
    double planned = 0.0;
    Expected<Model> meshed = mesh_front_faces(scene, options, s, planned);
    if (!meshed) return meshed.error();
    Model& model = *meshed;
    auto rt_scene = EmbreeScene::build(scene);
    if (!rt_scene) return rt_scene.error();
    const EmbreeScene& rt = **rt_scene;
    const Visibility vis_fn{rt};
    const radiosity::Visibility visible = [&vis_fn](const Vec3& x, const Vec3& nx, const Vec3& y,
                                                    const Vec3& ny) {
        return vis_fn(x, nx, y, ny);
    };
    if (Status ok =
            mesh_back_sides(model, scene, options, rt, visible, s, planned, tally.back_test_rays);
        !ok)
        return ok.error();

    const Stopwatch ff_clock;
    FormFactorResult ffr = form_factors(model, scene, rt, visible, form_factor_setup(s));
    radiosity::System sys;
    sys.n = int(model.patches.size());
    sys.precision = s.precision;
    sys.F = std::move(ffr.F);
    tally.ff_seconds = ff_clock.wall_seconds();
    for (int64_t r : ffr.row_rays)
        tally.ff_rays += r;
    if (!s.hemisphere)
        for (const HemisphereCount& c : ffr.closure)
            tally.closure_rays += c.rays;

    std::vector<int64_t> elem_rays;
    first_gather(model, scene, rt, s.nsamples, elem_rays);
    const std::vector<Rgb> light_exitance = set_up_system(model, sys);

    const Stopwatch solve_clock;
    radiosity::SolveOptions so;
    so.kind = s.solver;
    so.tolerance = s.tolerance;
    so.max_iterations = s.max_iterations;
    std::vector<Rgb> feed;
    radiosity::SolveResult sol = solve_pass(sys, so, s.bounce_cap, feed);
    if (sol.status != radiosity::SolveStatus::converged)
        return make_error(knob_loc(options, "solver", scene),
                          fmt::format("radiosity solver {} did not converge ({}): {}",
                                      radiosity::solver_name(s.solver),
                                      radiosity::status_name(sol.status), sol.message));
    tally.solve_seconds = solve_clock.wall_seconds();
    const std::vector<Rgb> indirect = patch_display(model, sys, sol, feed, s.gather);

    if (s.subdivide)
        tally.split_count = subdivision_pass(
            model, scene, rt, visible, s, SolvedPatches{sol, feed, indirect, light_exitance, ffr},
            elem_rays, tally.ff_rays);

    vertex_radiosities(model);
    RenderResult res;
    tally.display = display(model, scene, rt, s, res.image);
    if (auto e = rt.check_errors(); !e) return e.error();

    for (int64_t r : elem_rays)
        tally.shadow_rays += r;
    write_counters(res, model, sys, sol, ffr, tally, s, rt);
    write_settings(res, *knob, s);
    res.wall_seconds = clock.wall_seconds();
    res.cpu_seconds = clock.cpu_seconds();
    return res;
}

std::unique_ptr<Method> make_radiosity_method() {
    return std::make_unique<RadiosityMethod>();
}

} // namespace cl
