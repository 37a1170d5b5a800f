// validate --shard I/N and crosslight merge (issue 17): two shards merged give the verdicts of
// one unsharded run, the distrust of an oracle that failed calibration crosses shards, and bad
// shards are bad input that writes nothing. Cheap: three 64 x 64 calibration scenes, raytrace
// against the closed form (and POV-Ray on two of them, rendered once into the folder's cache and
// reused by every later run): a few seconds for the four runs of a test.

#include "core/image/image_io.h"
#include "reports/suite/history.h"
#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <tuple>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

const fs::path k_source = CL_SOURCE_DIR;

/// scenes/calibration/NAME.toml into DIR with only raytrace and `oracles`, its metamorphic
/// relations cut (they re-render POV-Ray), and `tolerances` ("pair" = {...} lines) added.
void put_scene(const fs::path& dir, const std::string& name, const std::string& oracles,
               const std::string& tolerances = "") {
    std::string text = slurp(k_source / "scenes/calibration" / (name + ".toml"));
    if (const size_t m = text.find("# Metamorphic relations"); m != std::string::npos)
        text.resize(m);
    const size_t at = text.find("[check]\n");
    ASSERT_NE(at, std::string::npos);
    text.insert(at + 8, "methods = [\"raytrace\"]\noracles = " + oracles + "\n");
    const size_t tol = text.find("[check.tolerance]\n");
    ASSERT_NE(tol, std::string::npos);
    text.insert(tol + 18, tolerances);
    fs::create_directories(dir);
    std::ofstream(dir / (name + ".toml")) << text;
}

/// lambert-point, whose POV-Ray calibration is made to fail (a bound of 1e-12 below POV-Ray's
/// half-float steps), and lambert-directional, whose raytrace:povray comparison fails the same
/// way: unsharded, the distrust of the uncalibrated POV-Ray turns that failure into a warning.
/// By cells (no history), the two land in different shards of 2 (3 cells each, then by name).
fs::path distrust_scenes(const Scratch& s) {
    const std::string tight =
        "{ metric = \"max_rel\", max = 1e-12, why = \"test: below POV-Ray's half floats\" }";
    put_scene(s / "sc", "lambert-point", "[\"analytic\", \"povray\"]",
              "\"povray:analytic\" = " + tight + "\n");
    put_scene(s / "sc", "lambert-directional", "[\"analytic\", \"povray\"]",
              "\"raytrace:povray\" = " + tight + "\n");
    put_scene(s / "sc", "spot-light", "[\"analytic\"]");
    return s / "sc";
}

using Cell = std::tuple<std::string, std::string, std::string, std::string, std::string>;

/// Every comparison of a report as (scene, method, against, kind, verdict), and its totals.
std::pair<std::multiset<Cell>, nlohmann::json> cells_of(const fs::path& report) {
    const auto j = nlohmann::json::parse(slurp(report / "results.json"));
    std::multiset<Cell> cells;
    for (const auto& sc : j["scenes"])
        for (const auto& c : sc["comparisons"])
            cells.insert({sc["name"].get<std::string>(), c["method"].get<std::string>(),
                          c["against"].get<std::string>(), c["kind"].get<std::string>(),
                          c["verdict"].get<std::string>()});
    return {cells, j["totals"]};
}

Result shard(const Scratch& s, const std::string& which, const std::string& out,
             const std::string& scenes = "sc") {
    return s.crosslight("validate " + scenes + " --shard " + which + " --out " + out +
                        " --no-progress");
}

} // namespace

TEST(Shard, TwoShardsMergedGiveTheUnshardedVerdictsAndOneHistoryRun) {
    Scratch s;
    distrust_scenes(s);
    const Result whole =
        s.crosslight("validate sc --out whole --history whole.sqlite --no-progress");
    ASSERT_EQ(whole.code, 1) << whole.err; // POV-Ray's calibration fails
    const Result a = shard(s, "1/2", "s1");
    const Result b = shard(s, "2/2", "s2");
    ASSERT_NE(a.code, 2) << a.err;
    ASSERT_NE(b.code, 2) << b.err;
    EXPECT_NE(a.err.find("shard 1/2: 2 of 3 scene(s), balanced by cells per scene"),
              std::string::npos)
        << a.err;
    // A shard writes no history: the merge appends the one run.
    EXPECT_FALSE(fs::exists(s / "history.sqlite"));
    EXPECT_TRUE(nlohmann::json::parse(slurp(s / "s1/results.json"))["history_run_id"].is_null());
    const Result m = s.crosslight("merge s1 s2 --out merged --history merged.sqlite --junit m.xml");
    EXPECT_EQ(m.code, whole.code) << m.err;
    const auto [want, want_totals] = cells_of(s / "whole");
    const auto [got, got_totals] = cells_of(s / "merged");
    EXPECT_EQ(got, want);
    EXPECT_EQ(got_totals, want_totals);
    // The cross-scene distrust happened in the merge: the failure in the shard without the
    // calibration scene is a warning once merged.
    EXPECT_TRUE(cells_of(s / "s1").first.count(
        {"lambert-directional", "raytrace", "povray", "oracle", "fail"}));
    EXPECT_TRUE(want.count({"lambert-directional", "raytrace", "povray", "oracle", "warn"}));
    EXPECT_TRUE(got.count({"lambert-directional", "raytrace", "povray", "oracle", "warn"}));
    EXPECT_EQ(cl::history_run_count(s / "merged.sqlite").value(), 1);
    EXPECT_TRUE(fs::exists(s / "merged/index.html"));
    EXPECT_TRUE(fs::exists(s / "merged/junit.xml"));
    EXPECT_TRUE(fs::exists(s / "m.xml"));
    // The images the merged report shows are in it.
    const auto j = nlohmann::json::parse(slurp(s / "merged/results.json"));
    for (const auto& sc : j["scenes"])
        for (const auto& c : sc["comparisons"])
            if (!c["image_test"].get<std::string>().empty())
                EXPECT_TRUE(fs::exists(s / "merged" / c["image_test"].get<std::string>()))
                    << c["image_test"];
}

TEST(Shard, BalancedByTheRecordedRunTimesWhenAHistoryIsGiven) {
    Scratch s;
    put_scene(s / "sc", "lambert-point", "[\"analytic\"]");
    put_scene(s / "sc", "spot-light", "[\"analytic\"]");
    ASSERT_EQ(s.crosslight("validate sc --out whole --history h.sqlite --no-progress").code, 0);
    const Result r =
        s.crosslight("validate sc --shard 1/2 --history h.sqlite --out s1 --no-progress");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("balanced by run times in h.sqlite (2 of 2 scenes recorded)"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(cl::history_run_count(s / "h.sqlite").value(), 1); // read, not written
}

TEST(Shard, BadShardNumbersAreBadInputAndWriteNothing) {
    Scratch s;
    put_scene(s / "sc", "spot-light", "[\"analytic\"]");
    for (const char* bad : {"3/2", "0/2", "1/0", "a/b", "-1/2", "1/1001"}) {
        const Result r = shard(s, bad, "out");
        EXPECT_EQ(r.code, 2) << bad << ": " << r.err;
        EXPECT_NE(r.err.find("--shard"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(s / "out")) << bad;
    }
}

TEST(Shard, MergeOfBadShardsIsBadInputAndKeepsTheEarlierReport) {
    Scratch s;
    put_scene(s / "sc", "lambert-point", "[\"analytic\"]");
    put_scene(s / "sc", "spot-light", "[\"analytic\"]");
    put_scene(s / "other", "lambert-point", "[\"analytic\"]");
    ASSERT_EQ(shard(s, "1/2", "s1").code, 0);
    ASSERT_EQ(shard(s, "2/2", "s2").code, 0);
    ASSERT_EQ(shard(s, "2/2", "o2", "other").code, 0);
    ASSERT_EQ(s.crosslight("validate sc --out plain --no-progress --history p.sqlite").code, 0);
    ASSERT_EQ(s.crosslight("merge s1 s2 --out merged --history m.sqlite").code, 0);
    const std::string before = slurp(s / "merged/results.json");
    struct Case {
        std::string args, message;
    };
    for (const Case& c :
         {Case{"s1 missing", "no such shard report folder"},
          Case{"s1 s1", "shard 1/2 is given twice"}, Case{"s1", "shard 2/2 is missing"},
          Case{"s1 o2", "is not of the run of"}, Case{"s1 plain", "not a shard's report"}}) {
        // Into the earlier report: it stays as it was (into a new folder: see below).
        const Result r =
            s.crosslight("merge " + c.args + " --out merged --history m.sqlite --junit j.xml");
        EXPECT_EQ(r.code, 2) << c.args << ": " << r.err;
        EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << ": " << r.err;
        EXPECT_FALSE(fs::exists(s / "j.xml")) << c.args;
        EXPECT_EQ(slurp(s / "merged/results.json"), before) << c.args;
        EXPECT_EQ(cl::history_run_count(s / "m.sqlite").value(), 1) << c.args;
    }
    EXPECT_EQ(s.crosslight("merge s1 s1 --out fresh --history fresh.sqlite").code, 2);
    EXPECT_FALSE(fs::exists(s / "fresh"));
    EXPECT_FALSE(fs::exists(s / "fresh.sqlite"));
}

// Shards on several nodes share one --cache: two processes that render the same POV-Ray
// reference at once into a cold cache both succeed with the same image, and the cache holds one
// good entry and no temporary (cache.cpp: each writer has its own temporary, renamed in whole).
TEST(Shard, TwoProcessesRenderingOneReferenceIntoOneCacheLeaveOneGoodEntry) {
    Scratch s(Scratch::Flags::given_flags);
    put_scene(s / "sc", "lambert-point", "[\"povray\"]");
    auto run = [&](const std::string& name) {
        return "'" CL_CROSSLIGHT_BIN "' --cache shared reference sc/lambert-point.toml --oracle "
               "povray -o " +
               name + ".exr 2>" + name + ".err; echo $? >" + name + ".rc";
    };
    const std::string cmd =
        "cd '" + s.dir().string() + "' && { (" + run("a") + ") & (" + run("b") + ") & wait; }";
    ASSERT_EQ(std::system(("bash -c \"" + cmd + "\"").c_str()), 0);
    EXPECT_EQ(slurp(s / "a.rc"), "0\n") << slurp(s / "a.err");
    EXPECT_EQ(slurp(s / "b.rc"), "0\n") << slurp(s / "b.err");
    const auto a = cl::read_image((s / "a.exr").string());
    const auto b = cl::read_image((s / "b.exr").string());
    ASSERT_TRUE(a && b);
    EXPECT_TRUE(a->data() == b->data()); // EXR bytes differ by their time stamp
    const Result v = s.crosslight("--cache shared cache verify");
    EXPECT_EQ(v.code, 0) << v.err;
    EXPECT_NE(v.err.find("1 entries, 1 good, 0 bad"), std::string::npos) << v.err;
    for (const auto& e : fs::recursive_directory_iterator(s / "shared"))
        EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}
