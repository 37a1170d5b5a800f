// The radiosity method end to end: the furnace box scene against B = E/(1 - rho) through the
// row-sum bracket, direct light through the first gather, an area light as an emitting patch
// against C-11, triangle meshes, subdivision, determinism, counters and bad input; the
// direct = gather / patches split and the bounces knob (radiosity.cpp parameter block).

#include "core/base/parallel.h"
#include "core/radiosity/hemicube.h"
#include "core/radiosity/radiosity.h"
#include "core/scene/loader.h"
#include "tests/radiosity/howell.h"
#include "tests/radiosity/radiosity_test_util.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <numbers>

namespace cl {
namespace {

using namespace cl::testing;

Expected<RenderResult> try_render(const Scene& s, std::map<std::string, std::string> knobs) {
    return RadiosityMethod{}.render(s, radiosity_test::options_of(knobs));
}

RenderResult render(const Scene& s, const std::map<std::string, std::string>& knobs) {
    return radiosity_test::render_with(RadiosityMethod{}, s, knobs);
}

using radiosity_test::from_text;
using radiosity_test::load;

std::map<std::string, std::string> scene_settings(const Scene& s) {
    std::map<std::string, std::string> k;
    if (auto it = s.check.settings.find("radiosity"); it != s.check.settings.end())
        for (const auto& [name, v] : it->second)
            k[name] = v.text;
    return k;
}

// ---- the furnace box ------------------------------------------------------------------
// With uniform emission e and albedo rho and numerical form factors whose row sums lie in
// [s_min, s_max], the exact discrete solution is B = sum_k (rho F)^k e 1, and
// (rho s_min)^k <= (rho F)^k 1 <= (rho s_max)^k componentwise (F >= 0), so
//     e / (1 - rho s_min) <= B <= e / (1 - rho s_max),
// and Gouraud interpolation (a convex combination) stays inside. The solver adds at most
// tol e / (1 - rho s_max) (its residual bound with ||(I - rho F)^-1||_inf <= 1/(1 - rho s_max)),
// the float image 2^-24 relative. Displayed radiance is B / pi, e = pi L_e.
TEST(FurnaceBox, EveryPixelInsideTheRowSumBracket) {
    const Scene s = load("scenes/radiosity/furnace-box.toml");
    const RenderResult r = render(s, scene_settings(s));
    const double rho = 0.9, le = 0.1, tol = 1e-9;
    const double smin = r.counters.at("row_sum_min"), smax = r.counters.at("row_sum_max");
    std::printf("furnace-box: %g patches, row sums [%.6f, %.6f], reciprocity %.2e, %g sweeps, "
                "residual %.2e, radius bound %.6f estimate %.6f, form factors %.3f s\n",
                r.counters.at("patches"), smin, smax, r.counters.at("reciprocity_error"),
                r.counters.at("solver_iterations"), r.counters.at("final_residual"),
                r.counters.at("spectral_radius_bound"), r.counters.at("spectral_radius_estimate"),
                r.counters.at("form_factor_seconds"));
    ASSERT_LT(rho * smax, 1.0);
    const double float_rounding = 6e-8;
    const double lo = le / (1 - rho * smin) * (1 - float_rounding) - tol * le / (1 - rho * smax);
    const double hi = le / (1 - rho * smax) * (1 + float_rounding) + tol * le / (1 - rho * smax);
    // The bracket is narrow enough to mean something: within the scene's 1.5% of the closed
    // form L_e / (1 - rho) = 1 (RAD-5: row sums within 1e-3).
    EXPECT_GT(lo, 1.0 - 1.5e-2);
    EXPECT_LT(hi, 1.0 + 1.5e-2);
    int outside = 0, brighter_outside = 0;
    for (int y = 0; y < s.image.height; ++y)
        for (int x = 0; x < s.image.width; ++x)
            for (int c = 0; c < 3; ++c) {
                const double v = r.image.at(x, y, c);
                outside += (v >= lo && v <= hi) ? 0 : 1;
                // Can fail: 2% brighter emission scales B by 1.02, past the bracket.
                const double b = 1.02 * v;
                brighter_outside += (b >= lo && b <= hi) ? 0 : 1;
            }
    EXPECT_EQ(outside, 0);
    EXPECT_EQ(brighter_outside, 3 * s.image.width * s.image.height);
    EXPECT_EQ(r.counters.at("nan_samples"), 0.0);
    // RAD-5: row sums within 1e-3 and reciprocity within 1%. Measured: row sums in
    // [1 + 8e-5, 1 + 4.7e-4] (each receiver point's contour values over all polygons tile its
    // hemisphere exactly, but near pairs use a finer point set than the rest of the row) and
    // reciprocity 4.6e-3 (near pairs refined 16x, radiosity.cpp). Can fail: the ray-cast
    // factors of the same box at 4 points miss the row-sum bound (measured 0.981: the disk
    // kernel underestimates touching pairs).
    EXPECT_NEAR(smin, 1.0, 1e-3);
    EXPECT_NEAR(smax, 1.0, 1e-3);
    EXPECT_LT(r.counters.at("reciprocity_error"), 1e-2);
    {
        auto rk = scene_settings(s);
        rk["form_factor"] = "raycast";
        rk["samples"] = "4";
        const RenderResult rc = render(s, rk);
        std::printf("raycast furnace-box: row sums [%.6f, %.6f], reciprocity %.2e\n",
                    rc.counters.at("row_sum_min"), rc.counters.at("row_sum_max"),
                    rc.counters.at("reciprocity_error"));
        EXPECT_GT(std::fabs(rc.counters.at("row_sum_max") - 1.0), 1e-3);
    }
}

TEST(FurnaceBox, SameBitsForOneAndTwoThreads) {
    const Scene s = load("scenes/radiosity/furnace-box.toml");
    auto k = scene_settings(s);
    k["patch_size"] = "1";
    set_thread_count(1);
    const RenderResult a = render(s, k);
    set_thread_count(2);
    const RenderResult b = render(s, k);
    set_thread_count(0);
    ASSERT_EQ(a.image.data().size(), b.image.data().size());
    EXPECT_EQ(std::memcmp(a.image.data().data(), b.image.data().data(),
                          a.image.data().size() * sizeof(float)),
              0);
}

TEST(FurnaceBox, EverySolverAgreesOnTheDiscreteSystem) {
    // Same mesh and form factors, so the four answers differ only by their residuals:
    // |B - B_direct| <= 2 tol e / (1 - rho s_max) relative to B ~ e/(1 - rho): with
    // tol = 1e-9, ~2e-8, below the float image rounding, so 1e-6 relative (float rounding of
    // a few ulps and the Southwell ambient term, which is O(residual)) holds; a 1% change fails.
    const Scene s = load("scenes/radiosity/furnace-box.toml");
    auto k = scene_settings(s);
    k["patch_size"] = "1";
    k["solver"] = "direct";
    const RenderResult ref = render(s, k);
    for (const char* solver : {"jacobi", "gauss-seidel", "southwell"}) {
        k["solver"] = solver;
        const RenderResult r = render(s, k);
        double worst = 0.0;
        for (size_t i = 0; i < ref.image.data().size(); ++i)
            worst =
                std::max(worst, std::fabs(double(r.image.data()[i]) / ref.image.data()[i] - 1.0));
        EXPECT_LT(worst, 1e-6) << solver;
        EXPECT_GT(std::fabs(1.01 * r.image.at(0, 0, 0) / ref.image.at(0, 0, 0) - 1.0),
                  1e-6); // can fail
        std::printf("%s: %g iterations, rate %.6f\n", solver, r.counters.at("solver_iterations"),
                    r.counters.at("convergence_rate"));
    }
}

// ---- direct light through the first gather ------------------------------------------------

const char* directional_floor = R"(
format = 1
name = "floor"
[image]
width = 16
height = 16
[camera]
position = [0.0, 3.0, 0.01]
look_at = [0.0, 0.0, 0.0]
fov = 30.0
[material.grey]
type = "lambert"
albedo = [0.5, 0.4, 0.3]
[[light]]
type = "directional"
direction = [0.0, -0.8, -0.6]
irradiance = [2.0, 2.0, 2.0]
[[object]]
type = "quad"
material = "grey"
position = [0.0, 0.0, 0.0]
u = [0.0, 0.0, 4.0]
v = [4.0, 0.0, 0.0]
)";

TEST(FirstGather, DirectionalLightOnAFloorIsRhoEcosOverPi) {
    // One quad alone: F = 0 (no other patch), so B = rho H with H = E cos(theta) = 2 * 0.8 at
    // every point, displayed B / pi. Exact up to float rounding of the image (2^-24) and of
    // the light direction (normalised by the loader in double): 1e-6 relative; a 1% brighter
    // light fails it.
    const Scene s = from_text(directional_floor);
    for (const char* display : {"gouraud", "flat"}) {
        const RenderResult r = render(s, {{"display", display}, {"patch_size", "1"}});
        const Rgb expect = Rgb(0.5, 0.4, 0.3) * (2.0 * 0.8 / std::numbers::pi);
        for (int c = 0; c < 3; ++c) {
            const double v = r.image.at(8, 8, c);
            EXPECT_NEAR(v / expect[c], 1.0, 1e-6) << display;
            EXPECT_GT(std::fabs(v / (1.01 * expect[c]) - 1.0), 1e-6); // can fail
        }
        EXPECT_GT(r.counters.at("rays_shadow"), 0.0);
    }
}

TEST(FirstGather, TriangleMeshFloorGivesTheSameAnswer) {
    // The same floor as a two-triangle mesh: exercises triangle meshing, Embree primitive
    // lookup and barycentric Gouraud; same exact value and tolerance.
    Scene s = from_text(directional_floor);
    auto mesh = std::make_shared<TriangleMesh>();
    mesh->positions = {{-2, 0, -2}, {2, 0, -2}, {2, 0, 2}, {-2, 0, 2}};
    mesh->indices = {0, 3, 2, 0, 2, 1}; // counter-clockwise seen from +y
    Object o = s.objects[0];
    o.shape = Mesh{"floor.obj", {}, false, mesh};
    s.objects[0] = o;
    // direct = patches goes through the triangle lattices' Gouraud vertices, pooled across
    // the two coplanar triangles (radiosity.cpp): uniform B must stay uniform through it.
    for (const char* direct : {"gather", "patches"}) {
        const RenderResult r = render(s, {{"patch_size", "0.7"}, {"direct", direct}});
        const double expect = 0.5 * 2.0 * 0.8 / std::numbers::pi;
        for (int y = 2; y < 14; y += 3)
            for (int x = 2; x < 14; x += 3)
                EXPECT_NEAR(r.image.at(x, y, 0) / expect, 1.0, 1e-6) << x << "," << y << direct;
        EXPECT_GT(r.counters.at("patches"), 2.0);
    }
}

// ---- an area light is an emitting patch ------------------------------------------------------

const char* area_over_floor = R"(
format = 1
name = "area"
[image]
width = 8
height = 8
[camera]
position = [0.5, 3.0, 0.51]
look_at = [0.5, 0.0, 0.5]
fov = 10.0
[material.grey]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[[light]]
type = "area"
position = [0.5, 1.0, 0.5]
u = [1.0, 0.0, 0.0]
v = [0.0, 0.0, 1.0]
radiance = [3.0, 3.0, 3.0]
[[object]]
type = "quad"
material = "grey"
position = [0.5, 0.0, 0.5]
u = [0.0, 0.0, 1.0]
v = [1.0, 0.0, 0.0]
)";

TEST(AreaLight, UnitSquareUnderAUnitSquareLightMatchesC11) {
    // Floor and light are opposed unit squares at separation 1 (one patch each, flat):
    // B_floor = rho * pi L * F(C-11, 1, 1, 1), displayed rho L F. The light patch is not
    // geometry (as in raytrace), so the camera above it sees the floor through it. Tolerance:
    // the analytic midpoint error at 1024 points (5e-4, radiosity_form_factor_test.cpp); a 1%
    // brighter light fails.
    const Scene s = from_text(area_over_floor);
    const RenderResult r = render(s, {{"form_factor", "analytic"},
                                      {"samples", "1024"},
                                      {"patch_size", "2"},
                                      {"display", "flat"},
                                      {"direct", "patches"}});
    const double expect = 0.5 * 3.0 * double(howell_c11(1, 1, 1));
    EXPECT_NEAR(r.image.at(4, 4, 0) / expect, 1.0, 5e-4);
    EXPECT_GT(std::fabs(r.image.at(4, 4, 0) / (1.01 * expect) - 1.0), 5e-4); // can fail
    EXPECT_EQ(r.counters.at("patches"), 2.0);
}

TEST(AreaLight, RaycastFormFactorsWithinTheirKernelBias) {
    // The ray-cast kernel's bias at separation 1 with n points: ~ (1/n)/pi relative (the disk
    // regularisation, radiosity_form_factor_test.cpp): 2e-3 allowed at 256 points.
    const Scene s = from_text(area_over_floor);
    const RenderResult r = render(
        s, {{"samples", "256"}, {"patch_size", "2"}, {"display", "flat"}, {"direct", "patches"}});
    const double expect = 0.5 * 3.0 * double(howell_c11(1, 1, 1));
    EXPECT_NEAR(r.image.at(4, 4, 0) / expect, 1.0, 2e-3);
    EXPECT_GT(std::fabs(r.image.at(4, 4, 0) / (1.01 * expect) - 1.0), 2e-3); // can fail
}

TEST(AreaLight, ABlockerBetweenShadowsTheFloorForEveryFormFactorMethod) {
    // A 3 x 3 m quad halfway between floor and light hides the light from every floor point:
    // F = 0 exactly (Embree shadow rays for raycast / analytic, the item buffer's depth test
    // for the hemicube), so the floor shows black; without the blocker it is lit (can fail).
    Scene s = from_text(area_over_floor);
    Object blocker = s.objects[0];
    blocker.shape = Quad{{0.5, 0.5, 0.5}, {0, 0, 3}, {3, 0, 0}};
    s.objects.push_back(blocker);
    // Camera under the blocker, looking at the floor's centre from the side.
    s.camera.position = {0.5, 0.2, 3.0};
    s.camera.look_at = {0.5, 0.0, 0.5};
    Scene open_scene = from_text(area_over_floor);
    open_scene.camera = s.camera;
    for (const char* ff : {"raycast", "analytic", "hemicube"}) {
        const RenderResult r = render(s, {{"form_factor", ff},
                                          {"patch_size", "2"},
                                          {"hemicube_res", "64"},
                                          {"display", "flat"},
                                          {"direct", "patches"}});
        EXPECT_EQ(r.image.at(4, 4, 0), 0.0f) << ff;
        const RenderResult open = render(open_scene, {{"form_factor", ff},
                                                      {"patch_size", "2"},
                                                      {"hemicube_res", "64"},
                                                      {"display", "flat"},
                                                      {"direct", "patches"}});
        EXPECT_GT(open.image.at(4, 4, 0), 0.1f) << ff;
    }
}

// ---- subdivision pass, display knobs ---------------------------------------------------------

TEST(Subdivision, SplitsWhereAShadowMakesAGradient) {
    // A point light over a floor with a box casting a shadow: the second pass splits the
    // patches along the shadow edge (relative step > 0.1) and only those.
    Scene s = from_text(R"(
format = 1
name = "shadow"
[image]
width = 16
height = 16
[camera]
position = [0.0, 4.0, 0.01]
look_at = [0.0, 0.0, 0.0]
fov = 50.0
[material.grey]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[[light]]
type = "point"
position = [0.0, 2.0, 0.0]
intensity = [5.0, 5.0, 5.0]
[[object]]
type = "quad"
material = "grey"
position = [0.0, 0.0, 0.0]
u = [0.0, 0.0, 4.0]
v = [4.0, 0.0, 0.0]
[[object]]
type = "box"
material = "grey"
min = [0.2, 0.5, -0.3]
max = [0.8, 0.6, 0.3]
)");
    const RenderResult off = render(s, {{"patch_size", "0.5"}, {"samples", "4"}});
    const RenderResult on =
        render(s, {{"patch_size", "0.5"}, {"samples", "4"}, {"subdivide", "on"}});
    EXPECT_EQ(off.counters.at("elements"), off.counters.at("patches"));
    const double split = on.counters.at("elements_subdivided");
    EXPECT_GT(split, 0.0);
    EXPECT_LT(split, on.counters.at("patches"));
    EXPECT_EQ(on.counters.at("elements"), on.counters.at("patches") + 3 * split);
    EXPECT_EQ(on.counters.at("nan_samples"), 0.0);
}

// ---- bad input and reports -----------------------------------------------------------------

TEST(FurnaceBox, HemicubeRowSumsAndBracket) {
    // In a closed box every hemicube pixel sees some patch, so each row sums to the delta
    // form-factor table's total (1 minus its discretisation; radiosity_form_factor_test.cpp
    // bounds it). RAD-5 asks for row sums within 1e-3; the bracket argument of the analytic
    // test then holds with these row sums.
    const Scene s = load("scenes/radiosity/furnace-box.toml");
    auto k = scene_settings(s);
    k["form_factor"] = "hemicube";
    k["hemicube_res"] = "64";
    k["samples"] = "1";
    const RenderResult r = render(s, k);
    const double smin = r.counters.at("row_sum_min"), smax = r.counters.at("row_sum_max");
    std::printf("hemicube 64: row sums [%.6f, %.6f], reciprocity %.2e\n", smin, smax,
                r.counters.at("reciprocity_error"));
    EXPECT_NEAR(smin, 1.0, 1e-3);
    EXPECT_NEAR(smax, 1.0, 1e-3);
    // Can fail: an 8-pixel hemicube's table (the row sum in a closed box) is off by ~8e-3.
    EXPECT_GT(std::fabs(radiosity::Hemicube(8).table_sum() - 1.0), 1e-3);
    const double rho = 0.9, le = 0.1, slack = 1e-6; // solver tol 1e-9 and float rounding
    const double lo = le / (1 - rho * smin) - slack, hi = le / (1 - rho * smax) + slack;
    for (int y = 0; y < s.image.height; ++y)
        for (int x = 0; x < s.image.width; ++x) {
            EXPECT_GE(r.image.at(x, y, 0), lo);
            EXPECT_LE(r.image.at(x, y, 0), hi);
            EXPECT_GT(1.02 * r.image.at(x, y, 0), hi); // can fail: 2% brighter
        }
}

TEST(BadInput, HemicubeResolutionOutOfRangeAtTheKnob) {
    const Scene s = from_text(directional_floor);
    auto r = try_render(s, {{"form_factor", "hemicube"}, {"hemicube_res", "2"}});
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(r.error().loc.file, "cli");
}

TEST(BadInput, UnknownKnobAndOutOfRangeValues) {
    const Scene s = from_text(directional_floor);
    EXPECT_FALSE(try_render(s, {{"patchsize", "1"}}).has_value());
    EXPECT_FALSE(try_render(s, {{"solver", "sor"}}).has_value());
    EXPECT_FALSE(try_render(s, {{"tolerance", "0"}}).has_value());
    auto huge = try_render(s, {{"patch_size", "0.001"}}); // 4000^2 patches: refused, not allocated
    ASSERT_FALSE(huge.has_value());
    EXPECT_NE(huge.error().message.find("GiB"), std::string::npos);
}

TEST(BadInput, AlbedoOneClosedBoxIsReportedSingular) {
    // RAD-9 through the method: rho = 1 and emission in a closed box. With numerical form
    // factors the row sums are not exactly 1, so the system is barely nonsingular or barely
    // divergent; either way no finite answer within max_iterations: reported, not returned.
    Scene s = load("scenes/radiosity/furnace-box.toml");
    s.materials[0].model = Lambert{{1.0, 1.0, 1.0}};
    auto k = scene_settings(s);
    k["patch_size"] = "1";
    for (const char* solver : {"jacobi", "gauss-seidel", "southwell", "direct"}) {
        k["solver"] = solver;
        auto r = try_render(s, k);
        if (r.has_value()) {
            // Only acceptable if the discrete system really is nonsingular: then the answer
            // is huge (1 / (1 - s_max)), finite, and the counters say how stiff it was.
            EXPECT_GT(r->counters.at("spectral_radius_estimate"), 0.999) << solver;
            continue;
        }
        std::printf("%s: %s\n", solver, r.error().message.c_str());
        EXPECT_NE(r.error().message.find("did not converge"), std::string::npos) << solver;
    }
}

TEST(Unsupported, NonLambertSpheresAndBackground) {
    Scene s = from_text(directional_floor);
    RadiosityMethod m;
    EXPECT_TRUE(m.unsupported(s).empty());
    s.materials[0].model = Phong{};
    s.objects.push_back(s.objects[0]);
    s.objects.back().shape = Sphere{};
    s.world.background = {1, 1, 1};
    EXPECT_EQ(m.unsupported(s).size(), 3u);
    EXPECT_FALSE(try_render(s, {}).has_value());
}

TEST(Unsupported, TexturedLambertIsRefused) {
    // A patch has one albedo; a textured lambert floor would show the untextured albedo
    // (texture-nearest.toml: max_rel 80 against the closed form), so it is refused by name.
    Scene s = from_text(directional_floor);
    s.materials[0].texture = TextureRef{"checker.png", {}, {}};
    RadiosityMethod m;
    const auto why = m.unsupported(s);
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("textured"), std::string::npos);
}

} // namespace
} // namespace cl

namespace cl {
namespace {

// ---- the Cornell box (published geometry, scenes/radiosity/cornell-box.toml) ---------------

TEST(CornellBox, ConvergesWithColourBleeding) {
    // No closed form: the checks are structural. The solve converges; no NaN; energy: every
    // patch's B is at least its emission and direct term (B - E = rho F B >= 0 for B >= 0);
    // colour bleeding: the white floor next to the red wall (x = 0.55) is redder (R/G) than
    // next to the green wall (x = 0), because the red wall reflects R 0.63 vs G 0.065 and the
    // green one the other way round. The oracle comparison (pathtrace, Cycles) is the suite's.
    const Scene s = load("scenes/radiosity/cornell-box.toml");
    ASSERT_FALSE(s.objects.empty()) << "cornell-box.toml must load";
    const RenderResult r = render(s, {{"patch_size", "0.1"}, {"samples", "4"}});
    std::printf("cornell: %g patches, form factors %.3f s (%g rays), solve %.4f s, %g sweeps, "
                "row sums [%.4f, %.4f], reciprocity %.2e, wall %.3f s\n",
                r.counters.at("patches"), r.counters.at("form_factor_seconds"),
                r.counters.at("rays_form_factor"), r.counters.at("solve_seconds"),
                r.counters.at("solver_iterations"), r.counters.at("row_sum_min"),
                r.counters.at("row_sum_max"), r.counters.at("reciprocity_error"), r.wall_seconds);
    EXPECT_EQ(r.counters.at("nan_samples"), 0.0);
    // Ray-cast row sums overshoot where patches touch (the disk kernel's bias, RAD-5; the
    // form-factor tests measure 1.3-4% per touching pair): measured max 1.012 here at 4
    // samples; 1.02 catches a gross error (a dropped cosine gives ~1.5).
    EXPECT_LE(r.counters.at("row_sum_max"), 1.02);
    // Floor pixels near the bottom of the image, left (red wall side: the camera looks down
    // +z, so +x is on the image's left) and right.
    const int y = s.image.height - 3;
    const float lr = r.image.at(4, y, 0), lg = r.image.at(4, y, 1);
    const float rr = r.image.at(s.image.width - 5, y, 0), rg = r.image.at(s.image.width - 5, y, 1);
    std::printf("floor left R/G %.4f right R/G %.4f\n", lr / lg, rr / rg);
    EXPECT_GT(lr / lg, rr / rg);
}

} // namespace
} // namespace cl
