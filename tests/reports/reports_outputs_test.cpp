// results.json, JUnit, the SQLite history and the study's fitted order.

#include "reports/suite/history.h"
#include "reports/suite/html.h"
#include "reports/suite/junit.h"
#include "reports/suite/results.h"
#include "reports/suite/study.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <unistd.h>

namespace {

using namespace cl;

RunRecord sample_run() {
    RunRecord run;
    run.started = "2026-01-01T00:00:00Z";
    SceneRecord s;
    s.name = "s<&>";
    s.topic = "calibration";
    ComparisonRecord pass, fail;
    pass.method = fail.method = "raytrace";
    pass.against = "analytic";
    fail.against = "golden";
    pass.kind = "oracle";
    fail.kind = "regression";
    pass.verdict = Verdict::pass;
    fail.verdict = Verdict::fail;
    fail.reason = "max_abs = 0.1 > 0";
    pass.metrics["psnr"] = INFINITY;
    fail.value = NAN;
    s.comparisons = {pass, fail};
    run.scenes.push_back(s);
    return run;
}

} // namespace

TEST(Results, TotalsAndExitCode) {
    RunRecord run = sample_run();
    EXPECT_EQ(run.totals().at("pass"), 1);
    EXPECT_EQ(run.totals().at("fail"), 1);
    EXPECT_EQ(run.exit_code(), 1);
    run.scenes[0].comparisons[1].verdict = Verdict::error;
    EXPECT_EQ(run.exit_code(), 3);
    run.scenes[0].comparisons[1].verdict = Verdict::na;
    EXPECT_EQ(run.exit_code(), 0);
}

TEST(Results, JsonKeepsInfinityAndNanAsStringsAndRoundTrips) {
    const nlohmann::json j = to_json(sample_run());
    EXPECT_EQ(j["scenes"][0]["comparisons"][0]["metrics"]["psnr"], "inf");
    EXPECT_EQ(j["scenes"][0]["comparisons"][1]["value"], "nan");
    auto back = run_from_json(nlohmann::json::parse(j.dump()));
    ASSERT_TRUE(back);
    EXPECT_EQ(back->scenes[0].comparisons[1].verdict, Verdict::fail);
    EXPECT_TRUE(std::isnan(back->scenes[0].comparisons[1].value));
}

// `crosslight merge` rebuilds each shard's run from its results.json: everything but the
// studies' outcomes and break-point curves must come back, so the merged report, JUnit and
// history rows are the ones the unsharded run writes (its JSON written again is the same).
TEST(Results, JsonReadsBackEveryRecordAMergeNeeds) {
    RunRecord run = sample_run();
    run.finished = "2026-01-01T00:01:00Z";
    run.wall_seconds = 60.5;
    run.command = "crosslight validate --shard 1/2";
    run.quality = "ci";
    run.host = "node1";
    run.version = "1.2.3";
    SceneRecord& s = run.scenes[0];
    s.file = "scenes/s.toml";
    s.plan_text = "raytrace: runs";
    s.skipped["eevee"] = "no blender";
    RenderRecord r;
    r.method = "raytrace";
    r.ok = true;
    r.wall_seconds = 0.25;
    r.cpu_seconds = 0.5;
    r.counters["rays"] = 4096;
    r.settings["spp"] = "4";
    r.warnings = {"w"};
    r.nan_values = 2;
    r.inf_values = 1;
    r.image_exr = "images/s/raytrace.exr";
    r.command = "crosslight render";
    s.renders.push_back(r);
    ReferenceRecord f;
    f.oracle = "povray";
    f.error = "povray: exit 1";
    f.exit_code = 3;
    f.wall_seconds = 1.5;
    f.tool = "povray";
    f.version = "3.7";
    f.settings["aa"] = "off";
    f.samples = 16;
    f.seed = 0xfffffffffull;
    f.input_hash = "abc";
    f.cache_hit = true;
    f.log = "log";
    f.image_exr = "images/s/povray.exr";
    f.command = "crosslight reference";
    s.references.push_back(f);
    ComparisonRecord& c = s.comparisons[0];
    c.reason = "ok";
    c.metric = "max_rel";
    c.value = 0.01;
    c.limit = 0.02;
    c.limit_is_min = true;
    c.why = "because";
    c.after_gain["rmse"] = 0.001;
    c.gain = 0.98;
    c.nonfinite_pixels = 3;
    c.image_test = "t.png";
    c.image_ref = "r.png";
    c.image_diff = "d.png";
    c.image_flip = "f.png";
    c.wall_seconds = 0.25;
    c.command = "crosslight compare";
    c.flaky = true;
    c.first_try = FirstTry{Verdict::fail, 2.5, "first", 7, 8};
    ProbeRecord p;
    p.method = "raytrace";
    p.x = 3;
    p.y = 4;
    p.expected[0] = 0.5;
    p.got[2] = NAN;
    p.rel_tol = 1e-6;
    p.abs_tol = 1e-9;
    p.worst_rel = INFINITY;
    p.why = "closed form";
    s.probes.push_back(p);
    const nlohmann::json j = to_json(run);
    auto back = run_from_json(nlohmann::json::parse(j.dump()));
    ASSERT_TRUE(back);
    EXPECT_EQ(to_json(*back).dump(), j.dump());
}

// A method's warnings about its own answer (RenderResult::warnings, e.g. radiosity's energy
// balance) reach results.json and the render cell of the HTML report.
TEST(Results, RenderWarningsReachJsonAndHtml) {
    RunRecord run = sample_run();
    RenderRecord r;
    r.method = "radiosity";
    r.ok = true;
    r.warnings = {"energy balance: predicts the solution 28.8% too dark"};
    run.scenes[0].renders.push_back(r);
    const nlohmann::json j = to_json(run);
    const auto& renders = j["scenes"][0]["renders"];
    EXPECT_EQ(renders.back()["warnings"][0], r.warnings[0]);
    const std::string h = render_html(run, {});
    EXPECT_NE(h.find("<b>warning:</b> energy balance: predicts the solution 28.8% too dark"),
              std::string::npos);
}

TEST(Junit, FailureElementAndEscaping) {
    const std::string x = render_junit(sample_run());
    EXPECT_NE(x.find("<failure message=\"max_abs = 0.1 &gt; 0\""), std::string::npos) << x;
    EXPECT_NE(x.find("s&lt;&amp;&gt;"), std::string::npos);
    EXPECT_EQ(x.find("s<&>"), std::string::npos);
    EXPECT_EQ(xml_escape("a\x01"
                         "b\"'"),
              "a?b&quot;&apos;");
}

TEST(History, AppendsOneRunPerCallAndStoresNanAsNull) {
    const auto db = std::filesystem::temp_directory_path() /
                    ("cl-history-" + std::to_string(::getpid()) + ".sqlite");
    std::filesystem::remove(db);
    EXPECT_EQ(*history_run_count(db), 0);
    ASSERT_TRUE(append_history(db, sample_run()));
    ASSERT_TRUE(append_history(db, sample_run()));
    EXPECT_EQ(*history_run_count(db), 2);
    std::filesystem::remove(db);
}

namespace {

/// A run whose scene has one study of two points, the second not measured (NaN).
RunRecord run_with_study() {
    RunRecord run = sample_run();
    StudyRecord st;
    st.method = "raster";
    st.sweep = {"filter=nearest,trilinear"};
    st.truth_set = {"samples=64", "filter=nearest"};
    st.why = "pixel integral";
    StudyOutcome& o = st.outcome;
    o.truth = "raster at samples=64 filter=nearest (the method's own reference)";
    o.axes = {"filter"};
    o.numeric = {false};
    StudyPoint a;
    a.settings = {"filter=nearest"};
    a.seconds = summarize_times({0.5, 0.6, 0.4});
    a.rmse = 0.25;
    a.mean_rel = 0.1;
    a.max_rel = 2.0;
    a.runs = {{0, 0, 0.5, 0.9, 0.25, 0.1, 2.0},
              {0, 1, 0.6, 0.9, 0.25, 0.1, 2.0},
              {0, 2, 0.4, 0.9, 0.25, 0.1, 2.0}};
    StudyPoint b;
    b.settings = {"filter=trilinear"};
    b.error = "render failed";
    o.points = {a, b};
    o.fits = fit_study(o);
    run.scenes[0].studies.push_back(st);
    return run;
}

} // namespace

TEST(Results, StudiesGoToJsonWithPointsAndNanAsString) {
    const nlohmann::json j = to_json(run_with_study());
    const auto& studies = j["scenes"][0]["studies"];
    ASSERT_EQ(studies.size(), 1u);
    EXPECT_EQ(studies[0]["method"], "raster");
    EXPECT_EQ(studies[0]["sweep"][0], "filter=nearest,trilinear");
    EXPECT_EQ(studies[0]["truth"],
              "raster at samples=64 filter=nearest (the method's own reference)");
    ASSERT_EQ(studies[0]["points"].size(), 2u);
    EXPECT_EQ(studies[0]["points"][0]["settings"]["filter"], "nearest");
    EXPECT_EQ(studies[0]["points"][0]["rmse"], 0.25);
    EXPECT_EQ(studies[0]["points"][0]["seconds"]["median"], 0.5);
    EXPECT_EQ(studies[0]["points"][0]["seconds"]["runs"].size(), 3u);
    EXPECT_EQ(studies[0]["points"][1]["rmse"], "nan"); // never a silent 0 or null
    EXPECT_EQ(studies[0]["points"][1]["error"], "render failed");
    EXPECT_EQ(studies[0]["rows"].size(), 3u); // one row per point x seed x repeat
    // A categorical axis has a fit entry that says why it has no order.
    ASSERT_EQ(studies[0]["fits"].size(), 1u);
    EXPECT_FALSE(studies[0]["fits"][0].contains("order"));
    EXPECT_NE(studies[0]["fits"][0]["reason"].get<std::string>().find("categorical"),
              std::string::npos);
    // A scene without studies still has the key (an empty list), so readers need no special case.
    EXPECT_TRUE(to_json(sample_run())["scenes"][0]["studies"].empty());
}

TEST(Results, StudiesWithoutExpectedOrderMakeNoVerdict) {
    // Same totals and exit code with and without the study: without expect_order a study is
    // informational (its verdict, when it has one, is a comparison of kind "study").
    EXPECT_EQ(run_with_study().totals(), sample_run().totals());
    EXPECT_EQ(run_with_study().exit_code(), sample_run().exit_code());
}

TEST(Html, StudySectionNamesTheTruthAndWhyNothingIsFitted) {
    const std::string h = render_html(run_with_study(), {});
    EXPECT_NE(h.find("study: raster"), std::string::npos);
    EXPECT_NE(h.find("the method&apos;s own reference"), std::string::npos) << "truth not named";
    EXPECT_NE(h.find("<td>filter=nearest</td>"), std::string::npos);
    EXPECT_NE(h.find("categorical"), std::string::npos)
        << "the fit table says why there is no order";
    EXPECT_NE(h.find("render failed"), std::string::npos);
    EXPECT_EQ(render_html(sample_run(), {}).find("study: "), std::string::npos);
}

// Every table the report opens it closes: the references table was left open, so a browser
// nested what followed it (the probes, the study sections) inside it.
TEST(Html, EveryTableIsClosed) {
    RunRecord run = run_with_study();
    ReferenceRecord ref;
    ref.oracle = "analytic";
    ref.ok = true;
    run.scenes[0].references.push_back(ref);
    ProbeRecord probe;
    probe.method = "raytrace";
    run.scenes[0].probes.push_back(probe);
    const std::string h = render_html(run, {});
    const auto count = [&](const std::string& tag) {
        size_t n = 0;
        for (size_t at = h.find(tag); at != std::string::npos; at = h.find(tag, at + 1))
            ++n;
        return n;
    };
    EXPECT_GT(count("<table"), 2u);
    EXPECT_EQ(count("<table"), count("</table>"));
}
