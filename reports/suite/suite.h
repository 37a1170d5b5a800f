#pragma once
/// `crosslight validate`: the matrix scene x method x oracle from the plans, run in parallel,
/// compared, and written as report/index.html, report/results.json, JUnit XML, and one more
/// run in the SQLite history.

#include "oracles/common/oracle.h"
#include "reports/suite/registry.h"
#include "reports/suite/results.h"
#include "reports/suite/shard.h"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace cl {

struct SuiteOptions {
    std::vector<std::filesystem::path> inputs; ///< scene files or folders (searched for *.toml)
    std::filesystem::path out = "report";
    std::optional<std::filesystem::path> junit; ///< default: OUT/junit.xml
    std::filesystem::path history = "history.sqlite";
    Quality quality = Quality::ci;
    int jobs = 0; ///< cells run at once, at most --threads of them; 0 = as many as --threads
    bool progress = true;
    std::string command_line;
    /// --shard I/N: only this share of the scenes (shard.h); the history is then read, never
    /// written (`crosslight merge` appends the one run), and the verdicts are the shard's own,
    /// before the distrust of oracles that failed calibration in another shard.
    std::optional<ShardSpec> shard;
    /// --history given with --shard: balance the shares by the run times it recorded.
    bool balance_by_history = false;
};

/// `crosslight merge R1 R2 ... --out R`: the shard reports of one validate run as one report.
struct MergeOptions {
    std::vector<std::filesystem::path> shards; ///< the shards' report folders
    std::filesystem::path out = "report";
    std::optional<std::filesystem::path> junit;
    std::filesystem::path history = "history.sqlite";
    std::string command_line;
};

/// Scene files named by `inputs`: files as given, folders searched recursively for *.toml
/// (sorted, so runs list scenes in the same order). A missing input is bad_input.
Expected<std::vector<std::filesystem::path>>
collect_scene_files(const std::vector<std::filesystem::path>& inputs);

/// Where the accepted regression output of a method on a scene lives: beside the scene,
/// golden/<scene>.<method>.exr.
std::filesystem::path golden_path(const std::filesystem::path& scene_file,
                                  const std::string& scene_name, const std::string& method);

/// Runs the suite. Returns the process exit code: 2 when any scene fails to load or plan
/// (then nothing is written), else RunRecord::exit_code().
int run_validate(const Registry& registry, const SuiteOptions& options);

/// Merges the shards of one `validate --shard I/N` run (each I once, all of 1..N, the same
/// scenes and quality) into one report, results.json, JUnit and one history run: the verdicts
/// an unsharded run gives. Bad shards are bad input (exit 2) and nothing is written; else the
/// exit code is RunRecord::exit_code().
int run_merge(const MergeOptions& options);

} // namespace cl
