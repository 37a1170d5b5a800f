// The history read back (issue 17): `crosslight history`, the report's trend column and its
// "changed since last run" list, and the one re-run a failed Monte Carlo cell gets. Each test
// runs the real binary in a scratch folder on a 64 x 64 calibration scene (one raytrace render
// and a closed form: well under a second a run) or a 16 x 16 path-traced one.

#include "reports/suite/history.h"
#include "reports/suite/results.h"
#include "tests/cli/scratch.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::Result;
using cl::cli_test::Scratch;
using cl::cli_test::slurp;

const fs::path k_source = CL_SOURCE_DIR;

/// lambert-point.toml with raytrace and the closed form only, its light `brightness` times as
/// bright (a change the accepted golden, bit-exact, catches; the closed form follows it).
fs::path lambert_scene(const Scratch& s, double brightness = 1.0) {
    std::string text = slurp(k_source / "scenes/calibration/lambert-point.toml");
    const size_t at = text.find("[check]\n");
    EXPECT_NE(at, std::string::npos);
    text.insert(at + 8, "methods = [\"raytrace\"]\noracles = [\"analytic\"]\n");
    const std::string light = "intensity = [6.0, 5.0, 4.0]";
    const size_t li = text.find(light);
    EXPECT_NE(li, std::string::npos);
    text.replace(li, light.size(),
                 fmt::format("intensity = [{}, {}, {}]", 6.0 * brightness, 5.0 * brightness,
                             4.0 * brightness));
    const fs::path p = s / "quick.toml";
    std::ofstream(p) << text;
    return p;
}

/// A Monte Carlo cell near its bound: pathtrace at 16 x 16, 4 random paths a pixel of a floor
/// under an area light, judged by bias_z against the closed form. Measured bias_z by run seed:
/// 0: 0.36, 1: 0.99, 8: 1.49, 9: 0.049 (seeds 0..9 spread over 0.05 .. 1.49): bound 0.75 fails
/// seed 8 and passes seed 9 by 0.7 either way; bound 0.2 fails seeds 0 and 1. 256 pixels x 4
/// paths: a few milliseconds a render.
fs::path noisy_scene(const Scratch& s, int seed, double max_z) {
    const fs::path p = s / "noisy.toml";
    std::ofstream(p) << fmt::format(R"(format = 1
name = "noisy-area"

[image]
width = 16
height = 16

[camera]
type = "perspective"
position = [0.0, 0.8, 0.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 0.0, -1.0]
fov = 60.0

[[light]]
type = "area"
position = [0.15, 1.0, -0.1]
u = [0.8, 0.0, 0.0]
v = [0.0, 0.0, 0.5]
radiance = [3.0, 2.5, 2.0]

[material.floor]
type = "lambert"
albedo = [0.8, 0.5, 0.25]

[[object]]
type = "quad"
material = "floor"
position = [0.0, 0.0, -0.00721688]
u = [4.0, 0.0, 0.0]
v = [0.0, 0.0, -4.0]

[check]
methods = ["pathtrace"]
oracles = ["analytic"]

[check.settings.pathtrace]
spp = 4
bounces = 0
sampler = "random"
seed = {}

[check.tolerance]
"pathtrace:analytic" = {{ metric = "bias_z", max = {}, why = "test: a bound among the seeds' bias_z" }}
)",
                                    seed, max_z);
    return p;
}

/// The scene's pathtrace:analytic comparison in rep/results.json.
nlohmann::json noisy_cell(const Scratch& s) {
    const auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
    for (const auto& c : j["scenes"][0]["comparisons"])
        if (c["against"] == "analytic") return c;
    ADD_FAILURE() << "no pathtrace:analytic comparison";
    return {};
}

Result validate_noisy(const Scratch& s) {
    return s.crosslight("validate noisy.toml --out rep --history h.sqlite --no-progress");
}

Result validate(const Scratch& s) {
    return s.crosslight("validate quick.toml --out rep --history h.sqlite --no-progress");
}

} // namespace

// A read never creates a history: a missing file is an error that names it (exit 2).
TEST(HistoryVerb, MissingHistoryIsAnErrorAndIsNotCreated) {
    Scratch s;
    const Result r = s.crosslight("history --history nope.sqlite");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("nope.sqlite"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("no such file"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "nope.sqlite"));
}

// Bad input: --last out of range, a file that is not a database or not ours.
TEST(HistoryVerb, BadInputExitsTwo) {
    Scratch s;
    std::ofstream(s / "junk.sqlite") << "not a database at all, just text\n";
    for (const std::string args :
         {"history --history junk.sqlite", "history --history h.sqlite --last 0",
          "history --history h.sqlite --last x"}) {
        const Result r = s.crosslight(args);
        EXPECT_EQ(r.code, 2) << args << "\n" << r.err;
        EXPECT_NE(r.err.find("error"), std::string::npos) << args << "\n" << r.err;
    }
    EXPECT_FALSE(fs::exists(s / "h.sqlite"));
}

// Two runs, then the verb: each comparison with its values and run ids, newest last; --last 1
// keeps the newest; text names the cell.
TEST(HistoryVerb, JsonListsEachComparisonOverTheLastRuns) {
    Scratch s;
    lambert_scene(s);
    for (int run = 0; run < 2; ++run)
        ASSERT_EQ(validate(s).code, 0);
    Result r = s.crosslight("history --history h.sqlite --json --last 5");
    ASSERT_EQ(r.code, 0) << r.err;
    auto j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["runs"].size(), 2u);
    bool found = false;
    for (const auto& c : j["comparisons"])
        if (c["scene"] == "lambert-point" && c["method"] == "raytrace" &&
            c["against"] == "analytic") {
            found = true;
            EXPECT_EQ(c["metric"], "max_rel");
            EXPECT_EQ(c["runs"], nlohmann::json({1, 2}));
            ASSERT_EQ(c["values"].size(), 2u);
            EXPECT_EQ(c["verdicts"], nlohmann::json({"pass", "pass"}));
        }
    EXPECT_TRUE(found) << r.out;
    for (const auto& c : j["comparisons"])
        EXPECT_NE(c["kind"], "probe") << "probes are not trends";

    r = s.crosslight("history --history h.sqlite --json --last 1");
    ASSERT_EQ(r.code, 0) << r.err;
    j = nlohmann::json::parse(r.out);
    ASSERT_EQ(j["runs"].size(), 1u);
    EXPECT_EQ(j["runs"][0]["id"], 2);
    for (const auto& c : j["comparisons"])
        EXPECT_EQ(c["runs"], nlohmann::json({2}));

    r = s.crosslight("history --history h.sqlite");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.out.find("lambert-point raytrace vs analytic max_rel:"), std::string::npos)
        << r.out;
}

// The report of a later run: a sparkline per comparison over the earlier runs plus this one,
// and "changed since last run" naming a new failure (a 1% brighter light against the accepted
// golden), then its fix.
TEST(HistoryReport, TrendColumnAndChangedSinceLastRun) {
    Scratch s;
    lambert_scene(s);
    Result r = validate(s);
    ASSERT_EQ(r.code, 0) << r.err;
    std::string html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("No earlier run in the history."), std::string::npos);
    ASSERT_EQ(s.crosslight("accept quick.toml --report rep").code, 0);
    r = validate(s);
    ASSERT_EQ(r.code, 0) << r.err;
    html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("Nothing changed since run 1"), std::string::npos) << "n.a. -> pass";

    lambert_scene(s, 1.01);
    r = validate(s);
    ASSERT_EQ(r.code, 1) << r.err;
    html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("<li><b>new failure</b>: <a href=\"#c-lambert-point-raytrace-golden\">"),
              std::string::npos)
        << html;

    lambert_scene(s);
    r = validate(s);
    ASSERT_EQ(r.code, 0) << r.err;
    html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("<li><b>fixed</b>: <a href=\"#c-lambert-point-raytrace-golden\">"),
              std::string::npos);
    // raytrace:analytic max_rel: three earlier runs and this one.
    EXPECT_NE(html.find("<svg class=spark width=\"84\" height=\"18\" data-runs=\"4\">"),
              std::string::npos);
}

// Drift: a passing cell whose value leaves the spread its earlier runs measured. Through the
// product's writer and reader, with values a test can choose.
TEST(HistoryReport, DriftIsAMoveBeyondTheMeasuredSpread) {
    Scratch s;
    auto run_with = [](double value, cl::Verdict v) {
        cl::RunRecord run;
        run.started = run.finished = "2026-01-01T00:00:00Z";
        cl::SceneRecord sc;
        sc.name = "box";
        cl::ComparisonRecord c;
        c.method = "pathtrace";
        c.against = "cycles";
        c.kind = "oracle";
        c.metric = "bias_z";
        c.value = value;
        c.limit = 4.0;
        c.verdict = v;
        sc.comparisons.push_back(c);
        run.scenes.push_back(sc);
        return run;
    };
    const fs::path db = s / "h.sqlite";
    for (double v : {1.0, 1.4, 1.2})
        ASSERT_TRUE(cl::append_history(db, run_with(v, cl::Verdict::pass)));
    auto t = cl::read_history(db, 20);
    ASSERT_TRUE(t) << t.error().format();
    // Band [1.0, 1.4], spread 0.4: 1.7 is inside band + spread, 1.9 beyond it.
    EXPECT_TRUE(cl::changes_since_last(*t, run_with(1.7, cl::Verdict::pass)).empty());
    const auto drift = cl::changes_since_last(*t, run_with(1.9, cl::Verdict::pass));
    ASSERT_EQ(drift.size(), 1u);
    EXPECT_EQ(drift[0].kind, cl::HistoryChange::Kind::drift);
    EXPECT_DOUBLE_EQ(drift[0].noise, 0.4);
    EXPECT_EQ(drift[0].noise_runs, 3);
    const auto fail = cl::changes_since_last(*t, run_with(5.0, cl::Verdict::fail));
    ASSERT_EQ(fail.size(), 1u);
    EXPECT_EQ(fail[0].kind, cl::HistoryChange::Kind::new_failure);
    // Two earlier runs cannot measure a spread: no drift from them.
    const fs::path db2 = s / "h2.sqlite";
    for (double v : {1.0, 1.0})
        ASSERT_TRUE(cl::append_history(db2, run_with(v, cl::Verdict::pass)));
    auto t2 = cl::read_history(db2, 20);
    ASSERT_TRUE(t2);
    EXPECT_TRUE(cl::changes_since_last(*t2, run_with(3.0, cl::Verdict::pass)).empty());
}

// A stochastic cell that fails is re-run once with the next run seed; both tries are kept, and
// the cell is flaky (a warning, exit 0) when they disagree.
TEST(FlakyCells, AFailedMonteCarloCellIsRerunAndMarkedFlakyWhenTheTriesDisagree) {
    Scratch s;
    noisy_scene(s, 8, 0.75);
    const Result r = validate_noisy(s);
    ASSERT_EQ(r.code, 0) << r.err;
    const auto c = noisy_cell(s);
    EXPECT_EQ(c["verdict"], "warn");
    EXPECT_EQ(c["flaky"], true);
    ASSERT_TRUE(c.contains("first_try")) << c.dump(2);
    EXPECT_EQ(c["first_try"]["verdict"], "fail");
    EXPECT_EQ(c["first_try"]["seed"], 8);
    EXPECT_EQ(c["first_try"]["rerun_seed"], 9);
    EXPECT_GT(c["first_try"]["value"].get<double>(), 0.75);
    EXPECT_LE(c["value"].get<double>(), 0.75);
    EXPECT_NE(c["reason"].get<std::string>().find("flaky: failed with run seed 8"),
              std::string::npos);
    const std::string html = slurp(s / "rep/index.html");
    EXPECT_NE(html.find("<span class=flaky>flaky</span>"), std::string::npos);
    // The history keeps both tries; the trend follows the verdict that counted.
    const auto h = s.crosslight("history --history h.sqlite --json");
    ASSERT_EQ(h.code, 0) << h.err;
    const auto hj = nlohmann::json::parse(h.out);
    for (const auto& cmp : hj["comparisons"]) {
        if (cmp["against"] == "analytic") {
            EXPECT_EQ(cmp["verdicts"], nlohmann::json({"warn"})) << cmp.dump();
        }
    }
}

// Two failures stay a failure (re-run, not flaky); a seed whose first try passes is not re-run.
TEST(FlakyCells, TwoFailuresStayAFailureAndAPassIsNotRerun) {
    Scratch s;
    noisy_scene(s, 0, 0.2);
    Result r = validate_noisy(s);
    EXPECT_EQ(r.code, 1) << r.err;
    auto c = noisy_cell(s);
    EXPECT_EQ(c["verdict"], "fail");
    EXPECT_EQ(c["flaky"], false);
    ASSERT_TRUE(c.contains("first_try"));
    EXPECT_EQ(c["first_try"]["verdict"], "fail");

    noisy_scene(s, 9, 0.75);
    r = validate_noisy(s);
    EXPECT_EQ(r.code, 0) << r.err;
    c = noisy_cell(s);
    EXPECT_EQ(c["verdict"], "pass");
    EXPECT_FALSE(c.contains("first_try"));
}

// A deterministic cell is never re-run: raytrace against a golden it no longer matches.
TEST(FlakyCells, ADeterministicFailureIsNotRerun) {
    Scratch s;
    lambert_scene(s);
    ASSERT_EQ(validate(s).code, 0);
    ASSERT_EQ(s.crosslight("accept quick.toml --report rep").code, 0);
    lambert_scene(s, 1.01);
    ASSERT_EQ(validate(s).code, 1);
    const auto j = nlohmann::json::parse(slurp(s / "rep/results.json"));
    for (const auto& c : j["scenes"][0]["comparisons"]) {
        EXPECT_FALSE(c.contains("first_try")) << c.dump();
        EXPECT_EQ(c["flaky"], false);
    }
}

// cl_bench's ratios recorded in the same history: one run of figures, read back by the verb,
// left out of validate's trends (its "last run" is the last validate run).
TEST(HistoryBench, RatiosAreRecordedAsARunAndValidateSkipsThem) {
    Scratch s;
    // The summary's ratio lines as tests/bench/bench_main.cpp ratio() prints them, and the
    // lines around them, which are not figures.
    std::ofstream(s / "bench.txt")
        << "==== cl_bench summary: 2 threads (cl::set_thread_count), ratios, not absolute "
           "times ====\n"
           "primary rays, 99226 triangles, 512x512:\n"
           "  ours(intersect+surface) / bare Intersect1       wall  0.912   cpu  0.905   "
           "(Ours_PrimaryRays / EmbreeBare_Intersect1)\n"
           "  ours occluded / bare Occluded1                  wall  1.031   cpu    nan   "
           "(Ours_ShadowRays / EmbreeBare_Occluded1)\n"
           "  ours packets(occluded16) / bare Occluded16      n/a (case not run)\n";
    lambert_scene(s);
    ASSERT_EQ(validate(s).code, 0);
    Result r = s.crosslight("history --history h.sqlite --record-bench bench.txt");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("recorded 4 benchmark figure(s) as run 2"), std::string::npos) << r.err;
    ASSERT_EQ(validate(s).code, 0);
    EXPECT_NE(slurp(s / "rep/index.html").find("Nothing changed since run 1"), std::string::npos);

    r = s.crosslight("history --history h.sqlite --json");
    ASSERT_EQ(r.code, 0) << r.err;
    int figures = 0;
    const auto j = nlohmann::json::parse(r.out);
    for (const auto& c : j["comparisons"])
        if (c["scene"] == "cl_bench") {
            ++figures;
            EXPECT_EQ(c["runs"], nlohmann::json({2}));
            if (c["method"] == "ours occluded / bare Occluded1" && c["metric"] == "cpu_ratio") {
                EXPECT_EQ(c["values"][0], "nan") << "a NaN ratio is kept as NaN";
            }
            if (c["method"] == "ours(intersect+surface) / bare Intersect1" &&
                c["metric"] == "wall_ratio") {
                EXPECT_DOUBLE_EQ(c["values"][0].get<double>(), 0.912);
            }
        }
    EXPECT_EQ(figures, 4) << r.out;

    std::ofstream(s / "empty.txt") << "no figures here\n";
    r = s.crosslight("history --history new.sqlite --record-bench empty.txt");
    EXPECT_EQ(r.code, 2) << r.err;
    EXPECT_NE(r.err.find("empty.txt"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(s / "new.sqlite"));
}
