// The scene loader against scenes/FORMAT.md: valid scenes load with the right values and
// defaults, OBJ meshes flatten correctly, and every file of the malformed corpus
// (tests/malformed/*.toml, one defect each) fails with the expected message at the expected
// FILE:LINE:COL.

#include "core/scene/loader.h"
#include "core/scene/obj.h"
#include "core/scene/planner.h"
#include "tests/scene/scene_test_util.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>
#include <unistd.h>

namespace cl {
namespace {

namespace fs = std::filesystem;

fs::path fixture(const std::string& name) {
    return fs::path(CL_TEST_DIR) / "fixtures" / name;
}
fs::path corpus_dir() {
    return fs::path(CL_SOURCE_DIR) / "tests" / "malformed";
}

using namespace cl::scene_test;

Expected<Scene> load_text(const std::string& text, const fs::path& file = fixture("inline.toml")) {
    return load_scene_from_string(text, file);
}

fs::path cube_obj() {
    return fixture("meshes/cube.obj");
}

// ---- valid scenes ---------------------------------------------------------------------

TEST(SceneLoader, MinimalSceneTakesTheDefaults) {
    const Expected<Scene> s = load_scene(fixture("minimal.toml"));
    ASSERT_TRUE(s) << s.error().format();
    EXPECT_EQ(s->format, 1);
    EXPECT_EQ(s->name, "minimal");
    EXPECT_EQ(s->description, "");
    EXPECT_EQ(s->image.width, 32);
    EXPECT_EQ(s->image.height, 16);
    EXPECT_EQ(s->image.samples, 1);
    EXPECT_EQ(s->camera.type, CameraType::perspective);
    EXPECT_EQ(s->camera.position, Vec3(0, 0, 5));
    EXPECT_EQ(s->camera.look_at, Vec3(0, 0, 0));
    EXPECT_EQ(s->camera.up, Vec3(0, 1, 0));
    EXPECT_EQ(s->camera.fov, 30.0);
    EXPECT_EQ(s->camera.near, 0.01);
    EXPECT_EQ(s->camera.far, 100.0);
    EXPECT_EQ(s->world.background, Rgb(0));
    EXPECT_EQ(s->world.ambient, Rgb(0));
    EXPECT_TRUE(s->lights.empty());
    EXPECT_TRUE(s->materials.empty());
    EXPECT_TRUE(s->objects.empty());
    EXPECT_FALSE(s->check.methods.has_value());
    EXPECT_FALSE(s->check.oracles.has_value());
    EXPECT_FALSE(s->check.truth.has_value());
    EXPECT_TRUE(s->check.probes.empty());
    EXPECT_TRUE(s->warnings.empty());
    EXPECT_EQ(s->file, fixture("minimal.toml"));
    EXPECT_EQ(s->folder, fixture("minimal.toml").parent_path());
}

class FullScene : public ::testing::Test {
  protected:
    void SetUp() override {
        Expected<Scene> s = load_scene(fixture("full.toml"));
        ASSERT_TRUE(s) << s.error().format();
        m_scene = std::move(*s);
    }
    const Material& material(const std::string& name) const {
        const int i = m_scene.find_material(name);
        EXPECT_GE(i, 0) << name;
        return m_scene.materials.at(size_t(i));
    }
    Scene m_scene;
};

TEST_F(FullScene, ReadsHeaderImageCameraAndWorld) {
    const Scene& s = m_scene;
    EXPECT_EQ(s.name, "full-0");
    EXPECT_EQ(s.description, "every key");
    EXPECT_EQ(s.image.width, 320);
    EXPECT_EQ(s.image.height, 240);
    EXPECT_EQ(s.image.samples, 4);
    EXPECT_EQ(s.camera.type, CameraType::orthographic);
    EXPECT_EQ(s.camera.position, Vec3(1, 2, 3));
    EXPECT_EQ(s.camera.look_at, Vec3(1, 2, 0));
    EXPECT_EQ(s.camera.up, Vec3(0, 2, 0)); // kept as written; camera_frame normalises
    EXPECT_EQ(s.camera.height, 3.5);
    EXPECT_EQ(s.camera.near, 0.5);
    EXPECT_EQ(s.camera.far, 50.0);
    EXPECT_EQ(s.camera.loc.line, 11);
    EXPECT_EQ(s.world.background, Rgb(0.1, 0.2, 0.3));
    EXPECT_EQ(s.world.ambient, Rgb(0.01, 0.02, 0.03));
}

TEST_F(FullScene, ReadsEveryLightTypeWithNormalisedDirections) {
    const auto& l = m_scene.lights;
    ASSERT_EQ(l.size(), 4u);
    EXPECT_EQ(l[0].name, "key");
    EXPECT_TRUE(l[0].shadows);
    const auto& point = std::get<PointLight>(l[0].shape);
    EXPECT_EQ(point.position, Vec3(0, 5, 0));
    EXPECT_EQ(point.intensity, Rgb(10, 20, 30));
    EXPECT_FALSE(l[1].shadows);
    EXPECT_EQ(std::get<DirectionalLight>(l[1].shape).direction, Vec3(0, -1, 0));
    const auto& spot = std::get<SpotLight>(l[2].shape);
    EXPECT_EQ(l[2].name, "");
    EXPECT_EQ(spot.direction, Vec3(0, 0, -1));
    EXPECT_EQ(spot.cone, 25.0);
    EXPECT_EQ(spot.blend, 0.5);
    const auto& area = std::get<AreaLight>(l[3].shape);
    EXPECT_EQ(area.u, Vec3(1, 0, 0));
    EXPECT_EQ(area.v, Vec3(0, 0, 0.5));
    EXPECT_EQ(area.radiance, Rgb(2, 2, 2));
    EXPECT_EQ(l[3].loc.line, 45);
    EXPECT_EQ(l[3].loc.col, 1);
}

TEST_F(FullScene, ReadsEveryMaterialTypeInFileOrder) {
    std::vector<std::string> names;
    for (const auto& m : m_scene.materials)
        names.push_back(m.name);
    EXPECT_EQ(names, (std::vector<std::string>{"red", "shiny", "half_shiny", "metal", "clay",
                                               "chrome", "water"}));

    const Material& red = material("red");
    EXPECT_EQ(std::get<Lambert>(red.model).albedo, Rgb(0.8, 0.1, 0.1));
    EXPECT_EQ(red.emission, Rgb(0.5, 0, 0));
    ASSERT_TRUE(red.texture.has_value());
    EXPECT_EQ(red.texture->file, "textures/checker.png");
    EXPECT_EQ(red.texture->path, fs::canonical(fixture("textures/checker.png")));
    EXPECT_EQ(red.texture->loc.line, 57);
    EXPECT_EQ(red.texture->loc.col, 11);
    EXPECT_EQ(red.filter, TextureFilter::trilinear);
    EXPECT_EQ(red.wrap, TextureWrap::clamp);

    const auto& shiny = std::get<Phong>(material("shiny").model);
    EXPECT_EQ(shiny.specular, Rgb(0.25)); // a number is broadcast
    EXPECT_EQ(shiny.exponent, 64.0);
    const auto& half = std::get<BlinnPhong>(material("half_shiny").model);
    EXPECT_EQ(half.specular, Rgb(0.1, 0.2, 0.3));
    EXPECT_EQ(half.exponent, 32.0); // default
    EXPECT_EQ(material("half_shiny").filter, TextureFilter::bilinear);
    EXPECT_EQ(material("half_shiny").wrap, TextureWrap::repeat);
    const auto& metal = std::get<CookTorrance>(material("metal").model);
    EXPECT_EQ(metal.specular, Rgb(0.9));
    EXPECT_EQ(metal.roughness, 0.3);
    EXPECT_EQ(metal.ior, 2.5);
    EXPECT_EQ(std::get<OrenNayar>(material("clay").model).roughness, 0.35);
    EXPECT_EQ(std::get<Mirror>(material("chrome").model).reflectance, Rgb(0.9));
    const auto& water = std::get<Glass>(material("water").model);
    EXPECT_EQ(water.ior, 1.33);
    EXPECT_EQ(water.tint, Rgb(0.9, 1, 1));
}

TEST_F(FullScene, ReadsEveryObjectTypeWithTransforms) {
    const auto& o = m_scene.objects;
    ASSERT_EQ(o.size(), 6u);
    EXPECT_EQ(o[0].name, "ball");
    EXPECT_EQ(o[0].material, "shiny");
    EXPECT_EQ(o[0].material_index, m_scene.find_material("shiny"));
    const auto& ball = std::get<Sphere>(o[0].shape);
    EXPECT_EQ(ball.center, Vec3(0, 1, 0));
    EXPECT_EQ(ball.radius, 0.75);
    EXPECT_EQ(ball.segments, 16);
    EXPECT_EQ(o[0].transform.translate, Vec3(1, 0, 0));
    EXPECT_EQ(o[0].transform.rotate, Vec3(0, 90, 0));
    EXPECT_EQ(o[0].transform.scale, Vec3(2)); // a number is broadcast

    const auto& quad = std::get<Quad>(o[1].shape);
    EXPECT_EQ(quad.u, Vec3(4, 0, 0));
    EXPECT_EQ(quad.v, Vec3(0, 0, -4));
    EXPECT_TRUE(o[1].transform.is_identity());

    EXPECT_EQ(std::get<Box>(o[2].shape).max, Vec3(1, 2, 1));
    EXPECT_EQ(o[2].transform.scale, Vec3(1, -2, 3));

    const auto& cube1 = std::get<Mesh>(o[3].shape);
    const auto& cube2 = std::get<Mesh>(o[4].shape);
    EXPECT_FALSE(cube1.smooth);
    EXPECT_TRUE(cube2.smooth); // default
    EXPECT_EQ(cube1.file, "meshes/cube.obj");
    EXPECT_EQ(cube2.file, "./meshes/../meshes/cube.obj");
    EXPECT_EQ(cube1.path, fs::canonical(fixture("meshes/cube.obj")));
    ASSERT_TRUE(cube1.data);
    EXPECT_EQ(cube1.data, cube2.data); // one file, loaded once
    EXPECT_EQ(cube1.data->triangle_count(), 12u);

    const auto& lens = std::get<Csg>(o[5].shape);
    EXPECT_EQ(lens.op, CsgOp::difference);
    const auto& inner = std::get<Csg>(lens.a->shape);
    EXPECT_EQ(inner.op, CsgOp::intersection);
    EXPECT_EQ(std::get<Sphere>(inner.a->shape).radius, 1.0);
    EXPECT_EQ(std::get<Box>(inner.b->shape).min, Vec3(-1));
    EXPECT_EQ(inner.b->transform.rotate, Vec3(0, 45, 0));
    EXPECT_EQ(std::get<Sphere>(lens.b->shape).center, Vec3(0, 0, 1));
}

TEST_F(FullScene, ReadsTheCheckSectionWithLocations) {
    const Check& c = m_scene.check;
    ASSERT_TRUE(c.methods && c.oracles && c.truth);
    EXPECT_EQ(*c.methods, (std::vector<std::string>{"raytrace", "raster"}));
    EXPECT_EQ(*c.oracles, (std::vector<std::string>{"analytic", "povray"}));
    EXPECT_EQ(*c.truth, "analytic");
    ASSERT_EQ(c.method_locs.size(), 2u);
    EXPECT_EQ(c.method_locs[1].line, 139);
    EXPECT_EQ(c.method_locs[1].col, 24);
    ASSERT_EQ(c.oracle_locs.size(), 2u);
    EXPECT_EQ(c.oracle_locs[0].line, 140);
    EXPECT_EQ(c.truth_loc.line, 141);
    EXPECT_EQ(c.truth_loc.col, 9);

    ASSERT_EQ(c.probes.size(), 2u);
    EXPECT_EQ(c.probes[0].x, 160);
    EXPECT_EQ(c.probes[0].y, 120);
    EXPECT_EQ(c.probes[0].value, Rgb(0.1591549));
    EXPECT_EQ(c.probes[0].rel_tol, 1e-3);
    EXPECT_EQ(c.probes[0].abs_tol, 1e-6);
    EXPECT_EQ(c.probes[0].why, "rho/pi * E with rho 0.5, E 1");
    EXPECT_EQ(c.probes[1].rel_tol, 1e-4); // default
    EXPECT_EQ(c.probes[1].abs_tol, 0.0);

    ASSERT_EQ(c.tolerances.size(), 3u);
    const Tolerance& pov = c.tolerances.at("raytrace:povray");
    EXPECT_EQ(pov.metric, "max_rel");
    EXPECT_EQ(pov.max, 1e-3);
    EXPECT_FALSE(pov.is_min);
    EXPECT_EQ(pov.why, "POV half-float EXR");
    const Tolerance& golden = c.tolerances.at("raster:golden");
    EXPECT_TRUE(golden.is_min);
    EXPECT_EQ(golden.max, 40.0);
    const Tolerance& frac = c.tolerances.at("raytrace:analytic");
    EXPECT_EQ(frac.threshold, 0.05);
    EXPECT_EQ(frac.max, 0.01);

    const auto& rt = c.settings.at("raytrace");
    EXPECT_EQ(rt.at("depth").text, "4");
    EXPECT_EQ(rt.at("light_samples").text, "64");
    EXPECT_EQ(rt.at("depth").loc.line, 161);
    EXPECT_EQ(rt.at("depth").loc.col, 9);
    const auto& rad = c.settings.at("radiosity");
    EXPECT_EQ(rad.at("patch_size").text, "0.05");
    EXPECT_EQ(rad.at("solver").text, "gauss-seidel");
    EXPECT_EQ(rad.at("display_gouraud").text, "true");
}

TEST_F(FullScene, WarnsOnceAboutIgnoredObjMaterials) {
    ASSERT_EQ(m_scene.warnings.size(), 1u);
    EXPECT_NE(m_scene.warnings[0].message.find("'mtllib' ignored"), std::string::npos);
    EXPECT_EQ(m_scene.warnings[0].loc.line, 3);
}

TEST(SceneLoader, AcceptsIntegersAsNumbers) {
    const Expected<Scene> s = load_text(std::string(k_base) + R"(
[[object]]
type = "sphere"
material = "white"
center = [0, 1, 0]
radius = 2
)");
    ASSERT_TRUE(s) << s.error().format();
    EXPECT_EQ(std::get<Sphere>(s->objects[0].shape).radius, 2.0);
    EXPECT_EQ(s->camera.fov, 40.0);
}

TEST(SceneLoader, EmptyMethodListMeansNone) {
    const Expected<Scene> s = load_text(std::string(k_base) + "[check]\nmethods = []\n");
    ASSERT_TRUE(s) << s.error().format();
    ASSERT_TRUE(s->check.methods.has_value()); // given, and empty: no method runs
    EXPECT_TRUE(s->check.methods->empty());
}

TEST(SceneLoader, LoadsFromStringRelativeToTheGivenFile) {
    const Expected<Scene> s = load_text(std::string(k_base) + R"(
[[object]]
type = "mesh"
material = "white"
file = "meshes/triangle_normals.obj"
)");
    ASSERT_TRUE(s) << s.error().format();
    const auto& m = std::get<Mesh>(s->objects[0].shape);
    ASSERT_TRUE(m.data);
    EXPECT_EQ(m.data->triangle_count(), 1u);
    ASSERT_EQ(m.data->normals.size(), 3u);
    EXPECT_EQ(m.data->normals[0], Vec3f(0, 0, 1)); // file normals are normalised
}

TEST(SceneLoader, OrthographicCameraRequiresHeight) {
    std::string text = k_base;
    text.replace(text.find("fov = 40"), 8, "type = \"orthographic\"");
    const Expected<Scene> s = load_text(text);
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("missing required key 'height' in [camera] (orthographic)"),
              std::string::npos)
        << s.error().message;
    EXPECT_EQ(s.error().loc.line, 6); // the [camera] header
    EXPECT_EQ(s.error().loc.col, 1);
}

TEST(SceneLoader, UnknownKeyListsAllowedKeysAndSuggestsNearest) {
    std::string text = k_base;
    text.replace(text.find("height = 8"), 10, "hieght = 8");
    const Expected<Scene> s = load_text(text);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().message, "unknown key 'hieght' in [image]; did you mean 'height'? allowed "
                                 "keys: height, samples, width");
    EXPECT_EQ(s.error().loc.line, 5);
    EXPECT_EQ(s.error().loc.col, 1);
}

TEST(SceneLoader, UnknownKeyWithoutLikelyTypoHasNoSuggestion) {
    const Expected<Scene> s = load_text(std::string(k_base) + "gloss = 1\n");
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().message.find("did you mean"), std::string::npos) << s.error().message;
    EXPECT_NE(s.error().message.find("allowed keys: albedo, emission, filter, texture, type, wrap"),
              std::string::npos)
        << s.error().message;
}

TEST(SceneLoader, DuplicateNameNotePointsToTheFirst) {
    const std::string light = "[[light]]\ntype = \"point\"\nname = \"key\"\nposition = [0, 1, "
                              "0]\nintensity = [1, 1, 1]\n";
    const fs::path file = fixture("inline.toml");
    const Expected<Scene> s = load_text(std::string(k_base) + light + light, file);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().loc.line, 20);
    EXPECT_EQ(s.error().loc.col, 8);
    ASSERT_EQ(s.error().notes.size(), 1u);
    EXPECT_EQ(s.error().notes[0], fmt::format("'key' was first defined at {}:15:8", file.string()));
}

TEST(SceneLoader, MissingSceneFileIsAnIoError) {
    const Expected<Scene> s = load_scene(fixture("does-not-exist.toml"));
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::io);
    EXPECT_EQ(exit_code(s.error().kind), 2);
}

TEST(SceneLoader, SyntaxErrorFromStringHasTheLocation) {
    const Expected<Scene> s = load_text("format = 1\nname = \"x\n");
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(s.error().loc.line, 2);
    EXPECT_EQ(s.error().loc.col, 10);
    EXPECT_EQ(s.error().message.rfind("TOML syntax error in string", 0), 0u) << s.error().message;
    EXPECT_EQ(s.error().message.find('\n'), std::string::npos); // raw newlines are escaped
}

TEST(SceneLoader, MinIsOnlyForHigherIsBetterMetrics) {
    const Expected<Scene> s = load_text(
        std::string(k_base) +
        "[check.tolerance]\n\"raster:golden\" = { metric = \"rmse\", min = 1, why = \"x\" }\n");
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("'min' is only for higher-is-better metrics"),
              std::string::npos)
        << s.error().message;
    EXPECT_EQ(s.error().loc.col, 38); // the `min` key
}

TEST(SceneLoader, FractionOverRequiresThreshold) {
    const Expected<Scene> s =
        load_text(std::string(k_base) + "[check.tolerance]\n\"raster:golden\" = { metric = "
                                        "\"fraction_over\", max = 0.01, why = \"x\" }\n");
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("missing required key 'threshold'"), std::string::npos)
        << s.error().message;
}

TEST(SceneLoader, ThresholdIsUnknownForOtherMetrics) {
    const Expected<Scene> s =
        load_text(std::string(k_base) + "[check.tolerance]\n\"raster:golden\" = { metric = "
                                        "\"rmse\", max = 0.01, threshold = 1, why = \"x\" }\n");
    ASSERT_FALSE(s);
    EXPECT_NE(s.error().message.find("unknown key 'threshold'"), std::string::npos)
        << s.error().message;
}

TEST(SceneLoader, ObjErrorIsAtTheFileValueAndNamesTheObjLine) {
    const fs::path scene = corpus_dir() / "broken_obj.toml";
    const Expected<Scene> s = load_scene(scene);
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().loc.file, scene.string());
    EXPECT_EQ(s.error().loc.line, 26);
    EXPECT_EQ(s.error().loc.col, 8);
    const std::string obj = (corpus_dir() / "meshes/broken.obj").lexically_normal().string();
    EXPECT_EQ(s.error().message,
              fmt::format("in mesh {}:4:11: vertex position 'v': 'abc' is not a number", obj));
    ASSERT_EQ(s.error().notes.size(), 1u);
    EXPECT_EQ(s.error().notes[0], fmt::format("{} line 4: v 0.0 1.0 abc", obj));
}

TEST(SceneLoader, ObjErrorWithoutALineNamesTheFile) {
    TempDir tmp;
    write_text(tmp.path() / "empty.obj", "# nothing\nv 0 0 0\n");
    write_text(tmp.path() / "s.toml",
               std::string(k_base) +
                   "[[object]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"empty.obj\"\n");
    const Expected<Scene> s = load_scene(tmp.path() / "s.toml");
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().loc.file, (tmp.path() / "s.toml").string());
    EXPECT_EQ(s.error().loc.line, 16);
    EXPECT_EQ(s.error().loc.col, 8);
    EXPECT_NE(s.error().message.find("mesh has no faces"), std::string::npos) << s.error().message;
}

TEST(SceneLoader, SymlinkInsideTheFolderIsAccepted) {
    TempDir tmp;
    fs::copy_file(fixture("meshes/cube.obj"), tmp.path() / "real.obj");
    fs::create_directories(tmp.path() / "meshes");
    fs::create_symlink("../real.obj", tmp.path() / "meshes" / "link.obj");
    write_text(
        tmp.path() / "s.toml",
        std::string(k_base) +
            "[[object]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"meshes/link.obj\"\n");
    const Expected<Scene> s = load_scene(tmp.path() / "s.toml");
    ASSERT_TRUE(s) << s.error().format();
    EXPECT_EQ(std::get<Mesh>(s->objects[0].shape).path, fs::canonical(tmp.path() / "real.obj"));
}

TEST(SceneLoader, SymlinkedFolderEscapingIsRejected) {
    TempDir tmp;
    fs::create_directories(tmp.path() / "outside");
    fs::copy_file(fixture("textures/checker.png"), tmp.path() / "outside" / "wood.png");
    fs::create_directories(tmp.path() / "scene");
    fs::create_directory_symlink(tmp.path() / "outside", tmp.path() / "scene" / "textures");
    write_text(tmp.path() / "scene" / "s.toml",
               std::string(k_base) + "texture = \"textures/wood.png\"\n");
    const Expected<Scene> s = load_scene(tmp.path() / "scene" / "s.toml");
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().loc.line, 13);
    EXPECT_EQ(s.error().loc.col, 11);
    EXPECT_NE(s.error().message.find("resolves through a symbolic link"), std::string::npos)
        << s.error().message;
}

// ---- OBJ --------------------------------------------------------------------------------

TEST(ObjMesh, TriangulatesQuadsAndSharesCorners) {
    const Expected<ObjMesh> m = load_obj(cube_obj(), "cube.obj");
    ASSERT_TRUE(m) << m.error().format();
    EXPECT_EQ(m->mesh.triangle_count(), 12u);
    EXPECT_TRUE(m->mesh.normals.empty());
    EXPECT_EQ(m->mesh.uvs.size(), m->mesh.positions.size());
    // One vertex per distinct (v, vt) pair of the file: 24 corners, of which 1/1, 2/2, 3/3
    // and 4/4 appear twice.
    EXPECT_EQ(m->mesh.positions.size(), 20u);
    // Closed and consistently outward: the signed volume is the cube's, +1.
    double volume = 0;
    for (size_t t = 0; t < m->mesh.triangle_count(); ++t) {
        const Vec3 a(m->mesh.positions[m->mesh.indices[3 * t]]);
        const Vec3 b(m->mesh.positions[m->mesh.indices[3 * t + 1]]);
        const Vec3 c(m->mesh.positions[m->mesh.indices[3 * t + 2]]);
        volume += dot(a, cross(b, c)) / 6.0;
    }
    EXPECT_EQ(volume, 1.0); // exact: coordinates are +-0.5, every product is a power of two
}

TEST(ObjMesh, NeverOpensTheMtlFile) {
    // cube.obj names cube.mtl, which does not exist: the only trace is a warning.
    const Expected<ObjMesh> m = load_obj(cube_obj(), "cube.obj");
    ASSERT_TRUE(m);
    ASSERT_EQ(m->warnings.size(), 1u);
    EXPECT_EQ(m->warnings[0].loc.line, 3);
}

TEST(ObjMesh, ResolvesNegativeIndices) {
    const Expected<ObjMesh> m = parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n", "t.obj");
    ASSERT_TRUE(m) << m.error().format();
    EXPECT_EQ(m->mesh.positions[2], Vec3f(0, 1, 0));
}

TEST(ObjMesh, TriangulatesAConcavePolygonInsideItsOutline) {
    // An L-shaped hexagon of area 3: a fan from corner 0 would cover area outside it.
    const Expected<ObjMesh> m =
        parse_obj("v 0 0 0\nv 2 0 0\nv 2 1 0\nv 1 1 0\nv 1 2 0\nv 0 2 0\nf 1 2 3 4 5 6\n", "l.obj");
    ASSERT_TRUE(m) << m.error().format();
    ASSERT_EQ(m->mesh.triangle_count(), 4u);
    double area = 0;
    for (size_t t = 0; t < 4; ++t) {
        const Vec3 a(m->mesh.positions[m->mesh.indices[3 * t]]);
        const Vec3 b(m->mesh.positions[m->mesh.indices[3 * t + 1]]);
        const Vec3 c(m->mesh.positions[m->mesh.indices[3 * t + 2]]);
        const Vec3 n = cross(b - a, c - a);
        EXPECT_GT(n.z, 0.0) << "triangle " << t << " lost the polygon's winding";
        area += 0.5 * n.z;
    }
    EXPECT_EQ(area, 3.0); // exact: integer coordinates
}

struct ObjDefect {
    const char* name;
    const char* text;
    int line, col;
    const char* message;
};

class ObjDefects : public ::testing::TestWithParam<ObjDefect> {};

TEST_P(ObjDefects, FailWithLineAndColumn) {
    const ObjDefect& d = GetParam();
    const Expected<ObjMesh> m = parse_obj(d.text, "bad.obj");
    ASSERT_FALSE(m);
    EXPECT_EQ(m.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(m.error().loc.file, "bad.obj");
    EXPECT_EQ(m.error().loc.line, d.line);
    EXPECT_EQ(m.error().loc.col, d.col);
    EXPECT_NE(m.error().message.find(d.message), std::string::npos) << m.error().message;
}

const char* k_tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";

INSTANTIATE_TEST_SUITE_P(
    ObjMesh, ObjDefects,
    ::testing::Values(
        ObjDefect{"nan", "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n", 2, 3, "'nan' is not finite"},
        ObjDefect{"inf", "v 0 0 0\nv 1 0 inf\n", 2, 7, "'inf' is not finite"},
        ObjDefect{"overflow", "v 0 0 1e999\n", 1, 7, "'1e999' is not finite"},
        ObjDefect{"beyond_float", "v 0 0 1e300\n", 1, 7, "does not fit in a float"},
        ObjDefect{"not_a_number", "v 0 0 1.5f\n", 1, 7, "'1.5f' is not a number"},
        ObjDefect{"too_few", "v 0 0\n", 1, 1, "needs at least 3 numbers"},
        ObjDefect{"index_out_of_range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", 4, 7,
                  "vertex index 4 is out of range"},
        ObjDefect{"relative_out_of_range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 1 2\n", 4, 3,
                  "out of range"},
        ObjDefect{"index_zero", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", 4, 3,
                  "index 0 is not valid"},
        ObjDefect{"uv_out_of_range", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", 5, 7,
                  "texture coordinate index 2"},
        ObjDefect{"two_corners", "v 0 0 0\nv 1 0 0\nf 1 2\n", 3, 1, "at least 3 corners"},
        ObjDefect{"malformed_corner", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/ 2 3\n", 4, 3,
                  "malformed face corner"},
        ObjDefect{"mixed_normals", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3\n", 5, 13,
                  "face corner has no normal but an earlier one has one"},
        ObjDefect{"zero_normal", "vn 0 0 0\n", 1, 1, "zero length"},
        ObjDefect{"empty", "# nothing here\n", 0, 0, "mesh has no faces"}),
    [](const ::testing::TestParamInfo<ObjDefect>& p) { return std::string(p.param.name); });

// ---- [[check.study]] ----------------------------------------------------------------------

int appended_line(int k) {
    return int(std::count(k_base, k_base + std::strlen(k_base), '\n')) + k;
}

TEST(SceneLoader, StudyKeepsItsStringsWithTheirLocations) {
    const Expected<Scene> s = load_text(std::string(k_base) + R"([[check.study]]
method = "raster"
sweep = ["filter=nearest,trilinear", "samples=1,4"]
set = ["shadows=map"]
truth_set = ["samples=64", "filter=nearest"]
why = "pixel integral"
)");
    ASSERT_TRUE(s) << s.error().format();
    ASSERT_EQ(s->check.studies.size(), 1u);
    const StudySpec& st = s->check.studies[0];
    EXPECT_EQ(st.method, "raster");
    EXPECT_EQ(st.method_loc.line, appended_line(2));
    ASSERT_EQ(st.sweeps.size(), 2u);
    EXPECT_EQ(st.sweeps[1].text, "samples=1,4");
    EXPECT_EQ(st.sweeps[1].loc.line, appended_line(3));
    EXPECT_EQ(st.sweeps[1].loc.col, 38); // the second string's opening quote
    ASSERT_EQ(st.sets.size(), 1u);
    EXPECT_EQ(st.sets[0].text, "shadows=map");
    ASSERT_EQ(st.truth_sets.size(), 2u);
    EXPECT_EQ(st.why, "pixel integral");
}

TEST(SceneLoader, StudyShapesAreCheckedWithExactLocations) {
    struct Case {
        std::string body;
        int line, col;
        std::string message;
    };
    const std::vector<Case> cases = {
        {"sweep = [\"filter=nearest\"]\n", 1, 1, "missing required key 'method'"},
        {"method = \"raster\"\n", 1, 1, "missing required key 'sweep'"},
        {"method = 3\nsweep = [\"filter=nearest\"]\n", 2, 10, "'method' must be a string"},
        {"method = \"raster\"\nsweep = \"filter=nearest\"\n", 3, 9,
         "'sweep' must be an array of strings"},
        {"method = \"raster\"\nsweep = []\n", 3, 9, "at least one"},
        {"method = \"raster\"\nsweep = [\"=nearest\"]\n", 3, 10, "must be \"knob=v1,v2,...\""},
        {"method = \"raster\"\nsweep = [\"filter=nearest,,trilinear\"]\n", 3, 10, "empty value"},
        {"method = \"raster\"\nsweep = [\"filter=nearest\"]\nset = [\"samples\"]\n", 4, 8,
         "must be \"knob=value\""},
        {"method = \"raster\"\nsweep = [\"filter=nearest\"]\ntruth_set = [1]\n", 4, 14,
         "'truth_set[0]' must be a string"},
        {"method = \"raster\"\nsweep = [\"filter=nearest\"]\nwhy = \"\"\n", 4, 7, "must say why"},
        {"method = \"raster\"\nsweep = [\"filter=nearest\"]\ntruth = \"x\"\n", 4, 1, "truth"},
    };
    for (const Case& c : cases) {
        const Expected<Scene> s = load_text(std::string(k_base) + "[[check.study]]\n" + c.body);
        ASSERT_FALSE(s) << c.body;
        EXPECT_EQ(s.error().kind, ErrorKind::bad_input) << c.body;
        EXPECT_EQ(s.error().loc.line, appended_line(c.line)) << c.body << s.error().format();
        EXPECT_EQ(s.error().loc.col, c.col) << c.body << s.error().format();
        EXPECT_NE(s.error().message.find(c.message), std::string::npos) << s.error().format();
    }
}

// ---- the malformed corpus -----------------------------------------------------------------

/// One corpus file's header: `# expect: LINE:COL: SUBSTRING` (the format the CLI test reads
/// too), optionally followed by `# setup: symlink LINK -> TARGET, then expect: SUBSTRING`: the
/// test then builds the case in a temp folder with LINK a symlink to TARGET outside the scene's
/// folder (no symlink to outside is committed), and the message must contain both substrings.
struct Expectation {
    int line = 0, col = 0;
    std::string message;
    std::string link, target, setup_message;
};

Expectation read_expectation(const fs::path& scene) {
    std::ifstream in(scene);
    std::string first, second;
    std::getline(in, first);
    std::getline(in, second);
    Expectation e;
    static const std::regex expect_re(R"(^# expect: (\d+):(\d+): (.+)$)");
    std::smatch m;
    if (!std::regex_match(first, m, expect_re)) {
        ADD_FAILURE() << scene << ": first line must be '# expect: LINE:COL: message', got '"
                      << first << "'";
        return e;
    }
    e.line = std::stoi(m[1]);
    e.col = std::stoi(m[2]);
    e.message = m[3];
    static const std::regex setup_re(R"(^# setup: symlink (\S+) -> (\S+), then expect: (.+)$)");
    if (std::regex_match(second, m, setup_re)) {
        e.link = m[1];
        e.target = m[2];
        e.setup_message = m[3];
    }
    return e;
}

std::vector<std::string> corpus_names() {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(corpus_dir()))
        if (entry.path().extension() == ".toml") names.push_back(entry.path().stem().string());
    std::sort(names.begin(), names.end());
    return names;
}

class MalformedCorpus : public ::testing::TestWithParam<std::string> {};

TEST_P(MalformedCorpus, FailsWithTheExpectedMessageAtTheExpectedLocation) {
    const fs::path source = corpus_dir() / (GetParam() + ".toml");
    const Expectation e = read_expectation(source);
    ASSERT_GT(e.line, 0);

    std::optional<TempDir> tmp;
    fs::path scene = source;
    if (!e.link.empty()) {
        tmp.emplace();
        const fs::path outside = tmp->path() / "outside" / e.target;
        write_text(outside, k_tri + std::string("f 1 2 3\n"));
        scene = tmp->path() / "scene" / source.filename();
        fs::create_directories(scene.parent_path());
        fs::copy_file(source, scene);
        fs::create_directories((scene.parent_path() / e.link).parent_path());
        fs::create_symlink(outside, scene.parent_path() / e.link);
    }

    // A scene that loads may still fail the planner (names in [check.settings.NAME]): plan it
    // against the oracles' names, none of which validates here (each then takes no settings;
    // the CLI corpus test runs the real table).
    Expected<Scene> s = load_scene(scene);
    if (s) {
        std::vector<OracleCandidate> oracles;
        for (const char* n : {"analytic", "povray", "cycles", "eevee", "workbench"})
            oracles.push_back({n, {}, {}, {}});
        if (auto plan = make_plan(*s, {}, oracles); !plan) s = plan.error();
    }
    ASSERT_FALSE(s) << scene << " loaded, but should fail with: " << e.message;
    const Diagnostic& d = s.error();
    EXPECT_EQ(d.kind, ErrorKind::bad_input) << d.format();
    EXPECT_EQ(d.loc.file, scene.string());
    EXPECT_EQ(d.loc.line, e.line) << d.format();
    EXPECT_EQ(d.loc.col, e.col) << d.format();
    EXPECT_NE(d.message.find(e.message), std::string::npos)
        << "message: " << d.message << "\nexpected: " << e.message;
    EXPECT_NE(d.message.find(e.setup_message), std::string::npos)
        << "message: " << d.message << "\nexpected: " << e.setup_message;

    const std::string text = d.format();
    const std::string prefix = fmt::format("{}:{}:{}: error: ", d.loc.file, e.line, e.col);
    EXPECT_EQ(text.rfind(prefix, 0), 0u) << text;
    static const std::regex caret_re(R"((^|\n)    [ \t]*\^\n)");
    EXPECT_TRUE(std::regex_search(text, caret_re)) << "no caret line in:\n" << text;
}

INSTANTIATE_TEST_SUITE_P(Corpus, MalformedCorpus, ::testing::ValuesIn(corpus_names()),
                         [](const ::testing::TestParamInfo<std::string>& p) { return p.param; });

TEST(MalformedCorpusFiles, AtLeastThirtyWithOneExpectationEach) {
    const std::vector<std::string> names = corpus_names();
    EXPECT_GE(names.size(), 30u);
    for (const auto& n : names) {
        const Expectation e = read_expectation(corpus_dir() / (n + ".toml"));
        EXPECT_GT(e.line, 0) << n;
        EXPECT_FALSE(e.message.empty()) << n;
    }
}

} // namespace
} // namespace cl
