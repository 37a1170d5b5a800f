#pragma once
/// `crosslight validate`: the matrix scene x method x oracle from the plans, run in parallel,
/// compared, and written as report/index.html, report/results.json, JUnit XML, and one more
/// run in the SQLite history.

#include "oracles/common/oracle.h"
#include "reports/suite/registry.h"
#include "reports/suite/results.h"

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

} // namespace cl
