// `crosslight cache verify` and `crosslight cache prune` end to end: which entries each reports
// and removes, the exit codes, and that nothing crosslight did not write is ever removed. The
// entries are written by ReferenceCache::store() itself (no renderer needed); the POV-Ray
// story (render, tamper, verify, prune) is in tests/oracles/oracles_cache_test.cpp.

#include "oracles/common/cache.h"
#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>

namespace fs = std::filesystem;

namespace {

using cl::cli_test::slurp;

void spit(const fs::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

using cl::cli_test::Result;

/// The test's scratch folder: runs get exactly the flags the test gives (these tests are about
/// --cache), and the cache is at ./cache.
class Scratch : public cl::cli_test::Scratch {
  public:
    Scratch() : cl::cli_test::Scratch(Flags::given_flags) {}
    fs::path cache() const { return dir() / "cache"; }

    Result cache_verb(const std::string& args) const {
        return crosslight("--cache cache cache " + args);
    }

    /// Stores a small synthetic reference; returns its entry folder.
    fs::path store(const std::string& oracle, const std::string& seed) const {
        cl::Reference r;
        r.image = cl::Image(8, 8, 3, 0.5f);
        r.second_seed = cl::Image(8, 8, 3, 0.25f);
        r.provenance.tool = oracle;
        r.provenance.version = "1";
        const std::string key = cl::reference_key(seed, "1", {});
        const cl::ReferenceCache c(cache());
        EXPECT_TRUE(c.store(oracle, key, r));
        return c.entry(oracle, key);
    }
};

/// Ages a file or folder by `hours`.
void age(const fs::path& p, double hours) {
    fs::last_write_time(p, fs::file_time_type::clock::now() -
                               std::chrono::duration_cast<fs::file_time_type::duration>(
                                   std::chrono::duration<double>(hours * 3600.0)));
}

/// Makes an entry bad: its image replaced by other (valid-looking) bytes.
void damage(const fs::path& entry) {
    spit(entry / "image.exr", "not the stored image");
}

std::string key_of(const fs::path& entry) {
    return entry.filename().string();
}

} // namespace

TEST(CacheVerb, VerifyPassesOnAGoodCache) {
    Scratch s;
    s.store("povray", "a");
    s.store("cycles", "b");
    const Result r = s.cache_verb("verify");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("2 entries, 2 good, 0 bad"), std::string::npos) << r.err;
}

TEST(CacheVerb, VerifyPrintsOneLinePerBadEntryAndExitsOne) {
    Scratch s;
    const fs::path good = s.store("povray", "a"), bad = s.store("povray", "b"),
                   unkeyed = s.store("cycles", "c");
    damage(bad);
    fs::rename(unkeyed,
               unkeyed.parent_path() / std::string(64, 'f')); // folder name no longer its key
    const Result r = s.cache_verb("verify");
    EXPECT_EQ(r.code, 1) << r.err;
    EXPECT_NE(r.err.find("bad povray/" + key_of(bad) + ": image.exr: "), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("bad cycles/" + std::string(64, 'f') + ": provenance.json: key " +
                         key_of(unkeyed) + " is not the folder's name"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find(key_of(good)), std::string::npos) << r.err;

    const Result j = s.cache_verb("verify --json");
    EXPECT_EQ(j.code, 1);
    const auto doc = nlohmann::json::parse(j.out);
    EXPECT_FALSE(doc["ok"].get<bool>());
    EXPECT_EQ(doc["entries"], 3);
    EXPECT_EQ(doc["good"], 1);
    ASSERT_EQ(doc["bad"].size(), 2u);
}

TEST(CacheVerb, EntriesWithoutHashesAreReportedAndPruned) {
    Scratch s;
    const fs::path old = s.store("povray", "a");
    auto j = nlohmann::json::parse(slurp(old / "provenance.json"));
    j.erase("files");
    spit(old / "provenance.json", j.dump());
    fs::remove(s.cache() / "CACHEDIR.TAG"); // as the previous version left a cache
    const Result v = s.cache_verb("verify");
    EXPECT_EQ(v.code, 1);
    EXPECT_NE(v.err.find("entry predates integrity hashes"), std::string::npos) << v.err;
    EXPECT_EQ(s.cache_verb("prune").code, 0);
    EXPECT_FALSE(fs::exists(old));
}

TEST(CacheVerb, PruneRemovesOnlyBadEntriesAndSaysWhatItFreed) {
    Scratch s;
    const fs::path good = s.store("povray", "a"), bad = s.store("povray", "b"),
                   no_provenance = s.store("cycles", "c");
    damage(bad);
    fs::remove(no_provenance / "provenance.json");
    const uintmax_t bytes =
        fs::file_size(bad / "image.exr") + fs::file_size(bad / "second_seed.exr") +
        fs::file_size(bad / "provenance.json") + fs::file_size(no_provenance / "image.exr") +
        fs::file_size(no_provenance / "second_seed.exr");
    const Result r = s.cache_verb("prune --json");
    EXPECT_EQ(r.code, 0) << r.err;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_EQ(doc["removed"].size(), 2u) << r.out;
    EXPECT_EQ(doc["bytes_freed"].get<uint64_t>(), bytes);
    EXPECT_FALSE(fs::exists(bad));
    EXPECT_FALSE(fs::exists(no_provenance));
    EXPECT_TRUE(cl::check_cache_entry(good).good());
    // The human form says the same.
    damage(good);
    const Result h = s.cache_verb("prune --bad");
    EXPECT_EQ(h.code, 0) << h.err;
    EXPECT_NE(h.err.find("removed povray/" + key_of(good) + " (bad: image.exr: "),
              std::string::npos)
        << h.err;
    EXPECT_NE(h.err.find("removed 1, freed"), std::string::npos) << h.err;
    EXPECT_EQ(s.cache_verb("verify").code, 0);
}

TEST(CacheVerb, PruneNeverRemovesWhatCrosslightDidNotWrite) {
    Scratch s;
    const fs::path bad = s.store("povray", "a");
    damage(bad);
    spit(bad / "my-notes.txt", "mine"); // a user's file inside a bad entry
    fs::create_directories(s.cache() / "povray" / "photos");
    spit(s.cache() / "povray" / "photos" / "image.exr", "mine");
    spit(s.cache() / "README", "mine");
    const fs::path fake_key =
        s.cache() / "povray" / std::string(64, 'e'); // key-named, but holds a foreign file
    fs::create_directories(fake_key);
    spit(fake_key / "thesis.tex", "mine");
    const Result r = s.cache_verb("prune --all");
    EXPECT_EQ(r.code, 1) << r.err; // asked to remove entries it could not: not a success
    EXPECT_NE(r.err.find("left povray/" + key_of(bad)), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("my-notes.txt, which crosslight does not write"), std::string::npos)
        << r.err;
    EXPECT_TRUE(fs::exists(bad / "my-notes.txt"));
    EXPECT_TRUE(fs::exists(bad / "image.exr"));
    EXPECT_TRUE(fs::exists(s.cache() / "povray" / "photos" / "image.exr"));
    EXPECT_TRUE(fs::exists(s.cache() / "README"));
    EXPECT_TRUE(fs::exists(fake_key / "thesis.tex"));
    EXPECT_TRUE(fs::exists(s.cache() / "CACHEDIR.TAG"));
}

TEST(CacheVerb, PruneRemovesTemporaryFoldersOfKilledRunsOnly) {
    Scratch s;
    const fs::path entry = s.store("povray", "a");
    const fs::path stale = entry.parent_path() / ("." + key_of(entry) + ".tmp4242-1");
    const fs::path fresh = entry.parent_path() / ("." + key_of(entry) + ".tmp4343-1");
    for (const auto& t : {stale, fresh}) {
        fs::create_directories(t);
        fs::copy_file(entry / "image.exr", t / "image.exr");
    }
    age(stale, 2.0); // a killed run, two hours ago
    const Result r = s.cache_verb("prune");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(stale));
    EXPECT_TRUE(fs::exists(fresh)); // may be a run writing right now
    EXPECT_TRUE(fs::exists(entry));
    EXPECT_NE(r.err.find("left by a killed run"), std::string::npos) << r.err;
}

TEST(CacheVerb, PruneOlderThanAndAll) {
    Scratch s;
    const fs::path old = s.store("povray", "a"), recent = s.store("povray", "b");
    age(old / "provenance.json", 24.0 * 3);
    Result r = s.cache_verb("prune --older-than 2");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(old));
    EXPECT_TRUE(fs::exists(recent));
    r = s.cache_verb("prune --all");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(recent));
    EXPECT_TRUE(fs::exists(s.cache() / "CACHEDIR.TAG")); // still a cache, now empty
    EXPECT_EQ(s.cache_verb("verify").code, 0);
}

TEST(CacheVerb, RefusesAFolderThatIsNotACache) {
    Scratch s;
    // A home folder given as the cache by mistake: dot files and folders of the user's.
    fs::create_directories(s / "home/Documents");
    spit(s / "home/.bashrc", "mine");
    spit(s / "home/Documents/letter.txt", "mine");
    for (const char* verb : {"verify", "prune --all"}) {
        const Result r = s.crosslight(std::string("--cache home cache ") + verb);
        EXPECT_EQ(r.code, 2) << verb << ": " << r.err;
        EXPECT_NE(r.err.find("does not look like a crosslight cache"), std::string::npos) << r.err;
    }
    EXPECT_TRUE(fs::exists(s / "home/.bashrc"));
    EXPECT_TRUE(fs::exists(s / "home/Documents/letter.txt"));
    // An empty folder, or none, is an empty cache.
    fs::create_directories(s / "empty");
    EXPECT_EQ(s.crosslight("--cache empty cache prune").code, 0);
    EXPECT_EQ(s.crosslight("--cache absent cache verify").code, 0);
    EXPECT_FALSE(fs::exists(s / "absent"));
}

TEST(CacheVerb, BadCommandLinesAreExitTwo) {
    Scratch s;
    EXPECT_EQ(s.crosslight("--no-cache cache verify").code, 2);
    EXPECT_EQ(s.cache_verb("prune --all --bad").code, 2);
    EXPECT_EQ(s.cache_verb("prune --older-than -1").code, 2);
    EXPECT_EQ(s.cache_verb("").code, 2);
}
