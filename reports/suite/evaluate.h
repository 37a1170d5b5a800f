#pragma once
/// From images to verdicts: which tolerance applies to a pair (the scene's, else a default
/// with its written reason), the verdict of a comparison, and the scene's probes.

#include "core/image/image.h"
#include "core/scene/method.h"
#include "core/scene/scene.h"
#include "reports/metrics/metrics.h"
#include "reports/suite/results.h"

#include <optional>
#include <string>
#include <vector>

namespace cl {

struct ToleranceSpec {
    std::string metric;
    double limit = 0.0;
    bool is_min = false;
    double threshold = 0.01; ///< fraction_over
    std::string why;
    bool from_scene = false;
};

/// The tolerance for method vs `against` ("golden" for regression): the scene's
/// [check.tolerance."method:against"] if present, else the default for that kind of pair
/// (defaults.cpp-style table below, each with its reason), else none.
std::optional<ToleranceSpec> tolerance_for(const Scene& scene, const std::string& method,
                                           const std::string& against);

/// Verdict of a metric value against a tolerance. Non-finite pixels in the test image are
/// a failure whatever the metric says (a NaN must never pass by being left out of a mean).
void apply_tolerance(ComparisonRecord& record, const Comparison& comparison,
                     const std::optional<ToleranceSpec>& tolerance);

/// Checks every [[check.probe]] of the scene on an image rendered by `method`.
std::vector<ProbeRecord> check_probes(const Scene& scene, const std::string& method,
                                      const Image& image);

/// Knob values for `method` on `scene`: the method's defaults are implicit, then the scene's
/// [check.settings.METHOD], then each "k=v" of the command line. Unknown knobs and malformed
/// "k=v" are bad_input.
Expected<Options> method_options(const Scene& scene, const Method& method,
                                 const std::vector<std::string>& cli_sets);

} // namespace cl
