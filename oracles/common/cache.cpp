#include "oracles/common/cache.h"

#include "core/base/hash.h"
#include "core/image/image_io.h"
#include "oracles/common/process.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sys/stat.h>
#include <unistd.h>

namespace cl {

namespace fs = std::filesystem;
using nlohmann::json;

std::string reference_key(const std::string& exported_input, const std::string& tool_version,
                          const std::map<std::string, std::string>& settings) {
    Sha256 h;
    // Length-prefixed fields: no two different (input, version, settings) give the same bytes.
    auto field = [&](const std::string& s) {
        h.update(fmt::format("{}:", s.size()));
        h.update(s);
    };
    field(exported_input);
    field(tool_version);
    for (const auto& [k, v] : settings) {
        field(k);
        field(v);
    }
    return h.hex_digest();
}

namespace {

constexpr const char* k_provenance = "provenance.json";
constexpr const char* k_tag = "CACHEDIR.TAG";
// The Cache Directory Tagging signature: backup tools skip a folder holding a file that starts
// with it. The second line says the tag is ours (another tool's tag does not make a root ours).
constexpr const char* k_tag_signature = "Signature: 8a477f597d28d172789f06886806bc55";
constexpr const char* k_tag_text =
    "Signature: 8a477f597d28d172789f06886806bc55\n"
    "# This file is a cache directory tag created by crosslight: its reference cache.\n";
// The largest provenance.json read: the tool's log is the only large field (a Blender log is
// ~100 KB); more than this is not a file we wrote, and parsing it would only cost memory.
constexpr uintmax_t k_max_provenance_bytes = 16u << 20;

bool is_hex64(const std::string& s) {
    return s.size() == 64 && s.find_first_not_of("0123456789abcdef") == std::string::npos;
}

/// "aov_" + the AOV's file name (store() allows [a-z0-9_-], ':' written as '@') + ".exr".
bool is_aov_file_name(const std::string& name) {
    if (name.size() <= 8 || name.rfind("aov_", 0) != 0 || name.substr(name.size() - 4) != ".exr")
        return false;
    return name.substr(4, name.size() - 8)
               .find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-@") == std::string::npos;
}

/// An image file name store() writes (and so the only names provenance.json may list).
bool is_entry_file_name(const std::string& name) {
    return name == "image.exr" || name == "mask.exr" || name == "second_seed.exr" ||
           is_aov_file_name(name);
}

bool is_our_file_name(const std::string& name) {
    return name == k_provenance || is_entry_file_name(name);
}

/// ".KEY.tmp...": store()'s folder while writing, and the old entry it swaps out.
bool is_temporary_name(const std::string& name) {
    return name.size() > 69 && name[0] == '.' && is_hex64(name.substr(1, 64)) &&
           name.compare(65, 4, ".tmp") == 0;
}

Expected<std::string> file_sha256(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    if (!f) return io_error(p.string(), fmt::format("cannot read: {}", std::strerror(errno)));
    Sha256 h;
    std::string buf(size_t(1) << 20, '\0'); // 1 MiB reads: few syscalls, little memory
    while (f) {
        f.read(buf.data(), std::streamsize(buf.size()));
        h.update(std::string_view(buf.data(), size_t(f.gcount())));
    }
    if (f.bad()) return io_error(p.string(), fmt::format("read failed: {}", std::strerror(errno)));
    return h.hex_digest();
}

Diagnostic entry_error(std::string reason) {
    return make_error(SourceLoc{}, std::move(reason), ErrorKind::io);
}

/// provenance.json of an entry folder as a JSON object; the error message is the reason.
Expected<json> read_provenance(const fs::path& dir) {
    const fs::path p = dir / k_provenance;
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (!fs::exists(st)) return entry_error("provenance.json: missing");
    if (!fs::is_regular_file(st)) return entry_error("provenance.json: not a regular file");
    if (fs::file_size(p, ec) > k_max_provenance_bytes)
        return entry_error("provenance.json: too large to be ours");
    std::ifstream f(p, std::ios::binary);
    if (!f)
        return entry_error(fmt::format("provenance.json: cannot read: {}", std::strerror(errno)));
    try {
        json j = json::parse(f);
        if (!j.is_object()) return entry_error("provenance.json: not a JSON object");
        return j;
    } catch (const json::exception& e) {
        return entry_error(fmt::format("provenance.json: not valid JSON ({})", e.what()));
    }
}

bool has_our_provenance(const fs::path& dir) {
    Expected<json> j = read_provenance(dir);
    return j && j->contains("key") && (*j)["key"].is_string();
}

struct FileRecord {
    std::string sha256;
    uint64_t bytes = 0;
};

/// provenance.json's "files": name -> {sha256, bytes}, names limited to what store() writes
/// (so a listed "../x" cannot reach outside the entry).
Expected<std::map<std::string, FileRecord>> listed_files(const json& j) {
    const json& files = j.at("files");
    if (!files.is_object()) return entry_error("provenance.json: \"files\" is not an object");
    std::map<std::string, FileRecord> out;
    for (const auto& [name, v] : files.items()) {
        if (!is_entry_file_name(name))
            return entry_error(
                fmt::format("provenance.json: lists '{}', not a cache file name", name));
        if (!v.is_object() || !v.contains("sha256") || !v["sha256"].is_string() ||
            !is_hex64(v["sha256"]) || !v.contains("bytes") || !v["bytes"].is_number_unsigned())
            return entry_error(
                fmt::format("provenance.json: the record of {} is not {{sha256, bytes}}", name));
        out[name] = FileRecord{v["sha256"], v["bytes"]};
    }
    if (!out.count("image.exr")) return entry_error("provenance.json: lists no image.exr");
    return out;
}

/// Every file in the folder is listed (nothing added, nothing left over from another entry).
Status nothing_unlisted(const fs::path& dir, const std::map<std::string, FileRecord>& files) {
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(dir, ec)) {
        const std::string name = f.path().filename().string();
        if (name != k_provenance && !files.count(name))
            return entry_error(fmt::format("{}: not listed in provenance.json", name));
    }
    if (ec) return entry_error(fmt::format("cannot list the folder: {}", ec.message()));
    return Ok{};
}

/// The file has the listed size and SHA-256.
Status matches_record(const fs::path& dir, const std::string& name, const FileRecord& rec) {
    const fs::path p = dir / name;
    std::error_code ec;
    const fs::file_status st = fs::symlink_status(p, ec);
    if (!fs::exists(st))
        return entry_error(fmt::format("{}: missing (listed in provenance.json)", name));
    if (!fs::is_regular_file(st)) return entry_error(fmt::format("{}: not a regular file", name));
    const uintmax_t size = fs::file_size(p, ec);
    if (ec) return entry_error(fmt::format("{}: {}", name, ec.message()));
    // The size first: a truncated file is said as such, without reading it.
    if (size != rec.bytes)
        return entry_error(fmt::format(
            "{}: does not match provenance.json ({} bytes, {} listed: truncated or replaced)", name,
            size, rec.bytes));
    Expected<std::string> h = file_sha256(p);
    if (!h) return entry_error(fmt::format("{}: {}", name, h.error().message));
    if (*h != rec.sha256)
        return entry_error(fmt::format(
            "{}: does not match provenance.json (SHA-256 differs: modified or damaged)", name));
    return Ok{};
}

Provenance provenance_of(const json& j) {
    Provenance p;
    p.tool = j.at("tool");
    p.version = j.at("version");
    p.settings = j.at("settings").get<std::map<std::string, std::string>>();
    p.seed = j.at("seed");
    p.samples = j.at("samples");
    p.input_hash = j.at("input_hash");
    p.wall_seconds = j.at("wall_seconds");
    p.render_seconds = j.value("render_seconds", 0.0); // entries of earlier versions have none
    p.log = j.value("log", "");
    p.cache_hit = true;
    return p;
}

/// check_cache_entry() plus the parsed provenance for load().
EntryCheck check_entry(const fs::path& dir, json* provenance) {
    auto bad = [](std::string reason) {
        return EntryCheck{EntryCheck::State::bad, std::move(reason)};
    };
    Expected<json> j = read_provenance(dir);
    if (!j) return bad(j.error().message);
    if (!j->contains("key") || !(*j)["key"].is_string()) return bad("provenance.json: no key");
    if ((*j)["key"] != dir.filename().string())
        return bad(fmt::format("provenance.json: key {} is not the folder's name",
                               (*j)["key"].get<std::string>()));
    if (!j->contains("files"))
        return EntryCheck{EntryCheck::State::legacy, "entry predates integrity hashes"};
    auto files = listed_files(*j);
    if (!files) return bad(files.error().message);
    try {
        (void)provenance_of(*j);
    } catch (const json::exception& e) {
        return bad(fmt::format("provenance.json: {}", e.what()));
    }
    if (Status s = nothing_unlisted(dir, *files); !s) return bad(s.error().message);
    for (const auto& [name, rec] : *files)
        if (Status s = matches_record(dir, name, rec); !s) return bad(s.error().message);
    if (provenance) *provenance = std::move(*j);
    return EntryCheck{EntryCheck::State::good, ""};
}

/// The images of a checked entry; the error message is the reason it cannot be used.
Expected<Reference> decode_entry(const fs::path& dir, const json& j) {
    Reference ref;
    try {
        ref.provenance = provenance_of(j);
    } catch (const json::exception& e) {
        return entry_error(fmt::format("provenance.json: {}", e.what()));
    }
    for (const auto& file : j.at("files").items()) {
        const std::string& name = file.key();
        Expected<Image> img = read_image((dir / name).string());
        if (!img)
            return entry_error(fmt::format("{}: does not decode ({})", name, img.error().message));
        if (name == "image.exr")
            ref.image = std::move(*img);
        else if (name == "mask.exr")
            ref.mask = std::move(*img);
        else if (name == "second_seed.exr")
            ref.second_seed = std::move(*img);
        else {
            std::string aov = name.substr(4, name.size() - 8);
            std::replace(aov.begin(), aov.end(), '@',
                         ':'); // "shadow@key" is the file of "shadow:key"
            ref.aovs[aov] = std::move(*img);
        }
    }
    return ref;
}

void warn_unusable(const fs::path& dir, const EntryCheck& c) {
    std::error_code ec;
    const fs::path where = fs::absolute(dir, ec); // a CI log names the folder to look at
    std::fprintf(stderr,
                 "%s: reference cache entry %s: %s; not used: rendering anew to replace it\n",
                 c.state == EntryCheck::State::legacy ? "note" : "warning",
                 (ec ? dir : where).c_str(), c.reason.c_str());
}

/// Writes the images of `ref` into `dir`; returns the file names written.
Expected<std::vector<std::string>> write_entry_images(const fs::path& dir, const Reference& ref) {
    std::vector<std::pair<std::string, const Image*>> images{{"image.exr", &ref.image}};
    if (!ref.mask.empty()) images.emplace_back("mask.exr", &ref.mask);
    if (ref.second_seed) images.emplace_back("second_seed.exr", &*ref.second_seed);
    for (const auto& [aov, image] : ref.aovs) {
        // The name becomes a file name: only [a-z0-9_-] and ':' (no path separators, no dots);
        // ':' (as in "shadow:key") is written as '@', which names never contain.
        if (aov.empty() ||
            aov.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_-:") != std::string::npos)
            return make_error(SourceLoc{}, fmt::format("AOV name '{}' is not [a-z0-9_-:]+", aov));
        std::string file = aov;
        std::replace(file.begin(), file.end(), ':', '@');
        images.emplace_back(fmt::format("aov_{}.exr", file), &image);
    }
    std::vector<std::string> names;
    for (const auto& [name, image] : images) {
        if (Status s = write_image((dir / name).string(), *image); !s) return s.error();
        names.push_back(name);
    }
    return names;
}

/// provenance.json's "files": the size and SHA-256 of each file as written (read back, so the
/// hash is of the bytes on disk).
Expected<json> file_records(const fs::path& dir, const std::vector<std::string>& names) {
    json files = json::object();
    for (const std::string& name : names) {
        Expected<std::string> h = file_sha256(dir / name);
        if (!h) return h.error();
        std::error_code ec;
        const uintmax_t bytes = fs::file_size(dir / name, ec);
        if (ec) return io_error((dir / name).string(), ec.message());
        files[name] = {{"sha256", *h}, {"bytes", bytes}};
    }
    return files;
}

/// The first thing in `dir` that crosslight does not write, described; empty when none.
std::string first_foreign_content(const fs::path& dir) {
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(dir, ec)) {
        const std::string name = f.path().filename().string();
        const fs::file_status st = f.symlink_status(ec);
        if (fs::is_symlink(st)) return name + " (a symbolic link)";
        if (!fs::is_regular_file(st)) return name + " (not a regular file)";
        if (!is_our_file_name(name)) return name;
    }
    if (ec) return fmt::format("(cannot list: {})", ec.message());
    return "";
}

/// Removes the old entry store() swapped out; something crosslight did not write stays.
void discard_old_entry(const fs::path& old) {
    CacheItem item;
    item.kind = CacheItem::Kind::temporary;
    item.path = old;
    item.foreign_content = first_foreign_content(old);
    if (Expected<uint64_t> r = remove_cache_item(item); !r)
        std::fprintf(stderr, "warning: reference cache: left the replaced entry %s: %s\n",
                     old.c_str(), r.error().message.c_str());
}

/// Moves the complete entry `tmp` to `final_dir`, swapping out whatever is there: the old
/// entry is renamed to `aside`, the new one renamed in, the old one removed. Only complete
/// entries are ever renamed to `final_dir`, and a folder once moved away never comes back
/// (load() relies on it to know it read one folder throughout).
Status install_entry(const fs::path& tmp, const fs::path& final_dir, const fs::path& aside) {
    std::error_code ec;
    bool moved_aside = false;
    // Each round fails only when another run swapped the same key at the same moment; four
    // rounds is far more than two racing runs need.
    for (int round = 0; round < 4; ++round) {
        fs::rename(tmp, final_dir, ec); // the common case: nothing there yet
        if (!ec) break;
        if (!moved_aside) {
            fs::rename(final_dir, aside, ec);
            moved_aside = !ec; // failing, another run may have moved it first: the next round tells
            continue;
        }
        // We moved the old entry out and the place is taken again: only a complete entry of
        // another run gets there, as good as ours.
        if (fs::exists(final_dir / k_provenance, ec)) {
            fs::remove_all(tmp, ec);
            break;
        }
    }
    if (moved_aside) discard_old_entry(aside);
    if (fs::exists(tmp, ec))
        return io_error(final_dir.string(), "cannot move the cache entry into place");
    return Ok{};
}

double age_seconds(const fs::path& p) {
    std::error_code ec;
    const auto t = fs::last_write_time(p, ec);
    if (ec) return 0.0;
    return std::chrono::duration<double>(fs::file_time_type::clock::now() - t).count();
}

uint64_t bytes_in(const fs::path& dir) {
    uint64_t total = 0;
    std::error_code ec;
    for (const auto& f : fs::directory_iterator(dir, ec))
        if (f.is_regular_file(ec)) total += f.file_size(ec);
    return total;
}

bool has_our_tag(const fs::path& root) {
    std::ifstream f(root / k_tag);
    std::string first, second;
    return std::getline(f, first) && first == k_tag_signature && std::getline(f, second) &&
           second.find("crosslight") != std::string::npos;
}

/// Tags the root (written whole under a temporary name: racing runs write the same text).
void write_tag(const fs::path& root) {
    const fs::path tmp = root / fmt::format(".{}.tmp{}", k_tag, writer_id());
    {
        std::ofstream f(tmp);
        f << k_tag_text;
        if (!f) return; // the tag is a courtesy to backup tools and to prune; the entry matters
    }
    std::error_code ec;
    fs::rename(tmp, root / k_tag, ec);
    if (ec) fs::remove(tmp, ec);
}

/// Which folder a path names (device and inode), held open so that the inode number cannot be
/// freed and given to a newer folder while we compare: a renamed-in entry is another folder.
class PinnedFolder {
  public:
    explicit PinnedFolder(const fs::path& dir)
        : m_fd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC)) {
        struct stat st {};
        if (m_fd >= 0 && ::fstat(m_fd, &st) == 0) m_id = {st.st_dev, st.st_ino};
    }
    ~PinnedFolder() {
        if (m_fd >= 0) ::close(m_fd);
    }
    PinnedFolder(const PinnedFolder&) = delete;
    PinnedFolder& operator=(const PinnedFolder&) = delete;
    /// False when the path named no folder when pinned.
    bool pinned() const { return m_id.has_value(); }
    /// The path still names the pinned folder.
    bool still_at(const fs::path& dir) const {
        struct stat st {};
        return m_id && ::lstat(dir.c_str(), &st) == 0 && std::pair(st.st_dev, st.st_ino) == *m_id;
    }

  private:
    int m_fd = -1;
    std::optional<std::pair<dev_t, ino_t>> m_id;
};

CacheItem classify(const fs::path& oracle_dir, const fs::directory_entry& f) {
    CacheItem item;
    item.oracle = oracle_dir.filename().string();
    item.name = f.path().filename().string();
    item.path = f.path();
    std::error_code ec;
    const fs::file_status st = f.symlink_status(ec);
    if (!fs::is_directory(st)) {
        item.check.reason = fs::is_symlink(st) ? "a symbolic link, not a crosslight entry"
                                               : "not a crosslight entry";
        return item;
    }
    item.foreign_content = first_foreign_content(item.path);
    item.bytes = bytes_in(item.path);
    if (is_temporary_name(item.name)) {
        item.kind = CacheItem::Kind::temporary;
        item.age_seconds = age_seconds(item.path);
    } else if (is_hex64(item.name) || has_our_provenance(item.path)) {
        item.kind = CacheItem::Kind::entry;
        item.check = check_cache_entry(item.path);
        item.age_seconds = age_seconds(
            fs::exists(item.path / k_provenance) ? item.path / k_provenance : item.path);
    } else {
        item.check.reason = "not a crosslight entry";
    }
    return item;
}

} // namespace

EntryCheck check_cache_entry(const fs::path& dir) {
    return check_entry(dir, nullptr);
}

fs::path ReferenceCache::default_root() {
    if (const char* c = std::getenv("CROSSLIGHT_CACHE"); c && *c) return c;
    if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) return fs::path(x) / "crosslight";
    if (const char* home = std::getenv("HOME"); home && *home)
        return fs::path(home) / ".cache" / "crosslight";
    return fs::temp_directory_path() / "crosslight-cache";
}

std::optional<Reference> ReferenceCache::load(const std::string& oracle,
                                              const std::string& key) const {
    const fs::path dir = entry(oracle, key);
    // A store() of the same key may swap the entry while we read it (renamed aside, then
    // removed): the folder's identity before and after tells, and then the new one is read.
    // Three swaps during one read is a busy key: a miss (render anew) costs only time.
    for (int attempt = 0; attempt < 3; ++attempt) {
        const PinnedFolder pin(dir);
        if (!pin.pinned()) {
            std::error_code ec;
            const fs::file_status st = fs::symlink_status(dir, ec);
            if (!fs::exists(st)) return std::nullopt; // a plain miss
            if (fs::is_directory(st)) continue;       // renamed in just after the open: pin it
            warn_unusable(dir, EntryCheck{EntryCheck::State::bad,
                                          "not a folder (a file or a symbolic link)"});
            return std::nullopt;
        }
        json provenance;
        EntryCheck c = check_entry(dir, &provenance);
        Expected<Reference> ref =
            c.good() ? decode_entry(dir, provenance) : Expected<Reference>(entry_error(c.reason));
        if (!pin.still_at(dir)) continue;
        if (ref) return std::move(*ref);
        if (c.good()) c = EntryCheck{EntryCheck::State::bad, ref.error().message};
        warn_unusable(dir, c);
        return std::nullopt;
    }
    return std::nullopt;
}

Status ReferenceCache::store(const std::string& oracle, const std::string& key,
                             const Reference& ref) const {
    const bool tag = !has_our_tag(m_root) && looks_like_cache();
    const fs::path final_dir = entry(oracle, key);
    // Per host, process and thread: two runs (or two cells of one run) never share a temporary.
    const std::string unique = writer_id();
    const fs::path tmp = m_root / oracle / fmt::format(".{}.tmp{}", key, unique);
    const fs::path aside = m_root / oracle / fmt::format(".{}.tmp{}.old", key, unique);
    std::error_code ec;
    fs::remove_all(tmp, ec); // left by a killed run of a process with our host and pid
    fs::create_directories(tmp, ec);
    if (ec) return io_error(tmp.string(), "cannot create a cache entry: " + ec.message());
    if (tag) write_tag(m_root);
    auto fail = [&](Diagnostic d) {
        fs::remove_all(tmp, ec);
        return Status(std::move(d));
    };
    Expected<std::vector<std::string>> names = write_entry_images(tmp, ref);
    if (!names) return fail(names.error());
    Expected<json> files = file_records(tmp, *names);
    if (!files) return fail(files.error());
    const Provenance& p = ref.provenance;
    json j = provenance_json(p);
    j["render_seconds"] = p.render_seconds;
    j["log"] = p.log;
    j["key"] = key;
    j["files"] = *files;
    {
        std::ofstream f(tmp / k_provenance);
        f << j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
        if (!f) return fail(io_error((tmp / k_provenance).string(), "cannot write"));
    }
    if (Status s = install_entry(tmp, final_dir, aside); !s) return fail(s.error());
    return Ok{};
}

bool ReferenceCache::looks_like_cache() const {
    std::error_code ec;
    const fs::file_status st = fs::status(m_root, ec);
    if (!fs::exists(st)) return true;
    if (!fs::is_directory(st)) return false;
    if (has_our_tag(m_root)) return true;
    bool any_child = false, any_entry = false;
    for (const auto& oracle : fs::directory_iterator(m_root, ec)) {
        any_child = true;
        if (!fs::is_directory(oracle.symlink_status(ec)))
            return false; // e.g. a home folder's dot files
        for (const auto& e : fs::directory_iterator(oracle.path(), ec))
            if (!any_entry && fs::is_directory(e.symlink_status(ec)) &&
                has_our_provenance(e.path()))
                any_entry = true;
    }
    return !any_child || any_entry;
}

Expected<std::vector<CacheItem>> ReferenceCache::scan() const {
    if (!looks_like_cache())
        return make_error(
            SourceLoc{m_root.string(), 0, 0},
            "does not look like a crosslight cache (no CACHEDIR.TAG of ours, and not only oracle "
            "folders holding entries); refusing to touch it");
    std::vector<CacheItem> items;
    std::error_code ec;
    if (!fs::exists(m_root, ec)) return items;
    for (const auto& top : fs::directory_iterator(m_root, ec)) {
        const std::string name = top.path().filename().string();
        if (name == k_tag) continue;
        if (!fs::is_directory(top.symlink_status(ec))) {
            CacheItem item;
            item.name = name;
            item.path = top.path();
            item.check.reason = "not an oracle folder";
            items.push_back(std::move(item));
            continue;
        }
        for (const auto& f : fs::directory_iterator(top.path(), ec))
            items.push_back(classify(top.path(), f));
    }
    if (ec) return io_error(m_root.string(), "cannot list the cache: " + ec.message());
    std::sort(items.begin(), items.end(),
              [](const CacheItem& a, const CacheItem& b) { return a.path < b.path; });
    return items;
}

Expected<uint64_t> remove_cache_item(const CacheItem& item) {
    if (item.kind == CacheItem::Kind::foreign)
        return io_error(item.path.string(), "not a crosslight entry: left alone");
    // Checked again now: files may have appeared since the scan.
    const std::string foreign = first_foreign_content(item.path);
    if (!foreign.empty())
        return io_error(
            item.path.string(),
            fmt::format("holds {}, which crosslight does not write: left alone", foreign));
    std::error_code ec;
    std::vector<std::pair<fs::path, uintmax_t>>
        files; // listed first: removing while listing is unspecified
    for (const auto& f : fs::directory_iterator(item.path, ec))
        files.emplace_back(f.path(), f.file_size(ec));
    if (ec) return io_error(item.path.string(), "cannot list: " + ec.message());
    uint64_t freed = 0;
    for (const auto& [path, size] : files) {
        fs::remove(path, ec);
        if (ec) return io_error(path.string(), "cannot remove: " + ec.message());
        freed += size;
    }
    // remove(), not remove_all(): a file that appeared since the listing makes this fail.
    fs::remove(item.path, ec);
    if (ec) return io_error(item.path.string(), "cannot remove: " + ec.message());
    return freed;
}

std::optional<ReferenceCache> oracle_cache(const OracleConfig& config) {
    if (config.cache_root.empty()) return std::nullopt;
    return ReferenceCache(config.cache_root);
}

std::optional<Reference> cached_reference(const std::optional<ReferenceCache>& cache,
                                          const OracleConfig& config, const std::string& oracle,
                                          const std::string& key) {
    if (!cache || config.refresh) return std::nullopt;
    return cache->load(oracle, key);
}

void store_reference(const std::optional<ReferenceCache>& cache, const std::string& oracle,
                     const std::string& key, Reference& ref) {
    if (!cache) return;
    if (Status s = cache->store(oracle, key, ref); !s)
        ref.provenance.log += "\n[crosslight] cache store failed: " + s.error().message;
}

nlohmann::json provenance_json(const Provenance& p) {
    return {{"tool", p.tool},
            {"version", p.version},
            {"settings", p.settings},
            {"seed", p.seed},
            {"samples", p.samples},
            {"input_hash", p.input_hash},
            {"wall_seconds", p.wall_seconds}};
}

} // namespace cl
