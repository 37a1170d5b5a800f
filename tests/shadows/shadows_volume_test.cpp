// Stencil shadow volumes, SV-1 ... SV-7: adjacency and closedness of the tessellator's meshes,
// silhouettes, extrusion to infinity, and the stencil count of z-pass / z-fail computed by
// casting the pixel's ray through the volume (volume_crossings + stencil_count), checked
// against the exact shadow (does the segment from the visible point to the light hit the
// occluder?).

#include "core/shadows/shadow_volume.h"

#include "core/base/rng.h"
#include "core/scene/tessellate.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdio>
#include <map>
#include <tuple>

using namespace cl;
using namespace cl::shadows;

namespace {

AdjacencyMesh closed(const TriangleMesh& m) {
    Expected<AdjacencyMesh> a = build_adjacency(m, SourceLoc{"test", 1, 1});
    EXPECT_TRUE(a.has_value()) << (a ? "" : a.error().format());
    return a ? *a : AdjacencyMesh{};
}

AdjacencyMesh cube(const Vec3& lo, const Vec3& hi) {
    return closed(tessellate_box(Box{lo, hi}));
}

/// Exact segment/mesh test in double (Möller-Trumbore): is the segment p -> light blocked?
/// Directional light: the ray from p toward the light.
bool blocked(const AdjacencyMesh& m, const Vec3& p, const Vec4& light) {
    const Vec3 dir = light.w != 0 ? light.xyz() - p : light.xyz();
    for (const auto& t : m.triangles) {
        const Vec3 a = m.positions[t[0]], b = m.positions[t[1]], c = m.positions[t[2]];
        const Vec3 e1 = b - a, e2 = c - a, pv = cross(dir, e2);
        const double det = dot(e1, pv);
        if (det == 0) continue;
        const Vec3 tv = p - a;
        const double u = dot(tv, pv) / det;
        const Vec3 qv = cross(tv, e1);
        const double v = dot(dir, qv) / det, s = dot(e2, qv) / det;
        if (u >= 0 && v >= 0 && u + v <= 1 && s > 0 && (light.w == 0 || s < 1)) return true;
    }
    return false;
}

/// Every directed edge of the volume's triangles has its reverse as often as itself: the
/// volume is a closed oriented surface (no cracks, no double silhouettes).
bool volume_is_closed(const ShadowVolume& v) {
    using Key = std::tuple<uint64_t, uint64_t, uint64_t, uint64_t>;
    auto key = [](const Vec4& p) {
        return Key{std::bit_cast<uint64_t>(p.x + 0.0), std::bit_cast<uint64_t>(p.y + 0.0),
                   std::bit_cast<uint64_t>(p.z + 0.0), std::bit_cast<uint64_t>(p.w + 0.0)};
    };
    std::map<std::pair<Key, Key>, int> count;
    for (const HTriangle& t : v.all())
        for (int k = 0; k < 3; ++k)
            ++count[{key(t.v[size_t(k)]), key(t.v[size_t((k + 1) % 3)])}];
    for (const auto& [e, n] : count) {
        const auto it = count.find({e.second, e.first});
        if (it == count.end() || it->second != n) return false;
    }
    return true;
}

struct Classified {
    int rays = 0, zfail_wrong = 0, zpass_wrong = 0, shadowed = 0;
};

/// Camera rays from `eye` over a 41 x 41 grid of directions around `forward` (tan of the half
/// angle `spread`), to the floor y = floor_y; each floor point classified by z-pass and z-fail
/// vs the exact shadow.
Classified classify(const AdjacencyMesh& occ, const Vec4& light, const Vec3& eye,
                    const Vec3& forward, double floor_y, double near, bool infinite_far = true,
                    double spread = 0.83) {
    const ShadowVolume vol = build_shadow_volume(occ, light);
    const Vec3 f = normalize(forward);
    const Vec3 r = normalize(cross(f, std::abs(f.y) < 0.9 ? Vec3(0, 1, 0) : Vec3(1, 0, 0)));
    const Vec3 u = cross(r, f);
    const StencilCamera cam{f, near, infinite_far};
    Classified c;
    for (int j = 0; j < 41; ++j)
        for (int i = 0; i < 41; ++i) {
            // Irrational-ish offsets keep rays off the volume's edges (silhouette pixels follow
            // rasterization rules, not this reference).
            const Vec3 d = normalize(f + r * ((i - 20.0 + 0.1234) / 20.0 * spread) +
                                     u * ((j - 20.0 + 0.0567) / 20.0 * spread));
            if (!(d.y < 0)) continue;
            const double t_floor = (floor_y - eye.y) / d.y;
            const Vec3 p = eye + d * t_floor;
            const bool truth = blocked(occ, p, light);
            const std::vector<Crossing> xs = volume_crossings(vol, eye, d);
            const bool zpass = stencil_count(xs, d, t_floor, StencilMode::zpass, cam).count() != 0;
            const bool zfail = stencil_count(xs, d, t_floor, StencilMode::zfail, cam).count() != 0;
            ++c.rays;
            c.shadowed += truth;
            c.zpass_wrong += zpass != truth;
            c.zfail_wrong += zfail != truth;
        }
    return c;
}

const Vec3 k_cube_lo{-1, -1, -1}, k_cube_hi{1, 1, 1};

} // namespace

TEST(ShadowVolume, TessellatedBoxesAndSpheresAreClosedAfterWelding) {
    const TriangleMesh box = tessellate_box(Box{{-1, -2, -3}, {4, 5, 6}});
    EXPECT_EQ(box.positions.size(), 24u); // 4 per face: open as given, closed once welded
    const AdjacencyMesh a = closed(box);
    EXPECT_EQ(a.positions.size(), 8u);
    EXPECT_EQ(a.edges.size(), 18u);
    for (int seg : {3, 8, 16, 64}) {
        const AdjacencyMesh s = closed(tessellate_sphere(Sphere{{0.5, -1, 2}, 1.5, seg}));
        // Euler characteristic of a sphere: V - E + F = 2; each edge has two triangles.
        EXPECT_EQ(long(s.positions.size()) - long(s.edges.size()) + long(s.triangles.size()), 2)
            << seg;
        EXPECT_EQ(2 * s.edges.size(), 3 * s.triangles.size());
        EXPECT_EQ(s.dropped_degenerate, 0u);
    }
}

// SV-5: a cube with a face removed (boundary edges) and two cubes sharing an edge (4 triangles
// on one edge) are rejected with a Diagnostic at the object's SourceLoc, not drawn with leaks.
TEST(ShadowVolume, SV5_OpenAndNonManifoldMeshesAreAClearError) {
    TriangleMesh open = tessellate_box(Box{{0, 0, 0}, {1, 1, 1}});
    open.indices.resize(open.indices.size() - 6);
    const Expected<AdjacencyMesh> a = build_adjacency(open, SourceLoc{"scene.toml", 7, 3});
    ASSERT_FALSE(a.has_value());
    EXPECT_EQ(a.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(a.error().loc.line, 7);
    EXPECT_NE(a.error().message.find("4 boundary edge"), std::string::npos) << a.error().message;
    ASSERT_FALSE(a.error().notes.empty());

    TriangleMesh two = tessellate_box(Box{{0, 0, 0}, {1, 1, 1}});
    const TriangleMesh other = tessellate_box(Box{{1, 1, 0}, {2, 2, 1}});
    const uint32_t base = uint32_t(two.positions.size());
    two.positions.insert(two.positions.end(), other.positions.begin(), other.positions.end());
    for (uint32_t i : other.indices)
        two.indices.push_back(base + i);
    const Expected<AdjacencyMesh> b = build_adjacency(two, SourceLoc{"scene.toml", 9, 1});
    ASSERT_FALSE(b.has_value());
    EXPECT_NE(b.error().message.find("1 non-manifold"), std::string::npos) << b.error().message;
}

// SV-5 fallback: per-triangle volumes of the open cube and of the two edge-sharing cubes shadow
// exactly like the ray-traced shadow of the same triangles (a deterministic result, no leaks).
TEST(ShadowVolume, SV5_PerTriangleVolumesShadowOpenMeshesCorrectly) {
    TriangleMesh open = tessellate_box(Box{{-1, -1, -1}, {1, 1, 1}});
    open.indices.resize(open.indices.size() - 6); // drop the +z face
    TriangleMesh two = tessellate_box(Box{{-1, -1, -1}, {0, 0, 0}});
    const TriangleMesh other = tessellate_box(Box{{0, 0, -1}, {1, 1, 0}});
    const uint32_t base = uint32_t(two.positions.size());
    two.positions.insert(two.positions.end(), other.positions.begin(), other.positions.end());
    for (uint32_t i : other.indices)
        two.indices.push_back(base + i);
    for (const TriangleMesh* m : {&open, &two})
        for (const Vec4& light :
             {point_light_h({0.4, 6, 2.5}), directional_light_h({-0.2, -1, -0.4})}) {
            // The triangles as an "adjacency mesh" only for the exact blocked() test.
            AdjacencyMesh tris;
            for (const Vec3f& p : m->positions)
                tris.positions.push_back(Vec3(p));
            for (size_t t = 0; t < m->triangle_count(); ++t)
                tris.triangles.push_back(
                    {m->indices[3 * t], m->indices[3 * t + 1], m->indices[3 * t + 2]});
            const ShadowVolume vol = build_triangle_volumes(*m, light);
            EXPECT_TRUE(volume_is_closed(vol));
            int rays = 0, wrong = 0, shadowed = 0;
            const Vec3 eye{3, 2, 5};
            for (int j = 0; j < 40; ++j)
                for (int i = 0; i < 40; ++i) {
                    const Vec3 floor_p{-4 + 0.2 * i + 0.0123, -3, -4 + 0.2 * j + 0.0456};
                    const Vec3 d = normalize(floor_p - eye);
                    const bool truth = blocked(tris, floor_p, light);
                    const StencilCount c = stencil_count(volume_crossings(vol, eye, d), d,
                                                         length(floor_p - eye), StencilMode::zfail,
                                                         {normalize(Vec3(-3, -5, -5)), 0.01, true});
                    ++rays;
                    shadowed += truth;
                    wrong += (c.count() != 0) != truth;
                }
            EXPECT_GT(shadowed, 20);
            EXPECT_EQ(wrong, 0);
        }
}

// SV-6: light (0, 1, 5) coplanar with the top face y = 1 of [-1,1]^3. One predicate per face,
// so each edge is a silhouette for both its faces or neither, and the volume is closed (every
// closed path crosses it an even number of times) under both facing rules.
TEST(ShadowVolume, SV6_EdgeOnFacesAreClassifiedOnceAndTheVolumeStaysClosed) {
    const AdjacencyMesh occ = cube(k_cube_lo, k_cube_hi);
    const Vec4 light = point_light_h({0, 1, 5});
    for (FacingRule rule : {FacingRule::inclusive, FacingRule::strict}) {
        const std::vector<uint8_t> lit = lit_faces(occ, light, rule);
        for (size_t t = 0; t < occ.triangles.size(); ++t) {
            const Vec3 n =
                cross(occ.positions[occ.triangles[t][1]] - occ.positions[occ.triangles[t][0]],
                      occ.positions[occ.triangles[t][2]] - occ.positions[occ.triangles[t][0]]);
            if (n.y > 0) { // the edge-on top face
                EXPECT_EQ(lit[t], rule == FacingRule::inclusive ? 1 : 0);
            }
        }
        EXPECT_TRUE(volume_is_closed(build_shadow_volume(occ, light, rule)));
    }
    // And it shadows correctly: floor y = -3 seen from above the light's side.
    const Classified c = classify(occ, light, {0, 4, 9}, {0, -0.8, -1}, -3.0, 0.1);
    EXPECT_GT(c.shadowed, 20);
    EXPECT_EQ(c.zfail_wrong, 0);
    EXPECT_EQ(c.zpass_wrong, 0); // the eye is outside every volume: z-pass is right too
}

TEST(ShadowVolume, VolumesOfSpheresAndBoxesAreClosedForPointAndDirectionalLights) {
    const AdjacencyMesh sphere = closed(tessellate_sphere(Sphere{{0, 0, 0}, 1.0, 24}));
    const AdjacencyMesh box = cube(k_cube_lo, k_cube_hi);
    for (const AdjacencyMesh* m : {&sphere, &box})
        for (const Vec4& light :
             {point_light_h({0.3, 6, -0.7}), directional_light_h({0.2, -1, 0.1})}) {
            const ShadowVolume v = build_shadow_volume(*m, light);
            EXPECT_TRUE(volume_is_closed(v));
            EXPECT_FALSE(v.sides.empty());
            EXPECT_EQ(v.dark_cap.empty(), light.w == 0); // directional sides meet in one point
        }
}

// SV-1: eye (0, -2, 0) under the cube [-1,1]^3 lit from (0, 10, 0), i.e. inside its shadow
// volume, looking at the floor y = -3. z-pass counts from the eye, so every pixel is inverted;
// z-fail counts behind the floor through the far cap and is right everywhere.
TEST(ShadowVolume, SV1_EyeInsideTheVolumeBreaksZPassNotZFail) {
    const AdjacencyMesh occ = cube(k_cube_lo, k_cube_hi);
    const Vec4 light = point_light_h({0, 10, 0});
    // tan 3 (71.6°): the floor disc seen reaches radius 3, beyond the shadow's 13/9.
    const Classified c = classify(occ, light, {0, -2, 0}, {0, -1, 0.001}, -3.0, 0.1, true, 3.0);
    std::printf("[SV-1] %d rays, %d shadowed: z-fail wrong %d, z-pass wrong %d\n", c.rays,
                c.shadowed, c.zfail_wrong, c.zpass_wrong);
    EXPECT_GT(c.shadowed, 100);
    EXPECT_LT(c.shadowed, c.rays);
    EXPECT_EQ(c.zfail_wrong, 0);
    EXPECT_EQ(c.zpass_wrong, c.rays); // the expected z-pass failure: the image is inverted
    // Directional light from straight above: the same.
    const Classified d = classify(occ, directional_light_h({0, -1, 0}), {0, -2, 0}, {0, -1, 0.001},
                                  -3.0, 0.1, true, 3.0);
    EXPECT_EQ(d.zfail_wrong, 0);
    EXPECT_EQ(d.zpass_wrong, d.rays);
}

// SV-2: the eye 0.05 outside the volume's side face (the plane through the light and the top
// edge x = 1, y = 1: 9x + y = 10), eye height -1.5 so that the floor y = -3 is beyond every
// near plane tried. z-pass loses the side-face crossings nearer than the near plane (a hole);
// z-fail does not depend on the near plane.
TEST(ShadowVolume, SV2_NearPlaneClippingMakesAZPassHoleNotAZFailOne) {
    const AdjacencyMesh occ = cube(k_cube_lo, k_cube_hi);
    const Vec4 light = point_light_h({0, 10, 0});
    const Vec3 n = normalize(Vec3(9, 1, 0));
    const Vec3 on_face{(10.0 + 1.5) / 9.0, -1.5, 0.0};
    const Vec3 eye = on_face + n * 0.05;
    const Vec3 forward{-0.6, -1, 0.01}; // looking down into the shadow
    int zpass_wrong_at_01 = 0;
    for (double near : {1e-3, 0.1, 1.0}) {
        const Classified c = classify(occ, light, eye, forward, -3.0, near);
        std::printf("[SV-2] near %g: %d rays, %d shadowed: z-fail wrong %d, z-pass wrong %d\n",
                    near, c.rays, c.shadowed, c.zfail_wrong, c.zpass_wrong);
        EXPECT_GT(c.shadowed, 50);
        EXPECT_EQ(c.zfail_wrong, 0) << near;
        if (near == 1e-3) { // every crossing is beyond 0.05 > 1e-3: no hole
            EXPECT_EQ(c.zpass_wrong, 0);
        }
        if (near == 0.1) zpass_wrong_at_01 = c.zpass_wrong;
    }
    EXPECT_GT(zpass_wrong_at_01, 0); // the hole
}

// SV-3: with P_inf a w = 0 vertex has z_clip == w_clip bit for bit in float (the z and w rows
// of P V share their first three coefficients exactly), so z_ndc = 1 and an inclusive clip
// keeps every far-cap vertex. A finite far plane clips them all, and z-fail then fails SV-1.
TEST(ShadowVolume, SV3_FarCapAtInfinityIsKeptByTheInfiniteProjection) {
    const Mat4 view = [] {
        Mat4 v = Mat4::identity();
        // A rotated, translated camera (any look-at works): rotation about y by 30°, then -z 2.
        const double c = std::cos(0.5235987755982988), s = std::sin(0.5235987755982988);
        v(0, 0) = c, v(0, 2) = s, v(2, 0) = -s, v(2, 2) = c, v(2, 3) = -2.0;
        return v;
    }();
    const Mat4 p_inf = infinite_perspective(60.0, 1.5, 0.1);
    // Float composition, as a GPU uniform would be: M = P V, then clip = M v, fixed order.
    float m[4][4];
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j) {
            float acc = 0;
            for (int k = 0; k < 4; ++k)
                acc += float(p_inf(i, k)) * float(view(k, j));
            m[i][j] = acc;
        }
    Rng rng(3, 3);
    int in_front = 0, clipped = 0, not_equal = 0;
    for (int k = 0; k < 100000; ++k) {
        const float v[4] = {float(2 * rng.next_double() - 1), float(2 * rng.next_double() - 1),
                            float(2 * rng.next_double() - 1), 0.0f};
        float c[4];
        for (int i = 0; i < 4; ++i)
            c[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2] + m[i][3] * v[3];
        if (!(c[3] > 0)) continue;
        ++in_front;
        not_equal += c[2] != c[3];
        clipped += c[2] > c[3];
    }
    EXPECT_GT(in_front, 40000);
    EXPECT_EQ(not_equal, 0);
    EXPECT_EQ(clipped, 0);
    // Can fail: with a finite far plane the far cap's directions land at z_ndc = (f+n)/(f-n) > 1
    // and are clipped; in SV-1 every ray that leaves the volume through the far cap then counts
    // 0 and is drawn lit. Rays within tan 0.1 of straight down all do (the shadow cone's
    // directions at infinity reach tan 1/9 from the vertical).
    const Classified finite = classify(cube(k_cube_lo, k_cube_hi), point_light_h({0, 10, 0}),
                                       {0, -2, 0}, {0, -1, 0.001}, -3.0, 0.1, false, 0.1);
    std::printf("[SV-3] finite far plane: %d of %d shadowed rays wrong under z-fail\n",
                finite.zfail_wrong, finite.shadowed);
    EXPECT_EQ(finite.shadowed, finite.rays);
    EXPECT_EQ(finite.zfail_wrong, finite.rays);
}

// SV-4: 8-bit stencil arithmetic (the table of scenes/stress/STIFF-CASES.md), then real geometry: a column of
// cubes under a high light, a floor point under all of them is inside every volume.
TEST(ShadowVolume, SV4_EightBitStencilWrapsAt256) {
    EXPECT_EQ(stencil_after(300, 299, StencilOps::wrap), 1);
    EXPECT_EQ(stencil_after(300, 299, StencilOps::saturate), 0); // lit: wrong
    EXPECT_EQ(stencil_after(256, 0, StencilOps::wrap), 0);       // lit: wrong (the 256 limit)
    EXPECT_EQ(stencil_after(256, 0, StencilOps::saturate), 255);
    EXPECT_EQ(stencil_after(300, 300, StencilOps::wrap), 0);
    EXPECT_EQ(stencil_after(300, 300, StencilOps::saturate), 0);

    const Vec4 light = point_light_h({0, 1000, 0});
    for (int count : {255, 256, 257}) {
        int inc = 0, dec = 0;
        const Vec3 eye{3, 0.5, 0.2};
        const Vec3 p{0.01, 0, 0.02}; // on the floor under the column
        const Vec3 d = normalize(p - eye);
        const double t = length(p - eye);
        for (int k = 0; k < count; ++k) {
            const double y = 2.0 + 0.5 * k;
            const AdjacencyMesh c = cube({-0.1, y, -0.1}, {0.1, y + 0.2, 0.1});
            const StencilCount s =
                stencil_count(volume_crossings(build_shadow_volume(c, light), eye, d), d, t,
                              StencilMode::zfail, {d, 0.01, true});
            inc += s.increments;
            dec += s.decrements;
        }
        EXPECT_EQ(inc - dec, count); // inside every volume
        const uint8_t wrap = stencil_after(inc, dec, StencilOps::wrap);
        std::printf("[SV-4] %d volumes over a point: true count %d, 8-bit wrap %d, saturate %d\n",
                    count, inc - dec, wrap, stencil_after(inc, dec, StencilOps::saturate));
        EXPECT_EQ(wrap != 0, count % 256 != 0); // exact unless count = 0 mod 256
    }
}

// SV-7: a light inside a closed occluder shadows everything outside it (no lit face, no
// silhouette; the dark cap covers every direction). A light exactly at a corner gives no NaN
// and, with the inclusive facing rule, a closed volume that shadows correctly; the strict rule
// loses the near side of the volume (all faces unlit) and leaks.
TEST(ShadowVolume, SV7_LightInsideOrOnTheOccluder) {
    const AdjacencyMesh occ = cube(k_cube_lo, k_cube_hi);
    const Vec4 inside = point_light_h({0.2, 0.1, -0.3});
    const ShadowVolume v = build_shadow_volume(occ, inside);
    EXPECT_TRUE(v.sides.empty());
    EXPECT_TRUE(v.light_cap.empty());
    EXPECT_EQ(v.dark_cap.size(), occ.triangles.size());
    const Classified c = classify(occ, inside, {0.5, 4, 6}, {0, -0.6, -1}, -3.0, 0.1);
    EXPECT_EQ(c.shadowed, c.rays);
    EXPECT_EQ(c.zfail_wrong, 0);

    const Vec4 corner = point_light_h({1, 1, 1});
    const ShadowVolume on = build_shadow_volume(occ, corner);
    for (const HTriangle& t : on.all())
        for (const Vec4& p : t.v) {
            EXPECT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z) &&
                        std::isfinite(p.w));
            EXPECT_FALSE(p.w == 0 && p.xyz() == Vec3(0, 0, 0)); // no zero-length extrusion
        }
    EXPECT_TRUE(volume_is_closed(on));
    // Look at the floor y = -3 from the side, past the cube: the shadow of the corner light is
    // the cube's cone, everything else lit.
    const Classified cc = classify(occ, corner, {-5, 2, -5}, {1, -0.9, 1}, -3.0, 0.1);
    std::printf("[SV-7] light at a corner: %d rays, %d shadowed, z-fail wrong %d\n", cc.rays,
                cc.shadowed, cc.zfail_wrong);
    EXPECT_GT(cc.shadowed, 20);
    EXPECT_EQ(cc.zfail_wrong, 0);
    EXPECT_FALSE(volume_is_closed(build_shadow_volume(occ, corner, FacingRule::strict)));
}
