// Oracles failing the ways real tools fail: killed mid-render, missing, too slow. Each must
// give an oracle-error cell (exit code 3) in a finished report. And the cache: a second
// identical request is a hit. And what crosses into the tools carries no scene text.

#include "core/image/image_io.h"
#include "core/scene/loader.h"
#include "oracles/blender/blender.h"
#include "oracles/common/process.h"
#include "oracles/povray/povray.h"
#include "oracles/povray/sdl.h"
#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

const fs::path k_source = CL_SOURCE_DIR;

using cl::cli_test::slurp;

/// The CLI tests' scratch folder (crosslight runs in it with a cache of its own), plus scene copies.
struct Scratch : cl::cli_test::Scratch {
    /// A copy of a calibration scene restricted to `oracles`, in the scratch folder.
    fs::path scene(const std::string& name, const std::string& oracles) const {
        std::string text = slurp(k_source / "scenes/calibration" / (name + ".toml"));
        const auto at = text.find("[check]\n");
        EXPECT_NE(at, std::string::npos);
        text.insert(at + 8, "oracles = [" + oracles + "]\n");
        const fs::path p = dir() / (name + ".toml");
        std::ofstream(p) << text;
        return p;
    }
};

nlohmann::json reference_of(const nlohmann::json& results, const std::string& oracle) {
    for (const auto& r : results["scenes"][0]["references"])
        if (r["oracle"] == oracle) return r;
    return {};
}

} // namespace

TEST(ReferenceCache, SecondRequestIsAHit) {
    Scratch s;
    const std::string scene = (k_source / "scenes/calibration/lambert-point.toml").string();
    ASSERT_EQ(s.crosslight("reference '" + scene + "' --oracle povray -o a.exr --json").code, 0)
        << slurp(s / ".stderr");
    EXPECT_FALSE(nlohmann::json::parse(slurp(s / ".stdout"))["cache_hit"].get<bool>());
    ASSERT_EQ(s.crosslight("reference '" + scene + "' --oracle povray -o b.exr --json").code, 0);
    const auto j = nlohmann::json::parse(slurp(s / ".stdout"));
    EXPECT_TRUE(j["cache_hit"].get<bool>());
    // Same pixels (the files differ in their capture date only).
    auto a = cl::read_image((s.dir() / "a.exr").string()),
         b = cl::read_image((s.dir() / "b.exr").string());
    ASSERT_TRUE(a && b);
    EXPECT_EQ(a->data(), b->data());
    ASSERT_EQ(
        s.crosslight("reference '" + scene + "' --oracle povray --refresh -o c.exr --json").code,
        0);
    EXPECT_FALSE(nlohmann::json::parse(slurp(s / ".stdout"))["cache_hit"].get<bool>());
}

TEST(OracleFailure, MissingPovrayGivesAnOracleErrorCellAndAReport) {
    Scratch s;
    const fs::path scene = s.scene("lambert-point", "\"analytic\", \"povray\"");
    // PATH without povray (crosslight itself is started by its absolute path).
    const int rc =
        s.crosslight("validate '" + scene.string() + "' --no-progress", "PATH=/nonexistent").code;
    EXPECT_EQ(rc, 3) << slurp(s / ".stderr");
    ASSERT_TRUE(fs::exists(s.dir() / "report/index.html"));
    const auto r =
        reference_of(nlohmann::json::parse(slurp(s.dir() / "report/results.json")), "povray");
    EXPECT_FALSE(r["ok"].get<bool>());
    EXPECT_NE(r["error"].get<std::string>().find("not installed"), std::string::npos) << r.dump();
    EXPECT_EQ(r["exit_code"], 3);
}

TEST(OracleFailure, OneSecondTimeoutGivesAnOracleErrorCellAndAReport) {
    Scratch s;
    const fs::path scene = s.scene("lambert-point", "\"analytic\", \"cycles\"");
    // Blender alone takes ~2 s to start: a 1 s limit always fires.
    const int rc =
        s.crosslight("--timeout 1 validate '" + scene.string() + "' --no-progress --quality full")
            .code;
    EXPECT_EQ(rc, 3) << slurp(s / ".stderr");
    ASSERT_TRUE(fs::exists(s.dir() / "report/index.html"));
    const auto r =
        reference_of(nlohmann::json::parse(slurp(s.dir() / "report/results.json")), "cycles");
    EXPECT_FALSE(r["ok"].get<bool>());
    EXPECT_NE(r["error"].get<std::string>().find("timed out"), std::string::npos) << r.dump();
    // The scene's relations list povray, which this copy's [check] oracles leave out: said in
    // the report's notes, not skipped without a word.
    EXPECT_NE(slurp(s.dir() / "report/index.html")
                  .find("[[check.metamorphic]] light-power: povray has no reference on this scene"),
              std::string::npos);
}

TEST(OracleFailure, KillingBlenderMidRenderGivesAnOracleErrorCellAndAReport) {
    Scratch s;
    const fs::path scene = s.scene("lambert-point", "\"analytic\", \"cycles\"");
    std::atomic<bool> done{false};
    std::atomic<bool> killed{false};
    std::thread killer([&] {
        // The Blender whose command line holds this test's folder, and no other process.
        for (int i = 0; i < 1200 && !done && !killed; ++i) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            for (const auto& e : fs::directory_iterator("/proc")) {
                const std::string pid = e.path().filename().string();
                if (pid.find_first_not_of("0123456789") != std::string::npos) continue;
                std::string cmdline = slurp(e.path() / "cmdline");
                const std::string argv0 = cmdline.substr(0, cmdline.find('\0'));
                if (fs::path(argv0).filename() != "blender" ||
                    cmdline.find(s.dir().string()) == std::string::npos)
                    continue;
                ::kill(std::stoi(pid), SIGKILL);
                killed = true;
                break;
            }
        }
    });
    const int rc =
        s.crosslight("validate '" + scene.string() + "' --no-progress --quality full").code;
    done = true;
    killer.join();
    ASSERT_TRUE(killed) << "Blender was never seen running";
    EXPECT_EQ(rc, 3) << slurp(s / ".stderr");
    ASSERT_TRUE(fs::exists(s.dir() / "report/index.html"));
    const auto r =
        reference_of(nlohmann::json::parse(slurp(s.dir() / "report/results.json")), "cycles");
    EXPECT_FALSE(r["ok"].get<bool>());
    EXPECT_NE(r["error"].get<std::string>().find("signal 9"), std::string::npos) << r.dump();
}

// Names are validated by the loader ([a-z0-9][a-z0-9_-]*), and on top of that neither the SDL
// nor the Blender description carries any name or path from the scene: only numbers.
TEST(OracleInputs, CarryNoSceneNamesOrPaths) {
    // Distinctive names, so a match can only mean the name was copied.
    auto scene = cl::load_scene_from_string(R"(format = 1
name = "zq-scene-name"
[image]
width = 8
height = 8
[camera]
position = [0.0, 0.0, 3.0]
look_at = [0.0, 0.0, 0.0]
fov = 40.0
[[light]]
type = "point"
name = "zq-light-name"
position = [0.0, 0.0, 2.0]
intensity = [1.0, 1.0, 1.0]
[material.zq-material-name]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
[[object]]
type = "quad"
name = "zq-object-name"
material = "zq-material-name"
position = [0.0, 0.0, 0.0]
u = [2.0, 0.0, 0.0]
v = [0.0, 2.0, 0.0]
)",
                                            "names.toml");
    ASSERT_TRUE(scene) << scene.error().format();
    const std::string sdl = cl::write_sdl(*scene, cl::SdlOptions{}).text;
    const std::string desc =
        cl::blender_description(*scene, cl::BlenderEngine::cycles, cl::Quality::ci).dump();
    EXPECT_EQ(sdl.find("zq-"), std::string::npos) << sdl;
    EXPECT_EQ(desc.find("zq-"), std::string::npos) << desc;
    // The only directive is #version: no #include, #fopen, #system or #declare of scene text.
    size_t directives = 0;
    for (size_t at = sdl.find('#'); at != std::string::npos; at = sdl.find('#', at + 1))
        ++directives;
    EXPECT_EQ(directives, 1u);
    EXPECT_NE(sdl.find("#version 3.7;"), std::string::npos);
}

// The sandbox: POV-Ray may neither write nor read outside its work folder. (POV-Ray's own
// povray.conf restrictions did not stop #fopen here; bwrap does.)
TEST(OracleInputs, PovrayCannotReadOrWriteOutsideItsWorkFolder) {
    Scratch s;
    const fs::path work = s.dir() / "work", outside = s.dir() / "outside.txt";
    fs::create_directories(work);
    std::ofstream(s.dir() / "secret.txt") << "secret\n";
    std::ofstream(work / "write.pov")
        << "#version 3.7;\n#fopen F \"" << outside.string()
        << "\" write\n#write (F, \"x\")\n#fclose F\nsphere { 0, 1 }\n";
    std::ofstream(work / "read.pov")
        << "#version 3.7;\n#include \"" << (s.dir() / "secret.txt").string()
        << "\"\nsphere { 0, 1 }\n";
    bool sandboxed = false;
    for (const char* pov : {"write.pov", "read.pov"}) {
        cl::ProcessSpec spec{
            cl::povray_command(work, {"-D", std::string("+I") + pov, "+Oout.png", "+W4", "+H4"},
                               sandboxed),
            work,
            60.0,
            work / "log.txt",
            {}};
        auto r = cl::run_process(spec);
        ASSERT_TRUE(r) << r.error().format();
        // A write outside lands in the sandbox's throwaway /tmp (checked below: nothing real
        // appears); a read outside finds no file, so the parse fails.
        if (std::string(pov) == "read.pov")
            EXPECT_NE(r->exit_code, 0) << "POV-Ray read outside its folder\n" << r->log;
    }
    EXPECT_TRUE(sandboxed) << "bwrap is not installed (crosslight.sh installs bubblewrap)";
    EXPECT_FALSE(fs::exists(outside));
}

// The .blend a user can open, and the translated inputs for inspection.
TEST(Export, WritesPovraySdlBlenderJsonAndABlendFile) {
    Scratch s;
    const std::string scene = (k_source / "scenes/calibration/mirror-emitter.toml").string();
    ASSERT_EQ(s.crosslight("export '" + scene + "' --to povray -o scene.pov").code, 0)
        << slurp(s / ".stderr");
    EXPECT_NE(slurp(s.dir() / "scene.pov").find("#version 3.7;"), std::string::npos);
    ASSERT_EQ(s.crosslight("export '" + scene + "' --to blender -o scene.json").code, 0)
        << slurp(s / ".stderr");
    EXPECT_EQ(nlohmann::json::parse(slurp(s.dir() / "scene.json"))["engine"], "CYCLES");
    ASSERT_EQ(s.crosslight("export '" + scene + "' --to blender -o scene.blend").code, 0)
        << slurp(s / ".stderr");
    EXPECT_EQ(slurp(s.dir() / "scene.blend").rfind("BLENDER", 0), 0u); // the .blend magic
    for (const auto& e : fs::directory_iterator(s.dir()))
        EXPECT_EQ(e.path().filename().string().rfind(".crosslight-blend", 0), std::string::npos)
            << "work folder left behind";
}
