#include "reports/cli/cache_command.h"

#include "oracles/common/cache.h"
#include "reports/suite/outputs.h"

#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cstdio>

namespace cl {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// A temporary folder lives only while store() writes an entry (seconds, after the render);
// one untouched for an hour belongs to a run that was killed.
constexpr double k_stale_temporary_seconds = 3600.0;
constexpr double k_seconds_per_day = 86400.0;

std::string human_bytes(uint64_t b) {
    if (b < 1024) return fmt::format("{} B", b);
    if (b < (1u << 20)) return fmt::format("{:.1f} KiB", double(b) / 1024.0);
    return fmt::format("{:.1f} MiB", double(b) / double(1u << 20));
}

/// "povray/KEY": the item as named in messages (the root is printed once).
std::string item_name(const CacheItem& item) {
    return item.oracle.empty() ? item.name : item.oracle + "/" + item.name;
}

Expected<std::vector<CacheItem>> scan_root(const fs::path& root) {
    if (root.empty())
        return make_error(SourceLoc{"<command line>", 0, 0},
                          "cache: there is no cache with --no-cache");
    return ReferenceCache(root).scan();
}

int verify(const fs::path& root, const std::vector<CacheItem>& items, bool as_json) {
    json bad = json::array(), temporary = json::array(), foreign = json::array();
    int entries = 0;
    for (const CacheItem& item : items) {
        if (item.kind == CacheItem::Kind::entry) {
            ++entries;
            if (item.check.good()) continue;
            bad.push_back({{"oracle", item.oracle},
                           {"key", item.name},
                           {"path", item.path.string()},
                           {"reason", item.check.reason}});
            if (!as_json)
                std::fprintf(stderr, "bad %s: %s\n", item_name(item).c_str(),
                             item.check.reason.c_str());
        } else if (item.kind == CacheItem::Kind::temporary) {
            const bool stale = item.age_seconds > k_stale_temporary_seconds;
            temporary.push_back({{"path", item.path.string()},
                                 {"age_seconds", item.age_seconds},
                                 {"stale", stale}});
            if (!as_json && stale)
                std::fprintf(stderr, "note: %s: left by a killed run (cache prune removes it)\n",
                             item_name(item).c_str());
        } else {
            foreign.push_back({{"path", item.path.string()}, {"reason", item.check.reason}});
            if (!as_json)
                std::fprintf(stderr, "note: %s: %s (left alone)\n", item_name(item).c_str(),
                             item.check.reason.c_str());
        }
    }
    const int good = entries - int(bad.size());
    if (as_json)
        std::printf("%s\n", json{{"root", root.string()},
                                 {"ok", bad.empty()},
                                 {"entries", entries},
                                 {"good", good},
                                 {"bad", bad},
                                 {"temporary", temporary},
                                 {"foreign", foreign}}
                                .dump(2)
                                .c_str());
    else
        std::fprintf(stderr, "%s: %d entries, %d good, %zu bad\n", root.c_str(), entries, good,
                     bad.size());
    return bad.empty() ? 0 : 1;
}

/// Why prune removes the item under these options; empty: it stays.
std::string prune_reason(const CacheItem& item, const CacheCommandArgs& a) {
    if (item.kind == CacheItem::Kind::temporary)
        return item.age_seconds > k_stale_temporary_seconds ? "left by a killed run" : "";
    if (item.kind != CacheItem::Kind::entry) return "";
    if (a.all) return "--all";
    if (a.older_than_days) {
        const double days = item.age_seconds / k_seconds_per_day;
        return days > *a.older_than_days ? fmt::format("stored {:.1f} days ago", days) : "";
    }
    return item.check.good() ? "" : "bad: " + item.check.reason;
}

int prune(const fs::path& root, const std::vector<CacheItem>& items, const CacheCommandArgs& a) {
    json removed = json::array(), left = json::array();
    uint64_t freed = 0;
    for (const CacheItem& item : items) {
        const std::string why = prune_reason(item, a);
        if (why.empty()) continue;
        Expected<uint64_t> r = remove_cache_item(item);
        if (!r) {
            left.push_back({{"path", item.path.string()}, {"reason", r.error().message}});
            if (!a.json)
                std::fprintf(stderr, "left %s: %s\n", item_name(item).c_str(),
                             r.error().message.c_str());
            continue;
        }
        freed += *r;
        removed.push_back({{"path", item.path.string()}, {"reason", why}, {"bytes", *r}});
        if (!a.json)
            std::fprintf(stderr, "removed %s (%s), %s\n", item_name(item).c_str(), why.c_str(),
                         human_bytes(*r).c_str());
    }
    if (a.json)
        std::printf("%s\n", json{{"root", root.string()},
                                 {"removed", removed},
                                 {"left", left},
                                 {"bytes_freed", freed}}
                                .dump(2)
                                .c_str());
    else
        std::fprintf(
            stderr, "%s\n",
            fmt::format("{}: removed {}, freed {} ({} bytes){}", root.string(), removed.size(),
                        human_bytes(freed), freed,
                        left.empty() ? "" : fmt::format(", {} could not be removed", left.size()))
                .c_str());
    return left.empty() ? 0 : 1; // something meant to go is still there: not a success
}

} // namespace

void add_cache_command(CLI::App& app, CacheCommandArgs& a) {
    a.cache = app.add_subcommand("cache", "check or clean the reference cache");
    a.cache->require_subcommand(1);
    a.verify = a.cache->add_subcommand(
        "verify",
        "check every entry: file hashes, file list, provenance, key; exit 1 if any is bad");
    a.verify->add_flag("--json", a.json, "print one JSON object on stdout");
    a.prune = a.cache->add_subcommand(
        "prune", "remove bad entries (default) and folders left by killed runs");
    auto* all = a.prune->add_flag("--all", a.all, "remove every entry");
    auto* bad =
        a.prune->add_flag("--bad", a.bad, "remove the entries verify reports (the default)");
    auto* older = a.prune
                      ->add_option("--older-than", a.older_than_days,
                                   "remove entries stored more than DAYS ago")
                      ->check(CLI::NonNegativeNumber);
    all->excludes(bad, older);
    bad->excludes(older);
    a.prune->add_flag("--json", a.json, "print one JSON object on stdout");
}

std::optional<int> run_cache_command(const CacheCommandArgs& a, const fs::path& root) {
    if (!a.cache || !a.cache->parsed()) return std::nullopt;
    Expected<std::vector<CacheItem>> items = scan_root(root);
    if (!items) return fail_with(items.error());
    return a.verify->parsed() ? verify(root, *items, a.json) : prune(root, *items, a);
}

} // namespace cl
