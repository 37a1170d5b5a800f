#include "reports/suite/evaluate.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

namespace cl {

namespace {

/// Defaults for pairs a scene does not name. Each carries its reason; a scene that needs a
/// different bound states it in [check.tolerance] with its own why.
std::optional<ToleranceSpec> default_tolerance(const std::string& against) {
    if (against == "golden")
        return ToleranceSpec{"max_abs",
                             0.0,
                             false,
                             0.01,
                             "regression default: our renderers are deterministic (seeds by pixel "
                             "and sample, tiles independent of threads), so the same build on the "
                             "same scene must reproduce its accepted output bit for bit",
                             false};
    if (against == "analytic")
        return ToleranceSpec{"max_rel",
                             1e-3,
                             false,
                             0.01,
                             "analytic default: float32 renderer against a double closed form at "
                             "pixel centres; float32 intersection and shading error is ~1e-6 "
                             "relative, 1e-3 leaves room for a scene's own approximations",
                             false};
    if (against == "povray")
        return ToleranceSpec{
            "fraction_over",
            0.01,
            false,
            1e-3,
            "povray default: POV writes half-float EXR (relative rounding 2^-11 = 4.9e-4, so "
            "1e-3 is twice it) and its fade-based 1/r^2 is off by FD^2/r^2 <= 1e-6; up to 1% of "
            "pixels may exceed that where a pixel-centre ray grazes a silhouette, which POV "
            "(double) and our float32 rays can resolve to different sides",
            false};
    if (against == "cycles")
        return ToleranceSpec{
            "fraction_over",
            0.01,
            false,
            2e-3,
            "cycles default: the Gaussian 0.01 pixel filter still jitters samples by +-0.015 px, "
            "about 1e-3 relative on a steep gradient (oracles/CONVENTIONS.md 'Known oracle "
            "defects'), and it can put a "
            "pixel whose centre lies that close to an edge on the other side; up to 1% of pixels "
            "may exceed 2e-3. Scenes dominated by Monte Carlo noise (glass, area lights) state "
            "their own bound",
            false};
    if (against == "eevee")
        return ToleranceSpec{
            "fraction_over",
            0.01,
            false,
            2e-3,
            "eevee default: EEVEE's empirical light fits are off by about 5e-4 "
            "(oracles/CONVENTIONS.md 'EEVEE lights': point "
            "+5.2e-4, sun -5e-4) and its shadows are shadow maps, so up to 1% of pixels (shadow "
            "edges) may exceed 2e-3",
            false};
    if (against == "opengl")
        return ToleranceSpec{
            "max_rel",
            1e-3,
            false,
            0.01,
            "opengl default: the same triangles and the same definitions (matrices, culling, "
            "rasterization rules, formulas), each side computing them itself, shaded in "
            "float32 GLSL against our double: ~50 float operations give ~3e-6 relative (measured "
            "3.2e-6 "
            "and 4.0e-6 on the phong/blinn calibration planes), and a highlight of exponent h "
            "multiplies "
            "the float error of its cosine by h (measured 1.6e-4 at h = 60 on "
            "raster-million-triangles); "
            "1e-3 leaves room to h ~ 500 and fails a 1% brighter light. Coverage must match "
            "exactly "
            "(coverage_mismatch). Textured scenes state their own bound: llvmpipe approximates the "
            "mip level",
            false};
    return std::nullopt;
}

} // namespace

std::optional<ToleranceSpec> tolerance_for(const Scene& scene, const std::string& method,
                                           const std::string& against) {
    const auto it = scene.check.tolerances.find(method + ":" + against);
    if (it != scene.check.tolerances.end()) {
        const Tolerance& t = it->second;
        return ToleranceSpec{t.metric, t.max, t.is_min, t.threshold, t.why, true};
    }
    // An oracle calibrated against the closed form is held to its own precision: the default
    // that pairs our methods with it.
    if (against == "analytic" && method != "analytic") {
        if (auto d = default_tolerance(method)) return d;
    }
    return default_tolerance(against);
}

void apply_tolerance(ComparisonRecord& record, const Comparison& comparison,
                     const std::optional<ToleranceSpec>& tolerance) {
    record.metrics = comparison.metrics;
    record.after_gain = comparison.after_gain;
    record.gain = comparison.gain;
    // Pixels with a NaN or Inf on either side, each counted once (metrics.h).
    const auto nf = comparison.metrics.find("nonfinite_pixels");
    record.nonfinite_pixels = nf != comparison.metrics.end() ? int64_t(nf->second) : 0;
    if (!tolerance) {
        record.verdict = Verdict::warn;
        record.reason =
            fmt::format("no tolerance for {}:{} in the scene's [check.tolerance] and no "
                        "default for this pair; metrics shown, nothing asserted",
                        record.method, record.against);
        return;
    }
    record.metric = tolerance->metric;
    record.limit = tolerance->limit;
    record.limit_is_min = tolerance->is_min;
    record.why = tolerance->why;
    const auto it = comparison.metrics.find(tolerance->metric);
    if (it == comparison.metrics.end()) {
        record.verdict = Verdict::error;
        record.reason = fmt::format("metric '{}' was not computed", tolerance->metric);
        return;
    }
    record.value = it->second;
    if (record.nonfinite_pixels > 0) {
        record.verdict = Verdict::fail;
        record.reason = fmt::format(
            "{} pixel(s) are NaN or Inf ({} NaN / {} Inf in {}, {} NaN / {} Inf in {}): "
            "never left out silently",
            record.nonfinite_pixels, comparison.nan_test, comparison.inf_test, record.method,
            comparison.nan_reference, comparison.inf_reference, record.against);
        return;
    }
    const bool ok =
        tolerance->is_min ? record.value >= tolerance->limit : record.value <= tolerance->limit;
    // NaN compares false both ways: a NaN metric fails, as it must.
    record.verdict = ok ? Verdict::pass : Verdict::fail;
    record.reason =
        fmt::format("{} = {:.6g} {} {:.6g}", tolerance->metric, record.value,
                    tolerance->is_min ? (ok ? ">=" : "<") : (ok ? "<=" : ">"), tolerance->limit);
}

std::vector<ProbeRecord> check_probes(const Scene& scene, const std::string& method,
                                      const Image& image) {
    std::vector<ProbeRecord> out;
    for (const Probe& p : scene.check.probes) {
        ProbeRecord r;
        r.method = method;
        r.x = p.x;
        r.y = p.y;
        r.rel_tol = p.rel_tol;
        r.abs_tol = p.abs_tol;
        r.why = p.why;
        r.pass = true;
        for (int c = 0; c < 3; ++c) {
            r.expected[c] = p.value[c];
            r.got[c] = (p.x < image.width() && p.y < image.height()) ? image.rgb(p.x, p.y)[c] : NAN;
            const double err = std::abs(r.got[c] - r.expected[c]);
            // |got - expected| <= abs_tol + rel_tol |expected|; NaN fails (comparison false).
            const bool ok = err <= p.abs_tol + p.rel_tol * std::abs(r.expected[c]);
            r.pass = r.pass && ok;
            const double rel = r.expected[c] != 0.0 ? err / std::abs(r.expected[c]) : err;
            r.worst_rel = std::isnan(rel) ? rel : std::max(r.worst_rel, rel);
        }
        out.push_back(r);
    }
    return out;
}

Expected<Options> method_options(const Scene& scene, const Method& method,
                                 const std::vector<std::string>& cli_sets) {
    Options o;
    const auto it = scene.check.settings.find(method.name());
    if (it != scene.check.settings.end()) o.values = it->second;
    for (const std::string& kv : cli_sets) {
        const auto eq = kv.find('=');
        if (eq == std::string::npos || eq == 0)
            return make_error(SourceLoc{"<command line>", 0, 0},
                              fmt::format("--set '{}': expected knob=value", kv));
        o.values[kv.substr(0, eq)] =
            SettingValue{kv.substr(eq + 1), SourceLoc{"<command line>", 0, 0}};
    }
    if (Status s = check_knobs(method, o); !s) return s.error();
    return o;
}

} // namespace cl
