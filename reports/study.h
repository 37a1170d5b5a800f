#pragma once
/// `crosslight study` and [[check.study]]: sweep knobs of one method on one scene and measure
/// error against the knob and against run time.
///
/// A study is a measurement, so:
///   - every point is timed `repeat` times (median, min and max are kept) and a stochastic
///     method (one with a `seed` knob) runs over `seeds` seeds: the error is the mean over
///     seeds, its spread their standard deviation;
///   - the truth states its own error (half the RMSE between two seeds when it is the mean of
///     two, 0 for a closed form, unknown otherwise, said so), and a point whose error is
///     within k_truth_limited_factor of it is marked truth-limited and left out of fits;
///   - numeric axes get a fitted order against the knob and against time, each with its 95%
///     interval (reports/convergence.h), per group of the other axes' settings; categorical
///     axes are grouped, never fitted; flat and non-monotone curves are flagged, not fitted.
/// Writes OUT/study.json (points, fits, one row per point x seed x repeat), OUT/study.csv
/// (those rows) and OUT/index.html (log-log plots with fitted lines, tables).

#include "reports/registry.h"
#include "reports/results.h"

#include <nlohmann/json_fwd.hpp>

#include <string>
#include <vector>

namespace cl {

/// Timed runs per point (and seed) unless the study says otherwise: three give a median that
/// one slow run (a page fault storm, another process) cannot move.
inline constexpr int k_default_study_repeat = 3;
/// Seeds per point for a stochastic method unless the study says otherwise: three is the
/// fewest that give a standard deviation worth printing.
inline constexpr int k_default_study_seeds = 3;

struct StudyOptions {
    std::string scene, method;
    std::vector<std::string> sweeps; ///< "knob=v1,v2,..."; several sweeps form a product
    std::vector<std::string> sets;   ///< fixed knobs
    /// Non-empty: the truth is the method itself with these knobs on top of `sets` (e.g.
    /// samples=256 filter=nearest: a supersampled pixel integral), instead of the plan's truth.
    std::vector<std::string> truth_sets;
    int repeat = 0; ///< 0: k_default_study_repeat
    int seeds = 0;  ///< 0: k_default_study_seeds for a stochastic method, else 1
    std::string out = "study";
    bool json = false;
    std::string command_line;
};

int run_study(const Registry& registry, const StudyOptions& options);

/// What a study asks for, as `crosslight study` flags or a scene's [[check.study]].
struct StudyRequest {
    std::string method;
    std::vector<std::string> sweeps;     ///< "knob=v1,v2,..."
    std::vector<std::string> sets;       ///< "knob=value"
    std::vector<std::string> truth_sets; ///< "knob=value"; non-empty: the method's own truth
    int repeat = 0;                      ///< 0: the default
    int seeds = 0;                       ///< 0: the default
};

/// Renders every point of the sweep product and measures it against the truth: the method at
/// `truth_sets` when given, else the plan's truth oracle (`plan_truth` when the caller already
/// rendered it for this scene and no samples sweep changes the pixel's meaning), else the last
/// point. Bad knobs or an unsupported scene: the Diagnostic; a failed point: its `error`.
Expected<StudyOutcome> measure_study(const Registry& registry, const Scene& scene,
                                     const StudyRequest& request,
                                     const Reference* plan_truth = nullptr);

/// Whether a swept knob is a numeric axis (fitted) or categorical (grouped), from the knob's
/// declaration: integer and real knobs are numeric, choice and on/off knobs categorical, whatever
/// the values look like; a numeric knob swept over its word ("all", "scene") is categorical. A
/// legacy `text` knob (core/scene/knob.h) is numeric when every value is a number.
bool numeric_axis(const Method& method, const std::string& knob, const std::vector<std::string>& values);

/// The fits of every axis of a measured study (measure_study calls it; exposed for tests).
std::vector<StudyFit> fit_study(const StudyOutcome& outcome);

/// The fit along `axis` against `against` ("knob" means the axis itself, or "time"); the first
/// group's when there are several. Null when the study has no such fit.
const StudyFit* find_fit(const StudyOutcome& outcome, const std::string& axis, const std::string& against);

/// results.json / --json form: {points, fits, rows, truth, ...} (the interface other tools read).
nlohmann::json study_json(const StudyOutcome& outcome);
/// One CSV row per point x seed x repeat, with a header line.
std::string study_csv(const StudyOutcome& outcome);
/// The HTML of a study: plots of error against time and against each numeric knob, the fits
/// with their intervals, a time-to-error table, and the points.
std::string study_html(const StudyOutcome& outcome);

} // namespace cl
