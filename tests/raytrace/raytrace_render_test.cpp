// The raytrace method end to end: determinism across thread counts, counters, NaN
// accounting, recursion depth semantics (scenes/stress/STIFF-CASES.md RT-10), camera conventions, AOVs,
// knobs, passes and unsupported scenes.

#include "core/base/parallel.h"
#include "core/raytrace/whitted.h"
#include "tests/analytic/calibration_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <numbers>

namespace cl {
namespace {

using namespace cl::testing;

RenderResult render(const Scene& s, std::map<std::string, std::string> knobs = {}) {
    Options o;
    for (const auto& [k, v] : knobs)
        o.values[k] = SettingValue{v, {}};
    RaytraceMethod m;
    auto r = m.render(s, o);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : RenderResult{};
}

bool bit_identical(const Image& a, const Image& b) {
    return a.same_shape(b) &&
           std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

/// Everything at once: spheres (glass, mirror, phong), a transformed box, a triangle mesh,
/// CSG, an area light with soft shadows, a spot, anti-aliasing.
Scene busy_scene() {
    Scene s = lambert_point();
    s.image = {48, 40, 4};
    s.camera.position = {0, 1.2, 2.5};
    s.camera.look_at = {0, 0.3, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 55;
    s.world.ambient = {0.02, 0.02, 0.02};
    s.world.background = {0.05, 0.07, 0.1};
    s.materials.push_back(make_material("glass", Glass{1.5, {1, 0.95, 0.9}}));
    s.materials.push_back(make_material("chrome", Mirror{{0.9, 0.8, 0.7}}));
    s.materials.push_back(make_material("plastic", Phong{{0.2, 0.4, 0.7}, {0.5, 0.5, 0.5}, 60}));
    s.materials.push_back(
        make_material("metal", CookTorrance{{0.1, 0.1, 0.1}, {1, 1, 1}, 0.4, 2.5}));
    s.materials.push_back(make_material("clay", OrenNayar{{0.6, 0.5, 0.4}, 0.5}));
    s.objects.push_back(make_object(Sphere{{-0.5, 0.35, 0}, 0.35, 64}, "glass", 1));
    s.objects.push_back(make_object(Sphere{{0.5, 0.3, -0.2}, 0.3, 64}, "chrome", 2));
    s.objects.push_back(make_object(Sphere{{0.0, 0.2, 0.5}, 0.2, 64}, "plastic", 3));
    Object box = make_object(Box{{-0.15, 0, -0.15}, {0.15, 0.3, 0.15}}, "clay", 5);
    box.transform.rotate = {0, 30, 0};
    box.transform.translate = {0.1, 0, -0.7};
    s.objects.push_back(box);
    auto mesh = std::make_shared<TriangleMesh>();
    mesh->positions = {{-0.9f, 0.0f, -0.6f}, {-0.6f, 0.0f, -0.9f}, {-0.75f, 0.5f, -0.75f}};
    mesh->indices = {0, 1, 2};
    s.objects.push_back(make_object(Mesh{"", "", false, mesh}, "metal", 4));
    auto a = std::make_shared<CsgNode>();
    a->shape = Sphere{{0.8, 0.15, 0.4}, 0.15, 64};
    auto b = std::make_shared<CsgNode>();
    b->shape = Box{{0.7, 0.1, 0.3}, {0.9, 0.4, 0.5}};
    s.objects.push_back(make_object(Csg{CsgOp::difference, a, b}, "clay", 5));
    s.lights.push_back(
        make_light(AreaLight{{0, 1.8, 0}, {0.6, 0, 0}, {0, 0, 0.6}, {3, 3, 3}}, "panel"));
    s.lights.push_back(
        make_light(SpotLight{{1, 1.5, 1}, normalize(Vec3{-1, -1.5, -1}), {2, 2, 2}, 25, 0.3}));
    return s;
}

TEST(Raytrace, BitIdenticalForOneAndTwoThreads) {
    const Scene s = busy_scene();
    set_thread_count(1);
    const RenderResult one = render(s);
    set_thread_count(2);
    const RenderResult two = render(s);
    set_thread_count(0);
    ASSERT_FALSE(one.image.empty());
    EXPECT_TRUE(bit_identical(one.image, two.image));
    for (const auto& [name, img] : one.aovs)
        EXPECT_TRUE(bit_identical(img, two.aovs.at(name))) << name;
    EXPECT_EQ(one.counters, two.counters);
    // The busy scene exercises every ray kind.
    for (const char* k : {"rays_camera", "rays_shadow", "rays_reflection", "rays_refraction"})
        EXPECT_GT(one.counters.at(k), 0) << k;
    EXPECT_EQ(one.counters.at("nan_samples"), 0);
    EXPECT_EQ(one.counters.at("triangles"), 1);
    EXPECT_TRUE(one.aovs.count("shadow:panel"));
    EXPECT_TRUE(one.aovs.count("shadow:key"));
    EXPECT_TRUE(one.aovs.count("shadow:2")); // the unnamed spot, by its index
}

TEST(Raytrace, CountersOnTheLambertPlane) {
    const RenderResult r = render(lambert_point());
    EXPECT_EQ(r.counters.at("rays_camera"), 64 * 64);
    EXPECT_EQ(r.counters.at("rays_shadow"), 64 * 64); // every pixel sees the floor, one light
    EXPECT_EQ(r.counters.at("rays_reflection"), 0);
    EXPECT_EQ(r.counters.at("max_depth_reached"), 0);
    EXPECT_EQ(r.settings.at("depth"), "8");
    EXPECT_EQ(r.settings.at("light_samples"), "16");
    EXPECT_EQ(r.settings.at("samples"), "1");
    const RenderResult aa = render(lambert_point(), {{"samples", "4"}});
    EXPECT_EQ(aa.counters.at("rays_camera"), 4 * 64 * 64);
}

TEST(Raytrace, NaNIsCountedAndKeptInTheImage) {
    Scene s = lambert_point();
    std::get<Lambert>(s.materials[0].model).albedo.y = std::nan("");
    const RenderResult r = render(s);
    EXPECT_EQ(r.counters.at("nan_samples"), 64 * 64);
    EXPECT_EQ(r.image.nan_count(), 64 * 64); // the green channel of every pixel, not repaired
    EXPECT_FALSE(std::isnan(r.image.at(5, 5, 0)));
}

TEST(RaytraceRT10, FacingEmissiveMirrorsTruncateAtTheDepthCap) {
    // L_e = 1 on both mirrors, reflectance rho: L_d = (1 - rho^(d+1))/(1 - rho).
    auto scene = [](double rho) {
        Scene s;
        s.image = {1, 1, 1};
        s.camera.type = CameraType::orthographic;
        s.camera.position = {0, 0, 0};
        s.camera.look_at = {0, 0, -1};
        s.camera.height = 0.5;
        s.materials.push_back(make_material("m", Mirror{Rgb(rho)}, Rgb(1.0)));
        s.objects.push_back(
            make_object(Quad{{0, 0, -1}, {4, 0, 0}, {0, 4, 0}}, "m", 0));                // faces +Z
        s.objects.push_back(make_object(Quad{{0, 0, 1}, {0, 4, 0}, {4, 0, 0}}, "m", 0)); // faces -Z
        return s;
    };
    struct Row {
        double rho;
        int d;
        double expect;
    };
    for (const Row& row : {Row{0.5, 5, 1.96875}, Row{0.9, 5, 4.68559}, Row{0.9, 50, 9.95362},
                           Row{0.99, 10, 10.466}}) {
        const RenderResult r = render(scene(row.rho), {{"depth", std::to_string(row.d)}});
        const double exact = (1 - std::pow(row.rho, row.d + 1)) / (1 - row.rho);
        EXPECT_NEAR(exact, row.expect, 1e-3 * row.expect); // the doc's rounded value
        EXPECT_NEAR(r.image.at(0, 0, 0), exact, 1e-6 * exact)
            << row.rho << " " << row.d; // float image
        EXPECT_EQ(r.counters.at("max_depth_reached"), 1);
        EXPECT_EQ(r.counters.at("rays_reflection"), row.d);
    }
}

TEST(RaytraceRT10, GlassSphereInAWhiteFurnace) {
    // Central pixel at normal incidence: L_d = R + T (1 - R^(d-1)), R = 0.04, T = 0.96.
    Scene s;
    s.image = {1, 1, 1};
    s.camera.type = CameraType::orthographic;
    s.camera.look_at = {0, 0, -1};
    s.camera.height = 0.1;
    s.world.background = {1, 1, 1};
    s.materials.push_back(make_material("g", Glass{1.5, {1, 1, 1}}));
    s.objects.push_back(make_object(Sphere{{0, 0, -5}, 1.0, 64}, "g", 0));
    for (int d : {2, 3, 5, 8}) {
        const RenderResult r = render(s, {{"depth", std::to_string(d)}});
        const double exact = 0.04 + 0.96 * (1 - std::pow(0.04, d - 1));
        EXPECT_NEAR(r.image.at(0, 0, 0), exact, 2e-7) << d; // float image + float ray
        EXPECT_LE(r.image.at(0, 0, 0), 1.0f) << "energy is never created";
    }
    EXPECT_NEAR(0.04 + 0.96 * (1 - 0.04), 0.9616, 1e-12); // the doc's d = 2 value
}

TEST(RaytraceRT10, MirrorSphereWithReflectanceOneIsInvisible) {
    Scene s;
    s.image = {16, 16, 1};
    s.camera.position = {0, 0, 3};
    s.camera.fov = 40;
    s.world.background = {0.25, 0.5, 1.0};
    s.materials.push_back(make_material("m", Mirror{{1, 1, 1}}));
    s.objects.push_back(make_object(Sphere{{0, 0, 0}, 1.0, 64}, "m", 0));
    const RenderResult r = render(s);
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x)
            ASSERT_EQ(r.image.rgb(x, y), Vec3f(0.25f, 0.5f, 1.0f)) << x << "," << y;
    EXPECT_GT(r.counters.at("rays_reflection"), 0);
}

TEST(Raytrace, CameraConventionsThroughTheDepthAov) {
    // Perspective: a plane z = -2 facing the camera; pixel (i, j) centre ray direction
    // (x, y, -1) with x = (2(i+1/2)/W - 1) tan(fov/2) W/H, y = (1 - 2(j+1/2)/H) tan(fov/2).
    Scene s;
    s.image = {8, 4, 1};
    s.camera.position = {0, 0, 0};
    s.camera.look_at = {0, 0, -1};
    s.camera.fov = 60;
    s.materials.push_back(make_material("m", Lambert{}));
    s.objects.push_back(make_object(Quad{{0, 0, -2}, {100, 0, 0}, {0, 100, 0}}, "m", 0));
    const RenderResult r = render(s);
    const double th = std::tan(30 * std::numbers::pi / 180);
    for (int j = 0; j < 4; ++j)
        for (int i = 0; i < 8; ++i) {
            const double x = (2 * (i + 0.5) / 8 - 1) * th * 2, y = (1 - 2 * (j + 0.5) / 4) * th;
            const double dist = 2 * std::sqrt(x * x + y * y + 1);
            EXPECT_NEAR(r.aovs.at("depth").at(i, j, 0), dist, 1e-6 * dist) << i << "," << j;
        }
    EXPECT_EQ(r.aovs.at("coverage").at(3, 2, 0), 1.0f);
    EXPECT_EQ(r.aovs.at("normal").rgb(0, 0), Vec3f(0, 0, 1));
    // Orthographic: every ray parallel; the depth is the plane distance, the top row is +y.
    s.camera.type = CameraType::orthographic;
    s.camera.height = 2;
    s.objects[0].shape = Quad{{0, 0.5, -2}, {100, 0, 0}, {0, 1, 0}}; // covers y in [0, 1] only
    const RenderResult o = render(s);
    EXPECT_EQ(o.aovs.at("coverage").at(0, 0, 0), 1.0f); // rows 0-1: y = 0.75, 0.25
    EXPECT_EQ(o.aovs.at("coverage").at(0, 1, 0), 1.0f);
    EXPECT_EQ(o.aovs.at("coverage").at(0, 2, 0), 0.0f); // rows 2-3: y < 0
    EXPECT_NEAR(o.aovs.at("depth").at(0, 0, 0), 2.0, 1e-6);
    EXPECT_EQ(o.aovs.at("depth").at(0, 3, 0), 0.0f); // no hit
}

TEST(Raytrace, FarPlaneClipsCameraRays) {
    Scene s = lambert_point();
    s.camera.far = 1.5; // the floor is 2 m below the eye
    const RenderResult r = render(s);
    EXPECT_EQ(r.aovs.at("coverage").at(32, 32, 0), 0.0f);
    EXPECT_EQ(r.image.rgb(32, 32), Vec3f(0, 0, 0));
}

TEST(Raytrace, ShadowMaskAov) {
    Scene s = lambert_point();
    s.lights[0].shape = PointLight{{0, 1.5, 0}, {5, 5, 5}};
    s.objects.push_back(make_object(Sphere{{0.3, 0.5, 0}, 0.2, 64}, "floor", 0));
    const RenderResult r = render(s);
    const Image& m = r.aovs.at("shadow:key");
    // The shadow of the sphere: the light (0,1.5,0) through the centre (0.3,0.5,0) meets the
    // floor at x = 0.3 * 1.5/1.0 = 0.45, i.e. column 32 + 0.45/0.029145 = 47.4.
    int lit = 0, dark = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            (m.at(x, y, 0) == 1.0f ? lit : dark) += 1;
    EXPECT_GT(dark, 0);
    EXPECT_GT(lit, dark);
    EXPECT_EQ(m.at(5, 5, 0), 1.0f);
    // Shadowed floor pixels are black (one light, no ambient).
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            if (m.at(x, y, 0) == 0.0f && r.aovs.at("depth").at(x, y, 0) > 1.9f) {
                EXPECT_EQ(r.image.rgb(x, y), Vec3f(0, 0, 0)) << x << "," << y;
            }
}

TEST(Raytrace, AreaLightSoftShadowAndLightSamplesKnob) {
    Scene s = lambert_point();
    s.lights[0].shape = AreaLight{{0, 1.5, 0}, {0.5, 0, 0}, {0, 0, 0.5}, {10, 10, 10}};
    ASSERT_LT(
        cross(std::get<AreaLight>(s.lights[0].shape).u, std::get<AreaLight>(s.lights[0].shape).v).y,
        0);
    s.objects.push_back(make_object(Sphere{{0, 0.6, 0}, 0.2, 64}, "floor", 0));
    const RenderResult r = render(s, {{"light_samples", "64"}});
    EXPECT_EQ(r.settings.at("light_samples"), "64");
    const Image& m = r.aovs.at("shadow:key");
    int partial = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            partial += (m.at(x, y, 0) > 0.0f && m.at(x, y, 0) < 1.0f) ? 1 : 0;
    EXPECT_GT(partial, 0) << "a penumbra";
    EXPECT_EQ(r.counters.at("rays_shadow"), 64.0 * 64 * 64); // every pixel, 64 samples
}

TEST(Raytrace, EmissionIsOneSided) {
    Scene s = mirror_emitter();
    s.objects[1].shape = Quad{{-1, 0, 4}, {4, 0, 0}, {0, 6, 0}}; // emitter now faces +Z, away
    const RenderResult r = render(s);
    EXPECT_EQ(r.image.rgb(32, 31), Vec3f(0, 0, 0)); // the mirror shows the emitter's back: black
}

TEST(Raytrace, PhongExponentExtremesRenderWithoutNaN) {
    for (double h : {0.0, 1.0, 1e4, 1e6}) {
        Scene s = lambert_point();
        s.materials[0].model = Phong{{0.5, 0.5, 0.5}, {1, 1, 1}, h};
        s.world.ambient = {0.1, 0.1, 0.1};
        const RenderResult r = render(s);
        EXPECT_EQ(r.counters.at("nan_samples"), 0) << h;
        EXPECT_EQ(r.counters.at("inf_samples"), 0) << h;
    }
}

TEST(Raytrace, KnobErrors) {
    RaytraceMethod m;
    Options o;
    o.values["bounces"] = {"4", {}};
    EXPECT_FALSE(m.render(lambert_point(), o).has_value());
    o.values.clear();
    o.values["depth"] = {"deep", {}};
    EXPECT_FALSE(m.render(lambert_point(), o).has_value());
    o.values.clear();
    o.values["samples"] = {"scene", {}};
    EXPECT_TRUE(m.render(lambert_point(), o).has_value());
    EXPECT_EQ(m.knobs().size(), 4u); // depth, samples, light_samples, precision
}

TEST(Raytrace, PassesFollowTheScene) {
    RaytraceMethod m;
    auto find = [](const std::vector<Pass>& ps, const std::string& n) {
        for (const auto& p : ps)
            if (p.name == n) return p;
        ADD_FAILURE() << "no pass " << n;
        return Pass{};
    };
    const auto lp = m.passes(lambert_point());
    EXPECT_TRUE(find(lp, "camera rays").needed);
    EXPECT_TRUE(find(lp, "shadow rays").needed);
    EXPECT_FALSE(find(lp, "reflection/refraction recursion").needed);
    EXPECT_FALSE(find(lp, "area light sampling").needed);
    EXPECT_FALSE(find(lp, "texture sampling").needed);
    EXPECT_FALSE(find(lp, "anti-aliasing").needed);
    for (const auto& p : lp)
        EXPECT_FALSE(p.reason.empty()) << p.name;

    const auto me = m.passes(mirror_emitter());
    EXPECT_FALSE(find(me, "shadow rays").needed);
    EXPECT_EQ(find(me, "shadow rays").reason, "the scene has no lights");
    EXPECT_TRUE(find(me, "reflection/refraction recursion").needed);

    Scene noshadow = lambert_point();
    noshadow.lights[0].shadows = false;
    EXPECT_FALSE(find(m.passes(noshadow), "shadow rays").needed);
    const auto busy = m.passes(busy_scene());
    EXPECT_TRUE(find(busy, "area light sampling").needed);
    EXPECT_TRUE(find(busy, "anti-aliasing").needed);
    EXPECT_TRUE(find(busy, "CSG interval classification").needed);
}

TEST(Raytrace, TexturedMaterialsAreSupportedAndAMissingFileIsADiagnostic) {
    // Textures are sampled now (raytrace_texture_test.cpp); a file that is not there fails the
    // render with the texture's Diagnostic, never silently untextured.
    RaytraceMethod m;
    Scene s = lambert_point();
    s.materials[0].texture = TextureRef{"textures/checker.png", "textures/checker.png", {}};
    EXPECT_TRUE(m.unsupported(s).empty());
    auto r = m.render(s, {});
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("texture"), std::string::npos);
}

} // namespace
} // namespace cl
