#pragma once
/// What a validation run produced, as plain data: renders, references, comparisons and
/// their verdicts. Everything the HTML report, results.json, JUnit and the history show comes
/// from here, so the three outputs can never disagree.

#include "reports/suite/convergence.h"

#include <nlohmann/json_fwd.hpp>

#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cl {

/// pass / warn / fail / n.a. (ARCHITECTURE.md principle 3), plus error for a cell whose render or
/// reference could not be produced (a crashed or missing tool, a renderer error).
enum class Verdict { pass, warn, fail, na, error };
const char* verdict_name(Verdict v);
/// Severity order for sorting (failures first) and for the run's overall verdict.
int verdict_rank(Verdict v);

struct RenderRecord {
    std::string method;
    bool ok = false;
    std::string error;
    double wall_seconds = 0.0;
    double cpu_seconds = 0.0;
    std::map<std::string, double> counters;
    std::map<std::string, std::string> settings;
    std::vector<std::string> warnings; ///< RenderResult::warnings
    int64_t nan_values = 0, inf_values = 0;
    std::string image_exr; ///< relative to the report folder
    std::string image_png;
    std::string command; ///< the command that reproduces this render
};

struct ReferenceRecord {
    std::string oracle;
    bool ok = false;
    std::string error;
    int exit_code = 0; ///< 3 when the tool failed
    double wall_seconds = 0.0;
    std::string tool, version;
    std::map<std::string, std::string> settings;
    int samples = 0;
    uint64_t seed = 0;
    std::string input_hash;
    bool cache_hit = false;
    std::string log;
    std::string image_exr, image_png;
    std::string command;
    std::string covers, shares; ///< the oracle's own statement (Oracle::covers, shares)
};

/// The first try of a stochastic comparison that failed and was judged again on a render with a
/// fresh run seed (suite.cpp, rerun_flaky): kept so both results are in the report and history.
struct FirstTry {
    Verdict verdict = Verdict::fail;
    double value = 0.0;
    std::string reason;
    uint64_t seed = 0, rerun_seed = 0; ///< the run seeds of the two tries
};

struct ComparisonRecord {
    std::string method;
    std::string against; ///< oracle name, "golden", or "probe"
    std::string kind;    ///< "oracle" | "regression" | "probe"
    Verdict verdict = Verdict::na;
    std::string reason; ///< why this verdict (always set for warn / fail / n.a. / error)
    std::string metric; ///< the metric the tolerance is on
    double value = 0.0;
    double limit = 0.0;
    bool limit_is_min = false;  ///< higher-is-better metric (psnr, ssim)
    std::string why;            ///< the tolerance's reason
    std::string covers, shares; ///< against an oracle: what it checks, what both sides share
    std::map<std::string, double> metrics;
    std::map<std::string, double> after_gain;
    double gain = 1.0;
    int64_t nonfinite_pixels = 0;
    std::string image_test, image_ref, image_diff, image_flip; ///< PNGs, relative
    double wall_seconds = 0.0; ///< of the method's render: error and time side by side
    std::string command;
    std::optional<FirstTry>
        first_try;      ///< set when the cell was re-run (the verdict is the re-run's)
    bool flaky = false; ///< re-run, and the two tries disagree on pass/fail
};

struct ProbeRecord {
    std::string method;
    int x = 0, y = 0;
    double expected[3] = {0, 0, 0};
    double got[3] = {0, 0, 0};
    double rel_tol = 0.0, abs_tol = 0.0;
    double worst_rel = 0.0;
    bool pass = false;
    std::string why;
    /// Stress cases, a method with a `precision` knob: max over channels of |float - double| /
    /// |expected| at the pixel (the method at precision = float against its default image);
    /// NaN when not measured (no such knob, not a stress case, or the float render failed:
    /// `float_note` says which).
    double float_minus_double = NAN;
    std::string float_note;
};

/// One timed render of a study point: which seed, which repeat, its time and its error.
struct StudyRun {
    int seed = 0, repeat = 0;
    double wall_seconds = NAN, cpu_seconds = NAN;
    double rmse = NAN, mean_rel = NAN, max_rel = NAN; ///< of this seed's image (repeats share it)
};

/// One point of a study's sweep product, summarised over its seeds and repeats.
struct StudyPoint {
    std::vector<std::string> settings; ///< the swept knob=value of this point
    TimeSummary seconds;               ///< wall time over every run (median, min, max, runs)
    double cpu_seconds = NAN;          ///< median CPU time
    double rmse = NAN, mean_rel = NAN, max_rel = NAN; ///< means over seeds; NaN when not measured
    double spread = 0.0;        ///< standard deviation of the RMSE over seeds (0 for one seed)
    bool truth_limited = false; ///< error within k_truth_limited_factor of the truth's own error
    std::vector<StudyRun> runs;
    std::string error; ///< a render failed
    std::string note;  ///< e.g. repeats of one seed were not bit-identical
};

/// A fitted order (or the reason there is none) along one swept axis, against the knob's value
/// or against time, over the points that share `group` (the other axes' settings).
struct StudyFit {
    std::string axis;
    std::string against; ///< "time" or the knob's name
    std::vector<std::string> group;
    OrderFit fit;
};

/// What a study measured, ready for the study page, results.json and the report.
struct StudyOutcome {
    std::vector<StudyPoint> points; ///< one per point of the product of the sweeps, in order
    std::vector<std::string> axes;  ///< the swept knobs, in sweep order
    std::vector<bool> numeric;      ///< per axis: its values are numbers (else categorical)
    std::string truth;              ///< what the error is against, in words
    double truth_rmse = NAN;        ///< the truth's own RMSE estimate; NaN: not known
    std::string truth_rmse_how;     ///< how it was estimated, or why it is not known
    std::vector<StudyFit> fits;
    int repeat = 1, seeds = 1;
    std::string
        clock; ///< what `seconds` measures, in words (render() wall time, a tool's own clock)
};

/// One [[check.study]] as validate ran it. With expect_order it also has a verdict (a
/// comparison of kind "study" in the scene), otherwise it is informational.
struct StudyRecord {
    std::string method; ///< or the oracle's name, with is_oracle
    bool is_oracle = false;
    std::string figure; ///< the [[check.study]]'s figure; empty: none
    std::vector<std::string> sweep, set, truth_set;
    std::string why;
    std::string error; ///< the study could not run (bad knob value, truth failed, ...)
    StudyOutcome outcome;
};

/// One method's or oracle's curve of a [[check.breakpoint]] sweep.
struct BreakpointCurve {
    std::string subject;
    bool is_oracle = false;
    std::vector<double> errors;     ///< per value; NaN: not measured (see notes)
    std::vector<std::string> notes; ///< per value: why it was not measured, non-finite pixels
    /// The first value, in the sweep's order, whose error exceeds the tolerance (NaN counts as
    /// exceeding); none: the curve holds through the last value.
    std::optional<size_t> break_index;
    /// The first value whose render failed (a tool or renderer error, not a measured error).
    std::optional<size_t> failed_render;
    /// A method with a `precision` knob: per value, the sweep's metric of its float image
    /// against its double image at that value (probe_rel: |float - double| / |expected| at the
    /// probes); empty for the others. NaN: not measured (float_notes says why).
    std::vector<double> float_minus_double;
    std::vector<std::string> float_notes;
    /// The first value whose float - double difference exceeds the tolerance.
    std::optional<size_t> float_break_index;
};

/// One [[check.breakpoint]] as validate ran it (informational unless it has expect_break: then
/// each entry is also a comparison of kind "breakpoint").
struct BreakpointRecord {
    std::string name, parameter;
    bool invariance = true;
    std::string expected;             ///< the truth in words
    std::vector<double> values;       ///< in the sweep's order, toward the limit
    std::vector<std::string> expects; ///< per value: the expected value (closed form) or "= base"
    std::string metric;               ///< the tolerance's metric ("probe_rel": closed form)
    double tolerance = 0.0;
    bool tolerance_is_min = false;
    std::string why;
    std::vector<BreakpointCurve> curves;
};

struct SceneRecord {
    std::string name;
    std::string file;
    std::string topic; ///< the scene's folder under scenes/ (calibration, raster, ...)
    std::string plan_text;
    std::map<std::string, std::string> skipped; ///< method or oracle left out -> the plan's reasons
    std::vector<RenderRecord> renders;
    std::vector<ReferenceRecord> references;
    std::vector<ComparisonRecord> comparisons;
    std::vector<ProbeRecord> probes;
    std::vector<StudyRecord> studies;
    std::vector<BreakpointRecord> breakpoints;
};

struct RunRecord {
    std::string started, finished; ///< ISO 8601 UTC
    double wall_seconds = 0.0;
    std::string command;
    std::string quality;
    std::string host;
    std::string version;
    std::vector<SceneRecord> scenes;

    /// Counts of comparison verdicts (probes count as comparisons of kind "probe").
    std::map<std::string, int> totals() const;
    /// 0 all pass (warn and n.a. included), 1 any fail, 3 an oracle or method error.
    int exit_code() const;
};

/// One line of the report's Stability section: a stiff case (a scene of topic "stress") checked
/// by one method against its expected value, from a probe or a comparison already recorded.
struct StabilityRow {
    std::string scene; ///< the case (scenes/stress/<id>-<name>.toml)
    std::string method;
    std::string against; ///< "probe (x, y)" or an oracle name (goldens are left out)
    std::string
        expected;    ///< the probe's value, "closed form" (analytic oracle) or the reference's name
    std::string got; ///< the probe's pixel, or the comparison's metric value
    double error = NAN;    ///< worst relative error (probe) or the metric's value (comparison)
    std::string tolerance; ///< e.g. "rel 1e-06 abs 0" or "max_rel <= 0.001"
    Verdict verdict = Verdict::na;
    std::string why;                 ///< the tolerance's reason
    double float_minus_double = NAN; ///< probe rows: ProbeRecord::float_minus_double
    std::string float_note;          ///< why it was not measured
    bool float_over = false;         ///< float_minus_double exceeds the probe's rel_tol
};
/// The Stability rows of a run, in scene order (probes, then comparisons other than goldens);
/// empty without stress scenes.
std::vector<StabilityRow> stability_rows(const RunRecord& run);

/// A number for JSON, which has no inf or NaN: those are written as the strings "inf", "-inf"
/// and "nan", so nothing is lost (PSNR of identical images is +inf; a NaN must stay visible).
nlohmann::json json_number(double v);

nlohmann::json to_json(const RunRecord& run);
/// Reads back what to_json wrote (for `crosslight accept` and `crosslight merge`): every record
/// but the studies' outcomes and the break-point curves, whose verdicts are comparisons already.
std::optional<RunRecord> run_from_json(const nlohmann::json& j);

} // namespace cl
