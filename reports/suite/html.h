#pragma once
/// report/index.html: calibration first, failures first; per comparison the images side by
/// side with hover-to-flip and zoom, the diff and FLIP heatmaps, metrics, tolerance and its
/// reason, run time beside error, and the command that reproduces it. One self-contained file
/// (images beside it), no script or style fetched from anywhere.

#include "reports/suite/history.h"
#include "reports/suite/results.h"

#include <optional>
#include <string>
#include <vector>

namespace cl {

/// What the history said before this run was appended: the trend column and "changed since
/// last run" come from it. No trends (a first run, or a history that could not be read, said
/// in `note`): the report says so instead.
struct ReportHistory {
    std::optional<HistoryTrends> trends;
    std::vector<HistoryChange> changes;
    std::string note;
};

/// `notes`: problems met while writing the report (e.g. an image that could not be written),
/// shown at the top rather than lost.
std::string render_html(const RunRecord& run, const std::vector<std::string>& notes,
                        const ReportHistory& history = {});

} // namespace cl
