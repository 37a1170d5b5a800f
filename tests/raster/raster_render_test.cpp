// The raster method end to end through the Method interface: Phong on a tessellated lit plane
// against the closed form of core/shading, flat = gouraud = phong where the model is constant,
// determinism for 1 and 2 threads, culling/clipping counters, the painter's failure on cyclic
// overlap, z-fighting standard vs reversed (RZ-4), degenerate projection (RZ-7), supersampled
// coverage, unsupported scenes and knobs.

#include "tests/raster/raster_test_scene.h"

#include "core/base/parallel.h"
#include "core/math/transform.h"
#include "core/raster/raster.h"
#include "core/raytrace/whitted.h"
#include "core/scene/tessellate.h"
#include "core/shading/brdf.h"
#include "core/shading/lights.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

namespace cl {
namespace {

using namespace cl::raster_test;

// Float image storage rounds to 2^-24 relative; the pipeline's double interpolation adds ~1e-13
// and the Phong lobe (exponent 20) amplifies relative position errors by ~20: 1e-6 covers all
// of it with margin, and a 1% error (brighter light) is 10^4 times larger.
constexpr double closed_form_rel_tol = 1e-6;

/// A y = 0 plane of g x g quads over [-2, 2]^2 (dyadic vertex positions: exact in float).
std::shared_ptr<TriangleMesh> plane_mesh(int g) {
    auto m = std::make_shared<TriangleMesh>();
    for (int j = 0; j <= g; ++j)
        for (int i = 0; i <= g; ++i) {
            m->positions.push_back(
                Vec3f(-2.0f + 4.0f * float(i) / float(g), 0.0f, 2.0f - 4.0f * float(j) / float(g)));
            m->normals.push_back(Vec3f(0, 1, 0));
            m->uvs.push_back(Vec2f(float(i) / float(g), float(j) / float(g)));
        }
    auto at = [&](int i, int j) { return uint32_t(j * (g + 1) + i); };
    for (int j = 0; j < g; ++j)
        for (int i = 0; i < g; ++i)
            m->indices.insert(m->indices.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j),
                                                 at(i + 1, j + 1), at(i, j + 1)});
    return m;
}

Scene lit_plane(double intensity = 2.0) {
    Scene s = base_scene(40, 32, {0.25, 1.0, 2.0}, {0, 0, -0.5}, 60);
    s.world.ambient = {0.01, 0.02, 0.03};
    s.materials.push_back(material("plastic", Phong{{0.5, 0.4, 0.3}, {0.3, 0.3, 0.3}, 20}));
    s.objects.push_back(mesh_object(plane_mesh(16), 0));
    s.lights.push_back(light(PointLight{{0.3, 1.5, 0.4}, {intensity, intensity, intensity}}));
    return s;
}

/// Closed form at pixel (i, j) of lit_plane: the eye ray through the pixel centre hits y = 0 at
/// p; L = rho I_a + phong(n = +y, wo = to the eye, wi = to the light, E = I / r^2).
bool plane_closed_form(const Scene& s, int i, int j, Rgb& L) {
    const CameraFrame fr = camera_frame(s.camera.position, s.camera.look_at, s.camera.up);
    const double t = std::tan(0.5 * s.camera.fov * std::numbers::pi / 180.0);
    const double aspect = double(s.image.width) / s.image.height;
    const double x = (2.0 * (i + 0.5) / s.image.width - 1.0) * t * aspect;
    const double y = (1.0 - 2.0 * (j + 0.5) / s.image.height) * t;
    const Vec3 d = fr.forward + fr.right * x + fr.up * y;
    if (!(d.y < 0)) return false;
    const Vec3 p = s.camera.position + d * (-s.camera.position.y / d.y);
    if (std::abs(p.x) > 2 || std::abs(p.z) > 2) return false;
    const MaterialModel& m = s.materials[0].model;
    const Vec3 n(0, 1, 0), wo = normalize(s.camera.position - p);
    L = ambient_radiance(m, s.world.ambient);
    const LightSample ls = sample_light(s.lights[0].shape, p, StrataGrid{}, 0, 0.5, 0.5);
    if (dot(n, ls.wi) > 0) L += reflected_radiance(m, n, wo, ls.wi, ls.e_perp);
    return true;
}

double max_rel_error(const Scene& s, const Scene& truth_scene, const RenderResult& r,
                     int& checked) {
    double worst = 0;
    checked = 0;
    for (int j = 0; j < s.image.height; ++j)
        for (int i = 0; i < s.image.width; ++i) {
            Rgb L;
            if (!plane_closed_form(truth_scene, i, j, L)) continue;
            if (r.aovs.at("coverage").at(i, j, 0) != 1.0f) continue;
            ++checked;
            const Vec3f got = r.image.rgb(i, j);
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(got[c] / L[c] - 1.0));
        }
    return worst;
}

TEST(RasterMethod, PhongOnTessellatedPlaneMatchesClosedForm) {
    const Scene s = lit_plane();
    const RenderResult r = render(s, {{"shading", "phong"}});
    int checked = 0;
    EXPECT_LT(max_rel_error(s, s, r, checked), closed_form_rel_tol);
    EXPECT_GT(checked, 500);
    EXPECT_EQ(r.counters.at("nan_samples"), 0);
    EXPECT_EQ(r.counters.at("triangles_in"), 16 * 16 * 2);
    // Standard depth gives the same colours (visibility only).
    const RenderResult st = render(s, {{"depth", "standard"}});
    EXPECT_LT(max_rel_error(s, s, st, checked), closed_form_rel_tol);
}

// The settings echo comes from raster's declarations: every declared knob, in its canonical
// text, with samples as used ("scene" resolved). Cheap: lit_plane is the small closed-form scene.
TEST(RasterMethod, SettingsEchoEveryDeclaredKnob) {
    const Scene s = lit_plane();
    const RenderResult r = render(s, {{"wireframe", "true"}, {"pcf", "3"}});
    for (const Knob& k : raster_knobs())
        EXPECT_EQ(r.settings.count(k.name), 1u) << k.name;
    EXPECT_EQ(r.settings.at("wireframe"), "on");
    EXPECT_EQ(r.aovs.count("wireframe"), 1u);
    EXPECT_EQ(r.settings.at("pcf"), "3");
    EXPECT_EQ(r.settings.at("shading"), "phong"); // the declared default
    EXPECT_EQ(r.settings.at("samples"), fmt::format("{}", s.image.samples));
}

TEST(RasterMethod, ClosedFormCheckFailsForOnePercentBrighterLight) {
    const Scene s = lit_plane(), brighter = lit_plane(2.0 * 1.01);
    const RenderResult r = render(s);
    int checked = 0;
    EXPECT_GT(max_rel_error(s, brighter, r, checked), closed_form_rel_tol * 100);
}

TEST(RasterMethod, FlatGouraudPhongAgreeWhereTheModelIsConstant) {
    // Lambert under a directional light on a plane: L = rho/pi E cos(theta) everywhere, so all
    // three shading modes give it exactly (up to float storage, 2^-24 relative).
    Scene s = base_scene(24, 24, {0, 2, 1}, {0, 0, 0}, 70);
    s.materials.push_back(material("m", Lambert{{0.6, 0.5, 0.4}}));
    s.objects.push_back(mesh_object(plane_mesh(4), 0));
    const Vec3 dir = normalize(Vec3(0.3, -1, 0.2));
    s.lights.push_back(light(DirectionalLight{dir, {3, 3, 3}}));
    const double cos_t = -dir.y;
    for (const char* mode : {"flat", "gouraud", "phong"}) {
        const RenderResult r = render(s, {{"shading", mode}});
        for (int j = 0; j < 24; ++j)
            for (int i = 0; i < 24; ++i) {
                if (r.aovs.at("coverage").at(i, j, 0) != 1.0f) continue;
                for (int c = 0; c < 3; ++c) {
                    const double albedo = std::get<Lambert>(s.materials[0].model).albedo[c];
                    const double expect = albedo / std::numbers::pi * 3.0 * cos_t;
                    EXPECT_NEAR(r.image.rgb(i, j)[c] / expect, 1.0, 1e-6) << mode;
                }
            }
    }
}

TEST(RasterMethod, GouraudMissesATightHighlightThatPhongCatches) {
    // Coarse sphere, tight highlight: Phong's per-fragment peak exceeds Gouraud's, whose
    // maximum is bounded by the vertex colours.
    Scene s = base_scene(48, 48, {0, 0, 3}, {0, 0, 0}, 40);
    s.materials.push_back(material("m", Phong{{0.3, 0.3, 0.3}, {1, 1, 1}, 200}));
    s.objects.push_back(object(Sphere{{0, 0, 0}, 1, 12}, 0));
    s.lights.push_back(light(PointLight{{0.2, 0.3, 3}, {5, 5, 5}}));
    const RenderResult ph = render(s, {{"shading", "phong"}}),
                       go = render(s, {{"shading", "gouraud"}});
    double max_ph = 0, max_go = 0;
    for (int j = 0; j < 48; ++j)
        for (int i = 0; i < 48; ++i) {
            max_ph = std::max(max_ph, double(ph.image.rgb(i, j).x));
            max_go = std::max(max_go, double(go.image.rgb(i, j).x));
        }
    EXPECT_GT(max_ph, 1.5 * max_go);
}

bool bit_identical(const Image& a, const Image& b) {
    return a.same_shape(b) &&
           std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

Scene busy_scene() {
    Scene s = base_scene(80, 64, {0.5, 1.2, 3}, {0, 0.3, 0}, 50);
    s.image.samples = 4;
    s.world.ambient = {0.05, 0.05, 0.05};
    s.world.background = {0.1, 0.2, 0.3};
    s.materials.push_back(material("a", Phong{{0.7, 0.2, 0.2}, {0.5, 0.5, 0.5}, 40}));
    s.materials.push_back(material("b", CookTorrance{{0.2, 0.5, 0.2}, {1, 1, 1}, 0.4, 1.5}));
    s.materials.push_back(material("c", OrenNayar{{0.4, 0.4, 0.7}, 0.5}, {0.1, 0, 0}));
    s.objects.push_back(object(Sphere{{0, 0.5, 0}, 0.5, 48}, 0));
    Object box = object(Box{{-0.3, 0, -0.3}, {0.3, 0.6, 0.3}}, 1);
    box.transform.rotate = {0, 30, 0};
    box.transform.translate = {1.0, 0, -0.5};
    s.objects.push_back(box);
    s.objects.push_back(mesh_object(plane_mesh(8), 2));
    s.lights.push_back(light(PointLight{{1, 2, 1}, {3, 3, 3}}));
    s.lights.push_back(
        light(SpotLight{{-1, 2, 1}, normalize(Vec3{1, -2, -1}), {4, 4, 4}, 30, 0.3}));
    return s;
}

TEST(RasterMethod, BitIdenticalForOneAndTwoThreads) {
    const Scene s = busy_scene();
    for (const char* vis : {"zbuffer", "painter"})
        for (const char* sh : {"flat", "gouraud", "phong"}) {
            set_thread_count(1);
            const RenderResult one = render(s, {{"visibility", vis}, {"shading", sh}});
            set_thread_count(2);
            const RenderResult two = render(s, {{"visibility", vis}, {"shading", sh}});
            EXPECT_TRUE(bit_identical(one.image, two.image)) << vis << " " << sh;
            EXPECT_TRUE(bit_identical(one.aovs.at("depth"), two.aovs.at("depth")));
            EXPECT_EQ(one.counters, two.counters);
        }
    set_thread_count(0);
}

TEST(RasterMethod, CountersForCullingOfAClosedSphere) {
    // UV sphere with S segments: 2 S (S/2 - 1) triangles (tessellate.h). From distance d = 4 a
    // unit sphere shows a cap of area fraction (1 - r/d)/2 = 0.375, so ~62.5% of its triangles
    // face away (coarse triangles straddle the silhouette: allow +-0.1).
    Scene s = base_scene(32, 32, {0, 0, 4}, {0, 0, 0}, 40);
    s.materials.push_back(material("m", Lambert{{0.5, 0.5, 0.5}}));
    s.objects.push_back(object(Sphere{{0, 0, 0}, 1, 16}, 0));
    s.lights.push_back(light(DirectionalLight{{0, 0, -1}, {1, 1, 1}}));
    const RenderResult r = render(s);
    const double n = 2 * 16 * (16 / 2 - 1);
    EXPECT_EQ(r.counters.at("triangles_in"), n);
    const double culled = r.counters.at("triangles_culled_backface");
    EXPECT_GT(culled, 0.525 * n);
    EXPECT_LT(culled, 0.725 * n);
    EXPECT_EQ(r.counters.at("triangles_clipped"), 0);
    EXPECT_EQ(r.counters.at("fragments_shaded"), r.counters.at("fragments_rasterized"));
}

TEST(RasterMethod, ASphereTheNearPlaneCutsIsTwoSided) {
    // The eye 0.05 m outside a sphere of radius 2, near = 0.1: the near plane cuts a cap of
    // radius sqrt(2^2 - 1.95^2) = 0.44 m off the sphere, and through that hole the camera sees
    // the sphere's inner side, as raytrace does (its rays start at the near plane too).
    // Culling the sphere (the old rule for every sphere) left the hole empty: background.
    Scene s = base_scene(15, 15, {0, 0, 2.05}, {0, 0, 0}, 20);
    s.materials.push_back(material("m", Lambert{{0.5, 0.5, 0.5}}));
    s.objects.push_back(object(Sphere{{0, 0, 0}, 2, 64}, 0));
    s.lights.push_back(light(DirectionalLight{{0, 0, -1}, {2, 2, 2}}));
    const RenderResult r = render(s);
    Options o;
    auto rt = make_raytrace_method()->render(s, o);
    ASSERT_TRUE(rt.has_value()) << rt.error().format();
    EXPECT_EQ(r.counters.at("triangles_culled_backface"), 0);
    EXPECT_EQ(r.aovs.at("coverage").at(7, 7, 0), 1.0f);
    // The centre pixel sees the far inner side at z = -2 head-on, lit head-on: rho/pi * E for
    // the exact sphere (to the float image); the tessellated one is within its chord error
    // (1.2e-3 r) of it.
    const double expected = 0.5 / std::numbers::pi * 2.0;
    EXPECT_NEAR(rt->image.rgb(7, 7).x, expected, 1e-6 * expected);
    EXPECT_NEAR(r.image.rgb(7, 7).x, expected, 1e-2 * expected);
}

TEST(RasterMethod, QuadsAreTwoSidedWithTheNormalTurnedToTheViewer) {
    // A quad whose front faces away from the camera is drawn (not culled) and lit as if its
    // normal pointed at the viewer: Lambert under a light from the camera side.
    Scene s = base_scene(16, 16, {0, 0, 2}, {0, 0, 0}, 40);
    s.materials.push_back(material("m", Lambert{{0.5, 0.5, 0.5}}));
    s.objects.push_back(object(Quad{{0, 0, 0}, {0, 2, 0}, {2, 0, 0}}, 0)); // u x v = -z
    s.lights.push_back(light(DirectionalLight{{0, 0, -1}, {2, 2, 2}}));
    const RenderResult r = render(s);
    EXPECT_EQ(r.counters.at("triangles_culled_backface"), 0);
    // rho/pi * E * cos 0 at the centre.
    EXPECT_NEAR(r.image.rgb(8, 8).x, 0.5 / std::numbers::pi * 2.0, 1e-6);
}

TEST(RasterMethod, TriangleBehindTheEyeIsClipped) {
    // RZ-1 through the whole method: camera at the origin looking down -z (view = identity),
    // fov 90, n = 0.1, f = 100; rows j <= 47 (y_ndc > -1/2) of 64 must stay empty.
    Scene s = base_scene(64, 64, {0, 0, 0}, {0, 0, -1}, 90);
    s.world.ambient = {1, 1, 1};
    s.materials.push_back(material("m", Phong{{1, 1, 1}, {0, 0, 0}, 1}));
    auto m = std::make_shared<TriangleMesh>();
    m->positions = {{-1, -1, -2}, {1, -1, -2}, {0, -1, 1}};
    m->indices = {0, 1, 2};
    s.objects.push_back(mesh_object(m, 0, false));
    const RenderResult r = render(s);
    EXPECT_EQ(r.counters.at("triangles_clipped"), 1);
    double upper = 0, lower = 0;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i)
            (j <= 47 ? upper : lower) += r.aovs.at("coverage").at(i, j, 0);
    EXPECT_EQ(upper, 0);
    EXPECT_GT(lower, 0);
    EXPECT_EQ(r.counters.at("nan_samples"), 0);
}

TEST(RasterMethod, RZ7EdgeOnQuadIsDegenerateAndDrawsNothing) {
    // A quad in the plane x = 0 seen from (0, 0, 5): every vertex projects to window x = W/2,
    // so the snapped area is exactly 0: culled as degenerate, no fragment, no NaN.
    Scene s = base_scene(16, 16, {0, 0, 5}, {0, 0, 0}, 40);
    s.materials.push_back(material("m", Lambert{{0.5, 0.5, 0.5}}));
    s.objects.push_back(object(Quad{{0, 0, 0}, {0, 1, 0}, {0, 0, 1}}, 0));
    const RenderResult r = render(s);
    EXPECT_EQ(r.counters.at("triangles_culled_degenerate"), 2);
    EXPECT_EQ(r.counters.at("fragments_rasterized"), 0);
    EXPECT_EQ(r.image.nan_count(), 0);
    EXPECT_EQ(r.aovs.at("depth").nan_count(), 0);
}

/// The cyclic scene: three bars (one triangle each) along the sides of an equilateral
/// triangle T0, T1, T2 (circumradius 1, T_k at angle 90 + 120 k degrees). Bar k: base (width
/// 0.5) 0.4 before T_k, apex 1.5 past T_{k+1}; z rises linearly from -0.5 (base) to +0.5 (apex).
/// At corner T_{k+1} bar k is at parameter (0.4 + sqrt 3)/(1.9 + sqrt 3) = 0.587 (z = 0.087) and
/// bar k+1 at 0.4/(1.9 + sqrt 3) = 0.11 (z = -0.39): bar k is in front at every corner, a cycle.
/// Every bar has the same painter key (mean z = -1/6), so the stable sort keeps draw order
/// 0, 1, 2 and a later bar overwrites: corner T1 (bar 0 in front) shows bar 1, T2 shows bar 2,
/// T0 (bar 2 in front of bar 0) is right. The painter gets exactly 2 of 3 corners wrong.
Scene cyclic_scene(std::vector<Vec2>& corners_px) {
    Scene s = base_scene(96, 96, {0, 0, 10}, {0, 0, 0});
    s.camera.type = CameraType::orthographic;
    s.camera.height = 5.0;
    s.world.ambient = {1, 1, 1};
    const Rgb colours[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    Vec2 T[3];
    for (int k = 0; k < 3; ++k) {
        const double a = (90.0 + 120.0 * k) * std::numbers::pi / 180.0;
        T[k] = {std::cos(a), std::sin(a)};
        corners_px.push_back({(T[k].x / 2.5 + 1) * 48, (1 - T[k].y / 2.5) * 48});
    }
    for (int k = 0; k < 3; ++k) {
        s.materials.push_back(
            material(std::string("bar") + char('0' + k), Phong{colours[k], {0, 0, 0}, 1}));
        const Vec2 a = T[k], b = T[(k + 1) % 3];
        const Vec2 u = (b - a) * (1.0 / std::hypot(b.x - a.x, b.y - a.y));
        const Vec2 perp(-u.y, u.x);
        const Vec2 base = a - u * 0.4, apex = b + u * 1.5;
        auto m = std::make_shared<TriangleMesh>();
        m->positions = {Vec3f(Vec3(base.x - perp.x * 0.25, base.y - perp.y * 0.25, -0.5)),
                        Vec3f(Vec3(apex.x, apex.y, 0.5)),
                        Vec3f(Vec3(base.x + perp.x * 0.25, base.y + perp.y * 0.25, -0.5))};
        m->indices = {0, 1, 2};
        s.objects.push_back(mesh_object(m, k, false));
    }
    return s;
}

TEST(RasterMethod, PainterFailsOnCyclicOverlapWhereZBufferIsRight) {
    std::vector<Vec2> corner;
    const Scene s = cyclic_scene(corner);
    const RenderResult z = render(s), p = render(s, {{"visibility", "painter"}});
    int z_right = 0, p_right = 0;
    for (int k = 0; k < 3; ++k) {
        // At corner T_{k+1} bar k (colour channel k) is in front.
        const Vec2 c = corner[size_t((k + 1) % 3)];
        const int i = int(c.x), j = int(c.y);
        z_right += z.image.rgb(i, j)[k] == 1.0f ? 1 : 0;
        p_right += p.image.rgb(i, j)[k] == 1.0f ? 1 : 0;
    }
    EXPECT_EQ(z_right, 3);
    EXPECT_EQ(p_right, 1);
}

TEST(RasterMethod, RZ4ZFightingPairStandardVersusReversed) {
    // Two large parallel quads 0.001 apart at eye distance 900 (n = 0.1, f = 1000), the far
    // (red) one drawn first. RZ-4: standard float depth ties almost everywhere (the LESS test
    // keeps the first, red), reversed float depth never ties (every pixel green).
    Scene s = base_scene(32, 32, {0, 0, 0}, {0, 0, -1}, 40);
    s.camera.far = 1000;
    s.world.ambient = {1, 1, 1};
    s.materials.push_back(material("red", Phong{{1, 0, 0}, {0, 0, 0}, 1}));
    s.materials.push_back(material("green", Phong{{0, 1, 0}, {0, 0, 0}, 1}));
    s.objects.push_back(object(Quad{{0, 0, -900.001}, {800, 0, 0}, {0, 800, 0}}, 0));
    s.objects.push_back(object(Quad{{0, 0, -900}, {800, 0, 0}, {0, 800, 0}}, 1));
    auto red_fraction = [&](const char* depth) {
        const RenderResult r = render(s, {{"depth", depth}});
        int red = 0;
        for (int j = 0; j < 32; ++j)
            for (int i = 0; i < 32; ++i)
                red += r.image.rgb(i, j).x > 0.5f ? 1 : 0;
        return red / 1024.0;
    };
    EXPECT_EQ(red_fraction("reversed"), 0.0);
    EXPECT_GT(red_fraction("standard"), 0.9);
}

TEST(RasterMethod, SupersampledCoverageOfAHalfCoveredPixelColumn) {
    // Orthographic, samples = 4 (2 x 2 ordered grid): a quad edge through the middle of a pixel
    // column gives that column coverage 1/2 and half the colour.
    Scene s = base_scene(8, 8, {0, 0, 5}, {0, 0, 0});
    s.camera.type = CameraType::orthographic;
    s.camera.height = 2.0;
    s.image.samples = 4;
    s.world.ambient = {1, 1, 1};
    s.materials.push_back(material("m", Phong{{1, 1, 1}, {0, 0, 0}, 1}));
    // Pixel width 0.25 world units; the quad spans x in [-1.125, -0.125]: its right edge halves
    // pixel 3 ([-0.25, 0]), whose two sample columns sit at x = -0.1875 (in) and -0.0625 (out).
    s.objects.push_back(object(Quad{{-0.625, 0, 0}, {1, 0, 0}, {0, 4, 0}}, 0));
    const RenderResult r = render(s);
    EXPECT_EQ(r.aovs.at("coverage").at(3, 4, 0), 0.5f);
    EXPECT_EQ(r.aovs.at("coverage").at(2, 4, 0), 1.0f);
    EXPECT_EQ(r.aovs.at("coverage").at(4, 4, 0), 0.0f);
    EXPECT_FLOAT_EQ(r.image.rgb(3, 4).x, 0.5f);
}

TEST(RasterMethod, WireframeAovMarksTriangleEdges) {
    Scene s = lit_plane();
    const RenderResult r = render(s, {{"wireframe", "on"}});
    ASSERT_TRUE(r.aovs.count("wireframe"));
    double lit = 0;
    for (float v : r.aovs.at("wireframe").data())
        lit += v;
    EXPECT_GT(lit, 100);
}

TEST(RasterMethod, UnsupportedScenesSayWhy) {
    auto m = make_raster_method();
    Scene s = lit_plane();
    EXPECT_TRUE(m->unsupported(s).empty());
    // Shadow-casting lights are supported (shadow maps, volumes, planar: shadow_pass.h).
    s.lights[0].shadows = true;
    auto why = m->unsupported(s);
    EXPECT_TRUE(why.empty());
    s.lights[0].shadows = false;
    s.materials.push_back(material("chrome", Mirror{}));
    s.objects.push_back(object(Sphere{}, 1));
    s.lights.push_back(light(AreaLight{{0, 2, 0}, {1, 0, 0}, {0, 0, 1}, {1, 1, 1}}));
    why = m->unsupported(s);
    EXPECT_EQ(why.size(), 2u);
    Options o;
    EXPECT_FALSE(m->render(s, o).has_value());
}

TEST(RasterMethod, BadKnobValuesAreDiagnostics) {
    auto m = make_raster_method();
    const Scene s = lit_plane();
    for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
             {"shading", "toon"}, {"depth", "w"}, {"samples", "0"}, {"nonsense", "1"}}) {
        Options o;
        o.values[k] = SettingValue{v, {}};
        const auto r = m->render(s, o);
        ASSERT_FALSE(r.has_value()) << k;
        EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
    }
}

} // namespace
} // namespace cl

namespace cl {
namespace {

// raster against raytrace on the same mesh: both evaluate the same brdf.h code at the plane
// point in double (raytrace refines Embree's float hit in double; measured max difference 0),
// so only the float image rounding (2^-24) remains: the closed-form tolerance applies.
constexpr double raytrace_rel_tol = closed_form_rel_tol;

TEST(RasterMethod, PhongPlaneAgreesWithTheRayTracerOnTheSameMesh) {
    Scene s = lit_plane();
    const RenderResult r = render(s);
    Options o;
    auto rt = make_raytrace_method()->render(s, o);
    ASSERT_TRUE(rt.has_value()) << rt.error().format();
    Scene brighter = lit_plane(2.0 * 1.01);
    auto rt_bright = make_raytrace_method()->render(brighter, o);
    ASSERT_TRUE(rt_bright.has_value());
    double worst = 0, worst_bright = 0;
    int n = 0;
    for (int j = 0; j < s.image.height; ++j)
        for (int i = 0; i < s.image.width; ++i) {
            if (r.aovs.at("coverage").at(i, j, 0) != 1.0f) continue;
            if (rt->aovs.at("coverage").at(i, j, 0) != 1.0f) continue;
            ++n;
            for (int c = 0; c < 3; ++c) {
                const double a = r.image.rgb(i, j)[c];
                worst = std::max(worst, std::abs(a / rt->image.rgb(i, j)[c] - 1.0));
                worst_bright =
                    std::max(worst_bright, std::abs(a / rt_bright->image.rgb(i, j)[c] - 1.0));
            }
        }
    EXPECT_GT(n, 500);
    EXPECT_LT(worst, raytrace_rel_tol);
    EXPECT_GT(worst_bright, raytrace_rel_tol);
    std::printf("raster vs raytrace on the plane mesh: max rel %.3g over %d pixels\n", worst, n);
}

} // namespace
} // namespace cl

namespace cl {
namespace {

TEST(RasterMethod, ClippedSharedEdgeMeshCoversEveryPixelExactlyOnce) {
    // RZ-5 through the whole pipeline: a plane mesh larger than the view (the border triangles
    // are clipped by the side planes) must cover each sample exactly once:
    // fragments_rasterized = W x H with full coverage everywhere. The clipper cuts a shared
    // edge at bit-identical points from both sides, and the top-left rule does the rest.
    // Pitch atan(0.9 / |(-0.2, -0.5)|) = 59 deg down with fov 80: the top ray is 19 deg below
    // the horizon and meets the plane 0.4 / tan 19 = 1.2 m away, well inside the 12 m mesh.
    Scene s = base_scene(37, 29, {0.3, 0.4, 0.2}, {0.1, -0.5, -0.3}, 80);
    s.materials.push_back(material("m", Lambert{{0.5, 0.5, 0.5}}));
    auto big = plane_mesh(16);
    for (auto& p : big->positions)
        p = Vec3f(p.x * 3.0f, p.y, p.z * 3.0f);
    s.objects.push_back(mesh_object(big, 0));
    s.lights.push_back(light(DirectionalLight{{0, -1, 0}, {1, 1, 1}}));
    const RenderResult r = render(s);
    EXPECT_GT(r.counters.at("triangles_clipped"), 10);
    int full = 0;
    for (float v : r.aovs.at("coverage").data())
        full += v == 1.0f ? 1 : 0;
    EXPECT_EQ(full, 37 * 29);
    EXPECT_EQ(r.counters.at("fragments_rasterized"), 37 * 29);
}

} // namespace
} // namespace cl
