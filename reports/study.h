#pragma once
/// `crosslight study`: sweep knobs of one method on one scene and measure error against run
/// time (DESIGN.md section 7). The error is against the scene's ground truth (its truth
/// oracle) when one runs, else against the sweep's last point, and the report says which.
/// Writes OUT/study.json, OUT/study.csv and OUT/index.html with a log-log plot and the fitted
/// convergence order (slope of log error over log time).

#include "reports/registry.h"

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

/// Least-squares slope of log(y) on log(x) over the points with x, y > 0 (NaN if < 2 points).
double loglog_slope(const std::vector<double>& x, const std::vector<double>& y);

} // namespace cl
