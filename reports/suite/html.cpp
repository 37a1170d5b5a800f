#include "reports/suite/html.h"

#include "reports/suite/breakpoint.h"
#include "reports/suite/junit.h"
#include "reports/suite/study.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <set>

namespace cl {

namespace {

std::string esc(const std::string& s) {
    return xml_escape(s);
}

std::string num(double v) {
    if (std::isnan(v)) return "NaN";
    if (std::isinf(v)) return v > 0 ? "∞" : "−∞";
    return fmt::format("{:.4g}", v);
}

std::string badge(Verdict v) {
    return fmt::format("<span class=\"v v-{}\">{}</span>",
                       v == Verdict::na ? "na" : verdict_name(v), verdict_name(v));
}

std::string anchor(const std::string& scene, const std::string& method,
                   const std::string& against) {
    return fmt::format("c-{}-{}-{}", scene, method, against);
}

/// The value of data-verdict (a CSS attribute value: "na" for n.a.).
std::string verdict_key(Verdict v) {
    return v == Verdict::na ? "na" : verdict_name(v);
}

/// A reason that would bury the verdicts when printed inline: a short label, the whole text
/// on hover (title) and on click (<details>), so nothing is lost.
std::string compact_reason(const std::string& label, const std::string& reason) {
    return fmt::format("<details class=why title=\"{0}\"><summary>{1}</summary>{0}</details>",
                       esc(reason), esc(label));
}

bool failing(Verdict v) {
    return v == Verdict::fail || v == Verdict::error;
}

/// The y pixel of `v` in a sparkline whose value range [lo, hi] spans [top, bottom].
double spark_y(double v, double lo, double hi, double top, double bottom) {
    return hi > lo ? bottom - (v - lo) / (hi - lo) * (bottom - top) : (top + bottom) / 2;
}

/// An inline SVG of a comparison's value over the earlier runs of the history and this run
/// (the last point), with its limit dashed; failing runs are red dots. The range is the
/// values' and the limit's, so the line shows how near the bound the cell lives.
std::string sparkline(const HistorySeries* s, const ComparisonRecord& c) {
    if (c.metric.empty()) return "";
    std::vector<double> v;
    std::vector<bool> bad;
    std::string title;
    if (s)
        for (size_t k = 0; k < s->values.size(); ++k) {
            v.push_back(s->values[k]);
            bad.push_back(s->verdicts[k] == "fail" || s->verdicts[k] == "error");
            title += fmt::format("run {}: {} {}\n", s->runs[k], num(s->values[k]), s->verdicts[k]);
        }
    v.push_back(c.value);
    bad.push_back(failing(c.verdict));
    title += fmt::format("this run: {} {}", num(c.value), verdict_name(c.verdict));
    if (v.size() < 2) return "<span title=\"no earlier run in the history\">—</span>";
    double lo = std::isfinite(c.limit) ? c.limit : INFINITY, hi = -lo;
    for (double x : v)
        if (std::isfinite(x)) lo = std::min(lo, x), hi = std::max(hi, x);
    if (!std::isfinite(lo) || !std::isfinite(hi))
        return "<span title=\"" + esc(title) + "\">NaN</span>";
    // 84 x 18 px: a cell of the comparisons table; 4 px a run for the 20 runs validate reads.
    constexpr double w = 84, h = 18, pad = 2;
    const double step = (w - 2 * pad) / double(v.size() - 1);
    std::string line, dots;
    for (size_t k = 0; k < v.size(); ++k) {
        if (!std::isfinite(v[k])) continue; // a NaN run is a gap, and counted in the title
        const double x = pad + step * double(k), y = spark_y(v[k], lo, hi, pad, h - pad);
        line += fmt::format("{:.1f},{:.1f} ", x, y);
        if (bad[k] || k + 1 == v.size())
            dots += fmt::format("<circle cx=\"{:.1f}\" cy=\"{:.1f}\" r=\"2\" fill=\"{}\"/>", x, y,
                                bad[k] ? "#c62828" : "#222");
    }
    const double ly = spark_y(c.limit, lo, hi, pad, h - pad);
    return fmt::format("<svg class=spark width=\"{0}\" height=\"{1}\" data-runs=\"{2}\">"
                       "<title>{3}</title><line x1=\"0\" x2=\"{0}\" y1=\"{4:.1f}\" "
                       "y2=\"{4:.1f}\" stroke=\"#c62828\" stroke-dasharray=\"2 2\"/>"
                       "<polyline fill=\"none\" stroke=\"#1565c0\" points=\"{5}\"/>{6}</svg>",
                       w, h, v.size(), esc(title), ly, line, dots);
}

/// "Changed since last run": new failures, fixes and drift, or why there is nothing to list.
std::string changes_section(const ReportHistory& history) {
    std::string h = "<h2 id=changes>Changed since last run</h2>";
    if (!history.trends || history.trends->runs.empty())
        return h + "<p>" +
               esc(history.note.empty() ? "No earlier run in the history." : history.note) + "</p>";
    if (history.changes.empty())
        return h + fmt::format("<p>Nothing changed since run {} ({}).</p>",
                               history.trends->runs.back(), esc(history.trends->started.back()));
    h += "<ul class=changes>";
    for (const HistoryChange& ch : history.changes) {
        std::string what = fmt::format("{} → {}", esc(ch.was), esc(ch.is));
        if (ch.kind == HistoryChange::Kind::drift)
            what = fmt::format("still passing, but {} moved {} → {}, beyond the spread {} of its "
                               "{} earlier runs",
                               esc(ch.metric), num(ch.before), num(ch.after), num(ch.noise),
                               ch.noise_runs);
        h += fmt::format("<li><b>{}</b>: <a href=\"#{}\">{} {} vs {}</a>: {}</li>",
                         change_kind_name(ch.kind), esc(anchor(ch.scene, ch.method, ch.against)),
                         esc(ch.scene), esc(ch.method), esc(ch.against), what);
    }
    return h + "</ul>";
}

constexpr const char* k_style = R"css(
body{font:14px/1.4 system-ui,sans-serif;margin:1.5em;color:#222;background:#fafafa}
h1{margin:0 0 .2em} h2{margin-top:1.6em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:.5em 0} td,th{border:1px solid #ddd;padding:3px 7px;text-align:left;vertical-align:top}
th{background:#eee} .num{text-align:right;font-variant-numeric:tabular-nums}
.v{display:inline-block;padding:0 6px;border-radius:3px;font-weight:600;color:#fff}
.v-pass{background:#2e7d32}.v-warn{background:#ef8f00}.v-fail{background:#c62828}.v-na{background:#757575}.v-error{background:#6a1b9a}
.card{background:#fff;border:1px solid #ddd;border-radius:4px;padding:.6em 1em;margin:1em 0}
.imgs{display:flex;gap:10px;flex-wrap:wrap} .imgs figure{margin:0} figcaption{font-size:12px;color:#555}
.imgs img{width:256px;image-rendering:pixelated;border:1px solid #999;cursor:zoom-in}
.imgs img.zoom{width:768px;cursor:zoom-out}
code,pre{background:#f0f0f0;padding:1px 4px;border-radius:3px} pre{padding:.5em;overflow:auto;max-height:20em}
.reason{color:#444} .notes{background:#fff3e0;border:1px solid #ef8f00;padding:.5em}
details.why{display:inline} details.why summary{cursor:pointer;color:#555;font-size:12px}
details.why[open]{display:block;max-width:28em;font-size:12px}
table.cal td,table.cal th{font-size:12px;padding:2px 4px} table.cal th{max-width:7em;overflow-wrap:anywhere}
.filter label{margin-right:1em} .flaky{background:#ffe082;border-radius:3px;padding:0 4px;font-size:12px}
.changes li{margin:.2em 0}
)css";

// Hover a test image to see the reference in its place (flip); click any image to zoom.
constexpr const char* k_script = R"js(
document.querySelectorAll('img[data-flip]').forEach(function(img){
  var a=img.src, b=img.getAttribute('data-flip');
  img.addEventListener('mouseenter',function(){img.src=b;});
  img.addEventListener('mouseleave',function(){img.src=a;});
});
document.querySelectorAll('.imgs img').forEach(function(img){
  img.addEventListener('click',function(){img.classList.toggle('zoom');});
});
// The verdict filter: rows and cards of an unticked verdict are hidden.
document.querySelectorAll('.filter input[data-verdict]').forEach(function(box){
  box.addEventListener('change',function(){
    var v=box.getAttribute('data-verdict');
    document.querySelectorAll('[data-verdict="'+v+'"]:not(input)').forEach(function(el){
      el.style.display=box.checked?'':'none';
    });
  });
});
)js";

std::string metrics_table(const ComparisonRecord& c) {
    std::string h = "<table><tr><th>metric</th><th>raw</th><th>after gain</th></tr>";
    for (const auto& [k, v] : c.metrics) {
        const auto g = c.after_gain.find(k);
        h += fmt::format("<tr><td>{}</td><td class=num>{}</td><td class=num>{}</td></tr>", esc(k),
                         num(v), g == c.after_gain.end() ? "" : num(g->second));
    }
    h += fmt::format("<tr><td>gain (least-squares scale)</td><td class=num>{}</td><td></td></tr>",
                     num(c.gain));
    h += fmt::format("<tr><td>NaN/Inf pixels</td><td class=num>{}</td><td></td></tr></table>",
                     c.nonfinite_pixels);
    return h;
}

std::string comparison_card(const SceneRecord& s, const ComparisonRecord& c) {
    std::string h =
        fmt::format("<div class=card id=\"{}\" data-verdict={}><h3>{} {} — {} vs {} "
                    "<small>({})</small></h3>",
                    esc(anchor(s.name, c.method, c.against)), verdict_key(c.verdict),
                    badge(c.verdict), esc(s.name), esc(c.method), esc(c.against), esc(c.kind));
    h += fmt::format("<p class=reason>{}</p>", esc(c.reason));
    if (c.first_try)
        h += fmt::format("<p>{}first try (run seed {}): {} {} = {} — {}; re-run (run seed {}): "
                         "{} {} = {}</p>",
                         c.flaky ? "<span class=flaky>flaky</span> " : "", c.first_try->seed,
                         badge(c.first_try->verdict), esc(c.metric), num(c.first_try->value),
                         esc(c.first_try->reason), c.first_try->rerun_seed, badge(c.verdict),
                         esc(c.metric), num(c.value));
    if (!c.metric.empty())
        h += fmt::format("<p>tolerance: <b>{} {} {}</b> — {}</p>", esc(c.metric),
                         c.limit_is_min ? "≥" : "≤", num(c.limit), esc(c.why));
    if (!c.covers.empty() || !c.shares.empty())
        h += fmt::format("<p class=scope>covers: {} — shares with {}: {}</p>", esc(c.covers),
                         esc(c.method), esc(c.shares));
    h += fmt::format("<p>render time of {}: {} s</p>", esc(c.method), num(c.wall_seconds));
    if (!c.image_test.empty()) {
        h += "<div class=imgs>";
        h += fmt::format("<figure><img src=\"{}\" data-flip=\"{}\" alt=\"{}\"><figcaption>{} "
                         "(hover: {})</figcaption></figure>",
                         esc(c.image_test), esc(c.image_ref), esc(c.method), esc(c.method),
                         esc(c.against));
        h += fmt::format("<figure><img src=\"{}\" alt=\"{}\"><figcaption>{}</figcaption></figure>",
                         esc(c.image_ref), esc(c.against), esc(c.against));
        if (!c.image_diff.empty())
            h += fmt::format("<figure><img src=\"{}\" alt=\"abs diff\"><figcaption>|difference| "
                             "heatmap</figcaption></figure>",
                             esc(c.image_diff));
        if (!c.image_flip.empty())
            h += fmt::format("<figure><img src=\"{}\" alt=\"FLIP\"><figcaption>HDR-FLIP map "
                             "(0..1)</figcaption></figure>",
                             esc(c.image_flip));
        h += "</div>";
    }
    if (!c.metrics.empty()) h += metrics_table(c);
    if (!c.command.empty()) h += fmt::format("<p>reproduce: <code>{}</code></p>", esc(c.command));
    h += "</div>\n";
    return h;
}

/// A line of the comparisons table. An n.a. reason (a plan's or a missing golden's, often a
/// paragraph) is folded behind a short label; a flaky cell says so beside its verdict.
std::string comparison_row(const SceneRecord& s, const ComparisonRecord& c,
                           const ReportHistory& history) {
    const HistorySeries* series =
        history.trends ? history.trends->find(s.name, c.method, c.against, c.metric) : nullptr;
    const std::string reason =
        c.verdict == Verdict::na ? compact_reason("why n.a.?", c.reason) : esc(c.reason);
    return fmt::format(
        "<tr data-verdict={}><td>{}{}</td><td><a href=\"#{}\">{}</a></td><td>{}</td><td>{}</td>"
        "<td>{}</td><td class=num>{}</td><td class=num>{}{}</td><td>{}</td><td "
        "class=num>{}</td><td>{}</td></tr>",
        verdict_key(c.verdict), badge(c.verdict), c.flaky ? " <span class=flaky>flaky</span>" : "",
        esc(anchor(s.name, c.method, c.against)), esc(s.name), esc(c.method), esc(c.against),
        esc(c.metric), c.metric.empty() ? "" : num(c.value),
        c.metric.empty() ? "" : (c.limit_is_min ? "≥ " : "≤ "),
        c.metric.empty() ? "" : num(c.limit), sparkline(series, c), num(c.wall_seconds), reason);
}

/// Why `who` (a method or oracle) has no result against `against` on a scene: the plan's
/// reason, folded behind a short label; a dash when the plan gave none.
std::string not_run_cell(const SceneRecord& s, const std::string& who, const std::string& against) {
    std::string why;
    if (auto it = s.skipped.find(against); it != s.skipped.end())
        why = against + ": " + it->second;
    else if (auto it2 = s.skipped.find(who); it2 != s.skipped.end())
        why = who + ": " + it2->second;
    return why.empty() ? "—" : compact_reason("n.a.", why);
}

/// A comparison in a calibration cell: its verdict (a link to its card) over value and metric.
std::string calibration_result(const SceneRecord& s, const ComparisonRecord& c,
                               const std::string& label) {
    return fmt::format("<a href=\"#{}\">{}</a> {}{}<br><small>{} · {} s</small>",
                       esc(anchor(s.name, c.method, c.against)), badge(c.verdict), label,
                       num(c.value), esc(c.metric), num(c.wall_seconds));
}

/// The probes of `who` on a scene in one line ("" without probes).
std::string probes_summary(const SceneRecord& s, const std::string& who) {
    int n = 0, ok = 0;
    double worst = 0.0;
    for (const auto& p : s.probes)
        if (p.method == who) {
            ++n;
            ok += p.pass;
            worst = std::isnan(p.worst_rel) ? p.worst_rel : std::max(worst, p.worst_rel);
        }
    if (n == 0) return "";
    return fmt::format("{} {}/{}<br><small>probes, worst rel {}</small>",
                       badge(ok == n ? Verdict::pass : Verdict::fail), ok, n, num(worst));
}

bool against_closed_form(const ComparisonRecord& c) {
    return (c.kind == "oracle" || c.kind == "calibration") && c.against == "analytic";
}

/// Every renderer against the closed form, one column per renderer: its comparison with the
/// analytic oracle over its probes (a full run has 8 renderers: 9 columns fit 1400 px).
std::string closed_form_table(const std::vector<const SceneRecord*>& cal) {
    std::set<std::string> cols, probed;
    for (const SceneRecord* s : cal) {
        for (const auto& c : s->comparisons)
            if (against_closed_form(c)) cols.insert(c.method);
        for (const auto& p : s->probes)
            cols.insert(p.method), probed.insert(p.method);
    }
    std::string h = "<table class=cal><tr><th>scene</th>";
    for (const auto& c : cols)
        h += fmt::format("<th>{}<br><small>vs analytic{}</small></th>", esc(c),
                         probed.count(c) ? " · probes" : "");
    h += "</tr>";
    for (const SceneRecord* s : cal) {
        h += fmt::format("<tr><td><a href=\"#s-{}\">{}</a></td>", esc(s->name), esc(s->name));
        for (const auto& who : cols) {
            std::string cell;
            for (const auto& c : s->comparisons)
                if (against_closed_form(c) && c.method == who) cell = calibration_result(*s, c, "");
            const std::string probes = probes_summary(*s, who);
            cell += (cell.empty() || probes.empty() ? "" : "<br>") + probes;
            h +=
                fmt::format("<td>{}</td>", cell.empty() ? not_run_cell(*s, who, "analytic") : cell);
        }
        h += "</tr>";
    }
    return h + "</table>";
}

/// Our methods against the other oracles on the calibration scenes, one column per oracle and
/// one line per method: moved out of the closed-form table, whose width they doubled.
std::string oracle_table(const std::vector<const SceneRecord*>& cal) {
    std::set<std::string> oracles;
    for (const SceneRecord* s : cal)
        for (const auto& c : s->comparisons)
            if (c.kind == "oracle" && c.against != "analytic") oracles.insert(c.against);
    if (oracles.empty()) return "";
    std::string h = "<table class=cal id=calibration-oracles><tr><th>scene</th>";
    for (const auto& o : oracles)
        h += fmt::format("<th>vs {}</th>", esc(o));
    h += "</tr>";
    for (const SceneRecord* s : cal) {
        h += fmt::format("<tr><td><a href=\"#s-{}\">{}</a></td>", esc(s->name), esc(s->name));
        for (const auto& o : oracles) {
            std::string cell;
            for (const auto& c : s->comparisons)
                if (c.kind == "oracle" && c.against == o)
                    cell += (cell.empty() ? "" : "<br>") +
                            calibration_result(*s, c, esc(c.method) + " ");
            h += fmt::format("<td>{}</td>", cell.empty() ? not_run_cell(*s, o, o) : cell);
        }
        h += "</tr>";
    }
    return h + "</table>";
}

std::string calibration_section(const RunRecord& run) {
    std::string h = "<h2 id=calibration>Calibration</h2>";
    std::vector<const SceneRecord*> cal;
    for (const auto& s : run.scenes)
        if (s.topic == "calibration") cal.push_back(&s);
    if (cal.empty())
        return h + "<p>No calibration scenes in this run (they live in scenes/calibration/). "
                   "Without them no oracle comparison below is calibrated.</p>";
    h += "<p>Every renderer against the closed form (the analytic oracle) and its probes:</p>";
    h += closed_form_table(cal);
    const std::string others = oracle_table(cal);
    if (!others.empty())
        h += "<p>Our methods against the other oracles on the same scenes:</p>" + others;
    return h;
}

// Where each method breaks: every [[check.breakpoint]] sweep of the run, plotted.
std::string breakpoint_sections(const RunRecord& run) {
    std::string h;
    for (const auto& s : run.scenes)
        for (const auto& b : s.breakpoints)
            h += breakpoint_html(s.name, b);
    return h.empty() ? h : "<h3 id=breakpoints>Break points</h3>" + h;
}

// The float - double cell of a Stability row: a dash where the method has no float switch.
std::string float_cell(const StabilityRow& r) {
    if (std::isnan(r.float_minus_double) && r.float_note.empty()) return "&mdash;";
    const std::string v = r.float_over
                              ? "<b style='color:#c62828'>" + num(r.float_minus_double) + "</b>"
                              : num(r.float_minus_double);
    return r.float_note.empty() ? v : v + "<br><small>" + esc(r.float_note) + "</small>";
}

// The Stability section: every stiff case of scenes/stress against its expected value, per method.
std::string stability_table(const RunRecord& run) {
    const auto rows = stability_rows(run);
    std::string h = "<h2 id=stability>Stability</h2>";
    if (rows.empty())
        return h +
               "<p>No stress scenes in this run (they live in scenes/stress/, listed in "
               "scenes/stress/STIFF-CASES.md).</p>" +
               breakpoint_sections(run);
    h += "<p>float &minus; double: the method at <code>precision = \"float\"</code> against its "
         "default (double) image, |float &minus; double| / |expected| at the probe; red when over "
         "the probe's rel_tol. Informational: float32 is expected to break somewhere.</p>";
    h += "<table><tr><th>case</th><th>method</th><th>against</th><th>expected</th><th>got</"
         "th><th>error</th>"
         "<th>tolerance</th><th>verdict</th><th>float &minus; double</th><th>why</th></tr>";
    for (const auto& r : rows)
        h += fmt::format(
            "<tr><td><a href=\"#s-{}\">{}</a></td><td>{}</td><td>{}</td><td class=num>{}</td>"
            "<td class=num>{}</td><td "
            "class=num>{}</td><td>{}</td><td>{}</td><td class=num>{}</td><td><small>{}</small></td>"
            "</tr>",
            esc(r.scene), esc(r.scene), esc(r.method), esc(r.against), esc(r.expected), esc(r.got),
            num(r.error), esc(r.tolerance), badge(r.verdict), float_cell(r), esc(r.why));
    return h + "</table>" + breakpoint_sections(run);
}

/// The page's head and title line: the run's totals, its command, and any problems met while
/// writing the report.
std::string report_header(const RunRecord& run, const std::vector<std::string>& notes) {
    const auto t = run.totals();
    std::string h =
        "<!doctype html><html><head><meta charset=utf-8><title>crosslight report</title><style>";
    h += k_style;
    h += "</style></head><body>";
    h += fmt::format("<h1>crosslight report</h1><p>{} — {} scene(s), quality {}, {} s on {}. "
                     "{} {} {} {} {}</p>",
                     esc(run.started), run.scenes.size(), esc(run.quality), num(run.wall_seconds),
                     esc(run.host), fmt::format("{} {}", badge(Verdict::pass), t.at("pass")),
                     fmt::format("{} {}", badge(Verdict::warn), t.at("warn")),
                     fmt::format("{} {}", badge(Verdict::fail), t.at("fail")),
                     fmt::format("{} {}", badge(Verdict::na), t.at("n.a.")),
                     fmt::format("{} {}", badge(Verdict::error), t.at("error")));
    h += fmt::format("<p>command: <code>{}</code></p>", esc(run.command));
    if (!notes.empty()) {
        h += "<div class=notes><b>Problems while writing this report:</b><pre>";
        for (const auto& n : notes)
            h += esc(n);
        h += "</pre></div>";
    }
    return h;
}

/// Every comparison of the run in one filterable table, failures first.
std::string comparisons_section(const RunRecord& run, const ReportHistory& history) {
    std::string h = "<h2 id=comparisons>Comparisons (failures first)</h2><p class=filter>show:";
    for (Verdict v : {Verdict::fail, Verdict::error, Verdict::warn, Verdict::na, Verdict::pass})
        h += fmt::format(" <label><input type=checkbox checked data-verdict={}> {}</label>",
                         verdict_key(v), badge(v));
    h += "</p><table id=comparison-table><tr><th>verdict</th><th>scene</th><th>method</th>"
         "<th>against</th><th>metric</th><th>value</th><th>limit</th><th>trend</th><th>time "
         "(s)</th><th>reason</th></tr>";
    std::vector<std::pair<const SceneRecord*, const ComparisonRecord*>> all;
    for (const auto& s : run.scenes)
        for (const auto& c : s.comparisons)
            all.push_back({&s, &c});
    std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
        return verdict_rank(a.second->verdict) < verdict_rank(b.second->verdict);
    });
    for (const auto& [s, c] : all)
        h += comparison_row(*s, *c, history);
    return h + "</table>";
}

/// A render's status cell: ok, its error, and any warnings the method gave about its answer.
std::string render_status(const RenderRecord& r) {
    std::string st = r.ok ? "ok" : "<b>error</b><pre>" + esc(r.error) + "</pre>";
    for (const auto& w : r.warnings)
        st += "<br><b>warning:</b> " + esc(w);
    return st;
}

/// A scene's renders: status, times, non-finite values, counters and settings.
std::string render_table(const SceneRecord& s) {
    std::string h = "<table><tr><th>method</th><th>status</th><th>wall (s)</th><th>cpu "
                    "(s)</th><th>NaN/Inf</th><th>counters</th><th>settings</th></tr>";
    for (const auto& r : s.renders) {
        std::string counters, settings;
        for (const auto& [k, v] : r.counters)
            counters += fmt::format("{}={} ", esc(k), num(v));
        for (const auto& [k, v] : r.settings)
            settings += fmt::format("{}={} ", esc(k), esc(v));
        h += fmt::format(
            "<tr><td>{}</td><td>{}</td><td class=num>{}</td><td class=num>{}</td>"
            "<td class=num>{}/{}</td><td><small>{}</small></td><td><small>{}</small></td></tr>",
            esc(r.method), render_status(r), num(r.wall_seconds), num(r.cpu_seconds), r.nan_values,
            r.inf_values, counters, settings);
    }
    return h + "</table>";
}

/// A scene's references: status, tool, time, sampling, cache and input hash (none: empty).
std::string reference_table(const SceneRecord& s) {
    if (s.references.empty()) return "";
    std::string h = "<table><tr><th>oracle</th><th>status</th><th>tool</th><th>wall "
                    "(s)</th><th>samples</th><th>seed</th><th>cache</th><th>input hash</th></tr>";
    for (const auto& r : s.references)
        h += fmt::format("<tr><td>{}</td><td>{}</td><td>{} {}</td><td class=num>{}</td><td "
                         "class=num>{}</td>"
                         "<td class=num>{}</td><td>{}</td><td><code>{}</code></td></tr>",
                         esc(r.oracle),
                         r.ok ? "ok" : "<b>oracle error</b><pre>" + esc(r.error) + "</pre>",
                         esc(r.tool), esc(r.version), num(r.wall_seconds), r.samples, r.seed,
                         r.cache_hit ? "hit" : "rendered", esc(r.input_hash));
    return h + "</table>";
}

/// A scene's probes: pixel, expected and got, error against tolerance (none: empty).
std::string probe_table(const SceneRecord& s) {
    if (s.probes.empty()) return "";
    std::string h =
        "<table><tr><th>method</th><th>pixel</th><th>expected</th><th>got</th><th>worst "
        "rel</th><th>tolerance</th><th>why</th><th></th></tr>";
    for (const auto& p : s.probes)
        h += fmt::format("<tr><td>{}</td><td>({}, {})</td><td class=num>{:.7g} {:.7g} {:.7g}</td>"
                         "<td class=num>{:.7g} {:.7g} {:.7g}</td><td class=num>{}</td><td>rel {} "
                         "abs {}</td>"
                         "<td>{}</td><td>{}</td></tr>",
                         esc(p.method), p.x, p.y, p.expected[0], p.expected[1], p.expected[2],
                         p.got[0], p.got[1], p.got[2], num(p.worst_rel), num(p.rel_tol),
                         num(p.abs_tol), esc(p.why), badge(p.pass ? Verdict::pass : Verdict::fail));
    return h + "</table>";
}

/// A scene's studies, each in its section, then its figures.
std::string study_sections(const SceneRecord& s) {
    std::string h;
    for (const auto& st : s.studies) {
        h += fmt::format("<section class=study><h3>study: {} with {}{}</h3>{}", esc(st.method),
                         esc(fmt::format("{}", fmt::join(st.sweep, " x "))),
                         st.set.empty() ? "" : esc(fmt::format(" ({})", fmt::join(st.set, " "))),
                         st.why.empty() ? "" : "<p>" + esc(st.why) + "</p>");
        if (!st.error.empty())
            h += fmt::format("<p><b>study error</b></p><pre>{}</pre>", esc(st.error));
        else
            h += study_html(st.outcome);
        h += "</section>";
    }
    for (const auto& [name, members] : scene_figures(s))
        h += figure_html(name, members);
    return h;
}

/// Per scene: plan, renders, references, probes, studies and comparison cards.
std::string scene_section(const SceneRecord& s) {
    std::string h = fmt::format("<h2 id=\"s-{}\">{} <small>({})</small></h2>", esc(s.name),
                                esc(s.name), esc(s.file));
    h += fmt::format("<details><summary>plan</summary><pre>{}</pre></details>", esc(s.plan_text));
    h += render_table(s) + reference_table(s) + probe_table(s) + study_sections(s);
    for (const auto& c : s.comparisons)
        h += comparison_card(s, c);
    return h;
}

} // namespace

std::string render_html(const RunRecord& run, const std::vector<std::string>& notes,
                        const ReportHistory& history) {
    std::string h = report_header(run, notes);
    h += changes_section(history);
    // 1. Calibration: every renderer against the closed form, before anything else.
    h += calibration_section(run);
    h += stability_table(run);
    // 2. Every comparison, failures first.
    h += comparisons_section(run, history);
    // 3. Per scene: plan, renders, references, probes, comparison cards.
    for (const auto& s : run.scenes)
        h += scene_section(s);
    h += "<script>";
    h += k_script;
    h += "</script></body></html>\n";
    return h;
}

} // namespace cl
