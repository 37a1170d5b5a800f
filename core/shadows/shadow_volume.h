#pragma once
/// Stencil shadow volumes (Crow 1977; Everitt & Kilgard, "Practical and Robust Stenciled Shadow
/// Volumes for Hardware-Accelerated Rendering", 2002): edge adjacency of a closed occluder,
/// silhouette edges for a point or directional light, extrusion to infinity with homogeneous
/// w = 0 vertices, light and dark caps for z-fail, the infinite-far-plane projection, 8-bit
/// stencil arithmetic, and a ray-cast reference of the stencil count a rasterizer must produce
/// at a pixel (used by the tests, and by the raster method's tests as the expected value).
///
/// Facing rule (SV-6), one predicate for every face: with s = n . (L - p0) for a point light at
/// L (n . (-d) for a directional light travelling along d), n = (p1 - p0) x (p2 - p0) in double
/// (s = 0 exactly when L is a corner of the face), a face is lit iff s >= 0 (FacingRule::
/// inclusive, the default) or s > 0 (strict). Each face is classified once and an edge is a
/// silhouette iff its two faces differ, so both faces of an edge always agree. Why inclusive:
/// with the light ON the surface (SV-7) the faces through it are edge-on; strict makes every
/// face unlit and the volume loses its near side (not closed: counts leak), inclusive keeps
/// them as a zero-solid-angle light cap and the volume closed (tests show both).

#include "core/base/diagnostics.h"
#include "core/math/mat.h"
#include "core/math/vec.h"
#include "core/scene/scene.h"

#include <array>
#include <cstdint>
#include <vector>

namespace cl::shadows {

/// A closed, consistently oriented 2-manifold: every directed edge a->b of a triangle has
/// exactly one triangle with b->a. Vertices welded by bit-identical position (the tessellator
/// repeats seam and pole vertices with other uvs; those become one vertex here).
struct AdjacencyMesh {
    struct Edge {
        uint32_t a = 0, b = 0;        ///< as it runs in triangle `left`
        uint32_t left = 0, right = 0; ///< triangles with a->b and b->a
    };
    std::vector<Vec3> positions;
    std::vector<std::array<uint32_t, 3>> triangles;
    std::vector<Edge> edges;
    size_t dropped_degenerate = 0; ///< triangles with two equal corners after welding
};

/// Builds the adjacency, or a bad_input Diagnostic at `loc` when the mesh is not a closed
/// 2-manifold (boundary edges, edges with more than two triangles, or inconsistent winding):
/// stencil volumes of such a mesh leak (SV-5). Documented fallback: the raster method renders
/// that light with a shadow map instead and reports why.
Expected<AdjacencyMesh> build_adjacency(const TriangleMesh& mesh, const SourceLoc& loc);

/// A light in homogeneous form: (L, 1) for a point light, (-d, 0) for a directional light
/// travelling along d (the point at infinity it comes from).
Vec4 point_light_h(const Vec3& position);
Vec4 directional_light_h(const Vec3& direction);

enum class FacingRule { inclusive, strict };

/// The facing predicate above, for every triangle.
std::vector<uint8_t> lit_faces(const AdjacencyMesh& mesh, const Vec4& light,
                               FacingRule rule = FacingRule::inclusive);
/// Silhouette edges: indices into mesh.edges.
std::vector<uint32_t> silhouette_edges(const AdjacencyMesh& mesh, const std::vector<uint8_t>& lit);

/// A triangle with homogeneous world-space vertices (w = 1 finite, w = 0 at infinity).
struct HTriangle {
    std::array<Vec4, 3> v;
};

struct ShadowVolume {
    std::vector<HTriangle> sides;     ///< extruded silhouette quads (2 triangles; 1 if directional)
    std::vector<HTriangle> light_cap; ///< the lit faces themselves
    std::vector<HTriangle> dark_cap;  ///< the unlit faces projected to infinity (point lights)
    size_t dropped_extrusions = 0;    ///< vertices exactly at the light (SV-7): no direction
    /// Every triangle of the closed volume, for drawing: sides, light cap, dark cap.
    std::vector<HTriangle> all() const;
};

/// Extrudes the silhouette to infinity: an edge a->b of a lit triangle gives the quad
/// (b, a, a_inf, b_inf) with x_inf = (x - L, 0) (point) or (d, 0) (directional, where the quad
/// is one triangle). Every triangle is wound so that it is front-facing (counter-clockwise)
/// seen from outside the volume. A vertex exactly at a point light has no extrusion direction:
/// its quad keeps the one triangle without it and dark-cap triangles touching it are dropped
/// (they are edge-on: zero-area cones), so no NaN is ever produced (SV-7).
ShadowVolume build_shadow_volume(const AdjacencyMesh& mesh, const Vec4& light,
                                 FacingRule rule = FacingRule::inclusive);

/// The fallback for meshes that are not closed (SV-5: a missing face, an open quad floor,
/// non-manifold edges): one closed volume per triangle, the triangle turned toward the light
/// as its light cap, its three edges extruded, its reversed copy at infinity as the dark cap
/// (point lights). Each volume counts +1 inside, so a point in the shadow of k triangles has
/// count k > 0: never a cancellation, only more fill than the silhouette method (3 quads per
/// triangle) and the 8-bit limit at 256 overlapping triangles (SV-4). Edge-on triangles
/// (n . l = 0) enclose nothing and are skipped. In the spirit of the multiplicity counting of
/// Kim, Kim, Turk (JGT 2008), without its silhouette optimisation.
ShadowVolume build_triangle_volumes(const TriangleMesh& mesh, const Vec4& light);

/// GL perspective projection with the far plane at infinity (Everitt & Kilgard 2002):
/// z row [0, 0, -1, -2n], w row [0, 0, -1, 0]. A w = 0 vertex gets z_clip == w_clip exactly,
/// so the clip test must be inclusive (z <= w) and the depth test LEQUAL against a 1.0 clear.
Mat4 infinite_perspective(double fov_y_degrees, double aspect, double near);

// ---- stencil arithmetic -------------------------------------------------------------------

enum class StencilOps { wrap, saturate }; ///< GL INCR_WRAP/DECR_WRAP or INCR/DECR, 8 bits

/// One stencil update by +1 or -1.
uint8_t stencil_step(uint8_t value, int delta, StencilOps ops);
/// An 8-bit stencil after `increments` then `decrements` (two-pass order: front faces, then
/// back faces, starting from 0). Exact whenever the true count mod 256 != 0 with wrap ops;
/// 256 overlapping volumes alias to 0 (the documented limit, SV-4).
uint8_t stencil_after(int increments, int decrements, StencilOps ops);

// ---- ray-cast reference of the stencil count ----------------------------------------------

enum class StencilMode { zpass, zfail };

/// One crossing of a camera ray with a volume face: t along the unit ray (+inf for the dark
/// cap at infinity) and +1 when the ray enters the volume (a front face for the camera).
struct Crossing {
    double t = 0;
    int enter = 0; ///< +1 enters (front-facing), -1 leaves (back-facing)
};

/// Every crossing of the ray origin + t dir (t > 0) with the volume, sorted by t.
std::vector<Crossing> volume_crossings(const ShadowVolume& volume, const Vec3& origin,
                                       const Vec3& dir);

/// The camera of a stencil pass: where the near plane is.
struct StencilCamera {
    Vec3 forward{0, 0, -1}; ///< unit viewing axis
    double near = 0.01;
    bool infinite_far = true; ///< far plane at infinity: the dark cap survives clipping (SV-3)
};

/// What the stencil holds at a pixel whose ray (from the eye, unit dir) sees a surface at
/// t_visible, as GL would compute it (true integer count, before 8-bit storage):
///   z-pass: + front faces, - back faces that PASS the depth test (t < t_visible) and survive
///           near clipping (view depth >= near);
///   z-fail: + back faces, - front faces that FAIL it (t > t_visible), the dark cap included
///           when it is in front of the eye and the far plane is at infinity.
/// Shadowed iff the count != 0.
struct StencilCount {
    int increments = 0, decrements = 0;
    int count() const { return increments - decrements; }
};
StencilCount stencil_count(const std::vector<Crossing>& crossings, const Vec3& dir,
                           double t_visible, StencilMode mode, const StencilCamera& camera);

} // namespace cl::shadows
