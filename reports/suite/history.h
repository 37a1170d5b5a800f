#pragma once
/// The SQLite history (history.sqlite): every validate run appends one row to `runs` and one
/// row per comparison or probe to `results`, for nightly trends. The schema is created on
/// first use; writes are one transaction, so a crash leaves the file as it was.

#include "core/base/diagnostics.h"
#include "reports/suite/results.h"

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace cl {

/// Whether a run could be recorded in `db`, checked before anything is rendered and writing
/// nothing: its folder exists and is writable, it is not a folder, and when it exists it opens
/// read-write, passes SQLite's quick_check, and holds our schema (or no table yet).
Status check_history(const std::filesystem::path& db);

/// Appends the run in one transaction; returns its id in `runs`. On failure the file is as it
/// was (a file this call created is removed) and the error names it with SQLite's message.
Expected<int64_t> append_history(const std::filesystem::path& db, const RunRecord& run);

/// Removes run `id` and its results in one transaction: the undo of append_history when the
/// report it belongs to could not be put in place.
Status remove_history_run(const std::filesystem::path& db, int64_t id);

/// Number of runs stored (0 for a missing file), for tests and the report's trend line.
Expected<int64_t> history_run_count(const std::filesystem::path& db);

/// One comparison (scene, method, against, metric) over the runs of a HistoryTrends window,
/// oldest first; a run without the comparison is left out, so `runs` may have gaps.
struct HistorySeries {
    std::string scene, method, against, kind, metric;
    std::vector<int64_t> runs;         ///< run ids, ascending
    std::vector<double> values;        ///< NaN where the run recorded no number
    std::vector<std::string> verdicts; ///< "pass", "fail", ...
    std::vector<double> limits;        ///< the tolerance at that run
};

/// The last runs of a history, for trends and "changed since last run".
struct HistoryTrends {
    std::vector<int64_t> runs;        ///< the window's run ids, ascending
    std::vector<std::string> started; ///< parallel to runs
    std::vector<HistorySeries> series;
    /// The series of one comparison, or nullptr.
    const HistorySeries* find(const std::string& scene, const std::string& method,
                              const std::string& against, const std::string& metric) const;
    /// The series of a cell in the newest run, whatever its metric (a changed tolerance keeps
    /// the cell, so its verdict can still be compared), or nullptr.
    const HistorySeries* find_last(const std::string& scene, const std::string& method,
                                   const std::string& against) const;
};

/// Now as ISO 8601 UTC ("2026-01-01T00:00:00Z"): the time stamps of a run.
std::string utc_now();

/// Which runs a read looks at: every run, or validate's only (not recorded benchmarks).
enum class HistoryRuns { all, validate };

/// The last `last` runs (last >= 1), opened read-only: never creates or changes the file. A
/// missing file, or one that is not a crosslight history, is an error that names it. Probes
/// and the first try of a re-run cell are left out: trends follow the verdicts that counted.
Expected<HistoryTrends> read_history(const std::filesystem::path& db, int last,
                                     HistoryRuns which = HistoryRuns::all);

/// The quality a recorded benchmark run has in `runs` (validate's are "ci" and "full").
inline constexpr const char* k_bench_quality = "bench";

/// The ratios cl_bench prints in its summary (tests/bench/bench_main.cpp, ratio()), one per
/// line: "  LABEL  wall W   cpu C   (CASE / CASE)", as a run to append_history: one comparison
/// per ratio and clock (scene "cl_bench", method LABEL, against the cases, kind "bench", metric
/// wall_ratio or cpu_ratio, verdict n.a.: recorded for trends, not judged), quality "bench".
/// A file without one such line is bad input naming it.
Expected<RunRecord> bench_run(const std::filesystem::path& summary);

/// What changed from the newest run of `before` to `now`: new failures, fixes, and drift.
struct HistoryChange {
    enum class Kind { new_failure, fixed, drift };
    Kind kind;
    std::string scene, method, against, metric;
    std::string was, is; ///< verdicts
    double before = 0.0, after = 0.0;
    double noise = 0.0; ///< drift: the spread it moved beyond
    int noise_runs = 0; ///< drift: how many earlier runs measured that spread
};
const char* change_kind_name(HistoryChange::Kind k);

/// Compares `now` with the newest run of `before` (cells both hold). Drift is a comparison
/// that passes in both but whose value left its measured noise: see history.cpp.
std::vector<HistoryChange> changes_since_last(const HistoryTrends& before, const RunRecord& now);

/// Seconds each scene took in the newest run of `quality` that holds it (the sum of its
/// methods' render times and its calibrations' oracle times), read-only: what
/// `validate --shard` balances by. A scene no such run holds is absent.
Expected<std::map<std::string, double>> scene_seconds(const std::filesystem::path& db,
                                                      const std::string& quality);

} // namespace cl
