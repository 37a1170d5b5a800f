#include "reports/suite/results.h"

#include "reports/suite/breakpoint.h"
#include "reports/suite/study.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>

namespace cl {

using nlohmann::json;

const char* verdict_name(Verdict v) {
    switch (v) {
    case Verdict::pass:
        return "pass";
    case Verdict::warn:
        return "warn";
    case Verdict::fail:
        return "fail";
    case Verdict::na:
        return "n.a.";
    case Verdict::error:
        return "error";
    }
    return "?";
}

int verdict_rank(Verdict v) {
    switch (v) {
    case Verdict::fail:
        return 0;
    case Verdict::error:
        return 1;
    case Verdict::warn:
        return 2;
    case Verdict::na:
        return 3;
    case Verdict::pass:
        return 4;
    }
    return 5;
}

json json_number(double v) {
    if (std::isnan(v)) return "nan";
    if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
    return v;
}

namespace {

Verdict verdict_from(const std::string& s) {
    for (Verdict v : {Verdict::pass, Verdict::warn, Verdict::fail, Verdict::na, Verdict::error})
        if (s == verdict_name(v)) return v;
    return Verdict::error;
}

double number_from(const json& j) {
    if (j.is_number()) return j.get<double>();
    if (j.is_string()) {
        const auto s = j.get<std::string>();
        if (s == "inf") return INFINITY;
        if (s == "-inf") return -INFINITY;
        return NAN;
    }
    return NAN;
}
json numbers(const std::map<std::string, double>& m) {
    json o = json::object();
    for (const auto& [k, v] : m)
        o[k] = json_number(v);
    return o;
}

} // namespace

std::map<std::string, int> RunRecord::totals() const {
    std::map<std::string, int> t{{"pass", 0}, {"warn", 0}, {"fail", 0}, {"n.a.", 0}, {"error", 0}};
    for (const auto& s : scenes) {
        for (const auto& c : s.comparisons)
            t[verdict_name(c.verdict)]++;
        for (const auto& p : s.probes)
            t[p.pass ? "pass" : "fail"]++;
    }
    return t;
}

int RunRecord::exit_code() const {
    const auto t = totals();
    if (t.at("fail") > 0) return 1;
    if (t.at("error") > 0) return 3;
    return 0;
}

namespace {

std::string rgb_text(const double (&v)[3]) {
    return fmt::format("{:.7g} {:.7g} {:.7g}", v[0], v[1], v[2]);
}

StabilityRow stability_row(const SceneRecord& s, const ProbeRecord& p) {
    return {s.name, p.method, fmt::format("probe ({}, {})", p.x, p.y), rgb_text(p.expected),
            rgb_text(p.got), p.worst_rel, fmt::format("rel {:g} abs {:g}", p.rel_tol, p.abs_tol),
            p.pass ? Verdict::pass : Verdict::fail, p.why, p.float_minus_double, p.float_note,
            // Informational (float32 is expected to break somewhere). NaN with no note: the
            // method has no float switch; NaN with a note: measured and failed, so over.
            !(p.float_minus_double <= p.rel_tol) &&
                !(std::isnan(p.float_minus_double) && p.float_note.empty())};
}

StabilityRow stability_row(const SceneRecord& s, const ComparisonRecord& c) {
    const std::string expected = c.against == "analytic" ? "closed form" : c.against;
    const std::string tol = c.metric.empty() ? ""
                                             : fmt::format("{} {} {:g}", c.metric,
                                                           c.limit_is_min ? ">=" : "<=", c.limit);
    const std::string got =
        c.metric.empty() ? c.reason : fmt::format("{} = {:.6g}", c.metric, c.value);
    return {s.name,   c.method,  c.against,
            expected, got,       c.metric.empty() ? NAN : c.value,
            tol,      c.verdict, c.why.empty() ? c.reason : c.why};
}

json stability_json(const RunRecord& run) {
    json rows = json::array();
    for (const auto& r : stability_rows(run))
        rows.push_back({{"case", r.scene},
                        {"method", r.method},
                        {"against", r.against},
                        {"expected", r.expected},
                        {"got", r.got},
                        {"error", json_number(r.error)},
                        {"tolerance", r.tolerance},
                        {"verdict", verdict_name(r.verdict)},
                        {"why", r.why},
                        {"float_minus_double", json_number(r.float_minus_double)},
                        {"float_over_tolerance", r.float_over},
                        {"float_note", r.float_note}});
    return rows;
}

} // namespace

std::vector<StabilityRow> stability_rows(const RunRecord& run) {
    std::vector<StabilityRow> rows;
    for (const auto& s : run.scenes) {
        if (s.topic != "stress") continue;
        for (const auto& p : s.probes)
            rows.push_back(stability_row(s, p));
        for (const auto& c :
             s.comparisons) // a golden is last run's image, not the case's expected value
            if (c.kind != "regression") rows.push_back(stability_row(s, c));
    }
    return rows;
}

// Long on purpose: results.json's whole schema in one place, one line per field, in the
// record's own nesting (run, scenes, renders, references, comparisons, probes, studies).
json to_json(const RunRecord& run) {
    json j;
    j["started"] = run.started;
    j["finished"] = run.finished;
    j["wall_seconds"] = run.wall_seconds;
    j["command"] = run.command;
    j["quality"] = run.quality;
    j["host"] = run.host;
    j["version"] = run.version;
    j["totals"] = run.totals();
    j["exit_code"] = run.exit_code();
    json scenes = json::array();
    for (const auto& s : run.scenes) {
        json js;
        js["name"] = s.name;
        js["file"] = s.file;
        js["topic"] = s.topic;
        js["plan"] = s.plan_text;
        js["skipped"] = s.skipped;
        json renders = json::array();
        for (const auto& r : s.renders)
            renders.push_back({{"method", r.method},
                               {"ok", r.ok},
                               {"error", r.error},
                               {"wall_seconds", r.wall_seconds},
                               {"cpu_seconds", r.cpu_seconds},
                               {"counters", numbers(r.counters)},
                               {"settings", r.settings},
                               {"warnings", r.warnings},
                               {"nan_values", r.nan_values},
                               {"inf_values", r.inf_values},
                               {"image_exr", r.image_exr},
                               {"image_png", r.image_png},
                               {"command", r.command}});
        js["renders"] = renders;
        json refs = json::array();
        for (const auto& r : s.references)
            refs.push_back({{"oracle", r.oracle},
                            {"ok", r.ok},
                            {"error", r.error},
                            {"exit_code", r.exit_code},
                            {"wall_seconds", r.wall_seconds},
                            {"tool", r.tool},
                            {"version", r.version},
                            {"settings", r.settings},
                            {"samples", r.samples},
                            {"seed", r.seed},
                            {"input_hash", r.input_hash},
                            {"cache_hit", r.cache_hit},
                            {"log", r.log},
                            {"image_exr", r.image_exr},
                            {"image_png", r.image_png},
                            {"command", r.command}});
        js["references"] = refs;
        json comps = json::array();
        for (const auto& c : s.comparisons)
            comps.push_back({{"method", c.method},
                             {"against", c.against},
                             {"kind", c.kind},
                             {"verdict", verdict_name(c.verdict)},
                             {"reason", c.reason},
                             {"metric", c.metric},
                             {"value", json_number(c.value)},
                             {"limit", json_number(c.limit)},
                             {"limit_is_min", c.limit_is_min},
                             {"why", c.why},
                             {"covers", c.covers},
                             {"shares", c.shares},
                             {"metrics", numbers(c.metrics)},
                             {"after_gain", numbers(c.after_gain)},
                             {"gain", json_number(c.gain)},
                             {"nonfinite_pixels", c.nonfinite_pixels},
                             {"image_test", c.image_test},
                             {"image_ref", c.image_ref},
                             {"image_diff", c.image_diff},
                             {"image_flip", c.image_flip},
                             {"wall_seconds", c.wall_seconds},
                             {"command", c.command},
                             {"flaky", c.flaky}});
        for (size_t k = 0; k < s.comparisons.size(); ++k)
            if (const auto& f = s.comparisons[k].first_try)
                comps[k]["first_try"] = {{"verdict", verdict_name(f->verdict)},
                                         {"value", json_number(f->value)},
                                         {"reason", f->reason},
                                         {"seed", f->seed},
                                         {"rerun_seed", f->rerun_seed}};
        js["comparisons"] = comps;
        json probes = json::array();
        for (const auto& p : s.probes)
            probes.push_back(
                {{"method", p.method},
                 {"pixel", {p.x, p.y}},
                 {"expected",
                  {json_number(p.expected[0]), json_number(p.expected[1]),
                   json_number(p.expected[2])}},
                 {"got", {json_number(p.got[0]), json_number(p.got[1]), json_number(p.got[2])}},
                 {"rel_tol", p.rel_tol},
                 {"abs_tol", p.abs_tol},
                 {"worst_rel", json_number(p.worst_rel)},
                 {"pass", p.pass},
                 {"why", p.why}});
        js["probes"] = probes;
        json studies = json::array();
        for (const auto& st : s.studies) {
            json js_study = study_json(st.outcome);
            js_study.update({{"method", st.method},
                             {"subject", st.is_oracle ? "oracle" : "method"},
                             {"figure", st.figure},
                             {"sweep", st.sweep},
                             {"set", st.set},
                             {"truth_set", st.truth_set},
                             {"why", st.why},
                             {"error", st.error}});
            studies.push_back(std::move(js_study));
        }
        js["studies"] = studies;
        json figures = json::array();
        for (const auto& [name, members] : scene_figures(s))
            figures.push_back(figure_json(name, members));
        js["figures"] = figures;
        scenes.push_back(js);
    }
    j["scenes"] = scenes;
    j["stability"] = stability_json(run);
    json sweeps = json::array();
    for (const auto& s : run.scenes)
        for (const auto& b : s.breakpoints)
            sweeps.push_back(breakpoint_json(s.name, b));
    j["breakpoints"] = sweeps;
    return j;
}

namespace {

std::map<std::string, double> numbers_from(const json& j) {
    std::map<std::string, double> m;
    for (const auto& [k, v] : j.items())
        m[k] = number_from(v);
    return m;
}

RenderRecord render_from_json(const json& r) {
    RenderRecord rr;
    rr.method = r.at("method").get<std::string>();
    rr.ok = r.at("ok").get<bool>();
    rr.error = r.value("error", "");
    rr.wall_seconds = number_from(r.value("wall_seconds", json(0.0)));
    rr.cpu_seconds = number_from(r.value("cpu_seconds", json(0.0)));
    rr.counters = numbers_from(r.value("counters", json::object()));
    rr.settings = r.value("settings", std::map<std::string, std::string>{});
    rr.warnings = r.value("warnings", std::vector<std::string>{});
    rr.nan_values = r.value("nan_values", int64_t(0));
    rr.inf_values = r.value("inf_values", int64_t(0));
    rr.image_exr = r.value("image_exr", "");
    rr.image_png = r.value("image_png", "");
    rr.command = r.value("command", "");
    return rr;
}

ReferenceRecord reference_from_json(const json& r) {
    ReferenceRecord rr;
    rr.oracle = r.at("oracle").get<std::string>();
    rr.ok = r.at("ok").get<bool>();
    rr.error = r.value("error", "");
    rr.exit_code = r.value("exit_code", 0);
    rr.wall_seconds = number_from(r.value("wall_seconds", json(0.0)));
    rr.tool = r.value("tool", "");
    rr.version = r.value("version", "");
    rr.settings = r.value("settings", std::map<std::string, std::string>{});
    rr.samples = r.value("samples", 0);
    rr.seed = r.value("seed", uint64_t(0));
    rr.input_hash = r.value("input_hash", "");
    rr.cache_hit = r.value("cache_hit", false);
    rr.log = r.value("log", "");
    rr.image_exr = r.value("image_exr", "");
    rr.image_png = r.value("image_png", "");
    rr.command = r.value("command", "");
    return rr;
}

ComparisonRecord comparison_from_json(const json& c) {
    ComparisonRecord cr;
    cr.method = c.at("method").get<std::string>();
    cr.against = c.at("against").get<std::string>();
    cr.kind = c.at("kind").get<std::string>();
    cr.verdict = verdict_from(c.at("verdict").get<std::string>());
    cr.reason = c.value("reason", "");
    cr.metric = c.value("metric", "");
    cr.value = number_from(c.at("value"));
    cr.limit = number_from(c.value("limit", json(0.0)));
    cr.limit_is_min = c.value("limit_is_min", false);
    cr.why = c.value("why", "");
    cr.metrics = numbers_from(c.value("metrics", json::object()));
    cr.after_gain = numbers_from(c.value("after_gain", json::object()));
    cr.gain = number_from(c.value("gain", json(1.0)));
    cr.nonfinite_pixels = c.value("nonfinite_pixels", int64_t(0));
    cr.image_test = c.value("image_test", "");
    cr.image_ref = c.value("image_ref", "");
    cr.image_diff = c.value("image_diff", "");
    cr.image_flip = c.value("image_flip", "");
    cr.wall_seconds = number_from(c.value("wall_seconds", json(0.0)));
    cr.command = c.value("command", "");
    cr.flaky = c.value("flaky", false);
    if (c.contains("first_try")) {
        const json& f = c.at("first_try");
        cr.first_try = FirstTry{verdict_from(f.at("verdict").get<std::string>()),
                                number_from(f.at("value")), f.value("reason", ""),
                                f.value("seed", uint64_t(0)), f.value("rerun_seed", uint64_t(0))};
    }
    return cr;
}

ProbeRecord probe_from_json(const json& p) {
    ProbeRecord pr;
    pr.method = p.at("method").get<std::string>();
    pr.x = p.at("pixel").at(0).get<int>();
    pr.y = p.at("pixel").at(1).get<int>();
    for (int k = 0; k < 3; ++k) {
        pr.expected[k] = number_from(p.at("expected").at(size_t(k)));
        pr.got[k] = number_from(p.at("got").at(size_t(k)));
    }
    pr.rel_tol = p.value("rel_tol", 0.0);
    pr.abs_tol = p.value("abs_tol", 0.0);
    pr.worst_rel = number_from(p.at("worst_rel"));
    pr.pass = p.at("pass").get<bool>();
    pr.why = p.value("why", "");
    return pr;
}

SceneRecord scene_from_json(const json& js) {
    SceneRecord s;
    s.name = js.at("name").get<std::string>();
    s.file = js.at("file").get<std::string>();
    s.topic = js.value("topic", "");
    s.plan_text = js.value("plan", "");
    s.skipped = js.value("skipped", std::map<std::string, std::string>{});
    for (const auto& r : js.at("renders"))
        s.renders.push_back(render_from_json(r));
    for (const auto& r : js.value("references", json::array()))
        s.references.push_back(reference_from_json(r));
    for (const auto& c : js.at("comparisons"))
        s.comparisons.push_back(comparison_from_json(c));
    for (const auto& p : js.value("probes", json::array()))
        s.probes.push_back(probe_from_json(p));
    return s;
}

} // namespace

std::optional<RunRecord> run_from_json(const json& j) {
    try {
        RunRecord run;
        run.started = j.at("started").get<std::string>();
        run.finished = j.value("finished", "");
        run.wall_seconds = number_from(j.value("wall_seconds", json(0.0)));
        run.command = j.value("command", "");
        run.quality = j.value("quality", "");
        run.host = j.value("host", "");
        run.version = j.value("version", "");
        for (const auto& js : j.at("scenes"))
            run.scenes.push_back(scene_from_json(js));
        return run;
    } catch (const json::exception&) {
        return std::nullopt;
    }
}

} // namespace cl
