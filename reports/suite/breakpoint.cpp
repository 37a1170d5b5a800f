#include "reports/suite/breakpoint.h"

#include "core/base/overloaded.h"
#include "core/scene/method.h"
#include "oracles/common/scene_scale.h"
#include "reports/metrics/metrics.h"
#include "reports/suite/evaluate.h"
#include "reports/suite/junit.h"
#include "reports/suite/metamorphic.h"
#include "reports/suite/plot.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cl {

namespace {

void set_albedo(Material& m, double v) {
    std::visit(
        [&](auto& model) {
            if constexpr (requires { model.albedo; }) model.albedo = Rgb(v);
        },
        m.model);
}

/// v turned by `degrees` about the unit axis k (Rodrigues' formula).
Vec3 turned(const Vec3& v, const Vec3& k, double degrees) {
    const double a = degrees * std::numbers::pi / 180.0;
    return v * std::cos(a) + cross(k, v) * std::sin(a) + k * (dot(k, v) * (1.0 - std::cos(a)));
}

void move_light(Light& l, const BreakpointSpec& spec, double v) {
    std::visit(Overloaded{
                   [&](PointLight& p) {
                       p.position = spec.toward + normalize(p.position - spec.toward) * v;
                   },
                   [&](SpotLight& s) {
                       if (spec.parameter == "light-distance")
                           s.position = spec.toward + normalize(s.position - spec.toward) * v;
                       else
                           s.direction = normalize(turned(s.direction, spec.axis, v));
                   },
                   [&](DirectionalLight& d) {
                       d.direction = normalize(turned(d.direction, spec.axis, v));
                   },
                   [&](AreaLight&) {},
               },
               l.shape);
}

Scene changed_scene(const Scene& scene, const BreakpointSpec& spec, double v) {
    if (spec.parameter == "translation") return translated_scene(scene, spec.direction * v);
    if (spec.parameter == "uniform-scale") return scaled_scene(scene, v);
    Scene s = scene;
    if (spec.parameter == "near-ratio") {
        s.camera.near = s.camera.far * v;
    } else if (spec.parameter == "albedo") {
        for (Material& m : s.materials)
            if (m.name == spec.material) set_albedo(m, v);
    } else {
        for (Light& l : s.lights)
            if (l.name == spec.light) move_light(l, spec, v);
    }
    return s;
}

/// The sweep's image metric of `image` against `base` (NaN, with the reason in `note`, when it
/// cannot be measured).
double image_difference(const BreakpointSpec& spec, const Image& image, const Image& base,
                        std::string& note) {
    CompareOptions o;
    o.maps = false;
    o.threshold = spec.tolerance.threshold;
    const Expected<Comparison> cmp = compare_images(image, base, o);
    if (!cmp) {
        note = cmp.error().message;
        return NAN;
    }
    // Non-finite pixels are left out of every metric: the point is not measured, and says why.
    if (const int64_t bad = std::max(cmp->nan_test, cmp->inf_test); bad > 0) {
        note = fmt::format("{} pixels NaN or Inf", bad);
        return NAN;
    }
    const auto m = cmp->metrics.find(spec.tolerance.metric);
    if (m == cmp->metrics.end()) {
        note = fmt::format("metric {} is not an image metric", spec.tolerance.metric);
        return NAN;
    }
    return m->second;
}

/// max over channels of |a - b| / |expected| at the probe's pixel (absolute where expected is
/// 0, as check_probes' relative error); NaN when a pixel is NaN or outside an image.
double probe_difference(const Probe& p, const Image& a, const Image& b) {
    const auto at = [&](const Image& im, int c) {
        return p.x < im.width() && p.y < im.height() ? double(im.rgb(p.x, p.y)[c]) : NAN;
    };
    double worst = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double d = std::abs(at(a, c) - at(b, c));
        const double rel = p.value[c] != 0.0 ? d / std::abs(p.value[c]) : d;
        worst = std::isnan(rel) ? rel : std::max(worst, rel);
    }
    return worst;
}

/// The worst probe_difference over the scene's probes, noted when NaN.
double probes_difference(const Scene& variant, const Image& a, const Image& b, std::string& note) {
    double worst = 0.0;
    for (const Probe& p : variant.check.probes) {
        const double d = probe_difference(p, a, b);
        worst = std::isnan(d) ? d : std::max(worst, d);
    }
    if (std::isnan(worst)) note = "a probe pixel is NaN";
    return worst;
}

/// The error of one image of the sweep at value `index` (NaN, with the reason in `note`, when it
/// cannot be measured).
double point_error(const Scene& variant, const BreakpointSpec& spec, const std::string& subject,
                   const Image& image, const Image& base, std::string& note) {
    if (spec.invariance()) return image_difference(spec, image, base, note);
    double worst = 0.0;
    for (const ProbeRecord& p : check_probes(variant, subject, image))
        worst = std::isnan(p.worst_rel) ? p.worst_rel : std::max(worst, p.worst_rel);
    if (std::isnan(worst)) note = "a probe pixel is NaN";
    return worst;
}

/// The float - double difference of one value: the float image against the double one.
double float_difference(const Scene& variant, const BreakpointSpec& spec, const Image& dbl,
                        const Expected<Image>& flt, std::string& note) {
    if (!flt) {
        note = "float did not render: " + flt.error().format();
        return NAN;
    }
    return spec.invariance() ? image_difference(spec, *flt, dbl, note)
                             : probes_difference(variant, *flt, dbl, note);
}

std::string num(double v) {
    return std::isfinite(v) ? fmt::format("{:.3g}", v) : (std::isnan(v) ? "NaN" : "inf");
}

std::string rgb_text(const Rgb& c) {
    return c[0] == c[1] && c[1] == c[2] ? fmt::format("{:.7g}", c[0])
                                        : fmt::format("{:.7g} {:.7g} {:.7g}", c[0], c[1], c[2]);
}

std::string break_text(const BreakpointRecord& r, const BreakpointCurve& c) {
    if (!c.break_index) return fmt::format("holds through {}", num(r.values.back()));
    const size_t i = *c.break_index;
    return fmt::format("{} ({} {})", num(r.values[i]), r.metric, num(c.errors[i]));
}

} // namespace

Scene breakpoint_scene(const Scene& scene, const BreakpointSpec& spec, size_t index) {
    Scene s = changed_scene(scene, spec, spec.values.at(index));
    s.check.probes.clear();
    for (const BreakpointProbe& bp : spec.probes) {
        Probe p;
        p.x = bp.x;
        p.y = bp.y;
        p.value = bp.values.at(index);
        p.rel_tol = spec.tolerance.max;
        p.abs_tol = 0.0;
        p.why = bp.why;
        p.loc = bp.loc;
        s.check.probes.push_back(p);
    }
    return s;
}

bool exceeds(double error, double tolerance, bool is_min) {
    return is_min ? !(error >= tolerance) : !(error <= tolerance);
}

std::optional<size_t> break_index(const std::vector<double>& errors, double tolerance,
                                  bool is_min) {
    for (size_t i = 0; i < errors.size(); ++i)
        if (exceeds(errors[i], tolerance, is_min)) return i;
    return std::nullopt;
}

BreakpointRecord breakpoint_record(const BreakpointSpec& spec) {
    BreakpointRecord r;
    r.name = spec.name;
    r.parameter = spec.parameter;
    r.invariance = spec.invariance();
    r.values = spec.values;
    r.metric = spec.tolerance.metric;
    r.tolerance = spec.tolerance.max;
    r.tolerance_is_min = spec.tolerance.is_min;
    r.why = spec.tolerance.why;
    if (r.invariance) {
        r.expected = "the image of the unmodified scene (invariance)";
        r.expects.assign(r.values.size(), "= base image");
        return r;
    }
    r.expected = "the probes' closed form at each value";
    for (size_t i = 0; i < r.values.size(); ++i) {
        std::string e;
        for (const BreakpointProbe& p : spec.probes)
            e += fmt::format("{}({}, {}) {}", e.empty() ? "" : "; ", p.x, p.y,
                             rgb_text(p.values[i]));
        r.expects.push_back(e);
    }
    for (const BreakpointProbe& p : spec.probes)
        r.expected += fmt::format("; ({}, {}): {}", p.x, p.y, p.why);
    return r;
}

BreakpointCurve sweep_curve(const Scene& scene, const BreakpointSpec& spec,
                            const std::string& subject, bool is_oracle, const Image& base,
                            const SweepRender& render, const SweepRender* render_float) {
    BreakpointCurve c;
    c.subject = subject;
    c.is_oracle = is_oracle;
    for (size_t i = 0; i < spec.values.size(); ++i) {
        const Scene variant = breakpoint_scene(scene, spec, i);
        std::string note, float_note = "double did not render";
        double error = NAN, diff = NAN;
        if (Expected<Image> im = render(variant); !im) {
            note = "did not render: " + im.error().format();
            if (!c.failed_render) c.failed_render = i;
        } else {
            error = point_error(variant, spec, subject, *im, base, note);
            if (render_float) {
                float_note.clear();
                diff = float_difference(variant, spec, *im, (*render_float)(variant), float_note);
            }
        }
        c.errors.push_back(error);
        c.notes.push_back(std::move(note));
        if (!render_float) continue;
        c.float_minus_double.push_back(diff);
        c.float_notes.push_back(std::move(float_note));
    }
    c.break_index = break_index(c.errors, spec.tolerance.max, spec.tolerance.is_min);
    if (render_float)
        c.float_break_index =
            break_index(c.float_minus_double, spec.tolerance.max, spec.tolerance.is_min);
    return c;
}

bool has_precision_knob(const Method& method) {
    return find_knob(method.knobs(), "precision") != nullptr;
}

Scene at_float(const Scene& scene, const std::string& method) {
    Scene s = scene;
    s.check.settings[method]["precision"] = SettingValue{"float", SourceLoc{}};
    return s;
}

void set_float_differences(const Scene& scene, const Image& double_image,
                           const Expected<Image>& float_image, std::vector<ProbeRecord>& probes) {
    for (size_t i = 0; i < probes.size() && i < scene.check.probes.size(); ++i) {
        ProbeRecord& r = probes[i];
        if (!float_image) {
            r.float_note = "float did not render: " + float_image.error().format();
            continue;
        }
        r.float_minus_double = probe_difference(scene.check.probes[i], *float_image, double_image);
        if (std::isnan(r.float_minus_double)) r.float_note = "a pixel is NaN";
    }
}

ComparisonRecord expect_break_verdict(const BreakpointRecord& r, const BreakpointCurve* curve,
                                      const ExpectedBreak& e) {
    ComparisonRecord c;
    c.kind = "breakpoint";
    c.method = e.subject;
    c.against = r.name;
    const std::string declared =
        e.holds ? std::string("declared to hold through the last value")
                : fmt::format("declared to break in [{}, {}]", num(e.lo), num(e.hi));
    c.why = fmt::format("{} sweep, {} {} {}: {}", r.parameter, r.metric,
                        r.tolerance_is_min ? ">=" : "<=", num(r.tolerance), r.why);
    if (!curve) {
        c.verdict = Verdict::na;
        c.reason = fmt::format("{} did not run on this scene: no curve to judge ({})", e.subject,
                               declared);
        return c;
    }
    const std::string got = break_text(r, *curve);
    const auto in_bracket = [&](double v) { return v >= e.lo && v <= e.hi; };
    const auto first = std::find_if(r.values.begin(), r.values.end(), in_bracket);
    const auto last = std::find_if(r.values.rbegin(), r.values.rend(), in_bracket);
    const std::optional<size_t> b = curve->break_index;
    if (b && b == curve->failed_render) {
        // A render that failed is no measurement: an error (exit 3), never a regression.
        c.verdict = Verdict::error;
        c.reason = fmt::format("{}: the render at {} failed, so its break point is not known: {}",
                               e.subject, num(r.values[*b]), curve->notes[*b]);
        return c;
    }
    if (e.holds) {
        c.verdict = b ? Verdict::fail : Verdict::pass;
    } else if (first == r.values.end()) {
        c.verdict = Verdict::error; // the loader refuses such a bracket
    } else if (b && *b < size_t(first - r.values.begin())) {
        c.verdict = Verdict::fail;
    } else if (!b || *b > size_t(r.values.rend() - last - 1)) {
        c.verdict = Verdict::warn;
    } else {
        c.verdict = Verdict::pass;
    }
    const char* meaning = c.verdict == Verdict::fail   ? ": earlier than declared, a regression"
                          : c.verdict == Verdict::warn ? ": later than declared, an improvement "
                                                         "(narrow the bracket)"
                                                       : "";
    c.reason = fmt::format("{}: {}; {}{}", e.subject, got, declared, meaning);
    return c;
}

double plot_x(const std::string& parameter, double value) {
    if (parameter == "albedo") return 1.0 - value;
    if (parameter == "light-angle") return 90.0 - value;
    return value;
}

std::string plot_x_label(const std::string& parameter) {
    if (parameter == "albedo") return "1 - albedo (the limit is albedo 1)";
    if (parameter == "light-angle") return "90 - angle, degrees (the limit is grazing)";
    if (parameter == "translation") return "translation (m)";
    if (parameter == "light-distance") return "light distance (m)";
    if (parameter == "near-ratio") return "near / far";
    return parameter;
}

namespace {

/// Log-log SVG: one curve per subject, errors of exactly 0 on the bottom line (hollow), NaN
/// points left out, each break point ringed, the tolerance dashed.
std::string breakpoint_svg(const BreakpointRecord& r) {
    double lx0 = INFINITY, lx1 = -INFINITY, ly0 = INFINITY, ly1 = -INFINITY;
    bool zeros = false;
    for (double v : r.values)
        if (plot_x(r.parameter, v) > 0) {
            lx0 = std::min(lx0, std::log10(plot_x(r.parameter, v)));
            lx1 = std::max(lx1, std::log10(plot_x(r.parameter, v)));
        }
    if (r.tolerance > 0) ly0 = ly1 = std::log10(r.tolerance);
    for (const BreakpointCurve& c : r.curves)
        for (double e : c.errors) {
            zeros = zeros || e == 0.0;
            if (e > 0 && std::isfinite(e)) {
                ly0 = std::min(ly0, std::log10(e));
                ly1 = std::max(ly1, std::log10(e));
            }
        }
    if (!std::isfinite(lx0)) return "<p>No value has a positive plotted x: nothing to plot.</p>";
    if (!std::isfinite(ly0)) ly0 = ly1 = -1;
    const LogFrame f(lx0, lx1, zeros ? ly0 - 1 : ly0, ly1);
    std::string s = f.open(plot_x_label(r.parameter), fmt::format("error ({})", r.metric));
    if (r.tolerance > 0)
        s += fmt::format("<line x1={0} x2={1} y1={2:.1f} y2={2:.1f} stroke='#000' "
                         "stroke-dasharray='6 3'><title>tolerance {3}</title></line>",
                         LogFrame::L, LogFrame::W - 10, f.py(std::log10(r.tolerance)),
                         num(r.tolerance));
    for (size_t k = 0; k < r.curves.size(); ++k) {
        const BreakpointCurve& c = r.curves[k];
        const char* colour = plot_colours[k % std::size(plot_colours)];
        std::string path;
        for (size_t i = 0; i < r.values.size(); ++i) {
            const double x = plot_x(r.parameter, r.values[i]), e = c.errors[i];
            if (!(x > 0) || !(e >= 0) || !std::isfinite(e)) {
                path += " "; // a gap: the next point starts a new piece
                continue;
            }
            const double X = f.px(std::log10(x)), Y = e > 0 ? f.py(std::log10(e)) : f.py(f.y0);
            const bool start = path.empty() || path.back() == ' ';
            path += fmt::format("{}{:.1f},{:.1f}", start ? "M" : " L", X, Y);
            s += fmt::format("<circle cx={:.1f} cy={:.1f} r=4 fill='{}' stroke='{}'><title>{} at "
                             "{}: {}</title></circle>",
                             X, Y, e > 0 ? colour : "#fff", colour, xml_escape(c.subject),
                             num(r.values[i]), e > 0 ? num(e) : "0 (exact)");
            if (c.break_index == i)
                s += fmt::format("<circle cx={:.1f} cy={:.1f} r=8 fill=none stroke='{}' "
                                 "stroke-width=2><title>{} breaks here</title></circle>",
                                 X, Y, colour, xml_escape(c.subject));
        }
        s += fmt::format("<path d='{}' fill=none stroke='{}' stroke-opacity=0.6/>", path, colour);
    }
    return s + "</svg>";
}

std::string legend(const BreakpointRecord& r) {
    std::string h;
    for (size_t k = 0; k < r.curves.size(); ++k)
        h += fmt::format("<span style='color:{}'>&#9679; {}{}</span> ",
                         plot_colours[k % std::size(plot_colours)], xml_escape(r.curves[k].subject),
                         r.curves[k].is_oracle ? " (oracle)" : "");
    return h + "black dashes: the tolerance; ring: the break point; &#9675; on the bottom line: "
               "error exactly 0; missing points: not measured (see the table)";
}

/// One cell of the errors table: the number, red when over the tolerance, and its note.
std::string error_cell(const BreakpointRecord& r, double error, const std::string& note) {
    const bool over = exceeds(error, r.tolerance, r.tolerance_is_min);
    return fmt::format("<td class=num>{}{}{}{}</td>", over ? "<b style='color:#c62828'>" : "",
                       num(error), over ? "</b>" : "",
                       note.empty() ? "" : "<br><small>" + xml_escape(note) + "</small>");
}

/// The break text of a curve's float - double column.
std::string float_break_text(const BreakpointRecord& r, const BreakpointCurve& c) {
    BreakpointCurve f;
    f.errors = c.float_minus_double;
    f.break_index = c.float_break_index;
    return break_text(r, f);
}

std::string errors_table(const BreakpointRecord& r) {
    std::string h = "<table><tr><th>value</th><th>expected</th>";
    for (const BreakpointCurve& c : r.curves) {
        h += fmt::format("<th>{}</th>", xml_escape(c.subject));
        if (!c.float_minus_double.empty())
            h += fmt::format("<th>{} float &minus; double</th>", xml_escape(c.subject));
    }
    h += "</tr>";
    for (size_t i = 0; i < r.values.size(); ++i) {
        h += fmt::format("<tr><td class=num>{}</td><td><small>{}</small></td>", num(r.values[i]),
                         xml_escape(r.expects[i]));
        for (const BreakpointCurve& c : r.curves) {
            h += error_cell(r, c.errors[i], c.notes[i]);
            if (!c.float_minus_double.empty())
                h += error_cell(r, c.float_minus_double[i], c.float_notes[i]);
        }
        h += "</tr>";
    }
    h += "</table><table><tr><th>method / oracle</th><th>break point (error there)</th><th>float "
         "&minus; double exceeds the tolerance from</th></tr>";
    for (const BreakpointCurve& c : r.curves)
        h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td></tr>", xml_escape(c.subject),
                         xml_escape(break_text(r, c)),
                         c.float_minus_double.empty() ? "no float switch"
                                                      : xml_escape(float_break_text(r, c)));
    return h + "</table>";
}

} // namespace

std::string breakpoint_html(const std::string& scene, const BreakpointRecord& r) {
    std::string h = fmt::format(
        "<section class=breakpoint id=\"b-{0}-{1}\"><h4>break points: <a href=\"#s-{0}\">{0}</a> "
        "/ {1} <small>({2} toward {3})</small></h4><p>expected: {4}</p><p>tolerance: <b>{5} {6} "
        "{7}</b> — {8}</p>",
        xml_escape(scene), xml_escape(r.name), xml_escape(r.parameter),
        r.values.empty() ? std::string("?") : num(r.values.back()), xml_escape(r.expected),
        xml_escape(r.metric), r.tolerance_is_min ? "≥" : "≤", num(r.tolerance), xml_escape(r.why));
    if (r.curves.empty()) return h + "<p>No method or oracle of this sweep ran.</p></section>";
    h += "<figure>" + breakpoint_svg(r) + "<figcaption style='font-size:12px'>" + legend(r) +
         "</figcaption></figure>";
    return h + errors_table(r) + "</section>";
}

nlohmann::json breakpoint_json(const std::string& scene, const BreakpointRecord& r) {
    nlohmann::json subjects = nlohmann::json::object();
    for (const BreakpointCurve& c : r.curves) {
        nlohmann::json errors = nlohmann::json::array();
        for (double e : c.errors)
            errors.push_back(json_number(e));
        subjects[c.subject] = {{"oracle", c.is_oracle},
                               {"errors", errors},
                               {"notes", c.notes},
                               {"break_point", c.break_index
                                                   ? nlohmann::json(r.values[*c.break_index])
                                                   : nlohmann::json(nullptr)}};
        if (c.float_minus_double.empty()) continue;
        nlohmann::json diffs = nlohmann::json::array();
        for (double e : c.float_minus_double)
            diffs.push_back(json_number(e));
        subjects[c.subject]["float_minus_double"] = diffs;
        subjects[c.subject]["float_notes"] = c.float_notes;
        subjects[c.subject]["float_break_point"] =
            c.float_break_index ? nlohmann::json(r.values[*c.float_break_index])
                                : nlohmann::json(nullptr);
    }
    return {{"scene", scene},
            {"name", r.name},
            {"parameter", r.parameter},
            {"kind", r.invariance ? "invariance" : "closed form"},
            {"expected", r.expected},
            {"values", r.values},
            {"expects", r.expects},
            {"tolerance",
             {{"metric", r.metric},
              {"max", json_number(r.tolerance)},
              {"is_min", r.tolerance_is_min},
              {"why", r.why}}},
            {"methods", subjects}};
}

} // namespace cl
