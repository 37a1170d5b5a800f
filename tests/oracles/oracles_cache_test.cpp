// The reference cache must not lie: an entry whose files are not the ones it stored (a valid
// EXR three times brighter swapped in, a truncated image, a missing provenance.json, an entry
// from before the hashes) is a miss said on stderr, and the fresh render replaces it, so the
// next run is a true hit with the right image. End to end with POV-Ray (~0.8 s a render; the
// analytic oracle does not go through the cache), then the same cases on ReferenceCache itself
// with synthetic references (no tool), and readers racing writers.

#include "core/image/image_io.h"
#include "oracles/common/cache.h"
#include "tests/cli/scratch.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

const fs::path k_source = CL_SOURCE_DIR;

using cl::cli_test::slurp;

void spit(const fs::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

using RunResult = cl::cli_test::Result;

nlohmann::json json_of(const RunResult& r) {
    return nlohmann::json::parse(r.out, nullptr, false);
}

/// The CLI tests' scratch folder: crosslight runs in it with the cache at ./.cache.
struct Scratch : cl::cli_test::Scratch {
    fs::path cache() const { return dir() / ".cache"; }
    /// `crosslight reference` of a calibration scene with POV-Ray, written to `out`.
    RunResult povray(const std::string& scene, const std::string& out,
                     const std::string& extra = "") const {
        return crosslight("reference '" +
                          (k_source / "scenes/calibration" / (scene + ".toml")).string() +
                          "' --oracle povray -o " + out + " --json " + extra);
    }
    cl::Image image(const std::string& file) const {
        auto img = cl::read_image((dir() / file).string());
        EXPECT_TRUE(img) << file;
        return img ? *img : cl::Image{};
    }
};

/// The entry folders (named by their key) of one oracle.
std::vector<fs::path> entries(const fs::path& cache, const std::string& oracle) {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(cache / oracle, ec))
        if (e.path().filename().string()[0] != '.') out.push_back(e.path());
    return out;
}

/// Everything starting with '.' in an oracle folder: temporaries and swapped-out entries.
std::vector<fs::path> leftovers(const fs::path& cache, const std::string& oracle) {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(cache / oracle, ec))
        if (e.path().filename().string()[0] == '.') out.push_back(e.path());
    return out;
}

/// Replaces an EXR by a valid EXR with every value times `gain`.
void brighten(const fs::path& exr, float gain) {
    auto img = cl::read_image(exr.string());
    ASSERT_TRUE(img) << exr;
    for (float& v : img->data())
        v *= gain;
    ASSERT_TRUE(cl::write_image(exr.string(), *img));
}

/// The one POV-Ray entry of a scratch cache, after a first (miss) render into a.exr.
fs::path first_entry(const Scratch& s, const std::string& scene = "lambert-point") {
    const RunResult r = s.povray(scene, "a.exr");
    EXPECT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(json_of(r).value("cache_hit", true));
    const auto e = entries(s.cache(), "povray");
    EXPECT_EQ(e.size(), 1u);
    return e.empty() ? fs::path() : e[0];
}

/// After a run that found the entry bad: the next run is a true hit with a.exr's pixels.
void expect_repaired(const Scratch& s) {
    const RunResult r = s.povray("lambert-point", "hit.exr");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_TRUE(json_of(r).value("cache_hit", false)) << r.err;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
    EXPECT_EQ(s.image("hit.exr").data(), s.image("a.exr").data());
    EXPECT_TRUE(leftovers(s.cache(), "povray").empty());
}

} // namespace

// ---- end to end, POV-Ray ---------------------------------------------------------------------

TEST(CacheIntegrity, BrighterImageSwappedInIsAWarnedMissAndTheEntryIsRepaired) {
    Scratch s;
    const fs::path entry = first_entry(s);
    ASSERT_FALSE(entry.empty());
    brighten(entry / "image.exr", 3.0f);
    const RunResult r = s.povray("lambert-point", "b.exr");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(json_of(r).value("cache_hit", true)) << "the brighter image was served";
    EXPECT_NE(r.err.find("warning: reference cache entry " + entry.string()), std::string::npos)
        << r.err;
    EXPECT_NE(r.err.find("image.exr: does not match provenance.json"), std::string::npos) << r.err;
    EXPECT_EQ(s.image("b.exr").data(), s.image("a.exr").data());
    expect_repaired(s);
}

TEST(CacheIntegrity, RefreshReplacesABadEntry) {
    Scratch s;
    const fs::path entry = first_entry(s);
    ASSERT_FALSE(entry.empty());
    brighten(entry / "image.exr", 3.0f);
    const RunResult r = s.povray("lambert-point", "b.exr", "--refresh");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(json_of(r).value("cache_hit", true));
    EXPECT_EQ(s.image("b.exr").data(), s.image("a.exr").data());
    expect_repaired(s);
}

TEST(CacheIntegrity, TruncatedImageIsReportedAndRepaired) {
    Scratch s;
    const fs::path entry = first_entry(s);
    ASSERT_FALSE(entry.empty());
    fs::resize_file(entry / "image.exr", fs::file_size(entry / "image.exr") / 2);
    const RunResult r = s.povray("lambert-point", "b.exr");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(json_of(r).value("cache_hit", true));
    EXPECT_NE(r.err.find("image.exr: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
    expect_repaired(s);
}

TEST(CacheIntegrity, MissingProvenanceIsReportedAndRepaired) {
    Scratch s;
    const fs::path entry = first_entry(s);
    ASSERT_FALSE(entry.empty());
    fs::remove(entry / "provenance.json");
    const RunResult r = s.povray("lambert-point", "b.exr");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_NE(r.err.find("warning: reference cache entry " + entry.string() +
                         ": provenance.json: missing"),
              std::string::npos)
        << r.err;
    expect_repaired(s);
}

TEST(CacheIntegrity, EntryWithoutHashesIsANoteAndReplaced) {
    Scratch s;
    const fs::path entry = first_entry(s);
    ASSERT_FALSE(entry.empty());
    // What the previous version wrote: the same provenance without "files".
    auto j = nlohmann::json::parse(slurp(entry / "provenance.json"));
    j.erase("files");
    spit(entry / "provenance.json", j.dump(2));
    const RunResult r = s.povray("lambert-point", "b.exr");
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(json_of(r).value("cache_hit", true));
    EXPECT_NE(r.err.find("note: reference cache entry " + entry.string() +
                         ": entry predates integrity hashes"),
              std::string::npos)
        << r.err;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err; // a note, not a warning
    expect_repaired(s);
}

TEST(CacheIntegrity, VerifyFailsOnTheBrighterEntryAndPruneBadRemovesOnlyIt) {
    Scratch s;
    const fs::path bad = first_entry(s, "lambert-point");
    ASSERT_EQ(s.povray("lambert-directional", "d.exr").code, 0);
    ASSERT_EQ(entries(s.cache(), "povray").size(), 2u);
    fs::path good;
    for (const auto& e : entries(s.cache(), "povray"))
        if (e != bad) good = e;
    EXPECT_EQ(s.crosslight("cache verify").code, 0);
    brighten(bad / "image.exr", 3.0f);

    const RunResult v = s.crosslight("cache verify");
    EXPECT_EQ(v.code, 1) << v.err;
    EXPECT_NE(v.err.find("bad povray/" + bad.filename().string() +
                         ": image.exr: does not match provenance.json"),
              std::string::npos)
        << v.err;
    EXPECT_EQ(v.err.find(good.filename().string()), std::string::npos) << v.err;

    const RunResult p = s.crosslight("cache prune --bad");
    EXPECT_EQ(p.code, 0) << p.err;
    EXPECT_NE(p.err.find("removed povray/" + bad.filename().string()), std::string::npos) << p.err;
    EXPECT_FALSE(fs::exists(bad));
    EXPECT_TRUE(fs::exists(good / "image.exr"));
    EXPECT_EQ(s.crosslight("cache verify").code, 0);
    // The good entry is still a hit.
    const RunResult hit = s.povray("lambert-directional", "d2.exr");
    EXPECT_TRUE(json_of(hit).value("cache_hit", false)) << hit.err;
}

// ---- ReferenceCache on synthetic references (no tool) -----------------------------------------

namespace {

/// A reference with every kind of file an entry holds; `value` makes two of them differ.
cl::Reference synthetic(float value) {
    cl::Reference r;
    r.image = cl::Image(16, 8, 3, value);
    r.mask = cl::Image(16, 8, 1, 1.0f);
    r.second_seed = cl::Image(16, 8, 3, value + 0.5f);
    r.aovs["depth"] = cl::Image(16, 8, 1, 2.0f * value);
    r.aovs["shadow:key"] = cl::Image(16, 8, 1, 0.25f);
    r.provenance.tool = "synthetic";
    r.provenance.version = "1";
    r.provenance.settings = {{"value", std::to_string(value)}};
    r.provenance.seed = 7;
    r.provenance.samples = 4;
    r.provenance.input_hash = "input";
    r.provenance.wall_seconds = 0.5;
    return r;
}

const std::string k_key = cl::reference_key("input", "1", {{"synthetic", "yes"}});

/// load() with its stderr.
std::pair<std::optional<cl::Reference>, std::string>
load_capturing(const cl::ReferenceCache& cache) {
    ::testing::internal::CaptureStderr();
    auto r = cache.load("synthetic", k_key);
    return {std::move(r), ::testing::internal::GetCapturedStderr()};
}

} // namespace

TEST(ReferenceCacheIntegrity, RoundTripOfEveryFileKindIsAGoodEntry) {
    Scratch s;
    const cl::ReferenceCache cache(s.cache());
    ASSERT_TRUE(cache.store("synthetic", k_key, synthetic(1.0f)));
    EXPECT_TRUE(cl::check_cache_entry(cache.entry("synthetic", k_key)).good());
    const auto [hit, err] = load_capturing(cache);
    ASSERT_TRUE(hit);
    EXPECT_TRUE(err.empty()) << err;
    EXPECT_TRUE(hit->provenance.cache_hit);
    EXPECT_EQ(hit->image.data(), synthetic(1.0f).image.data());
    EXPECT_EQ(hit->second_seed->data(), synthetic(1.0f).second_seed->data());
    EXPECT_EQ(hit->aovs.at("shadow:key").data(), synthetic(1.0f).aovs.at("shadow:key").data());
    const auto j =
        nlohmann::json::parse(slurp(cache.entry("synthetic", k_key) / "provenance.json"));
    EXPECT_EQ(j["files"].size(), 5u) << j.dump(2);
    EXPECT_TRUE(fs::exists(s.cache() / "CACHEDIR.TAG"));
}

/// Each way an entry can be wrong, what load() says about it.
struct Hostile {
    const char* name;
    std::function<void(const fs::path& entry)> damage;
    const char* reason; ///< in the warning
    /// The damage is something crosslight does not write (a stray file, a folder, a link): the
    /// replaced entry is left aside rather than deleted with it.
    bool leaves_aside = false;
};

TEST(ReferenceCacheIntegrity, EveryHostileEntryIsAWarnedMissAndStoreRepairsIt) {
    auto edit_provenance = [](std::function<void(nlohmann::json&)> f) {
        return [f](const fs::path& e) {
            auto j = nlohmann::json::parse(slurp(e / "provenance.json"));
            f(j);
            spit(e / "provenance.json", j.dump(2));
        };
    };
    const std::vector<Hostile> cases{
        {"brighter image", [](const fs::path& e) { brighten(e / "image.exr", 3.0f); },
         "image.exr: does not match provenance.json"},
        {"brighter second seed", [](const fs::path& e) { brighten(e / "second_seed.exr", 3.0f); },
         "second_seed.exr: does not match provenance.json"},
        {"seeds swapped",
         [](const fs::path& e) {
             fs::rename(e / "image.exr", e / "x");
             fs::rename(e / "second_seed.exr", e / "image.exr");
             fs::rename(e / "x", e / "second_seed.exr");
         },
         "image.exr: "},
        {"one byte flipped",
         [](const fs::path& e) {
             std::fstream f(e / "image.exr", std::ios::in | std::ios::out | std::ios::binary);
             f.seekg(100);
             const char c = char(f.get() ^ 0x01);
             f.seekp(100);
             f.put(c);
         },
         "image.exr: does not match provenance.json (SHA-256 differs"},
        {"truncated aov", [](const fs::path& e) { fs::resize_file(e / "aov_depth.exr", 10); },
         "aov_depth.exr: does not match provenance.json (10 bytes"},
        {"empty image", [](const fs::path& e) { fs::resize_file(e / "image.exr", 0); },
         "image.exr: does not match provenance.json (0 bytes"},
        {"listed file missing", [](const fs::path& e) { fs::remove(e / "mask.exr"); },
         "mask.exr: missing"},
        {"unlisted file", [](const fs::path& e) { spit(e / "aov_extra.exr", "x"); },
         "aov_extra.exr: not listed"},
        {"stray file", [](const fs::path& e) { spit(e / "notes.txt", "x"); },
         "notes.txt: not listed", true},
        {"image is a folder",
         [](const fs::path& e) {
             fs::remove(e / "image.exr");
             fs::create_directory(e / "image.exr");
         },
         "image.exr: not a regular file", true},
        {"image is a symlink",
         [](const fs::path& e) {
             fs::rename(e / "image.exr", e.parent_path() / "elsewhere.exr");
             fs::create_symlink(e.parent_path() / "elsewhere.exr", e / "image.exr");
         },
         "image.exr: not a regular file", true},
        {"provenance missing", [](const fs::path& e) { fs::remove(e / "provenance.json"); },
         "provenance.json: missing"},
        {"provenance not JSON",
         [](const fs::path& e) { spit(e / "provenance.json", "{\"key\": "); }, "not valid JSON"},
        {"provenance an array", [](const fs::path& e) { spit(e / "provenance.json", "[]"); },
         "not a JSON object"},
        {"key of another entry",
         edit_provenance([](nlohmann::json& j) { j["key"] = std::string(64, 'a'); }),
         "is not the folder's name"},
        {"no key", edit_provenance([](nlohmann::json& j) { j.erase("key"); }),
         "provenance.json: no key"},
        {"hash edited", edit_provenance([](nlohmann::json& j) {
             j["files"]["mask.exr"]["sha256"] = std::string(64, '0');
         }),
         "mask.exr: does not match provenance.json (SHA-256 differs"},
        {"file outside the entry listed", edit_provenance([](nlohmann::json& j) {
             j["files"]["../../x.exr"] = {{"sha256", std::string(64, '0')}, {"bytes", 1}};
         }),
         "not a cache file name"},
        {"image not listed",
         edit_provenance([](nlohmann::json& j) { j["files"].erase("image.exr"); }),
         "lists no image.exr"},
        {"missing field", edit_provenance([](nlohmann::json& j) { j.erase("version"); }),
         "provenance.json: "},
        {"legacy", edit_provenance([](nlohmann::json& j) { j.erase("files"); }),
         "note: reference cache entry"},
    };
    for (const Hostile& h : cases) {
        SCOPED_TRACE(h.name);
        Scratch s;
        const cl::ReferenceCache cache(s.cache());
        ASSERT_TRUE(cache.store("synthetic", k_key, synthetic(1.0f)));
        const fs::path entry = cache.entry("synthetic", k_key);
        h.damage(entry);
        EXPECT_FALSE(cl::check_cache_entry(entry).good());
        const auto [miss, err] = load_capturing(cache);
        EXPECT_FALSE(miss);
        EXPECT_NE(err.find("reference cache entry " + entry.string()), std::string::npos) << err;
        EXPECT_NE(err.find(h.reason), std::string::npos) << err;
        EXPECT_EQ(std::count(err.begin(), err.end(), '\n'), 1) << err; // one line
        // The fresh render replaces it whole.
        ASSERT_TRUE(cache.store("synthetic", k_key, synthetic(1.0f)));
        EXPECT_TRUE(cl::check_cache_entry(entry).good()) << cl::check_cache_entry(entry).reason;
        const auto [hit, quiet] = load_capturing(cache);
        ASSERT_TRUE(hit);
        EXPECT_TRUE(quiet.empty()) << quiet;
        EXPECT_EQ(hit->image.data(), synthetic(1.0f).image.data());
        EXPECT_EQ(leftovers(s.cache(), "synthetic").size(), h.leaves_aside ? 1u : 0u);
    }
}

TEST(ReferenceCacheIntegrity, StoreReplacesAGoodEntryWhole) {
    Scratch s;
    const cl::ReferenceCache cache(s.cache());
    ASSERT_TRUE(cache.store("synthetic", k_key, synthetic(1.0f)));
    cl::Reference other = synthetic(2.0f);
    other.aovs.erase("depth"); // the new entry has fewer files: none of the old may survive
    ASSERT_TRUE(cache.store("synthetic", k_key, other));
    const auto [hit, err] = load_capturing(cache);
    ASSERT_TRUE(hit) << err;
    EXPECT_EQ(hit->image.data(), other.image.data());
    EXPECT_EQ(hit->aovs.count("depth"), 0u);
    EXPECT_TRUE(leftovers(s.cache(), "synthetic").empty());
}

TEST(ReferenceCacheIntegrity, ReadersRacingWritersSeeAWholeEntryOrNone) {
    Scratch s;
    const cl::ReferenceCache cache(s.cache());
    const cl::Reference a = synthetic(1.0f), b = synthetic(2.0f);
    ASSERT_TRUE(cache.store("synthetic", k_key, a));
    std::atomic<bool> stop{false};
    std::atomic<int> stores{0};
    // Two writers replacing the entry with a or b, as --refresh runs would.
    std::vector<std::thread> writers;
    for (int w = 0; w < 2; ++w)
        writers.emplace_back([&, w] {
            for (int i = 0; !stop; ++i) {
                EXPECT_TRUE(cache.store("synthetic", k_key, (i + w) % 2 ? a : b));
                ++stores;
            }
        });
    ::testing::internal::CaptureStderr();
    int hits = 0, misses = 0, mixed = 0;
    // Loads until 150 swaps have happened under them (each store is a few ms); 300 at least.
    // The time cap only keeps a stuck writer from hanging the test.
    const auto start = std::chrono::steady_clock::now();
    for (int i = 0; (i < 300 || stores < 150) &&
                    std::chrono::steady_clock::now() - start < std::chrono::seconds(60);
         ++i) {
        const auto r = cache.load("synthetic", k_key);
        if (!r) {
            ++misses;
            continue;
        }
        ++hits;
        const bool is_a = r->image.data() == a.image.data() &&
                          r->second_seed->data() == a.second_seed->data() &&
                          r->aovs.at("depth").data() == a.aovs.at("depth").data() &&
                          r->provenance.settings == a.provenance.settings;
        const bool is_b = r->image.data() == b.image.data() &&
                          r->second_seed->data() == b.second_seed->data() &&
                          r->aovs.at("depth").data() == b.aovs.at("depth").data() &&
                          r->provenance.settings == b.provenance.settings;
        if (!is_a && !is_b) {
            ++mixed;
            auto which = [&](const std::vector<float>& v, const std::vector<float>& va,
                             const std::vector<float>& vb) {
                return v == va ? 'a' : v == vb ? 'b' : '?';
            };
            std::printf("mixed: image %c second %c depth %c settings %s mask %zu\n",
                        which(r->image.data(), a.image.data(), b.image.data()),
                        which(r->second_seed->data(), a.second_seed->data(), b.second_seed->data()),
                        which(r->aovs.at("depth").data(), a.aovs.at("depth").data(),
                              b.aovs.at("depth").data()),
                        r->provenance.settings.at("value").c_str(), r->mask.data().size());
        }
    }
    stop = true;
    for (auto& t : writers)
        t.join();
    const std::string err = ::testing::internal::GetCapturedStderr();
    EXPECT_EQ(mixed, 0);
    EXPECT_GT(hits, 0);
    EXPECT_GE(stores.load(), 150) << "the writers did not overlap the readers";
    EXPECT_TRUE(err.empty()) << err; // never a "damaged" warning for an entry being replaced
    EXPECT_TRUE(cl::check_cache_entry(cache.entry("synthetic", k_key)).good());
    EXPECT_TRUE(leftovers(s.cache(), "synthetic").empty());
    std::printf("racing: %d hits, %d misses while %d stores\n", hits, misses, stores.load());
}
