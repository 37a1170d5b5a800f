#pragma once
/// `crosslight study`: sweep knobs of one method on one scene and measure error against run
/// time (DESIGN.md section 7). The error is against the scene's ground truth (its truth
/// oracle) when one runs, else against the sweep's last point, and the report says which.
/// Writes OUT/study.json, OUT/study.csv and OUT/index.html with a log-log plot and the fitted
/// convergence order (slope of log error over log time).

#include "reports/registry.h"

#include <cmath>
#include <string>
#include <vector>

namespace cl {

struct StudyOptions {
    std::string scene, method;
    std::vector<std::string> sweeps; ///< "knob=v1,v2,..."; several sweeps form a product
    std::vector<std::string> sets;   ///< fixed knobs
    /// Non-empty: the truth is the method itself with these knobs on top of `sets` (e.g.
    /// samples=256 filter=nearest: a supersampled pixel integral), instead of the plan's truth.
    std::vector<std::string> truth_sets;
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
};

struct StudyPoint {
    std::vector<std::string> sets; ///< the swept knob=value of this point
    double wall = 0, cpu = 0;
    double rmse = NAN, mean_rel = NAN, max_rel = NAN;
    std::string error;
};

struct StudyOutcome {
    std::vector<StudyPoint> points; ///< one per point of the product of the sweeps, in order
    std::string truth;              ///< what the error is against, in words
    double order = NAN;             ///< loglog_slope(wall, rmse)
};

/// Renders every point of the sweep product and measures it against the truth: the method at
/// `truth_sets` when given, else the plan's truth oracle (`plan_truth` when the caller already
/// rendered it for this scene and no samples sweep changes the pixel's meaning), else the last
/// point. Bad knobs or an unsupported scene: the Diagnostic; a failed point: its `error`.
Expected<StudyOutcome> measure_study(const Registry& registry, const Scene& scene,
                                     const StudyRequest& request,
                                     const Reference* plan_truth = nullptr);

/// Least-squares slope of log(y) on log(x) over the points with x, y > 0 (NaN if < 2 points).
double loglog_slope(const std::vector<double>& x, const std::vector<double>& y);

} // namespace cl
