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
        fmt::format("<div class=card id=\"{}\"><h3>{} {} — {} vs {} <small>({})</small></h3>",
                    esc(anchor(s.name, c.method, c.against)), badge(c.verdict), esc(s.name),
                    esc(c.method), esc(c.against), esc(c.kind));
    h += fmt::format("<p class=reason>{}</p>", esc(c.reason));
    if (!c.metric.empty())
        h += fmt::format("<p>tolerance: <b>{} {} {}</b> — {}</p>", esc(c.metric),
                         c.limit_is_min ? "≥" : "≤", num(c.limit), esc(c.why));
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

// Where each method breaks: every [[check.breakpoint]] sweep of the run, plotted.
std::string breakpoint_sections(const RunRecord& run) {
    std::string h;
    for (const auto& s : run.scenes)
        for (const auto& b : s.breakpoints)
            h += breakpoint_html(s.name, b);
    return h.empty() ? h : "<h3 id=breakpoints>Break points</h3>" + h;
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
    h += "<table><tr><th>case</th><th>method</th><th>against</th><th>expected</th><th>got</"
         "th><th>error</th>"
         "<th>tolerance</th><th>verdict</th><th>why</th></tr>";
    for (const auto& r : rows)
        h += fmt::format(
            "<tr><td><a href=\"#s-{}\">{}</a></td><td>{}</td><td>{}</td><td class=num>{}</td>"
            "<td class=num>{}</td><td "
            "class=num>{}</td><td>{}</td><td>{}</td><td><small>{}</small></td></tr>",
            esc(r.scene), esc(r.scene), esc(r.method), esc(r.against), esc(r.expected), esc(r.got),
            num(r.error), esc(r.tolerance), badge(r.verdict), esc(r.why));
    return h + "</table>" + breakpoint_sections(run);
}

} // namespace

std::string render_html(const RunRecord& run, const std::vector<std::string>& notes) {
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

    // 1. Calibration: every renderer against the closed form, before anything else.
    h += "<h2>Calibration</h2>";
    std::vector<const SceneRecord*> cal;
    for (const auto& s : run.scenes)
        if (s.topic == "calibration") cal.push_back(&s);
    if (cal.empty()) {
        h += "<p>No calibration scenes in this run (they live in scenes/calibration/). Without "
             "them no "
             "oracle comparison below is calibrated.</p>";
    } else {
        std::set<std::string> cols;
        for (const SceneRecord* s : cal) {
            for (const auto& c : s->comparisons)
                if (c.kind == "oracle" || c.kind == "calibration")
                    cols.insert(c.method + " vs " + c.against);
            for (const auto& p : s->probes)
                cols.insert(p.method + " probes");
        }
        h += "<table><tr><th>scene</th>";
        for (const auto& c : cols)
            h += fmt::format("<th>{}</th>", esc(c));
        h += "</tr>";
        for (const SceneRecord* s : cal) {
            h += fmt::format("<tr><td><a href=\"#s-{}\">{}</a></td>", esc(s->name), esc(s->name));
            for (const auto& col : cols) {
                std::string cell;
                for (const auto& c : s->comparisons)
                    if ((c.kind == "oracle" || c.kind == "calibration") &&
                        c.method + " vs " + c.against == col)
                        cell =
                            fmt::format("<a href=\"#{}\">{}</a> {} = {}<br><small>{} s</small>",
                                        esc(anchor(s->name, c.method, c.against)), badge(c.verdict),
                                        esc(c.metric), num(c.value), num(c.wall_seconds));
                int n = 0, ok = 0;
                double worst = 0.0;
                for (const auto& p : s->probes)
                    if (p.method + " probes" == col) {
                        ++n;
                        ok += p.pass;
                        worst =
                            std::isnan(p.worst_rel) ? p.worst_rel : std::max(worst, p.worst_rel);
                    }
                if (n > 0)
                    cell = fmt::format("{} {}/{} probes, worst rel {}",
                                       badge(ok == n ? Verdict::pass : Verdict::fail), ok, n,
                                       num(worst));
                if (cell.empty()) {
                    // Not run on this scene: say why (the plan's reason), never a bare dash.
                    const std::string who = col.substr(0, col.find(' '));
                    const std::string against = col.find(" vs ") != std::string::npos
                                                    ? col.substr(col.find(" vs ") + 4)
                                                    : "";
                    std::string why;
                    if (auto it = s->skipped.find(against); it != s->skipped.end())
                        why = against + ": " + it->second;
                    else if (auto it2 = s->skipped.find(who); it2 != s->skipped.end())
                        why = who + ": " + it2->second;
                    cell = why.empty()
                               ? "—"
                               : fmt::format("{} <small>{}</small>", badge(Verdict::na), esc(why));
                }
                h += fmt::format("<td>{}</td>", cell);
            }
            h += "</tr>";
        }
        h += "</table>";
    }

    h += stability_table(run);

    // 2. Every comparison, failures first.
    h += "<h2>Comparisons (failures "
         "first)</h2><table><tr><th>verdict</th><th>scene</th><th>method</th>"
         "<th>against</th><th>metric</th><th>value</th><th>limit</th><th>time "
         "(s)</th><th>reason</th></tr>";
    std::vector<std::pair<const SceneRecord*, const ComparisonRecord*>> all;
    for (const auto& s : run.scenes)
        for (const auto& c : s.comparisons)
            all.push_back({&s, &c});
    std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
        return verdict_rank(a.second->verdict) < verdict_rank(b.second->verdict);
    });
    for (const auto& [s, c] : all)
        h += fmt::format(
            "<tr><td>{}</td><td><a href=\"#{}\">{}</a></td><td>{}</td><td>{}</td><td>{}</td>"
            "<td class=num>{}</td><td class=num>{}{}</td><td class=num>{}</td><td>{}</td></tr>",
            badge(c->verdict), esc(anchor(s->name, c->method, c->against)), esc(s->name),
            esc(c->method), esc(c->against), esc(c->metric), c->metric.empty() ? "" : num(c->value),
            c->metric.empty() ? "" : (c->limit_is_min ? "≥ " : "≤ "),
            c->metric.empty() ? "" : num(c->limit), num(c->wall_seconds), esc(c->reason));
    h += "</table>";

    // 3. Per scene: plan, renders, references, probes, comparison cards.
    // A render's status cell: ok, its error, and any warnings the method gave about its answer.
    const auto render_status = [&](const RenderRecord& r) {
        std::string st = r.ok ? "ok" : "<b>error</b><pre>" + esc(r.error) + "</pre>";
        for (const auto& w : r.warnings)
            st += "<br><b>warning:</b> " + esc(w);
        return st;
    };
    for (const auto& s : run.scenes) {
        h += fmt::format("<h2 id=\"s-{}\">{} <small>({})</small></h2>", esc(s.name), esc(s.name),
                         esc(s.file));
        h += fmt::format("<details><summary>plan</summary><pre>{}</pre></details>",
                         esc(s.plan_text));
        h += "<table><tr><th>method</th><th>status</th><th>wall (s)</th><th>cpu "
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
                esc(r.method), render_status(r), num(r.wall_seconds), num(r.cpu_seconds),
                r.nan_values, r.inf_values, counters, settings);
        }
        h += "</table>";
        if (!s.references.empty()) {
            h += "<table><tr><th>oracle</th><th>status</th><th>tool</th><th>wall "
                 "(s)</th><th>samples</th><th>seed</th><th>cache</th><th>input hash</th></tr>";
            for (const auto& r : s.references)
                h += fmt::format("<tr><td>{}</td><td>{}</td><td>{} {}</td><td class=num>{}</td><td "
                                 "class=num>{}</td>"
                                 "<td class=num>{}</td><td>{}</td><td><code>{}</code></td></tr>",
                                 esc(r.oracle),
                                 r.ok ? "ok" : "<b>oracle error</b><pre>" + esc(r.error) + "</pre>",
                                 esc(r.tool), esc(r.version), num(r.wall_seconds), r.samples,
                                 r.seed, r.cache_hit ? "hit" : "rendered", esc(r.input_hash));
        }
        if (!s.probes.empty()) {
            h += "<table><tr><th>method</th><th>pixel</th><th>expected</th><th>got</th><th>worst "
                 "rel</th><th>tolerance</th><th>why</th><th></th></tr>";
            for (const auto& p : s.probes)
                h += fmt::format(
                    "<tr><td>{}</td><td>({}, {})</td><td class=num>{:.7g} {:.7g} {:.7g}</td>"
                    "<td class=num>{:.7g} {:.7g} {:.7g}</td><td class=num>{}</td><td>rel {} abs "
                    "{}</td>"
                    "<td>{}</td><td>{}</td></tr>",
                    esc(p.method), p.x, p.y, p.expected[0], p.expected[1], p.expected[2], p.got[0],
                    p.got[1], p.got[2], num(p.worst_rel), num(p.rel_tol), num(p.abs_tol),
                    esc(p.why), badge(p.pass ? Verdict::pass : Verdict::fail));
            h += "</table>";
        }
        for (const auto& st : s.studies) {
            h +=
                fmt::format("<section class=study><h3>study: {} with {}{}</h3>{}", esc(st.method),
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
        for (const auto& c : s.comparisons)
            h += comparison_card(s, c);
    }
    h += "<script>";
    h += k_script;
    h += "</script></body></html>\n";
    return h;
}

} // namespace cl
