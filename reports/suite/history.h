#pragma once
/// The SQLite history (history.sqlite): every validate run appends one row to `runs` and one
/// row per comparison or probe to `results`, for nightly trends. The schema is created on
/// first use; writes are one transaction, so a crash leaves the file as it was.

#include "core/base/diagnostics.h"
#include "reports/suite/results.h"

#include <filesystem>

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

} // namespace cl
