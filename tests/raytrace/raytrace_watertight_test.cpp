// scenes/stress/STIFF-CASES.md RT-6 (rays aimed exactly at shared edges and vertices of Embree triangles)
// and RT-7 (sliver triangle barycentrics), on EmbreeScene as the renderers use it: robust
// traversal, float rays, the hit re-solved in double.

#include "core/base/rng.h"
#include "core/math/robust.h"
#include "core/raytrace/embree_scene.h"
#include "core/scene/tessellate.h"
#include "tests/analytic/calibration_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace cl {
namespace {

using namespace cl::testing;

Scene mesh_scene(std::shared_ptr<TriangleMesh> mesh) {
    Scene s;
    s.materials.push_back(make_material("m", Lambert{}));
    s.objects.push_back(make_object(Mesh{"m.obj", "m.obj", false, std::move(mesh)}, "m", 0));
    return s;
}

/// A float ray from `from` aimed at `target`: the origin is rounded to float FIRST and the
/// direction taken from the rounded origin, so the float ray passes within direction rounding
/// (2^-24 relative, times the distance 3: ~2e-7) of the exact target.
RtRay aimed(const Vec3& from, const Vec3& target) {
    const Vec3f of(from);
    return {of, Vec3f(normalize(target - Vec3(of))), 0.0f, 10.0f};
}

/// Points on the unit shell's front hemisphere (about `front`), deterministic.
Vec3 shell_point(Rng& rng, const Vec3& front) {
    for (;;) {
        const Vec3 v(2 * rng.next_double() - 1, 2 * rng.next_double() - 1,
                     2 * rng.next_double() - 1);
        const double l = length(v);
        if (l > 1e-3 && l <= 1 && dot(v, front) > 0.2 * l) return v / l;
    }
}

TEST(WatertightRT6, RaysAtTheSharedDiagonalNeverLeak) {
    // Planar quad A(0,0,0) B(1,0,0.3) C(1,1,0.7) D(0,1,0.4) (A + C = B + D: planar) split along
    // AC into (A, B, C) and (A, C, D), both with the same float vertices. Rays from a shell of
    // radius 3 on the front side aimed at A + s (C - A), s in [0.01, 0.99]: Embree's robust
    // (watertight, Woop et al. 2013) test must report a hit for every one, since the edge is
    // shared bit for bit. Float Moller-Trumbore leaks 8% here (RT-6 table). Expected leaks: 0.
    const Vec3 A(0, 0, 0), B(1, 0, 0.3), C(1, 1, 0.7), D(0, 1, 0.4);
    const Vec3 front = normalize(cross(B - A, C - A));
    struct Case {
        double offset, scale;
    };
    for (const Case cs : {Case{0, 1}, Case{1e3, 1}, Case{1e5, 1}, Case{0, 1e-3}}) {
        SCOPED_TRACE(::testing::Message() << "offset " << cs.offset << " scale " << cs.scale);
        auto mesh = std::make_shared<TriangleMesh>();
        for (const Vec3& p : {A, B, C, D})
            mesh->positions.push_back(Vec3f(p * cs.scale + Vec3(cs.offset)));
        mesh->indices = {0, 1, 2, 0, 2, 3};
        auto rt = EmbreeScene::build(mesh_scene(mesh));
        ASSERT_TRUE(rt.has_value());
        // The edge as Embree holds it: the float vertices, in double.
        const Vec3 a(mesh->positions[0]), c(mesh->positions[2]);
        Rng rng(1234, 1);
        int leaks = 0, n = 0;
        for (int k = 0; k < 5000; ++k) {
            const double s = 0.01 + 0.98 * rng.next_double();
            const Vec3 target = a + (c - a) * s;
            const Vec3 from = target + shell_point(rng, front) * (3 * cs.scale);
            const RtRay r = aimed(from, target);
            ++n;
            leaks += (*rt)->intersect(r, false).object < 0 ? 1 : 0;
            leaks += (*rt)->occluded(r, false) ? 0 : 1;
        }
        EXPECT_EQ(leaks, 0) << "of " << n << " rays";
        // The count can fail: rays aimed just outside the quad (past C) are counted as misses.
        int outside = 0;
        for (int k = 0; k < 100; ++k) {
            const Vec3 target = a + (c - a) * 1.05;
            outside +=
                (*rt)->intersect(aimed(target + front * (3 * cs.scale), target), false).object < 0
                    ? 1
                    : 0;
        }
        EXPECT_EQ(outside, 100);
    }
}

TEST(WatertightRT6, RaysAtASharedFanVertexNeverLeak) {
    // Six triangles around V = (0.2, 0.1, 0) in the plane z = 0 (a hexagon of radius 1 at
    // angles k 60 deg, shifted so no coordinate is a round number): rays aimed exactly at V
    // from the front shell must hit one of them. Float MT leaks 3.8% (RT-6). Expected: 0.
    for (double offset : {0.0, 1e3, 1e5}) {
        SCOPED_TRACE(offset);
        auto mesh = std::make_shared<TriangleMesh>();
        const Vec3 v(0.2 + offset, 0.1 + offset, offset);
        mesh->positions.push_back(Vec3f(v));
        for (int k = 0; k < 6; ++k) {
            const double a = k * std::numbers::pi / 3 + 0.1;
            mesh->positions.push_back(Vec3f(v + Vec3(std::cos(a), std::sin(a), 0)));
        }
        for (uint32_t k = 0; k < 6; ++k)
            mesh->indices.insert(mesh->indices.end(), {0, 1 + k, 1 + (k + 1) % 6});
        auto rt = EmbreeScene::build(mesh_scene(mesh));
        ASSERT_TRUE(rt.has_value());
        const Vec3 vf(mesh->positions[0]);
        Rng rng(99, 3);
        int leaks = 0;
        for (int k = 0; k < 3000; ++k) {
            const RtRay r = aimed(vf + shell_point(rng, Vec3(0, 0, 1)) * 3.0, vf);
            leaks += (*rt)->intersect(r, false).object < 0 ? 1 : 0;
        }
        EXPECT_EQ(leaks, 0);
    }
}

TEST(SliverRT7, InteriorPointsHitAndDoubleBarycentricsAreExact) {
    // v0 = (o, o, o), v1 = v0 + (1, 0, 0), v2 = v0 + (0.5, h, 0), rays to random interior
    // points from the direction offset (0.3, 0.2, 5). Truth: the float vertices in double, the
    // target's barycentrics (b1, b2) drawn first.
    // Hit guarantee (derived): the float ray misses its target by at most
    //   origin rounding 0.5 ulp(|o_max|) sqrt(3) (ulp at the origin's magnitude, float)
    //   + direction rounding 2^-24 sqrt(3) |from - target| (~2.9e-7 * 5.4)
    //   + Embree's watertight test on vertices translated to the ray origin: 4 gamma7 times
    //     the translated coordinates (|v - o| <= 6).
    // A target farther than that margin from all three edges must be hit.
    // Barycentrics: mesh uvs (0,0), (1,0), (0,1) make surface_uv's uv = (b1, b2), computed in
    // double from the re-solved double hit: error ~ 2^-53 (|p| + 1) / h, far below the float
    // MT error of RT-7 (1.5e-4 at h = 1e-4, o = 0). Bound used: 64 * 2^-53 (|p| + 1) / h.
    struct Case {
        double h, o;
    };
    for (const Case cs : {Case{1e-4, 0}, Case{1e-4, 100}, Case{1e-2, 1e4}}) {
        SCOPED_TRACE(::testing::Message() << "h " << cs.h << " o " << cs.o);
        auto mesh = std::make_shared<TriangleMesh>();
        const Vec3 v0(cs.o);
        mesh->positions = {Vec3f(v0), Vec3f(v0 + Vec3(1, 0, 0)), Vec3f(v0 + Vec3(0.5, cs.h, 0))};
        mesh->uvs = {{0, 0}, {1, 0}, {0, 1}};
        mesh->indices = {0, 1, 2};
        auto rt = EmbreeScene::build(mesh_scene(mesh));
        ASSERT_TRUE(rt.has_value());
        const Vec3 p0(mesh->positions[0]), p1(mesh->positions[1]), p2(mesh->positions[2]);
        const Vec3 e1 = p1 - p0, e2 = p2 - p0;
        const double area2 = length(cross(e1, e2)); // twice the area
        const Vec3 offset_dir(0.3, 0.2, 5);
        const double dist = length(offset_dir);
        const float big = float(std::abs(cs.o) + 1.0);
        const double ulp_o = double(next_float_up(big) - big);
        const double margin = 0.5 * ulp_o * std::sqrt(3.0) +
                              std::ldexp(1.0, -24) * std::sqrt(3.0) * dist +
                              4 * gamma<float>(7) * (dist + 1.0);
        const double bary_tol = 64 * std::ldexp(1.0, -53) * (length(p0) + 1) / cs.h;
        Rng rng(7, 11);
        int must_hit = 0, missed = 0, hits = 0;
        double worst_bary = 0;
        for (int k = 0; k < 4000; ++k) {
            double b1 = rng.next_double(), b2 = rng.next_double();
            if (b1 + b2 > 1) {
                b1 = 1 - b1;
                b2 = 1 - b2;
            }
            const Vec3 target = p0 + e1 * b1 + e2 * b2;
            // Distance to each edge: 2 area * b_i / |opposite edge|.
            const double b0 = 1 - b1 - b2;
            const double d_edge = std::min(
                {area2 * b0 / length(p2 - p1), area2 * b1 / length(e2), area2 * b2 / length(e1)});
            const Vec3 from = target + offset_dir;
            const RtRay r = aimed(from, target);
            const RtHit h = (*rt)->intersect(r, false);
            const bool inside_margin = d_edge > margin;
            must_hit += inside_margin ? 1 : 0;
            if (h.object < 0) {
                missed += inside_margin ? 1 : 0;
                continue;
            }
            ++hits;
            const Vec3 d = normalize(target - from);
            const SurfaceHit s = (*rt)->surface(from, d, h);
            SurfaceUv su;
            ASSERT_TRUE((*rt)->surface_uv(h, s, su));
            worst_bary = std::max({worst_bary, std::abs(su.uv.x - b1), std::abs(su.uv.y - b2)});
        }
        EXPECT_EQ(missed, 0) << "of " << must_hit << " targets beyond the margin " << margin;
        EXPECT_GT(must_hit, 1000); // the guarantee covers most of the sliver
        EXPECT_LE(worst_bary, bary_tol) << hits << " hits";
        // Float MT's barycentric error at h = 1e-4 (1.5e-4, RT-7) is far outside bary_tol.
        EXPECT_LT(bary_tol, 1.5e-4 / 100);
    }
}

TEST(Packets, Intersect16AndOccluded16MatchSingleRaysBitForBit) {
    // The renderer traces camera and delta-light shadow rays as 16-wide packets and promises
    // the same image as ray by ray: every lane's hit (object, t, u, v, primitive, Ng) must be
    // the single-ray hit exactly, on triangles (a smooth tessellated sphere), analytic
    // spheres, quads, boxes and CSG, with partial packets (count < 16) and misses.
    Scene s;
    s.materials.push_back(make_material("m", Lambert{}));
    auto tm = std::make_shared<TriangleMesh>(tessellate_sphere(Sphere{{-0.6, 0, 0}, 0.5, 48}));
    s.objects.push_back(make_object(Mesh{"s.obj", "s.obj", true, tm}, "m", 0));
    s.objects.push_back(make_object(Sphere{{0.6, 0, 0}, 0.45, 64}, "m", 0));
    s.objects.push_back(make_object(Quad{{0, -0.6, 0}, {3, 0, 0}, {0, 0, -3}}, "m", 0));
    Object box = make_object(Box{{-0.2, -0.2, -0.2}, {0.2, 0.2, 0.2}}, "m", 0);
    box.transform.rotate = {10, 30, 0};
    box.transform.translate = {0, 0.5, -0.5};
    s.objects.push_back(box);
    auto a = std::make_shared<CsgNode>();
    a->shape = Sphere{{0, 0, 0}, 0.3, 16};
    auto b = std::make_shared<CsgNode>();
    b->shape = Box{{0, 0, 0}, {0.4, 0.4, 0.4}};
    Object csg = make_object(Csg{CsgOp::difference, a, b}, "m", 0);
    csg.transform.translate = {0, 0, 0.6};
    s.objects.push_back(csg);
    auto rt = EmbreeScene::build(s);
    ASSERT_TRUE(rt.has_value());
    Rng rng(5, 5);
    int hits = 0;
    for (int packet = 0; packet < 400; ++packet) {
        const int n = 1 + packet % EmbreeScene::packet_size;
        RtRay rays[EmbreeScene::packet_size];
        for (int i = 0; i < n; ++i) {
            const Vec3 o(4 * rng.next_double() - 2, 4 * rng.next_double() - 2, 3);
            const Vec3 target(2 * rng.next_double() - 1, 2 * rng.next_double() - 1,
                              rng.next_double() - 0.5);
            rays[i] = RtRay{Vec3f(o), Vec3f(normalize(target - o)), 0.0f, 20.0f};
        }
        RtHit h16[EmbreeScene::packet_size];
        bool occ16[EmbreeScene::packet_size];
        (*rt)->intersect16(rays, n, h16, packet % 2 == 0);
        (*rt)->occluded16(rays, n, occ16, packet % 2 == 0);
        for (int i = 0; i < n; ++i) {
            const RtHit h1 = (*rt)->intersect(rays[i], packet % 2 == 0);
            ASSERT_EQ(h16[i].object, h1.object);
            EXPECT_EQ(occ16[i], (*rt)->occluded(rays[i], true));
            if (h1.object < 0) continue;
            ++hits;
            EXPECT_EQ(h16[i].t, h1.t);
            EXPECT_EQ(h16[i].u, h1.u);
            EXPECT_EQ(h16[i].v, h1.v);
            EXPECT_EQ(h16[i].prim, h1.prim);
            EXPECT_EQ(h16[i].ng, h1.ng);
        }
    }
    EXPECT_GT(hits, 1000);
}

} // namespace
} // namespace cl
