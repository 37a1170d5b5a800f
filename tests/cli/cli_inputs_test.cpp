// Hostile inputs end to end: files and numbers that used to crash crosslight, pass the loader
// and fail at render time (exit 3, a replaced report, a history row), or be accepted with
// absurd work. Each must now stop every verb at load with exit 2, the position of the value
// in the scene, and nothing written. Also `compare` on an EXR whose data window is offset.

#include "core/image/image.h"
#include "core/image/image_io.h"
#include "reports/suite/history.h"
#include "tests/cli/scratch.h"

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

namespace {

const fs::path k_source = CL_SOURCE_DIR;
const fs::path k_corpus = k_source / "tests/malformed";

void write_text(const fs::path& p, const std::string& text) {
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
}

/// "FILE:LINE:COL: error: " of the first line of `text` holding `needle`, at the needle's column.
std::string position_of(const fs::path& file, const std::string& text, const std::string& needle) {
    const size_t at = text.find(needle);
    if (at == std::string::npos) return "<" + needle + " not in the scene>";
    const size_t line_start =
        text.rfind('\n', at) == std::string::npos ? 0 : text.rfind('\n', at) + 1;
    const long line = std::count(text.begin(), text.begin() + long(at), '\n') + 1;
    return file.string() + ":" + std::to_string(line) + ":" + std::to_string(at - line_start + 1) +
           ": error: ";
}

/// A textured quad seen by an orthographic camera, raytrace only and no oracles (fast).
const std::string k_textured = R"(format = 1
name = "textured"

[image]
width = 8
height = 8

[camera]
type = "orthographic"
position = [0.0, 0.0, 1.0]
look_at = [0.0, 0.0, 0.0]
height = 1.0

[[light]]
type = "directional"
direction = [0.0, 0.0, -1.0]
irradiance = [1.0, 1.0, 1.0]

[material.grid]
type = "lambert"
albedo = [0.8, 0.6, 0.4]
texture = "textures/grid.png"

[[object]]
type = "quad"
material = "grid"
position = [0.0, 0.0, 0.0]
u = [1.0, 0.0, 0.0]
v = [0.0, 1.0, 0.0]

[check]
methods = ["raytrace"]
oracles = []
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
    const size_t at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
}

bool has_staging_folder(const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir))
        if (e.path().filename().string().find(".tmp") != std::string::npos) return true;
    return false;
}

} // namespace

// Issue defect 1: a 69-byte PNG whose header claims 65535 x 65535 crashed plan, render and
// validate with std::bad_alloc (SIGABRT). Now each exits 2 at the texture's position.
TEST(HostileInputs, HugeTextureHeaderStopsEveryVerbAtTheTexture) {
    Scratch s;
    fs::create_directories(s / "scene/textures");
    const std::string text = slurp(k_source / "scenes/calibration/texture-nearest.toml");
    const fs::path scene = s / "scene/texture-nearest.toml";
    write_text(scene, text);
    fs::copy_file(k_corpus / "textures/header_65535x65535.png",
                  s / "scene/textures/texture-grid.png");
    const std::string at = position_of(scene, text, "\"textures/texture-grid.png\"");
    const std::string message = "texture 'textures/texture-grid.png' is 65535 x 65535 texels";
    for (const std::string verb : {"plan", "render --method raytrace -o out.exr",
                                   "validate --out rep --history h.sqlite --no-progress"}) {
        const std::string args =
            verb.substr(0, verb.find(' ')) + " '" + scene.string() + "'" +
            (verb.find(' ') == std::string::npos ? "" : verb.substr(verb.find(' ')));
        const Result r = s.crosslight(args);
        EXPECT_EQ(r.code, 2) << verb << "\n" << r.err;
        EXPECT_EQ(r.err.rfind(at, 0), 0u) << verb << ": expected " << at << "\n" << r.err;
        EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    }
    EXPECT_FALSE(fs::exists(s / "out.exr"));
    EXPECT_FALSE(fs::exists(s / "rep"));
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
    EXPECT_FALSE(has_staging_folder(s.dir()));
}

// Issue defect 2: a NaN or corrupt texture, a scale of 1e300 and a quad of 1e308 were found at
// render time: plan exited 0 and validate 3, replacing the earlier report and adding a history
// row. Now validate stops at load: exit 2 at the value, the earlier report and history as they
// were, no staging folder left.
TEST(HostileInputs, RenderTimeErrorsAreLoadErrorsAndKeepEarlierOutputs) {
    Scratch s;
    const fs::path scene = s / "scenes/textured.toml";
    write_text(scene, k_textured);
    fs::create_directories(s / "scenes/textures");
    fs::copy_file(k_source / "scenes/calibration/textures/texture-grid.png",
                  s / "scenes/textures/grid.png");
    for (const char* f : {"nan.exr", "truncated.png", "not_an_image.png"})
        fs::copy_file(k_corpus / "textures" / f, s / "scenes/textures" / f);
    const Result good = s.crosslight("validate scenes --out rep --history h.sqlite --no-progress");
    ASSERT_LE(good.code, 1) << good.err;
    ASSERT_TRUE(fs::exists(s / "rep/index.html"));
    const std::string report = slurp(s / "rep/index.html");
    ASSERT_EQ(*cl::history_run_count(s / "h.sqlite"), 1);

    struct Case {
        std::string from, to, at, message;
    };
    const std::vector<Case> cases = {
        {"textures/grid.png", "textures/nan.exr", "\"textures/nan.exr\"",
         "texture 'textures/nan.exr' holds 4 non-finite texel values"},
        {"textures/grid.png", "textures/truncated.png", "\"textures/truncated.png\"",
         "PNG is truncated"},
        {"textures/grid.png", "textures/not_an_image.png", "\"textures/not_an_image.png\"",
         "not a readable image"},
        {"v = [0.0, 1.0, 0.0]\n", "v = [0.0, 1.0, 0.0]\ntransform = { scale = 1e300 }\n", "1e300",
         "'scale' is 1e+300: beyond the scale limit"},
        {"u = [1.0, 0.0, 0.0]", "u = [1e308, 0.0, 0.0]", "1e308",
         "'u[0]' is 1e+308: beyond the extent limit"},
    };
    for (const Case& c : cases) {
        const std::string text = replaced(k_textured, c.from, c.to);
        write_text(scene, text);
        const Result plan = s.crosslight("plan '" + scene.string() + "'");
        EXPECT_EQ(plan.code, 2) << c.to << "\n" << plan.err;
        const Result r = s.crosslight("validate scenes --out rep --history h.sqlite --no-progress");
        EXPECT_EQ(r.code, 2) << c.to << "\n" << r.err;
        const std::string at = position_of(fs::path("scenes/textured.toml"), text, c.at);
        EXPECT_EQ(r.err.rfind(at, 0), 0u) << "expected " << at << "\n" << r.err;
        EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
        EXPECT_TRUE(slurp(s / "rep/index.html") == report) << c.to << ": the report changed";
        EXPECT_EQ(*cl::history_run_count(s / "h.sqlite"), 1) << c.to;
        EXPECT_FALSE(has_staging_folder(s.dir())) << c.to;
    }
}

// `plan` stops at load on the corpus scenes of the issue's cases too (every corpus scene is run
// through render and validate by cli_test.cpp; plan loads the same way, so a few suffice here).
TEST(HostileInputs, PlanRejectsTheIssuesCorpusScenesAtTheirPosition) {
    Scratch s;
    for (const char* name : {"texture_header_65535", "texture_nan_texels", "scale_1e300",
                             "quad_1e308", "far_1e308", "intensity_1e308", "pixel_samples"}) {
        const fs::path scene = k_corpus / (std::string(name) + ".toml");
        std::ifstream f(scene);
        std::string first;
        std::getline(f, first);
        std::smatch m;
        ASSERT_TRUE(std::regex_search(first, m, std::regex(R"(expect:\s*(\d+):(\d+):)"))) << scene;
        const Result r = s.crosslight("plan '" + scene.string() + "'");
        EXPECT_EQ(r.code, 2) << scene << "\n" << r.err;
        const std::string prefix =
            scene.string() + ":" + m[1].str() + ":" + m[2].str() + ": error: ";
        EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << "expected " << prefix << "\n" << r.err;
    }
}

// Issue defect 4: work is bounded per render, pixels x samples per pixel, for a method's knob
// from `--set` (reported as the command line's) and from [check.settings.METHOD] (at the value).
TEST(HostileInputs, PerPixelSampleKnobsAreBoundedByTheWorkLimit) {
    Scratch s;
    // 1024 x 1024 pixels: 1024 samples a pixel is the limit exactly; each knob's own range
    // (pathtrace spp, raytrace samples: up to 65536) let far more through before.
    fs::create_directories(s / "scenes/textures");
    fs::copy_file(k_source / "scenes/calibration/textures/texture-grid.png",
                  s / "scenes/textures/grid.png");
    write_text(s / "scenes/big.toml", replaced(replaced(k_textured, "width = 8", "width = 1024"),
                                               "height = 8\n", "height = 1024\n"));
    Result r = s.crosslight("render scenes/big.toml --method pathtrace --set spp=2048 -o out.exr");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.rfind("<command line>: error: knob 'spp' = '2048': 1024 x 1024 pixels x 2048 "
                          "samples = 2.15e+09 pixel samples: over the work limit of 1073741824",
                          0),
              0u)
        << r.err;
    r = s.crosslight("render scenes/big.toml --method raytrace --set samples=1025 -o out.exr");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("knob 'samples' = '1025'"), std::string::npos) << r.err;
    fs::remove(s / "scenes/big.toml");
    EXPECT_FALSE(fs::exists(s / "out.exr"));

    const fs::path scene = s / "scenes/textured.toml";
    const std::string text =
        replaced(k_textured, "oracles = []\n",
                 "oracles = []\n[check.settings.raytrace]\nsamples = 20000000\n");
    write_text(scene, text);
    const std::string at = position_of(fs::path("scenes/textured.toml"), text, "20000000");
    for (const std::string verb : {"plan scenes/textured.toml",
                                   "validate scenes --out rep --history h.sqlite --no-progress"}) {
        r = s.crosslight(verb);
        EXPECT_EQ(r.code, 2) << verb << "\n" << r.err;
        EXPECT_EQ(r.err.rfind(at, 0), 0u) << verb << ": expected " << at << "\n" << r.err;
    }
    EXPECT_FALSE(fs::exists(s / "rep"));
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
}

// Issue defect 5: `compare` ignored the EXR data window, so an image shifted by 5 pixels
// compared as identical (max_abs 0, pass). The data window is now placed in the display window.
TEST(HostileInputs, CompareSeesAnOffsetDataWindow) {
    Scratch s;
    cl::Image img(16, 8, 3);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 16; ++x)
            img.set_rgb(x, y, {float(x) / 16.0f, float(y) / 8.0f, 0.5f});
    ASSERT_TRUE(cl::write_image((s / "a.exr").string(), img));
    // The same pixels, stored as a data window starting 5 pixels right of the display window.
    OIIO::ImageSpec spec(16, 8, 3, OIIO::TypeDesc::FLOAT);
    spec.x = 5;
    spec.full_x = 0;
    spec.full_y = 0;
    spec.full_width = 16;
    spec.full_height = 8;
    auto out = OIIO::ImageOutput::create((s / "b.exr").string());
    ASSERT_TRUE(out);
    ASSERT_TRUE(out->open((s / "b.exr").string(), spec));
    ASSERT_TRUE(out->write_image(OIIO::TypeDesc::FLOAT, img.data().data()));
    ASSERT_TRUE(out->close());

    const Result same = s.crosslight("compare a.exr a.exr --metric max_abs --max 0");
    EXPECT_EQ(same.code, 0) << same.err;
    const Result shifted = s.crosslight("compare b.exr a.exr --metric max_abs --max 0");
    EXPECT_EQ(shifted.code, 1) << shifted.err;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(shifted.err, m, std::regex(R"(max_abs = ([0-9.eE+-]+))")))
        << shifted.err;
    // Columns 0..4 of b are the zero fill: the largest difference is a's green in the bottom
    // row, 7/8 (the shifted columns differ by 5/16 in red).
    EXPECT_EQ(std::stod(m[1]), 0.875) << shifted.err;
}
