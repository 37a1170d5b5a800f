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
///     interval (reports/suite/convergence.h), per group of the other axes' settings; categorical
///     axes are grouped, never fitted; flat and non-monotone curves are flagged, not fitted.
/// Writes OUT/study.json (points, fits, one row per point x seed x repeat), OUT/study.csv
/// (those rows) and OUT/index.html (log-log plots with fitted lines, tables).

#include "reports/suite/registry.h"
#include "reports/suite/results.h"

#include <nlohmann/json_fwd.hpp>

#include <cmath>
#include <memory>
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
    std::string scene, method; ///< method: or the oracle's name, with is_oracle
    bool is_oracle = false;
    Quality quality = Quality::ci;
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

/// What a study's error is against: an image, its mask, and its own error.
struct StudyTruth {
    Image image, mask;
    std::string name;  ///< in words: which renderer at which settings
    double rmse = NAN; ///< its own RMSE estimate; NaN: not known
    std::string how;   ///< how that was estimated, or why it is not known
};

/// What a study asks for, as `crosslight study` flags or a scene's [[check.study]].
struct StudyRequest {
    /// A method's name, or with `is_oracle` an oracle's, whose [check.settings.ORACLE] keys are
    /// then the knobs; each oracle point is a fresh render (never the cache) timed by the
    /// tool's own render clock (Provenance::render_seconds), without its start-up.
    std::string method;
    bool is_oracle = false;
    Quality quality = Quality::full;     ///< an oracle subject renders at this quality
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
/// `figure_truth`, when given: a set truth is used as it is (the figure's, from its first
/// study); an empty one receives the truth this study measured against.
Expected<StudyOutcome> measure_study(const Registry& registry, const Scene& scene,
                                     const StudyRequest& request,
                                     const Reference* plan_truth = nullptr,
                                     std::shared_ptr<const StudyTruth>* figure_truth = nullptr);

/// Whether a swept knob is a numeric axis (fitted) or categorical (grouped), from the knob's
/// declaration: integer and real knobs are numeric, choice and on/off knobs categorical, whatever
/// the values look like; a numeric knob swept over its word ("all", "scene") is categorical. A
/// legacy `text` knob (core/scene/knob.h) is numeric when every value is a number.
bool numeric_axis(const Method& method, const std::string& knob,
                  const std::vector<std::string>& values);

/// The fits of every axis of a measured study (measure_study calls it; exposed for tests).
std::vector<StudyFit> fit_study(const StudyOutcome& outcome);

/// The fit along `axis` against `against` ("knob" means the axis itself, or "time"); the first
/// group's when there are several. Null when the study has no such fit.
const StudyFit* find_fit(const StudyOutcome& outcome, const std::string& axis,
                         const std::string& against);

/// results.json / --json form: {points, fits, rows, truth, ...} (the interface other tools read).
nlohmann::json study_json(const StudyOutcome& outcome);
/// One CSV row per point x seed x repeat, with a header line.
std::string study_csv(const StudyOutcome& outcome);
/// The HTML of a study: plots of error against time and against each numeric knob, the fits
/// with their intervals, a time-to-error table, and the points.
std::string study_html(const StudyOutcome& outcome);

/// One study of a figure, as the figure draws it.
struct FigureMember {
    std::string label; ///< e.g. "pathtrace", "cycles", "radiosity form_factor=analytic"
    const StudyOutcome* outcome = nullptr;
};

/// A point on a figure's Pareto front: no other point of any member is both faster (median
/// seconds) and more accurate (RMSE). Truth-limited and failed points take no part.
struct ParetoPoint {
    size_t member = 0, point = 0;
};
std::vector<ParetoPoint> pareto_front(const std::vector<FigureMember>& members);

/// The figure of several studies on one truth: RMSE against time for every member, the Pareto
/// front, each member's order against time with its interval, the time each member needs to
/// reach an RMSE (fitted, and the fastest measured point), and the table of every point.
std::string figure_html(const std::string& name, const std::vector<FigureMember>& members);
/// The figures of a scene's studies, in first-appearance order: each with its members (studies
/// that ran without error), labelled by subject and fixed settings.
std::vector<std::pair<std::string, std::vector<FigureMember>>>
scene_figures(const SceneRecord& scene);
/// results.json form of a figure: {name, members: [label], pareto: [{member, point}]}.
nlohmann::json figure_json(const std::string& name, const std::vector<FigureMember>& members);

} // namespace cl
