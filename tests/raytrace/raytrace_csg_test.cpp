// CSG by interval classification (core/raytrace/csg.h) on the coincident and thin-shell
// cases of scenes/stress/STIFF-CASES.md RT-13.

#include "core/raytrace/csg.h"
#include "core/raytrace/whitted.h"
#include "tests/analytic/calibration_scenes.h"

#include <gtest/gtest.h>

#include <cmath>

namespace cl {
namespace {

using namespace cl::testing;

std::shared_ptr<const CsgNode> leaf(std::variant<Sphere, Box, Csg> shape, Transform t = {}) {
    auto n = std::make_shared<CsgNode>();
    n->shape = std::move(shape);
    n->transform = t;
    return n;
}

CsgTree tree(CsgOp op, std::shared_ptr<const CsgNode> a, std::shared_ptr<const CsgNode> b) {
    auto t = CsgTree::build(Csg{op, std::move(a), std::move(b)}, Transform{});
    EXPECT_TRUE(t.has_value());
    return std::move(*t);
}

const Vec3 o_axis{0, 0, -5}, d_axis{0, 0, 1};

TEST(CsgRT13, ThinShellKeepsBothWalls) {
    // R = 1 minus r = 1 - 1e-6, ray from (0, 0, -D): exact walls at D-1, D-1+1e-6, D+1-1e-6, D+1.
    for (double D : {5.0, 100.0, 1000.0}) {
        const CsgTree t = tree(CsgOp::difference, leaf(Sphere{{0, 0, 0}, 1.0, 64}),
                               leaf(Sphere{{0, 0, 0}, 1.0 - 1e-6, 64}));
        const CsgSpans s = t.spans({0, 0, -D}, d_axis);
        ASSERT_EQ(s.size(), 2u) << D;
        // Double: the walls carry ulp(D) ~ 1.1e-13 at D = 1000 (float32 merges them there).
        const double tol = 4 * D * 2.2e-16;
        EXPECT_NEAR(s[0].in.t, D - 1, tol);
        EXPECT_NEAR(s[0].out.t, D - 1 + 1e-6, tol + 1e-6 * 1e-6);
        EXPECT_NEAR(s[1].in.t, D + 1 - 1e-6, tol + 1e-6 * 1e-6);
        EXPECT_NEAR(s[1].out.t, D + 1, tol);
        for (const auto& sp : s) {
            EXPECT_LT(sp.in.t, sp.out.t);
            EXPECT_LT(dot(sp.in.n, d_axis), 0.0) << "entry normal faces the ray";
            EXPECT_GT(dot(sp.out.n, d_axis), 0.0) << "exit normal faces away";
        }
    }
}

TEST(CsgRT13, SelfDifferenceIsEmptyAndSelfUnionIsItself) {
    auto a = leaf(Sphere{{0, 0, 0}, 1.0, 64});
    EXPECT_TRUE(tree(CsgOp::difference, a, a).spans(o_axis, d_axis).empty());
    const CsgSpans u = tree(CsgOp::union_, a, a).spans(o_axis, d_axis);
    ASSERT_EQ(u.size(), 1u);
    EXPECT_DOUBLE_EQ(u[0].in.t, 4.0);
    EXPECT_DOUBLE_EQ(u[0].out.t, 6.0);
    const CsgSpans i = tree(CsgOp::intersection, a, a).spans(o_axis, d_axis);
    ASSERT_EQ(i.size(), 1u);
}

TEST(CsgRT13, BoxesSharingAFaceHaveNoInternalFace) {
    const CsgSpans s =
        tree(CsgOp::union_, leaf(Box{{-1, -1, -1}, {1, 1, 0}}), leaf(Box{{-1, -1, 0}, {1, 1, 1}}))
            .spans(o_axis, d_axis);
    ASSERT_EQ(s.size(), 1u);
    EXPECT_DOUBLE_EQ(s[0].in.t, 4.0);
    EXPECT_DOUBLE_EQ(s[0].out.t, 6.0);
}

TEST(CsgRT13, TangentSpheresIntersectInNothing) {
    const CsgSpans s = tree(CsgOp::intersection, leaf(Sphere{{0, 0, -1}, 1.0, 64}),
                            leaf(Sphere{{0, 0, 1}, 1.0, 64}))
                           .spans(o_axis, d_axis);
    EXPECT_TRUE(s.empty());
    for (const auto& sp : s)
        EXPECT_FALSE(std::isnan(sp.in.t));
}

TEST(Csg, DifferenceFlipsTheSubtrahendsNormals) {
    // Box minus a sphere poking out of its +z side: the ray along +z leaves through the
    // sphere's surface, whose normal in the result must point along +z (outward of A - B).
    const CsgSpans s = tree(CsgOp::difference, leaf(Box{{-1, -1, -1}, {1, 1, 1}}),
                            leaf(Sphere{{0, 0, 1}, 0.5, 64}))
                           .spans(o_axis, d_axis);
    ASSERT_EQ(s.size(), 1u);
    EXPECT_DOUBLE_EQ(s[0].in.t, 4.0);
    EXPECT_DOUBLE_EQ(s[0].out.t, 5.5);
    EXPECT_GT(s[0].out.n.z, 0.99);
}

TEST(Csg, NodeTransformsKeepTheRayParameter) {
    Transform scale2;
    scale2.scale = {2, 2, 2};
    const CsgSpans s = tree(CsgOp::union_, leaf(Sphere{{0, 0, 0}, 1.0, 64}, scale2),
                            leaf(Box{{5, 5, 5}, {6, 6, 6}}))
                           .spans({0, 0, -5}, {0, 0, 1});
    ASSERT_EQ(s.size(), 1u);
    EXPECT_NEAR(s[0].in.t, 3.0, 1e-15); // radius 2 after scaling
    EXPECT_NEAR(s[0].out.t, 7.0, 1e-15);
    EXPECT_NEAR(s[0].in.n.z, -1.0, 1e-15);
}

TEST(Csg, NestedAndFirstHit) {
    auto lens = std::make_shared<CsgNode>();
    lens->shape = Csg{CsgOp::intersection, leaf(Sphere{{0, 0, 0.5}, 1.0, 64}),
                      leaf(Sphere{{0, 0, -0.5}, 1.0, 64})};
    const CsgTree t = tree(CsgOp::difference, lens, leaf(Box{{-0.05, -0.05, -2}, {0.05, 0.05, 2}}));
    double th = 0;
    Vec3 n;
    // Through the hole: nothing. Beside it: the lens surface at z = -0.5 + ... .
    EXPECT_FALSE(t.first_hit(o_axis, d_axis, 0.0, 100.0, th, n));
    ASSERT_TRUE(t.first_hit({0.2, 0, -5}, d_axis, 0.0, 100.0, th, n));
    EXPECT_NEAR(th, 5 + 0.5 - std::sqrt(1 - 0.04), 1e-12);
    Vec3 lo, hi;
    t.bounds(lo, hi);
    EXPECT_LE(hi.z, 0.5 + 1e-12); // the overlap of the two spheres' boxes
}

TEST(Csg, RendersThroughTheMethodWithoutNaN) {
    Scene s = lambert_point();
    s.image = {32, 32, 1};
    auto a = leaf(Sphere{{0, 0.5, 0}, 0.5, 64});
    auto b = leaf(Box{{-0.2, 0.3, -1}, {0.2, 1.5, 1}});
    s.objects.push_back(make_object(Csg{CsgOp::difference, a, b}, "floor", 0));
    RaytraceMethod m;
    auto r = m.render(s, {});
    ASSERT_TRUE(r.has_value()) << r.error().format();
    EXPECT_EQ(r->counters.at("nan_samples"), 0.0);
    EXPECT_EQ(r->image.nan_count(), 0);
}

} // namespace
} // namespace cl
