// End-to-end tests of the crosslight command line: each runs the real binary in a scratch
// folder and checks exit codes, diagnostics, and which files exist afterwards.

#include "core/image/image_io.h"
#include "oracles/common/process.h"
#include "reports/suite/history.h"
#include "reports/suite/results.h"
#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <sys/mount.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::copy_scenes;
using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

const fs::path k_source = CL_SOURCE_DIR;

/// Copies a scene folder into the scratch folder so goldens and edits stay out of the tree.
struct Expectation {
    int line = 0, col = 0;
    std::string message;
};

/// The first line of a malformed scene: "# expect: LINE:COL: message substring".
Expectation expectation_of(const fs::path& file) {
    std::ifstream f(file);
    std::string first;
    std::getline(f, first);
    std::smatch m;
    Expectation e;
    if (std::regex_search(first, m, std::regex(R"(expect:\s*(\d+):(\d+):\s*(.*))"))) {
        e.line = std::stoi(m[1]);
        e.col = std::stoi(m[2]);
        e.message = m[3];
        while (!e.message.empty() && std::isspace(static_cast<unsigned char>(e.message.back())))
            e.message.pop_back();
    }
    return e;
}

std::vector<fs::path> malformed_scenes() {
    std::vector<fs::path> v;
    for (const auto& e : fs::directory_iterator(k_source / "tests/malformed"))
        if (e.path().extension() == ".toml") v.push_back(e.path());
    std::sort(v.begin(), v.end());
    return v;
}

} // namespace

class MalformedScene : public ::testing::TestWithParam<fs::path> {};

// Every malformed scene: exit 2, FILE:LINE:COL with the expected position, and no file written
// by render (its -o target) or by validate (report folder, history database).
TEST_P(MalformedScene, RejectedWithPositionAndNothingWritten) {
    Scratch s;
    const fs::path scene = GetParam();
    const Expectation e = expectation_of(scene);
    ASSERT_GT(e.line, 0) << scene << " lacks its '# expect: LINE:COL: message' first line";
    const Result r = s.crosslight("render '" + scene.string() + "' --method raytrace -o out.exr");
    EXPECT_EQ(r.code, 2) << r.err;
    const std::string prefix =
        scene.string() + ":" + std::to_string(e.line) + ":" + std::to_string(e.col) + ": error: ";
    EXPECT_EQ(r.err.rfind(prefix, 0), 0u) << "expected prefix " << prefix << "\ngot:\n" << r.err;
    EXPECT_NE(r.err.find(e.message), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("^"), std::string::npos) << "no caret line:\n" << r.err;
    EXPECT_FALSE(fs::exists(s / "out.exr"));
    for (const auto& f : fs::directory_iterator(s.dir()))
        EXPECT_EQ(f.path().filename().string()[0], '.') << "unexpected output " << f.path();
}

// validate over the whole corpus: one diagnostic per file, each at its position, exit 2, and
// neither the report folder nor the history database is created.
TEST(MalformedCorpus, ValidateReportsEveryFileAndWritesNothing) {
    Scratch s;
    const Result v = s.crosslight("validate '" + (k_source / "tests/malformed").string() +
                                  "' --out rep --history h.sqlite --no-progress");
    EXPECT_EQ(v.code, 2);
    for (const fs::path& scene : malformed_scenes()) {
        const Expectation e = expectation_of(scene);
        const std::string at = scene.string() + ":" + std::to_string(e.line) + ":" +
                               std::to_string(e.col) + ": error: ";
        EXPECT_NE(v.err.find(at), std::string::npos) << at;
    }
    EXPECT_FALSE(fs::exists(s / "rep"));
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
    for (const auto& f : fs::directory_iterator(s.dir()))
        EXPECT_EQ(f.path().filename().string()[0], '.') << "unexpected output " << f.path();
}

INSTANTIATE_TEST_SUITE_P(Corpus, MalformedScene, ::testing::ValuesIn(malformed_scenes()),
                         [](const ::testing::TestParamInfo<fs::path>& info) {
                             std::string n = info.param.stem().string();
                             for (char& c : n)
                                 if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                             return n;
                         });

TEST(MalformedCorpus, HasAtLeastTwentyFiveScenes) {
    EXPECT_GE(malformed_scenes().size(), 25u);
}

TEST(Cli, UnknownVerbAndBadOptionsExitTwo) {
    Scratch s;
    EXPECT_EQ(s.crosslight("frobnicate").code, 2);
    EXPECT_EQ(s.crosslight("render").code, 2);
    const Result r =
        s.crosslight("render '" + (k_source / "scenes/calibration/lambert-point.toml").string() +
                     "' --method no-such-method -o x.exr");
    EXPECT_EQ(r.code, 2);
    EXPECT_NE(r.err.find("unknown method 'no-such-method'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "x.exr"));
}

// A typed knob's bad value is bad_input at the value, from the declaration (core/scene/knob.h).
TEST(Cli, BadKnobValueIsBadInputFromItsDeclaration) {
    Scratch s;
    const Result r =
        s.crosslight("render '" + (k_source / "scenes/calibration/lambert-point.toml").string() +
                     "' --method raster --set samples=x -o x.exr");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(
        r.err.rfind(
            "<command line>: error: raster knob samples = 'x': expected an integer in 1..256 or "
            "'scene'",
            0),
        0u)
        << r.err;
    EXPECT_FALSE(fs::exists(s / "x.exr"));
}

// `crosslight methods` lists every knob from its declaration: type, range, default, unit.
TEST(Cli, MethodsListsKnobsFromTheirDeclarations) {
    Scratch s;
    Result r = s.crosslight("methods raster");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("samples = scene  (an integer in 1..256 or 'scene')"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("shading = phong  (one of flat, gouraud, phong)"), std::string::npos)
        << r.out;
    r = s.crosslight("methods --json");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("\"cost_axis\": true"), std::string::npos) << r.out;
    r = s.crosslight("methods nope");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("unknown method 'nope'"), std::string::npos) << r.err;
}

TEST(Cli, BadKnobIsBadInput) {
    Scratch s;
    const Result r =
        s.crosslight("render '" + (k_source / "scenes/calibration/lambert-point.toml").string() +
                     "' --method raytrace --set no_such_knob=3 -o x.exr");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("no knob 'no_such_knob'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "x.exr"));
}

TEST(Cli, PlanJsonListsMethodsOraclesAndReasons) {
    Scratch s;
    const Result r = s.crosslight(
        "plan '" + (k_source / "scenes/calibration/lambert-point.toml").string() + "' --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["scene"], "lambert-point");
    ASSERT_FALSE(j["methods"].empty());
    for (const auto& m : j["methods"])
        if (!m["runs"].get<bool>()) EXPECT_FALSE(m["reasons"].empty()) << m.dump();
    for (const auto& o : j["oracles"])
        if (!o["runs"].get<bool>()) EXPECT_FALSE(o["reasons"].empty()) << o.dump();
}

TEST(Cli, CompareIdenticalPassesAndOnePercentBrighterFails) {
    Scratch s;
    cl::Image a(8, 8, 3, 0.25f), b = a;
    for (float& v : b.data())
        v *= 1.01f; // 1% brighter
    ASSERT_TRUE(cl::write_image((s / "a.exr").string(), a));
    ASSERT_TRUE(cl::write_image((s / "b.exr").string(), b));
    EXPECT_EQ(s.crosslight("compare a.exr a.exr --metric max_abs --max 0").code, 0);
    // max_rel of 1.01 x against x is 0.01 > 1e-3: must fail with exit 1.
    const Result r = s.crosslight("compare b.exr a.exr --metric max_rel --max 1e-3 --json");
    EXPECT_EQ(r.code, 1) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_NEAR(j["metrics"]["max_rel"].get<double>(), 0.01, 1e-6); // float32 rounding of 0.25*1.01
    EXPECT_NEAR(j["gain"].get<double>(), 1.0 / 1.01, 1e-6);
    EXPECT_EQ(j["verdict"], "fail");
    // Shape mismatch is bad input.
    ASSERT_TRUE(cl::write_image((s / "c.exr").string(), cl::Image(4, 8, 3, 0.25f)));
    EXPECT_EQ(s.crosslight("compare a.exr c.exr").code, 2);
    EXPECT_EQ(s.crosslight("compare a.exr missing.exr").code, 2);
}

TEST(Cli, RenderPassesCalibrationProbesAndWritesJson) {
    Scratch s;
    const Result r =
        s.crosslight("render '" + (k_source / "scenes/calibration/lambert-point.toml").string() +
                     "' --method raytrace -o out.exr --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    EXPECT_EQ(j["probes_failed"], 0);
    EXPECT_FALSE(j["probes"].empty());
    EXPECT_TRUE(fs::exists(s / "out.exr"));
}

// A method's warning about its own answer is printed and in the JSON (issue 12: the raycast
// form factors of a 99% closed box lose 0.4% a bounce, -29% in the image). ~1 s: 384 patches.
TEST(Cli, RenderPrintsTheMethodsEnergyWarning) {
    Scratch s;
    const Result r =
        s.crosslight("render '" + (k_source / "scenes/stress/closed-box-99.toml").string() +
                     "' --method radiosity --set form_factor=raycast -o out.exr --json");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("warning: energy balance: the raycast form factors lose"),
              std::string::npos)
        << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["warnings"].size(), 1u);
    EXPECT_NE(j["warnings"][0].get<std::string>().find("too dark"), std::string::npos);
}

// validate writes the report, JUnit and one history row per run; a later malformed run exits 2
// and leaves the earlier report and history exactly as they were.
TEST(Cli, ValidateWritesReportJunitHistoryAndBadInputKeepsThem) {
    Scratch s;
    const fs::path scenes = copy_scenes(s, "calibration");
    const Result r = s.crosslight(
        "validate scenes/calibration --out rep --history h.sqlite --junit j.xml --no-progress");
    ASSERT_LE(r.code, 1) << r.err;
    for (const char* f :
         {"rep/index.html", "rep/results.json", "rep/junit.xml", "j.xml", "h.sqlite"})
        EXPECT_TRUE(fs::exists(s / f)) << f;
    const auto results = nlohmann::json::parse(slurp(s / "rep/results.json"));
    EXPECT_FALSE(results["scenes"].empty());
    EXPECT_NE(slurp(s / "rep/index.html").find("Calibration"), std::string::npos);
    EXPECT_EQ(*cl::history_run_count(s / "h.sqlite"), 1);

    const std::string before = slurp(s / "rep/index.html");
    std::ofstream(scenes / "zz-broken.toml") << "format = 1\nname = \"zz-broken\"\n[image\n";
    const Result bad =
        s.crosslight("validate scenes/calibration --out rep --history h.sqlite --no-progress");
    EXPECT_EQ(bad.code, 2) << bad.err;
    EXPECT_NE(bad.err.find("zz-broken.toml:3:"), std::string::npos) << bad.err;
    EXPECT_EQ(slurp(s / "rep/index.html"), before);
    EXPECT_EQ(*cl::history_run_count(s / "h.sqlite"), 1);
}

// The regression path: no golden -> n.a.; accept writes it; the same render then passes; a 1%
// brighter light fails the bit-exact golden tolerance.
TEST(Cli, AcceptThenRegressionPassesAndBrighterLightFails) {
    Scratch s;
    const fs::path scenes = copy_scenes(s, "calibration");
    const fs::path scene = scenes / "lambert-point.toml";
    Result r = s.crosslight("validate scenes/calibration/lambert-point.toml --out rep --history "
                            "h.sqlite --no-progress");
    ASSERT_EQ(r.code, 0) << r.err;
    auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
    bool saw_na = false;
    for (const auto& c : j["scenes"][0]["comparisons"])
        if (c["kind"] == "regression") saw_na = c["verdict"] == "n.a.";
    EXPECT_TRUE(saw_na);
    r = s.crosslight("accept scenes/calibration/lambert-point.toml --report rep");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(scenes / "golden/lambert-point.raytrace.exr"));
    r = s.crosslight("validate scenes/calibration/lambert-point.toml --out rep --history h.sqlite "
                     "--no-progress");
    EXPECT_EQ(r.code, 0) << r.err;

    // Scale every light intensity by 1.01 in the scene text.
    std::string text = slurp(scene);
    std::smatch m;
    const std::regex intensity(
        R"(intensity\s*=\s*\[\s*([0-9.eE+-]+)\s*,\s*([0-9.eE+-]+)\s*,\s*([0-9.eE+-]+)\s*\])");
    ASSERT_TRUE(std::regex_search(text, m, intensity))
        << "scene has no point-light intensity triple";
    std::ostringstream repl;
    repl.precision(17);
    repl << "intensity = [" << std::stod(m[1]) * 1.01 << ", " << std::stod(m[2]) * 1.01 << ", "
         << std::stod(m[3]) * 1.01 << "]";
    text = m.prefix().str() + repl.str() + m.suffix().str();
    std::ofstream(scene) << text;
    r = s.crosslight("validate scenes/calibration/lambert-point.toml --out rep --history h.sqlite "
                     "--no-progress");
    EXPECT_EQ(r.code, 1) << r.err;
    j = nlohmann::json::parse(slurp(s / "rep/results.json"));
    std::string regression;
    for (const auto& c : j["scenes"][0]["comparisons"])
        if (c["kind"] == "regression") regression = c["verdict"];
    EXPECT_EQ(regression, "fail");
    EXPECT_EQ(*cl::history_run_count(s / "h.sqlite"), 3);
}

// Issue 5's texture-filter figure: each filter against the method's own supersampled pixel
// integral (--truth-set). On a checkerboard receding to the horizon the error must fall from
// nearest (aliasing) to bilinear to trilinear (mip-mapped); measured RMSE 0.297 / 0.120 /
// 0.100. Trilinear keeps an error against the pixel integral: GL's isotropic footprint
// (the longer derivative decides the level) over-blurs along the grazing direction.
TEST(Cli, StudyAgainstTheMethodsOwnSupersampledReference) {
    Scratch s;
    const std::string scene = (k_source / "scenes/raster/checker-horizon.toml").string();
    const Result r =
        s.crosslight("--no-cache study '" + scene +
                     "' --method raster --sweep filter=nearest,bilinear,trilinear "
                     "--truth-set samples=64 --truth-set filter=nearest --out st --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["points"].size(), 3u);
    const double nearest = j["points"][0]["rmse"], bilinear = j["points"][1]["rmse"],
                 trilinear = j["points"][2]["rmse"];
    EXPECT_GT(nearest, bilinear);
    EXPECT_GT(bilinear, trilinear);
    EXPECT_GT(trilinear, 0.0); // a real reference, not the last sweep point standing in
    EXPECT_NE(j.dump().find("the method's own reference"), std::string::npos);
    // The filter is a category: grouped, never given an order.
    ASSERT_EQ(j["fits"].size(), 1u) << j["fits"].dump(2);
    EXPECT_FALSE(j["fits"][0].contains("order"));
    EXPECT_NE(j["fits"][0]["reason"].get<std::string>().find("categorical"), std::string::npos);
    // Each point timed 3 times by default; raster is deterministic, so one seed.
    EXPECT_EQ(j["points"][0]["seconds"]["runs"].size(), 3u);
    EXPECT_EQ(j["rows"].size(), 9u);
}

// A stochastic method over seeds: error is the mean over seeds with its spread, and a numeric
// axis gets an order with its interval against the knob and against time.
TEST(Cli, StudyFitsOrdersWithIntervalsOverSeeds) {
    Scratch s;
    const std::string scene = (k_source / "scenes/calibration/area-light.toml").string();
    const Result r = s.crosslight("--no-cache study '" + scene +
                                  "' --method pathtrace --sweep spp=4,16,64 "
                                  "--repeat 2 --seeds 3 --out st --json");
    ASSERT_EQ(r.code, 0) << r.err;
    const auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["points"].size(), 3u);
    EXPECT_EQ(j["rows"].size(), 18u); // 3 points x 3 seeds x 2 repeats
    EXPECT_GT(j["points"][0]["spread"].get<double>(), 0.0);
    EXPECT_EQ(j["truth_rmse"], 0.0); // a closed form
    ASSERT_EQ(j["fits"].size(), 2u) << j["fits"].dump(2);
    EXPECT_EQ(j["fits"][0]["against"], "spp");
    EXPECT_EQ(j["fits"][1]["against"], "time");
    const double order = j["fits"][0]["order"];
    EXPECT_LT(j["fits"][0]["interval"][0].get<double>(), order);
    EXPECT_GT(j["fits"][0]["interval"][1].get<double>(), order);
    // Scrambled Sobol on a smooth integrand: about spp^-1.5 (the scene's study derives it).
    EXPECT_LT(order, -1.2);
    EXPECT_GT(order, -1.8);
}

// expect_order makes a study a verdict: the area-light study passes with the default sampler
// and fails when the sampler is forced to independent random points (order -0.5).
TEST(Cli, ExpectedOrderFailsWhenTheSamplerLosesItsStratification) {
    Scratch s;
    const fs::path scenes = copy_scenes(s, "calibration");
    const fs::path f = scenes / "area-light.toml";
    std::string text = slurp(f);
    // Only the closed form as oracle: the verdict under test is the study's, and Blender's
    // renders of this scene would add a minute to the test.
    const std::string truth = "truth = \"analytic\"";
    ASSERT_NO_FATAL_FAILURE(
        cl::cli_test::replace_once(text, truth, truth + "\noracles = [\"analytic\"]"));
    std::ofstream(f) << text;
    const std::string only = " --no-progress --history h.sqlite scenes/calibration/area-light.toml";
    {
        const Result r = s.crosslight("validate --out good" + only);
        ASSERT_LE(r.code, 1) << r.err;
        const auto j = nlohmann::json::parse(slurp(s / "good/results.json"));
        bool found = false;
        for (const auto& c : j["scenes"][0]["comparisons"])
            if (c["kind"] == "study") {
                found = true;
                EXPECT_EQ(c["verdict"], "pass") << c.dump(2);
            }
        EXPECT_TRUE(found);
    }
    // The same scene with the study's points forced onto random samples.
    text = slurp(f);
    const std::string key = "sweep = [\"spp=4,16,64\"]";
    ASSERT_NO_FATAL_FAILURE(
        cl::cli_test::replace_once(text, key, key + "\nset = [\"sampler=random\"]"));
    std::ofstream(f) << text;
    const Result r = s.crosslight("validate --out bad" + only);
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("OUTSIDE"), std::string::npos) << r.err;
}

// validate runs the scene's [[check.study]] and records it (informational without expect_order).
TEST(Cli, ValidateRunsTheScenesStudyIntoResultsJson) {
    Scratch s;
    const fs::path scenes = copy_scenes(s, "raster");
    const Result r =
        s.crosslight("validate scenes/raster/checker-horizon.toml --out rep --history h.sqlite "
                     "--no-progress");
    ASSERT_LE(r.code, 1) << r.err;
    const auto results = nlohmann::json::parse(slurp(s / "rep/results.json"));
    ASSERT_EQ(results["scenes"].size(), 1u);
    const auto& studies = results["scenes"][0]["studies"];
    ASSERT_EQ(studies.size(), 1u) << studies.dump(2);
    EXPECT_EQ(studies[0]["method"], "raster");
    EXPECT_EQ(studies[0]["error"], "");
    const auto& pts = studies[0]["points"];
    ASSERT_EQ(pts.size(), 3u);
    EXPECT_EQ(pts[0]["settings"]["filter"], "nearest");
    EXPECT_EQ(pts[2]["settings"]["filter"], "trilinear");
    // The same ordering `crosslight study` shows (StudyAgainstTheMethodsOwnSupersampledReference).
    const double nearest = pts[0]["rmse"], bilinear = pts[1]["rmse"], trilinear = pts[2]["rmse"];
    EXPECT_GT(nearest, bilinear);
    EXPECT_GT(bilinear, trilinear);
    EXPECT_GT(trilinear, 0.0);
    EXPECT_NE(studies[0]["truth"].get<std::string>().find("the method's own reference"),
              std::string::npos);
    const std::string html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("study: raster"), std::string::npos);
    EXPECT_NE(html.find("categorical"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Output safety, interrupts, and failures reported as failures.

namespace {

const std::string k_lambert = (k_source / "scenes/calibration/lambert-point.toml").string();

/// lambert-point with only raytrace against the closed form: a whole validate in well under a
/// second, no external tool.
fs::path quick_scene(const Scratch& s, const std::string& name = "quick.toml") {
    std::string text = slurp(k_lambert);
    const size_t at = text.find("[check]\n");
    EXPECT_NE(at, std::string::npos);
    text.insert(at + 8, "methods = [\"raytrace\"]\noracles = [\"analytic\"]\n");
    const fs::path p = s / name;
    std::ofstream(p) << text;
    return p;
}

/// Every entry of the scratch folder whose name has ".tmp" or ".old" in it: leftovers.
std::vector<std::string> leftovers(const fs::path& dir) {
    std::vector<std::string> v;
    for (const auto& e : fs::recursive_directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        if (n.find(".tmp") != std::string::npos || n.find(".old") != std::string::npos)
            v.push_back(e.path().string());
    }
    return v;
}

/// A tiny tmpfs mounted on `dir` for full-disk cases; unmounted when it goes. Needs root.
class TinyDisk {
  public:
    TinyDisk(const fs::path& dir, int kib) : m_dir(dir) {
        fs::create_directories(dir);
        const std::string opts = "size=" + std::to_string(kib) + "k";
        m_ok = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, opts.c_str()) == 0;
        if (!m_ok) m_why = std::strerror(errno);
    }
    ~TinyDisk() {
        if (m_ok) ::umount2(m_dir.c_str(), MNT_DETACH);
    }
    bool ok() const { return m_ok; }
    const std::string& why() const { return m_why; }
    /// Fills the disk with one file, then gives back `leave_kib` KiB.
    void fill(int leave_kib) const {
        const int fd = ::open((m_dir / "filler").c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ASSERT_GE(fd, 0);
        const std::string block(4096, 'x');
        off_t size = 0;
        while (::write(fd, block.data(), block.size()) == ssize_t(block.size()))
            size += off_t(block.size());
        ASSERT_EQ(::ftruncate(fd, std::max<off_t>(0, size - off_t(leave_kib) * 1024)), 0);
        ::close(fd);
    }

  private:
    fs::path m_dir;
    bool m_ok = false;
    std::string m_why;
};

#define SKIP_WITHOUT(disk)                                                                         \
    if (!(disk).ok())                                                                              \
    GTEST_SKIP() << "cannot mount a tmpfs (" << (disk).why()                                       \
                 << "): full-disk cases need root and mount rights"

/// A history with one run in it, made through the product's own writer.
void seed_history(const fs::path& db) {
    cl::RunRecord run;
    run.started = run.finished = "2026-01-01T00:00:00Z";
    run.command = "seed";
    ASSERT_TRUE(cl::append_history(db, run));
}

/// A report folder a previous crosslight run left (marker and one page).
void seed_report(const fs::path& dir) {
    fs::create_directories(dir);
    std::ofstream(dir / ".crosslight-report") << "made by crosslight\n";
    std::ofstream(dir / "index.html") << "previous report\n";
}

} // namespace

// Defect 1: --out must never replace what crosslight did not make, nor an input, nor the history.
TEST(OutputSafety, ValidateRefusesAFolderItDidNotMake) {
    Scratch s;
    const fs::path scene = quick_scene(s);
    fs::create_directories(s / "p");
    std::ofstream(s / "p/notes.txt") << "x\n";
    const Result r = s.crosslight("validate quick.toml --out p --history h.sqlite --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("--out 'p'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("not made by crosslight"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(s / "p/notes.txt"), "x\n");
    EXPECT_FALSE(fs::exists(s / "p/index.html"));
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

TEST(OutputSafety, ValidateRefusesInputsHistoryAndFilesAsOut) {
    Scratch s;
    fs::create_directories(s / "scenes");
    quick_scene(s, "scenes/quick.toml");
    const std::string before = slurp(s / "scenes/quick.toml");
    struct Case {
        std::string args, says;
    };
    for (const Case& c :
         {Case{"scenes/quick.toml --out scenes", "contains"}, // the input folder
          Case{"scenes/quick.toml --out scenes/quick.toml", "is 'scenes/quick.toml'"}, // the scene
          Case{"scenes --out scenes/rep", "lies inside"}, // inside an input
          Case{"scenes/quick.toml --out hist --history hist/h.sqlite", "contains"},
          Case{"scenes/quick.toml --out .", "contains"}}) {
        fs::create_directories(s / "hist");
        const Result r = s.crosslight("validate " + c.args + " --no-progress");
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.err;
        EXPECT_NE(r.err.find(c.says), std::string::npos) << c.args << "\n" << r.err;
        EXPECT_EQ(slurp(s / "scenes/quick.toml"), before) << c.args;
        EXPECT_FALSE(fs::exists(s / "scenes/rep")) << c.args;
        EXPECT_TRUE(fs::is_empty(s / "hist")) << c.args;
    }
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

// A report crosslight made is replaced; a user's REPORT.old beside it is not touched; and the
// report says which history run it is.
TEST(OutputSafety, ValidateReplacesItsOwnReportAndRecordsTheHistoryRun) {
    Scratch s;
    quick_scene(s);
    fs::create_directories(s / "rep.old");
    std::ofstream(s / "rep.old/mine.txt") << "mine\n";
    for (int run = 1; run <= 2; ++run) {
        const Result r =
            s.crosslight("validate quick.toml --out rep --history h.sqlite --no-progress");
        ASSERT_EQ(r.code, 0) << r.err;
        EXPECT_TRUE(fs::exists(s / "rep/.crosslight-report"));
        const auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
        EXPECT_EQ(j["history_run_id"], run);
        EXPECT_EQ(*cl::history_run_count(s / "h.sqlite"), run);
    }
    EXPECT_EQ(slurp(s / "rep.old/mine.txt"), "mine\n");
}

// A report of a crosslight older than the marker (only the names it writes, results.json
// among them) is still replaced, so a nightly job survives the upgrade; a folder of someone's
// images is not.
TEST(OutputSafety, AnOlderReportIsReplacedAFolderOfImagesIsNot) {
    Scratch s;
    quick_scene(s);
    fs::create_directories(s / "old/images");
    std::ofstream(s / "old/results.json") << "{}\n";
    std::ofstream(s / "old/index.html") << "old\n";
    Result r = s.crosslight("validate quick.toml --out old --history h.sqlite --no-progress");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(fs::exists(s / "old/.crosslight-report"));
    fs::create_directories(s / "photos/images");
    std::ofstream(s / "photos/images/cat.png") << "cat\n";
    r = s.crosslight("validate quick.toml --out photos --history h.sqlite --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(slurp(s / "photos/images/cat.png"), "cat\n");
}

TEST(OutputSafety, StudyMapsAndAovDirRefuseAFolderTheyDidNotMake) {
    Scratch s;
    quick_scene(s);
    fs::create_directories(s / "p");
    std::ofstream(s / "p/notes.txt") << "x\n";
    cl::Image a(8, 8, 3, 0.25f);
    ASSERT_TRUE(cl::write_image((s / "a.exr").string(), a));
    for (const std::string& args :
         {std::string("study quick.toml --method raytrace --sweep max_depth=1,2 --out p"),
          std::string("compare a.exr a.exr --maps p"),
          std::string("render quick.toml --method raytrace -o out.exr --aov-dir p")}) {
        const Result r = s.crosslight(args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
        EXPECT_NE(r.err.find("'p'"), std::string::npos) << args << "\n" << r.err;
        EXPECT_EQ(slurp(s / "p/notes.txt"), "x\n");
        EXPECT_EQ(std::distance(fs::directory_iterator(s / "p"), fs::directory_iterator()), 1)
            << args;
        EXPECT_FALSE(fs::exists(s / "out.exr")) << args;
    }
    // Its own folders are replaced whole: maps twice into the same folder.
    EXPECT_EQ(s.crosslight("compare a.exr a.exr --maps m").code, 0);
    const Result again = s.crosslight("compare a.exr a.exr --maps m");
    EXPECT_EQ(again.code, 0) << again.err;
    EXPECT_TRUE(fs::exists(s / "m/abs.exr"));
    EXPECT_TRUE(fs::exists(s / "m/.crosslight-report"));
    // -o over the scene itself is refused too.
    const std::string before = slurp(s / "quick.toml");
    EXPECT_EQ(s.crosslight("render quick.toml --method raytrace -o quick.toml").code, 2);
    EXPECT_EQ(slurp(s / "quick.toml"), before);
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

// Defect 3: a history that cannot take the run is an error found before rendering.
TEST(History, BadHistoryPathsFailBeforeRenderingAndWriteNothing) {
    Scratch s;
    quick_scene(s);
    fs::create_directories(s / "adir");
    std::ofstream(s / "garbage.sqlite")
        << "this is not a database, it is a text file of some length\n";
    seed_history(s / "trunc.sqlite");
    fs::resize_file(s / "trunc.sqlite", fs::file_size(s / "trunc.sqlite") / 2);
    const std::string garbage = slurp(s / "garbage.sqlite"), trunc = slurp(s / "trunc.sqlite");
    struct Case {
        std::string history, says;
    };
    for (const Case& c :
         {Case{"missing/h.sqlite", "does not exist"}, Case{"adir", "is a folder"},
          Case{"garbage.sqlite", "not a database"}, Case{"trunc.sqlite", "history:"}}) {
        const Result r =
            s.crosslight("validate quick.toml --out rep --history " + c.history + " --no-progress");
        EXPECT_EQ(r.code, 2) << c.history << "\n" << r.err;
        EXPECT_NE(r.err.find(c.history), std::string::npos) << r.err;
        EXPECT_NE(r.err.find(c.says), std::string::npos) << c.history << "\n" << r.err;
        EXPECT_FALSE(fs::exists(s / "rep")) << c.history;
    }
    EXPECT_EQ(slurp(s / "garbage.sqlite"), garbage);
    EXPECT_EQ(slurp(s / "trunc.sqlite"), trunc);
    EXPECT_FALSE(fs::exists(s / "missing"));
    EXPECT_TRUE(fs::is_empty(s / "adir"));
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

TEST(History, ForeignDatabaseIsRefused) {
    Scratch s;
    quick_scene(s);
    ASSERT_EQ(std::system(("sqlite3 '" + (s / "other.sqlite").string() +
                           "' 'CREATE TABLE runs(x);' 2>/dev/null || "
                           "python3 -c \"import sqlite3; sqlite3.connect('" +
                           (s / "other.sqlite").string() + "').execute('CREATE TABLE runs(x)')\"")
                              .c_str()),
              0);
    const Result r =
        s.crosslight("validate quick.toml --out rep --history other.sqlite --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("not a crosslight history"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "rep"));
}

// A full disk under the history: nonzero, the file and SQLite's error named, the previous
// report and history untouched.
TEST(History, FullDiskKeepsThePreviousReportAndHistory) {
    Scratch s;
    quick_scene(s);
    TinyDisk disk(s / "full", 256);
    SKIP_WITHOUT(disk);
    seed_history(s / "full/h.sqlite");
    seed_report(s / "rep");
    disk.fill(0);
    const Result r =
        s.crosslight("validate quick.toml --out rep --history full/h.sqlite --no-progress");
    EXPECT_NE(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("full/h.sqlite"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("database or disk is full"), std::string::npos)
        << r.err; // SQLite's own words
    EXPECT_EQ(slurp(s / "rep/index.html"), "previous report\n");
    EXPECT_EQ(*cl::history_run_count(s / "full/h.sqlite"), 1);
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

// Every failure to write a report file (here the images, on a full disk) fails the run.
TEST(WriteFailures, FullDiskUnderTheReportFailsAndKeepsThePreviousOne) {
    Scratch s;
    quick_scene(s);
    TinyDisk disk(s / "full", 256);
    SKIP_WITHOUT(disk);
    seed_report(s / "full/rep");
    disk.fill(8); // room for the staging folder's marker, not for an image
    const Result r =
        s.crosslight("validate quick.toml --out full/rep --history h.sqlite --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("full/rep.tmp"), std::string::npos) << r.err;
    EXPECT_EQ(slurp(s / "full/rep/index.html"), "previous report\n");
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
    EXPECT_TRUE(leftovers(s.dir()).empty()) << leftovers(s.dir())[0];
}

TEST(WriteFailures, CompareMapsOnAFullDiskFails) {
    Scratch s;
    TinyDisk disk(s / "full", 256);
    SKIP_WITHOUT(disk);
    // Noise, so the maps do not compress to nothing: each needs more than the room left.
    cl::Image a(128, 128, 3, 0.25f), b = a;
    uint32_t state = 12345;
    for (float& v : b.data())
        v = float((state = state * 1664525u + 1013904223u) >> 8) / float(1 << 24);
    ASSERT_TRUE(cl::write_image((s / "a.exr").string(), a));
    ASSERT_TRUE(cl::write_image((s / "b.exr").string(), b));
    disk.fill(8); // room for the staging folder's marker, not for a map
    const Result r = s.crosslight("compare a.exr b.exr --maps full/maps");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("full/maps.tmp"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "full/maps"));
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

TEST(WriteFailures, RenderOutputAndJunitOnAFullDiskFail) {
    Scratch s;
    quick_scene(s);
    TinyDisk disk(s / "full", 256);
    SKIP_WITHOUT(disk);
    disk.fill(0);
    // PNG: OIIO's own PNG file output reports nothing on a full disk and leaves an empty file.
    Result r = s.crosslight("render quick.toml --method raytrace -o full/out.png");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("full/out.png"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "full/out.png"));
    r = s.crosslight(
        "validate quick.toml --out rep --history h.sqlite --junit full/j.xml --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("full/j.xml"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("No space left on device"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "rep"));
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

// Defect 3: numbers that are not finite, and an empty scenes folder, are bad input.
TEST(BadInput, NonFiniteNumbersAndEmptyFolderAreRefused) {
    Scratch s;
    quick_scene(s);
    cl::Image a(8, 8, 3, 0.25f);
    ASSERT_TRUE(cl::write_image((s / "a.exr").string(), a));
    for (const std::string& args :
         {std::string("--timeout nan validate quick.toml --out rep --no-progress"),
          std::string("--timeout inf validate quick.toml --out rep --no-progress"),
          std::string("compare a.exr a.exr --metric max_abs --max nan"),
          std::string("compare a.exr a.exr --metric max_abs --min nan"),
          std::string("compare a.exr a.exr --metric max_abs --max -inf")}) {
        const Result r = s.crosslight(args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
        EXPECT_NE(r.err.find("finite"), std::string::npos) << args << "\n" << r.err;
    }
    fs::create_directories(s / "empty/sub");
    const Result r = s.crosslight("validate empty --out rep --history h.sqlite --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("no scene files in empty"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "rep"));
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
}

// Defect 3: without bubblewrap POV-Ray does not run at all: an oracle error that says why.
TEST(Sandbox, PovrayRefusesToRunWithoutBubblewrap) {
    Scratch s;
    const std::string povray = cl::find_executable("povray");
    if (povray.empty()) GTEST_SKIP() << "povray is not installed";
    fs::create_directories(s / "bin");
    fs::create_symlink(povray, s / "bin/povray"); // POV-Ray on PATH, bwrap not
    const Result r =
        s.crosslight("--no-cache reference '" + k_lambert + "' --oracle povray -o out.exr",
                     "PATH=" + (s / "bin").string());
    EXPECT_EQ(r.code, 3) << r.err;
    EXPECT_NE(r.err.find("install the Debian package bubblewrap"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "out.exr"));
}

// Defect 4: what crosslight echoes cannot drive the terminal; paths that are not UTF-8 are
// refused up front instead of crashing after the work.
TEST(BadInput, ControlCharactersAreEscapedAndNonUtf8PathsRefused) {
    Scratch s;
    quick_scene(s);
    Result r = s.crosslight("validate 'evil\x1b]0;owned\x07.toml' --out rep --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_EQ(r.err.find('\x1b'), std::string::npos) << "raw ESC on the terminal";
    EXPECT_EQ(r.err.find('\x07'), std::string::npos) << "raw BEL on the terminal";
    EXPECT_NE(r.err.find("evil\\x1b]0;owned\\x07.toml"), std::string::npos) << r.err;

    fs::copy_file(s / "quick.toml", s / "q\xff.toml");
    for (const std::string& args :
         {std::string("render 'q\xff.toml' --method raytrace -o out.exr"),
          std::string("render quick.toml --method raytrace -o 'out\xff.exr'"),
          std::string("validate 'q\xff.toml' --out rep --history h.sqlite --no-progress")}) {
        r = s.crosslight(args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
        EXPECT_NE(r.err.find("not valid UTF-8"), std::string::npos) << args << "\n" << r.err;
        EXPECT_NE(r.err.find("\\xff"), std::string::npos) << r.err;
    }
    // Found in a folder rather than named: refused as well, before anything runs.
    fs::create_directories(s / "dir");
    fs::rename(s / "q\xff.toml", s / "dir/q\xff.toml");
    r = s.crosslight("validate dir --out rep --history h.sqlite --no-progress");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("not UTF-8"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "rep"));
    EXPECT_FALSE(fs::exists(s / "out.exr"));
    EXPECT_TRUE(leftovers(s.dir()).empty());
}

TEST(BadInput, JunitPathCheckedUpFrontAndKnobsGivenOnce) {
    Scratch s;
    quick_scene(s);
    fs::create_directories(s / "adir");
    for (const std::string& junit :
         {std::string("missing/j.xml"), std::string("adir"), std::string("rep/j.xml")}) {
        const Result r = s.crosslight("validate quick.toml --out rep --history h.sqlite --junit " +
                                      junit + " --no-progress");
        EXPECT_EQ(r.code, 2) << junit << "\n" << r.err;
        EXPECT_NE(r.err.find("--junit '" + junit + "'"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(s / "rep")) << junit;
        EXPECT_FALSE(fs::exists(s / "h.sqlite")) << junit;
    }
    Result r = s.crosslight(
        "render quick.toml --method raytrace --set max_depth=1 --set max_depth=2 -o out.exr");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("knob 'max_depth'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "out.exr"));
    r = s.crosslight(
        "study quick.toml --method raytrace --sweep max_depth=1,2 --set max_depth=3 --out st");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("knob 'max_depth'"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "st"));
}

namespace {

struct ProcInfo {
    pid_t pid = 0, ppid = 0;
    char state = '?';
    unsigned long long start = 0;
    std::string cmdline;
};

std::optional<ProcInfo> proc_info_or_throw(pid_t pid) {
    std::ifstream f("/proc/" + std::to_string(pid) + "/stat");
    std::string stat((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) return std::nullopt;
    std::istringstream rest(stat.substr(close + 2));
    ProcInfo p;
    p.pid = pid;
    rest >> p.state >> p.ppid;
    std::string skip;
    for (int field = 5; field < 22; ++field)
        rest >> skip; // fields 5..21
    rest >> p.start;  // field 22: start time
    std::string cmd = slurp("/proc/" + std::to_string(pid) + "/cmdline");
    std::replace(cmd.begin(), cmd.end(), '\0', ' ');
    p.cmdline = cmd;
    return p;
}

std::optional<ProcInfo> proc_info(pid_t pid) {
    // A process can exit between the /proc listing and these reads, which then fail with ESRCH
    // (libstdc++ throws it from the stream buffer): the process is simply gone.
    try {
        return proc_info_or_throw(pid);
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

/// Every live process whose parent chain reaches `root`.
std::vector<ProcInfo> descendants(pid_t root) {
    std::map<pid_t, ProcInfo> all;
    for (const auto& e : fs::directory_iterator("/proc")) {
        const std::string n = e.path().filename().string();
        if (n.find_first_not_of("0123456789") != std::string::npos) continue;
        if (auto p = proc_info(std::stoi(n))) all[p->pid] = *p;
    }
    std::vector<ProcInfo> out;
    for (const auto& [pid, p] : all) {
        for (pid_t up = p.ppid; up > 1 && all.count(up); up = all[up].ppid)
            if (up == root) {
                out.push_back(p);
                break;
            }
    }
    return out;
}

} // namespace

// Defect 2: SIGTERM while Blender renders stops every tool, removes the staging and probe
// folders, leaves the previous report and history as they were, and exits 128 + 15.
TEST(Interrupt, SigtermDuringBlenderStopsEveryToolAndKeepsOutputs) {
    if (cl::find_executable("blender").empty()) GTEST_SKIP() << "blender is not installed";
    Scratch s;
    seed_report(s / "rep");
    seed_history(s / "h.sqlite");
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        if (::chdir(s.dir().c_str()) != 0) _exit(120);
        const int out = ::open(".stderr", O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(out, 1);
        ::dup2(out, 2);
        ::execl(CL_CROSSLIGHT_BIN, "crosslight", "--no-cache", "validate", k_lambert.c_str(),
                "--out", "rep", "--history", "h.sqlite", "--no-progress",
                static_cast<char*>(nullptr));
        _exit(121);
    }
    // Wait for Blender's render (its loader script), not only its version probe.
    std::vector<ProcInfo> tools;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(120);
    bool rendering = false;
    while (!rendering && std::chrono::steady_clock::now() < deadline) {
        tools = descendants(pid);
        rendering = std::any_of(tools.begin(), tools.end(), [](const ProcInfo& p) {
            return p.cmdline.find("loader.py") != std::string::npos;
        });
        if (!rendering) std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_TRUE(rendering) << "no Blender render started within 120 s:\n" << slurp(s / ".stderr");
    ASSERT_EQ(::kill(pid, SIGTERM), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
    EXPECT_EQ(WEXITSTATUS(status), 143) << slurp(s / ".stderr");
    // Every tool it had started is gone (or a zombie waiting to be reaped by init).
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    tools = descendants(pid);
    for (const ProcInfo& t : tools)
        ADD_FAILURE() << "still a descendant: " << t.pid << " " << t.cmdline;
    for (const ProcInfo& t : descendants(1))
        if (t.cmdline.find(s.dir().string()) != std::string::npos && t.state != 'Z')
            ADD_FAILURE() << "survivor re-parented: " << t.pid << " " << t.cmdline;
    EXPECT_TRUE(leftovers(s.dir()).empty()) << leftovers(s.dir())[0];
    const std::string suffix = "-" + std::to_string(pid); // the probe and work folders end so
    for (const auto& e : fs::directory_iterator(fs::temp_directory_path())) {
        const std::string n = e.path().filename().string();
        if (n.rfind("crosslight-", 0) == 0 && n.size() > suffix.size() &&
            n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
            ADD_FAILURE() << "left behind: " << e.path();
    }
    EXPECT_EQ(slurp(s / "rep/index.html"), "previous report\n");
    EXPECT_EQ(*cl::history_run_count(s / "h.sqlite"), 1);
    EXPECT_NE(slurp(s / ".stderr").find("interrupted by SIGTERM"), std::string::npos)
        << slurp(s / ".stderr");
}
