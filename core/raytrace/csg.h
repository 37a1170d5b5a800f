#pragma once
/// Constructive solid geometry by interval classification along the ray (Roth, "Ray casting
/// for modeling solids", CGIP 18(2), 1982): every leaf (sphere, box) gives the parameter
/// intervals where the line o + t d is inside it; an operator combines its operands' sorted
/// interval lists by a sweep over their boundaries; the hit is the first boundary of the
/// root's list inside (t_min, t_max).
///
/// Degenerate and coincident boundaries (scenes/stress/STIFF-CASES.md RT-13) are handled by sweeping all
/// boundaries with the SAME t as one event: the inside/outside state is evaluated only after
/// the whole group, so A - A, A u A, touching boxes under union and tangent spheres under
/// intersection create no zero-length interval, no internal face and no reversed normal.
/// Normals are outward normals of the resulting solid: the subtrahend's are flipped.
///
/// Transforms: each node (and the object) may carry scene-format's transform; the ray is
/// taken into the node's space as o' = M^-1 o, d' = M^-1 d WITHOUT renormalising d', so the
/// parameter t is the same in every space and intervals of different nodes compare directly.
/// Normals come back through the inverse transpose.

#include "core/base/diagnostics.h"
#include "core/math/mat.h"
#include "core/scene/scene.h"

#include <vector>

namespace cl {

struct CsgCrossing {
    double t = 0;
    Vec3 n; ///< unit outward normal of the solid at the crossing, in the caller's space
};
struct CsgSpan {
    CsgCrossing in, out; ///< in.t < out.t
};
using CsgSpans = std::vector<CsgSpan>;

/// Boolean combination of two sorted, disjoint span lists (exposed for tests).
CsgSpans csg_combine(const CsgSpans& a, const CsgSpans& b, CsgOp op);

class CsgTree {
  public:
    /// Flattens a scene CSG with the object's transform on top. bad_input for a singular
    /// transform (a zero scale) anywhere in the tree.
    static Expected<CsgTree> build(const Csg& csg, const Transform& object_transform);

    /// Every span of the solid along the whole line o + t d (world space).
    CsgSpans spans(const Vec3& o, const Vec3& d) const;
    /// The first boundary with t_min < t < t_max.
    bool first_hit(const Vec3& o, const Vec3& d, double t_min, double t_max, double& t,
                   Vec3& n) const;
    /// A world-space box containing the solid (conservative: union of operands for union,
    /// their overlap for intersection, the minuend for difference).
    void bounds(Vec3& lo, Vec3& hi) const;

  private:
    enum class Kind { sphere, box, op };
    struct Node {
        Kind kind = Kind::sphere;
        CsgOp op = CsgOp::union_;
        int a = -1, b = -1;
        Vec3 centre, bmin, bmax; ///< sphere centre / box corners, node space
        double radius = 0;
        bool identity = true;
        Mat4 m, minv, nmat; ///< node -> parent, parent -> node, normals node -> parent
    };
    Expected<int> add(const std::variant<Sphere, Box, Csg>& shape, const Transform& transform);
    CsgSpans node_spans(int i, const Vec3& o, const Vec3& d) const;
    void node_bounds(int i, Vec3& lo, Vec3& hi) const;

    std::vector<Node> m_nodes;
    int m_root = -1;
};

} // namespace cl
