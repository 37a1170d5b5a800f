#pragma once
/// `crosslight cache verify | prune`: checks and cleans the reference cache
/// (oracles/common/cache.h). main.cpp only registers the verb and hands it the cache root.

#include <filesystem>
#include <optional>

namespace CLI {
class App;
}

namespace cl {

/// The parsed `cache` verb (filled by CLI11 through add_cache_command()).
struct CacheCommandArgs {
    CLI::App* cache = nullptr;
    CLI::App* verify = nullptr;
    CLI::App* prune = nullptr;
    bool json = false;
    bool all = false;                      ///< prune: every entry
    bool bad = false;                      ///< prune: bad entries only (the default)
    std::optional<double> older_than_days; ///< prune: entries stored longer ago than this
};

/// Adds `cache verify [--json]` and `cache prune [--all | --bad | --older-than DAYS] [--json]`.
void add_cache_command(CLI::App& app, CacheCommandArgs& args);

/// The exit code of the `cache` verb run on the cache at `root` (empty: --no-cache), or
/// nothing when the command line's verb is another one.
std::optional<int> run_cache_command(const CacheCommandArgs& args,
                                     const std::filesystem::path& root);

} // namespace cl
