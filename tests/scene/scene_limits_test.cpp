// The limits of core/scene/limits.h at load time: what the malformed corpus cannot hold (files
// too large to commit, limits that depend on the rest of the scene, the knob budget of the
// planner), and that the suite's own scenes stay legal and quiet.

#include "core/image/image_io.h"
#include "core/image/texture.h"
#include "core/scene/limits.h"
#include "core/scene/loader.h"
#include "core/scene/obj.h"
#include "core/scene/planner.h"
#include "core/scene/tessellate.h"
#include "tests/scene/scene_test_util.h"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <unistd.h>

namespace cl {
namespace {

namespace fs = std::filesystem;

using namespace cl::scene_test;

Expected<Scene> load_text(const std::string& text, const fs::path& file) {
    write_text(file, text);
    return load_scene(file);
}

/// The line of `text` holding `needle` (1-based), for expected locations.
int line_of(const std::string& text, const std::string& needle) {
    const size_t at = text.find(needle);
    return at == std::string::npos
               ? 0
               : int(std::count(text.begin(), text.begin() + long(at), '\n')) + 1;
}

std::vector<fs::path> suite_scenes() {
    std::vector<fs::path> out;
    for (const auto& e : fs::recursive_directory_iterator(fs::path(CL_SOURCE_DIR) / "scenes"))
        if (e.path().extension() == ".toml") out.push_back(e.path());
    std::sort(out.begin(), out.end());
    return out;
}

// ---- the suite stays legal ---------------------------------------------------------------

// Every scene of the suite loads within every limit and draws no precision warning; the
// million-triangle scene (the largest work the suite asks for) among them.
TEST(SceneLimits, EverySuiteSceneLoadsQuietly) {
    const auto scenes = suite_scenes();
    ASSERT_GE(scenes.size(), 20u);
    for (const fs::path& f : scenes) {
        const Expected<Scene> s = load_scene(f);
        ASSERT_TRUE(s) << s.error().format();
        // The stiff cases of scenes/stress (rt-1's 2e-6 m sphere, rt-2's unit sphere at 1e6 m, rt-6
        // at 1e5 m) ask beyond float32 on purpose: the warning is their subject, their probes say
        // whether the methods survive it (scenes/stress/STIFF-CASES.md "Scene per case").
        const bool stiff_case = f.parent_path().filename() == "stress" &&
                                f.stem().string().find("-scale-") == std::string::npos;
        for (const Diagnostic& w : s->warnings) {
            if (!stiff_case) {
                EXPECT_EQ(w.message.find("float32"), std::string::npos) << w.format();
            }
        }
        for (const Material& m : s->materials)
            if (m.texture) EXPECT_TRUE(m.texture->data) << f << ": texture not decoded at load";
    }
    const Expected<Scene> million =
        load_scene(fs::path(CL_SOURCE_DIR) / "scenes/raster/million-triangles.toml");
    ASSERT_TRUE(million);
    int64_t triangles = 0;
    for (const Object& o : million->objects)
        triangles += tessellated_triangles(o);
    EXPECT_EQ(triangles, 1002000);
    EXPECT_LE(16 * triangles, k_max_scene_triangles);
}

// The count the limit uses is the one tessellate() makes.
TEST(SceneLimits, TriangleCountIsTessellates) {
    std::vector<Object> objects;
    for (int seg : {3, 4, 5, 16, 64, 301}) {
        Object o;
        o.shape = Sphere{Vec3(0), 1.0, seg};
        objects.push_back(o);
    }
    Object quad;
    quad.shape = Quad{Vec3(0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
    objects.push_back(quad);
    Object box;
    box.shape = Box{Vec3(0), Vec3(1)};
    objects.push_back(box);
    for (const Object& o : objects) {
        const auto mesh = tessellate(o);
        ASSERT_TRUE(mesh);
        EXPECT_EQ(tessellated_triangles(o), int64_t(mesh->triangle_count()));
    }
    Object largest;
    largest.shape = Sphere{Vec3(0), 1.0, 4096}; // the format's largest segments stays legal
    EXPECT_LE(tessellated_triangles(largest), k_max_scene_triangles);
}

// ---- textures: decoded once at load, within the scene's budget ---------------------------

TEST(SceneLimits, TexturesAreDecodedOnceAndShared) {
    TempDir d;
    fs::create_directories(d / "t");
    ASSERT_TRUE(write_image((d / "t/a.png").string(), Image(4, 2, 3, 0.5f)));
    const std::string text = std::string(k_base) +
                             "[material.a]\ntype = \"lambert\"\nalbedo = [1, 1, 1]\n"
                             "texture = \"t/a.png\"\n"
                             "[material.b]\ntype = \"lambert\"\nalbedo = [1, 1, 1]\n"
                             "texture = \"t/a.png\"\n";
    const Expected<Scene> s = load_text(text, d / "s.toml");
    ASSERT_TRUE(s) << s.error().format();
    const auto& ta = s->materials[1].texture->data;
    ASSERT_TRUE(ta);
    EXPECT_EQ(ta, s->materials[2].texture->data);
    EXPECT_EQ(ta->width(), 4);
    auto same = texture_of(*s->materials[1].texture);
    ASSERT_TRUE(same);
    EXPECT_EQ(*same, ta); // renderers take the loader's copy
}

// Two textures that fit one at a time but not together: the second, 4096 x 4096 (just under
// 256 MiB with its mips), is refused from its header (a 69-byte file) at its own `texture`
// value once a 256 x 256 one (1 MiB) has taken its share, with a note on what that took.
TEST(SceneLimits, TheTextureBudgetIsTheScenes) {
    TempDir d;
    fs::create_directories(d / "t");
    ASSERT_TRUE(write_image((d / "t/small.png").string(), Image(256, 256, 3, 0.25f)));
    fs::copy_file(fs::path(CL_SOURCE_DIR) / "tests/malformed/textures/header_4096x4096.png",
                  d / "t/header.png");
    EXPECT_LE(Texture::decoded_bytes(4096, 4096), k_max_scene_texture_bytes);
    EXPECT_GT(Texture::decoded_bytes(4096, 4096) + Texture::decoded_bytes(256, 256),
              k_max_scene_texture_bytes);
    const std::string material = "[material.{}]\ntype = \"lambert\"\nalbedo = [1, 1, 1]\n"
                                 "texture = \"t/{}.png\"\n";
    const std::string one = std::string(k_base) +
                            fmt::format(fmt::runtime(material), "a", "small") +
                            fmt::format(fmt::runtime(material), "b", "small");
    ASSERT_TRUE(load_text(one, d / "one.toml")); // the same file twice counts once
    const std::string two = std::string(k_base) +
                            fmt::format(fmt::runtime(material), "a", "small") +
                            fmt::format(fmt::runtime(material), "b", "header");
    const Expected<Scene> s = load_text(two, d / "two.toml");
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().loc.line, line_of(two, "t/header.png"));
    EXPECT_EQ(s.error().loc.col, 11);
    EXPECT_NE(s.error().message.find("texture 't/header.png' is 4096 x 4096 texels: 256 MiB "
                                     "decoded (RGB float with its mip chain), over the 255 MiB it "
                                     "may use"),
              std::string::npos)
        << s.error().format();
    ASSERT_EQ(s.error().notes.size(), 1u);
    EXPECT_NE(s.error().notes[0].find("may take 256 MiB decoded in all; the ones before this one "
                                      "take 1.0 MiB"),
              std::string::npos)
        << s.error().notes[0];
}

// ---- meshes: file size and triangles, before parsing -------------------------------------

// An OBJ one byte over the size limit, as a sparse file: refused from its size on disk at the
// scene's `file` value, nothing read.
TEST(SceneLimits, AnObjOverTheSizeLimitIsRefusedUnread) {
    TempDir d;
    write_text(d / "m/huge.obj", "");
    fs::resize_file(d / "m/huge.obj", uintmax_t(k_max_obj_bytes) + 1);
    const std::string text =
        std::string(k_base) +
        "[[object]]\ntype = \"mesh\"\nmaterial = \"white\"\nfile = \"m/huge.obj\"\n";
    const Expected<Scene> s = load_text(text, d / "s.toml");
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(s.error().loc.line, line_of(text, "m/huge.obj"));
    EXPECT_NE(s.error().message.find(fmt::format("mesh is {} bytes: over the limit of {} bytes",
                                                 k_max_obj_bytes + 1, k_max_obj_bytes)),
              std::string::npos)
        << s.error().format();
}

// The strict scanner counts triangles (n - 2 per face) and stops at the face that crosses the
// limit, before tinyobjloader allocates anything.
TEST(SceneLimits, ObjTrianglesAreCountedByTheScanner) {
    const std::string obj = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf 1 2 3\n";
    ObjLimits limits;
    limits.max_triangles = 3;
    EXPECT_TRUE(parse_obj(obj, "m.obj", limits));
    limits.max_triangles = 2;
    const auto r = parse_obj(obj, "m.obj", limits);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().loc.line, 6);
    EXPECT_EQ(r.error().loc.col, 1);
    EXPECT_NE(
        r.error().message.find("this face brings the mesh to 3 triangles: over the limit of 2"),
        std::string::npos)
        << r.error().message;
    limits.max_bytes = 10;
    EXPECT_FALSE(parse_obj(obj, "m.obj", limits));
}

// ---- numbers: magnitudes that are fine, and the precision warning ------------------------

// Directions are normalised whatever their finite length, and scales inside the limits load.
TEST(SceneLimits, HugeDirectionsAndModestScalesAreFine) {
    TempDir d;
    const std::string text = std::string(k_base) +
                             "[[light]]\ntype = \"directional\"\ndirection = [0, -1e300, 0]\n"
                             "irradiance = [1, 1, 1]\n"
                             "[[object]]\ntype = \"sphere\"\nmaterial = \"white\"\n"
                             "center = [0, 0, 0]\nradius = 1e-3\ntransform = { scale = 1e3 }\n";
    const Expected<Scene> s = load_text(text, d / "s.toml");
    ASSERT_TRUE(s) << s.error().format();
    EXPECT_EQ(std::get<DirectionalLight>(s->lights[0].shape).direction, Vec3(0, -1, 0));
    const std::string up = std::string(k_base).replace(std::string(k_base).find("fov = 40"), 8,
                                                       "fov = 40\nup = [0, 1e308, 0]");
    const Expected<Scene> u = load_text(up, d / "u.toml");
    ASSERT_TRUE(u) << u.error().format();
    EXPECT_EQ(u->camera.up, Vec3(0, 1e308, 0));
}

// A unit sphere 1e9 m from the origin is within the extent limit, but float32 spaces values
// 64 m apart there: a warning at the object, not an error.
TEST(SceneLimits, AnObjectFloat32CannotResolveIsAWarning) {
    TempDir d;
    const std::string text = std::string(k_base) +
                             "[[object]]\ntype = \"sphere\"\nmaterial = \"white\"\n"
                             "center = [1e9, 0, 0]\nradius = 1\n";
    const Expected<Scene> s = load_text(text, d / "s.toml");
    ASSERT_TRUE(s) << s.error().format();
    ASSERT_EQ(s->warnings.size(), 1u);
    EXPECT_EQ(s->warnings[0].loc.line, line_of(text, "[[object]]"));
    EXPECT_NE(s->warnings[0].message.find("object #1 is 2 m across at 1e+09 m from the origin (or "
                                          "the camera): float32, as Embree and OpenGL use, "
                                          "resolves 64 m there"),
              std::string::npos)
        << s->warnings[0].message;
    EXPECT_EQ(float_spacing(1.0), std::ldexp(1.0, -23));
    EXPECT_EQ(float_spacing(1e9), 64.0);
}

// ---- the knob budget: pixels x samples per pixel, at the knob's value ---------------------

class SamplesMethod : public Method {
  public:
    std::string name() const override { return "pt"; }
    std::string description() const override { return "a method with a per-pixel knob"; }
    std::vector<Knob> knobs() const override {
        return {{"spp", "64", "paths per pixel", KnobKind::pixel_samples},
                {"light_samples", "1", "per light", KnobKind::plain}};
    }
    std::vector<std::string> unsupported(const Scene&) const override { return {}; }
    std::vector<Pass> passes(const Scene&) const override { return {}; }
    Expected<RenderResult> render(const Scene&, const Options&) const override {
        return RenderResult{};
    }
};

TEST(SceneLimits, PerPixelKnobsAreBoundedByTheWorkLimit) {
    const SamplesMethod m;
    const ImageSpec image{1024, 1024, 1};
    Options o;
    o.values["spp"] = SettingValue{"1024", SourceLoc{"s.toml", 9, 7}};
    EXPECT_TRUE(check_knobs(m, o, &image)); // 2^30 exactly
    o.values["spp"].text = "1025";
    const Status over = check_knobs(m, o, &image);
    ASSERT_FALSE(over);
    EXPECT_EQ(over.error().loc.line, 9);
    EXPECT_EQ(over.error().loc.col, 7);
    EXPECT_NE(
        over.error().message.find("knob 'spp' = '1025': 1024 x 1024 pixels x 1025 samples = "
                                  "1.07e+09 pixel samples: over the work limit of 1073741824"),
        std::string::npos)
        << over.error().message;
    EXPECT_TRUE(check_knobs(m, o));               // without an image: names only
    o.values["spp"].text = "9223372036854775807"; // no overflow in the product
    EXPECT_FALSE(check_knobs(m, o, &image));
    o.values["spp"].text = "lots"; // the method's own parser reports it
    EXPECT_TRUE(check_knobs(m, o, &image));
    o.values.clear();
    o.values["light_samples"] = SettingValue{"100000000", SourceLoc{"s.toml", 3, 1}};
    EXPECT_TRUE(check_knobs(m, o, &image)); // not a per-pixel knob

    // In the planner: [check.settings.pt] spp over the limit stops the plan at the value.
    Scene s;
    s.name = "budget";
    s.image = image;
    s.check.settings["pt"]["spp"] = SettingValue{"100000", SourceLoc{"s.toml", 12, 7}};
    const auto plan = make_plan(s, {&m}, {});
    ASSERT_FALSE(plan);
    EXPECT_EQ(plan.error().loc.line, 12);
    EXPECT_NE(plan.error().message.find("over the work limit"), std::string::npos);
}

} // namespace
} // namespace cl
