#pragma once
/// The reference cache (ARCHITECTURE.md "Oracles"): references stored by content. The key is the
/// SHA-256 of (exported input, tool version, settings), so a change to any of them renders
/// anew and nothing stale is ever served.
///
/// An entry is the folder ROOT/ORACLE/KEY holding image.exr (and mask.exr, second_seed.exr,
/// aov_NAME.exr) plus provenance.json, which names the key and lists every file with its size
/// and SHA-256. load() trusts an entry only when every listed file is there with its hash and
/// nothing else is: anything else is a miss, said on stderr, and the fresh render replaces the
/// entry. An entry is written complete under a temporary name and swapped in by renames, so a
/// reader sees the old entry, the new one, or none, never half of one.

#include "core/base/diagnostics.h"
#include "oracles/common/oracle.h"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cl {

/// Content key of a reference.
std::string reference_key(const std::string& exported_input, const std::string& tool_version,
                          const std::map<std::string, std::string>& settings);

/// What check_cache_entry() found.
struct EntryCheck {
    enum class State {
        good,   ///< every listed file is there with its hash, nothing else is
        legacy, ///< written before provenance.json listed hashes: cannot be checked
        bad,    ///< damaged, modified, incomplete or misnamed
    };
    State state = State::bad;
    std::string reason; ///< why not good: "image.exr: ...", "provenance.json: ..."
    bool good() const { return state == State::good; }
};

/// Checks the entry folder `dir` (named by its key) without decoding any image: provenance.json
/// readable and naming the folder's key, every file it lists present with the listed size and
/// SHA-256, and no other file.
EntryCheck check_cache_entry(const std::filesystem::path& dir);

/// A folder found in an oracle folder of the cache (ReferenceCache::scan()).
struct CacheItem {
    enum class Kind {
        entry,     ///< an entry (recognised by its key name or our provenance.json)
        temporary, ///< ".KEY.tmp...": an entry being written, or left by a killed run
        foreign,   ///< not made by crosslight: reported, never removed
    };
    Kind kind = Kind::foreign;
    std::string oracle, name; ///< ROOT/oracle/name
    std::filesystem::path path;
    EntryCheck check;         ///< entries only
    uint64_t bytes = 0;       ///< the files in it
    double age_seconds = 0.0; ///< since it was written (provenance.json, else the folder)
    /// Why removing it would delete something crosslight did not write (a file with a name we
    /// never use, a sub-folder, a symlink); empty when it holds our files only.
    std::string foreign_content;
};

class ReferenceCache {
  public:
    explicit ReferenceCache(std::filesystem::path root) : m_root(std::move(root)) {}
    /// $CROSSLIGHT_CACHE, else $XDG_CACHE_HOME/crosslight, else ~/.cache/crosslight.
    static std::filesystem::path default_root();

    const std::filesystem::path& root() const { return m_root; }
    std::filesystem::path entry(const std::string& oracle, const std::string& key) const {
        return m_root / oracle / key;
    }
    /// The stored reference (provenance.cache_hit set), or nothing. Absent is a silent miss; an
    /// entry that fails check_cache_entry() or does not decode is a miss with a warning on
    /// stderr naming the entry and the file (a note for a legacy entry): the caller renders
    /// and store() replaces it.
    std::optional<Reference> load(const std::string& oracle, const std::string& key) const;
    /// Writes the entry, replacing any entry already stored under the key (a bad one, or a
    /// good one on --refresh) by renames: a reader never sees half an entry.
    Status store(const std::string& oracle, const std::string& key, const Reference& ref) const;

    /// True when the root is empty or absent, carries our CACHEDIR.TAG, or holds only oracle
    /// folders with at least one entry (a cache written before the tag). Commands that remove
    /// things refuse any other folder (e.g. a home folder given by mistake).
    bool looks_like_cache() const;
    /// Every folder under every oracle folder, plus foreign things in the root itself.
    /// bad_input when the root does not look like a cache.
    Expected<std::vector<CacheItem>> scan() const;

  private:
    std::filesystem::path m_root;
};

/// Removes a scanned entry or temporary folder, file by file, only when it holds nothing but
/// files crosslight writes (refused otherwise). Returns the bytes freed.
Expected<uint64_t> remove_cache_item(const CacheItem& item);

/// The reference cache of an external oracle run under `config`: none without a cache root.
std::optional<ReferenceCache> oracle_cache(const OracleConfig& config);

/// The reference cached under `key`, unless there is no cache or `config` asks for a fresh
/// render (--refresh).
std::optional<Reference> cached_reference(const std::optional<ReferenceCache>& cache,
                                          const OracleConfig& config, const std::string& oracle,
                                          const std::string& key);

/// Stores a fresh reference under `key`; a failure is noted in the reference's log, not fatal
/// (the render itself is good).
void store_reference(const std::optional<ReferenceCache>& cache, const std::string& oracle,
                     const std::string& key, Reference& ref);

/// The provenance fields every record of a reference carries (a cache entry's provenance file,
/// `render-oracle --json`): tool, version, settings, seed, samples, input hash, wall time.
nlohmann::json provenance_json(const Provenance& p);

} // namespace cl
