// Issue 14 (an independent GL oracle) and issue 12 (OpenGL from memory). crosslight-gl computes
// its matrices, culling, light frusta, bias, shadow volumes and planar projections itself
// (oracles/opengl/gl_geometry.h) instead of linking core/raster and core/shadows (CMake refuses
// to configure if it does). These tests hold the two implementations against each other in
// double, without drawing: they agree where both follow the definitions, so a raster-vs-opengl
// pass that differs points at a bug on one side. Then the oracle draws a scene that exists only
// in memory, and crosslight-gl refuses a broken geometry file (exit 2) before any GL call.

#include "core/math/transform.h"
#include "core/raster/shading.h"
#include "core/scene/loader.h"
#include "core/scene/tessellate.h"
#include "core/shadows/planar.h"
#include "core/shadows/shadow_volume.h"
#include "core/shadows/shadows.h"
#include "oracles/common/process.h"
#include "oracles/common/scene_json.h"
#include "oracles/opengl/gl_geometry.h"
#include "oracles/opengl/gl_protocol.h"
#include "oracles/opengl/opengl.h"
#include "tests/opengl/gl_test_support.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace cl;

namespace {

// The two sides evaluate the same formulas in double in (nearly) the same order: a few ulps of
// the largest entry. 1e-12 relative is ~4500 ulps, far below anything a pixel could see (float
// matrices in GL round at 6e-8) and far above reordering noise; a wrong formula is off by O(1).
constexpr double k_same_formula = 1e-12;

::testing::AssertionResult near_mat(const Mat4& a, const Mat4& b) {
    double scale = 0, worst = 0;
    for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) {
            scale = std::max(scale, std::abs(b(r, c)));
            worst = std::max(worst, std::abs(a(r, c) - b(r, c)));
        }
    if (worst <= k_same_formula * std::max(scale, 1.0)) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "worst entry difference " << worst << " of " << scale;
}

::testing::AssertionResult near_vec(const Vec3& a, const Vec3& b) {
    const double scale = std::max({std::abs(b.x), std::abs(b.y), std::abs(b.z), 1.0});
    if (length(a - b) <= k_same_formula * scale) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "(" << a.x << ", " << a.y << ", " << a.z << ") vs ("
                                         << b.x << ", " << b.y << ", " << b.z << ")";
}

Scene repo_scene(const std::string& rel) {
    Expected<Scene> s = load_scene(fs::path(CL_SOURCE_DIR) / rel);
    EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().format());
    return s ? *s : Scene{};
}

std::vector<TriangleMesh> world_meshes(const Scene& s) {
    std::vector<TriangleMesh> out;
    for (const Object& o : s.objects) {
        Expected<TriangleMesh> m = tessellate(o);
        EXPECT_TRUE(m.has_value());
        if (m) out.push_back(std::move(*m));
    }
    return out;
}

/// A volume as a sorted list of triangles, each rotated to start at its smallest vertex
/// (winding kept): the two builders may emit the same triangles in another order.
using Tri4 = std::array<std::array<double, 4>, 3>;
std::vector<Tri4> canonical(const std::vector<Vec4>& v) {
    std::vector<Tri4> out;
    for (size_t k = 0; k + 2 < v.size(); k += 3) {
        Tri4 t;
        for (int c = 0; c < 3; ++c)
            t[size_t(c)] = {v[k + size_t(c)].x, v[k + size_t(c)].y, v[k + size_t(c)].z,
                            v[k + size_t(c)].w};
        std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
        out.push_back(t);
    }
    std::sort(out.begin(), out.end());
    return out;
}

std::vector<Vec4> core_volume(const TriangleMesh& mesh, const Vec4& light, bool& closed) {
    shadows::ShadowVolume vol;
    auto adj = shadows::build_adjacency(mesh, SourceLoc{});
    closed = adj.has_value();
    vol = closed ? shadows::build_shadow_volume(*adj, light)
                 : shadows::build_triangle_volumes(mesh, light);
    std::vector<Vec4> out;
    for (const shadows::HTriangle& h : vol.all())
        out.insert(out.end(), h.v.begin(), h.v.end());
    return out;
}

} // namespace

TEST(OpenglIndependence, CameraMatricesMatchTransformH) {
    const Vec3 eye(0.3, 1.7, 4.2), target(-0.5, 0.2, -1.0), up(0.1, 1.0, 0.05);
    EXPECT_TRUE(near_mat(glo::look_at(eye, target, up), look_at(eye, target, up)));
    EXPECT_TRUE(near_vec(glo::view_forward(eye, target), camera_frame(eye, target, up).forward));
    EXPECT_TRUE(
        near_mat(glo::perspective(37.0, 1.5, 0.01, 250.0), perspective(37.0, 1.5, 0.01, 250.0)));
    EXPECT_TRUE(
        near_mat(glo::orthographic(3.0, 0.75, 0.5, 40.0), orthographic(3.0, 0.75, 0.5, 40.0)));
    EXPECT_TRUE(near_mat(glo::infinite_perspective(50.0, 2.0, 0.1),
                         shadows::infinite_perspective(50.0, 2.0, 0.1)));
    // A wrong convention (the fov taken as horizontal) must not pass.
    EXPECT_FALSE(near_mat(glo::perspective(37.0, 1.5, 0.01, 250.0),
                          perspective(37.0 * 1.5, 1.5, 0.01, 250.0)));
}

TEST(OpenglIndependence, CullingDecisionMatchesRaster) {
    // camera-inside-sphere: the eye inside a closed sphere (not culled) and objects beyond.
    for (const char* rel :
         {"scenes/raster/camera-inside-sphere.toml", "scenes/raster/near-clip.toml",
          "scenes/shadows/box-on-plane-point.toml"}) {
        const Scene s = repo_scene(rel);
        const std::vector<TriangleMesh> meshes = world_meshes(s);
        for (size_t i = 0; i < meshes.size(); ++i)
            EXPECT_EQ(glo::culls_back_faces(s.camera, s.objects[i].shape, meshes[i]),
                      raster::culls_back_faces(s, s.objects[i], meshes[i]))
                << rel << " object " << i;
    }
}

TEST(OpenglIndependence, LightFrustaAndBiasMatchCoreShadows) {
    const Scene s = repo_scene("scenes/shadows/box-on-plane-point.toml");
    const std::vector<TriangleMesh> meshes = world_meshes(s);
    // Directional lights on both sides of the up-hint switch (|d.y| = 0.9), a spot, a point.
    std::vector<Light> lights;
    for (const Vec3& d : {Vec3(0.3, -1.0, 0.2), Vec3(1.0, -0.2, 0.4), Vec3(0.0, -1.0, 0.0)})
        lights.push_back(Light{"", true, DirectionalLight{normalize(d), Vec3(1.0)}, {}});
    lights.push_back(Light{
        "", true, SpotLight{Vec3(1, 4, 1), normalize(Vec3(-0.2, -1, -0.1)), Vec3(1), 35, 0.1}, {}});
    lights.push_back(Light{"", true, PointLight{Vec3(0.5, 3, 0.7), Vec3(1)}, {}});
    shadows::ShadowSettings settings;
    for (const Light& light : lights) {
        const auto mine = glo::map_frustum(light, glo::bounds_of(meshes));
        Expected<shadows::LightView> theirs =
            shadows::light_view_for(light, shadows::bounds_of(meshes));
        ASSERT_TRUE(mine && theirs);
        ASSERT_EQ(mine->faces.size(), theirs->faces.size());
        EXPECT_EQ(mine->cube, theirs->cube);
        EXPECT_TRUE(near_vec(mine->position, theirs->position));
        for (size_t f = 0; f < mine->faces.size(); ++f) {
            const glo::MapFace& a = mine->faces[f];
            const shadows::LightFace& b = theirs->faces[f];
            EXPECT_EQ(a.perspective, b.projection == shadows::LightProjection::perspective);
            for (const auto& [x, y] : {std::pair{a.eye, b.eye},
                                       {a.right, b.right},
                                       {a.up, b.up},
                                       {a.forward, b.forward}})
                EXPECT_TRUE(near_vec(x, y)) << "face " << f;
            EXPECT_NEAR(a.half_width, b.half_width, k_same_formula * b.half_width);
            EXPECT_NEAR(a.near, b.near, k_same_formula * b.far);
            EXPECT_NEAR(a.far, b.far, k_same_formula * b.far);
            EXPECT_TRUE(near_mat(a.view_proj, b.view_proj)) << "face " << f;
        }
        const shadows::ShadowMap map(*theirs, 1);
        EXPECT_EQ(glo::constant_bias(*mine), shadows::bias_for(map, settings).constant);
    }
    for (int pcf : {1, 2, 5}) {
        Options o;
        o.values["pcf"] = SettingValue{std::to_string(pcf), {}};
        EXPECT_EQ(glo::slope_scale(pcf), shadows::parse_shadow_settings(o)->bias.slope_scale);
    }
}

TEST(OpenglIndependence, ShadowVolumesAreTheSameTriangles) {
    // Closed sphere and box, an open quad (per-triangle volumes); a point light, one exactly on
    // a box corner (SV-7: extrusions dropped), and a directional light.
    const Scene s = repo_scene("scenes/shadows/box-on-plane-point.toml");
    std::vector<TriangleMesh> meshes = world_meshes(s);
    Object sphere;
    sphere.shape = Sphere{Vec3(0, 1, 0), 0.5, 12};
    meshes.push_back(*tessellate(sphere));
    size_t checked_closed = 0, checked_open = 0;
    for (const TriangleMesh& mesh : meshes) {
        const Vec3 corner(mesh.positions[0]);
        for (const Vec4& light : {Vec4(0.7, 3.0, 0.4, 1.0), Vec4(corner, 1.0),
                                  Vec4(normalize(Vec3(0.2, 1.0, 0.3)), 0.0)}) {
            bool closed = false;
            const std::vector<Vec4> theirs = core_volume(mesh, light, closed);
            const glo::Volume mine = glo::shadow_volume(mesh, light);
            EXPECT_EQ(mine.closed, closed);
            EXPECT_EQ(canonical(mine.vertices), canonical(theirs));
            (closed ? checked_closed : checked_open) += 1;
        }
    }
    EXPECT_GT(checked_closed, 0u);
    EXPECT_GT(checked_open, 0u);
}

TEST(OpenglIndependence, PlanarProjectionMatchesBlinnMatrixAndGuard) {
    const glo::Plane mine{normalize(Vec3(0.1, 1.0, -0.05)), 0.2};
    const shadows::Plane theirs{mine.n, mine.d};
    for (const Vec4& light : {Vec4(0.5, 3.0, 0.2, 1.0), Vec4(normalize(Vec3(0.3, 1, 0.1)), 0.0)}) {
        EXPECT_TRUE(near_mat(glo::plane_projection(mine, light),
                             shadows::planar_shadow_matrix(theirs, light)));
        // Triangles wholly above, crossing the plane, crossing the light's level, and behind.
        const std::array<Vec3, 3> tris[] = {
            {Vec3(0, 1, 0), Vec3(0.5, 1.2, 0), Vec3(0, 1.1, 0.5)},
            {Vec3(0, 1, 0), Vec3(0.5, -1.0, 0), Vec3(0, 0.5, 0.5)},
            {Vec3(0, 2, 0), Vec3(0.5, 4.0, 0), Vec3(0, 2.5, 0.5)},
            {Vec3(0, -1, 0), Vec3(0.5, -1.2, 0), Vec3(0, -1.1, 0.5)}};
        for (const auto& tri : tris) {
            const std::vector<Vec3> a = glo::planar_shadow(tri, mine, light);
            const std::vector<Vec3> b = shadows::planar_shadow_polygon(tri, theirs, light, true);
            ASSERT_EQ(a.size(), b.size());
            for (size_t k = 0; k < a.size(); ++k)
                EXPECT_TRUE(near_vec(a[k], b[k]));
        }
    }
}

TEST(OpenglIndependence, SceneJsonRoundTrips) {
    // What crosslight-gl reads is what the parent wrote, for scenes of every kind.
    for (const char* rel :
         {"scenes/raster/checker-horizon.toml", "scenes/shadows/box-on-plane-spot.toml",
          "scenes/raster/sphere-highlight.toml", "scenes/stress/metamorphic-two-lights.toml"}) {
        const nlohmann::json j = scene_to_json(repo_scene(rel));
        Expected<Scene> back = scene_from_json(j);
        ASSERT_TRUE(back.has_value()) << rel << ": " << back.error().format();
        EXPECT_EQ(scene_to_json(*back), j) << rel;
    }
    nlohmann::json broken = scene_to_json(repo_scene("scenes/raster/sphere-highlight.toml"));
    broken["lights"][0]["type"] = "laser";
    Expected<Scene> bad = scene_from_json(broken);
    ASSERT_FALSE(bad.has_value());
    EXPECT_NE(bad.error().message.find("laser"), std::string::npos) << bad.error().message;
}

// Issue 12: a scene changed in memory (no file of its own, as a break-point sweep or a
// metamorphic relation builds it) draws, and draws what a file of the same scene draws.
// 32 x 32, one sample, no shadows: under a second of llvmpipe.
TEST(OpenglFromMemory, ASceneWithoutAFileDrawsLikeItsFile) {
    gltest::Scratch scratch;
    const std::string toml = R"(format = 1
name = "memory"
[image]
width = 32
height = 32
[camera]
position = [0.0, 1.0, 4.0]
look_at = [0.0, 0.5, 0.0]
fov = 45.0
[[light]]
type = "point"
position = [LX, 3.0, 2.0]
intensity = [5.0, 5.0, 5.0]
shadows = false
[material.m]
type = "lambert"
albedo = [0.8, 0.6, 0.4]
[[object]]
type = "sphere"
center = [0.0, 0.5, 0.0]
radius = 0.5
segments = 24
material = "m"
[[object]]
type = "quad"
position = [0.0, 0.0, 0.0]
u = [4.0, 0.0, 0.0]
v = [0.0, 0.0, -4.0]
material = "m"
)";
    Scene memory = scratch.scene(gltest::with(toml, "LX", "1.0"));
    // The light moved in memory, the file left as it was, then the file forgotten.
    std::get<PointLight>(memory.lights[0].shape).position.x = -1.5;
    memory.file.clear();
    const OracleConfig no_cache; // an empty cache_root: nothing cached, both really drawn
    const Expected<Reference> drawn = scratch.draw(memory, no_cache, "memory");
    ASSERT_TRUE(drawn.has_value()) << drawn.error().format();
    const Scene file = scratch.scene(gltest::with(toml, "LX", "-1.5"), "file");
    const Expected<Reference> from_file = scratch.draw(file, no_cache, "file");
    ASSERT_TRUE(from_file.has_value()) << from_file.error().format();
    EXPECT_EQ(drawn->image.data(), from_file->image.data());
    EXPECT_EQ(drawn->aovs.at("coverage").data(), from_file->aovs.at("coverage").data());
}

// crosslight-gl checks the geometry file before anything reaches GL: cut short, or an index
// past its vertices, is bad input (exit 2) naming the file.
TEST(OpenglFromMemory, BrokenGeometryFileIsBadInput) {
    gltest::Scratch scratch;
    const Scene s = scratch.scene(R"(format = 1
name = "broken-geometry"
[image]
width = 8
height = 8
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 45.0
[material.m]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[[object]]
type = "box"
min = [-0.5, -0.5, -0.5]
max = [0.5, 0.5, 0.5]
material = "m"
)");
    ASSERT_FALSE(s.objects.empty());
    const Expected<gl::Settings> st = opengl_settings(s);
    ASSERT_TRUE(st.has_value());
    const Expected<fs::path> helper = opengl_helper();
    ASSERT_TRUE(helper.has_value()) << helper.error().format();
    const fs::path dir = scratch.dir() / "in";
    ASSERT_TRUE(write_opengl_inputs(s, *st, dir).has_value());
    std::string bytes;
    {
        std::ifstream f(dir / "geometry.bin", std::ios::binary);
        bytes.assign(std::istreambuf_iterator<char>(f), {});
    }
    auto run_with = [&](const std::string& geometry) {
        std::ofstream(dir / "geometry.bin", std::ios::binary) << geometry;
        ProcessSpec spec;
        spec.argv = {helper->string(), "render",        "scene.json",
                     "geometry.bin",   "settings.json", "."};
        spec.work_dir = dir;
        spec.timeout_seconds = 60; // refused before a GL context exists: well under a second
        Expected<ProcessResult> r = run_process(spec);
        EXPECT_TRUE(r.has_value());
        return r ? *r : ProcessResult{};
    };
    const ProcessResult cut = run_with(bytes.substr(0, bytes.size() - 2));
    EXPECT_EQ(cut.exit_code, gl::exit_bad_input);
    EXPECT_NE(cut.log.find("geometry.bin"), std::string::npos) << cut.log;
    std::string past = bytes;
    const uint32_t beyond = 1u << 20;
    std::memcpy(past.data() + past.size() - sizeof beyond, &beyond, sizeof beyond);
    const ProcessResult wild = run_with(past);
    EXPECT_EQ(wild.exit_code, gl::exit_bad_input);
    EXPECT_NE(wild.log.find("indexes past its vertices"), std::string::npos) << wild.log;
    const ProcessResult good = run_with(bytes);
    EXPECT_EQ(good.exit_code, 0) << good.log;
}

// Every comparison against the oracle carries its own statement of scope into the report:
// what raster-vs-opengl checks, and that the sides share only inputs (issue 14).
TEST(OpenglIndependence, OracleSaysWhatItCoversAndShares) {
    const auto oracle = make_opengl_oracle({});
    EXPECT_NE(oracle->covers().find("light frusta"), std::string::npos) << oracle->covers();
    const std::string shares = oracle->shares();
    for (const char* word : {"tessellated triangles", "cl_raster", "cl_shadows", "Not covered"})
        EXPECT_NE(shares.find(word), std::string::npos) << word << " in: " << shares;
}
