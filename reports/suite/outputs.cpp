#include "reports/suite/outputs.h"

#include "core/base/file_io.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <unistd.h>

namespace cl {

namespace fs = std::filesystem;

namespace {

/// Length of the well-formed UTF-8 sequence starting at s[i] (its code point in `cp`), or 0.
size_t utf8_sequence(std::string_view s, size_t i, uint32_t& cp) {
    const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = b(i);
    size_t n = 0;
    uint32_t min = 0;
    if (c < 0x80) {
        cp = c;
        return 1;
    }
    if ((c & 0xE0) == 0xC0)
        n = 2, cp = c & 0x1F, min = 0x80;
    else if ((c & 0xF0) == 0xE0)
        n = 3, cp = c & 0x0F, min = 0x800;
    else if ((c & 0xF8) == 0xF0)
        n = 4, cp = c & 0x07, min = 0x10000;
    else
        return 0;
    if (i + n > s.size()) return 0;
    for (size_t k = 1; k < n; ++k) {
        if ((b(i + k) & 0xC0) != 0x80) return 0;
        cp = (cp << 6) | (b(i + k) & 0x3F);
    }
    if (cp < min || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
    return n;
}

/// The absolute, normalized spelling of a path, without a trailing separator.
fs::path normalized(const fs::path& p) {
    fs::path n = fs::absolute(p).lexically_normal();
    if (!n.has_filename() && n != n.root_path()) n = n.parent_path();
    return n;
}

/// The path's components with symbolic links resolved as far as the path exists.
std::vector<std::string> components(const fs::path& p) {
    std::error_code ec;
    fs::path r = fs::weakly_canonical(normalized(p), ec);
    if (ec) r = normalized(p);
    std::vector<std::string> parts;
    for (const auto& part : r)
        if (!part.empty()) parts.push_back(part.string());
    return parts;
}

Diagnostic refuse(const std::string& flag, const fs::path& what, const std::string& why) {
    return make_error(SourceLoc{"<command line>", 0, 0},
                      fmt::format("{} '{}': {}", flag, what.string(), why));
}

/// An output of a crosslight older than the marker: it holds the first of the names it writes
/// (results.json for a report) and nothing but those names.
bool is_legacy_output(const fs::path& dir, const std::vector<std::string>& names) {
    std::error_code ec;
    if (names.empty() || !fs::is_regular_file(dir / names.front(), ec)) return false;
    for (auto it = fs::directory_iterator(dir, ec); !ec && it != fs::directory_iterator();
         it.increment(ec))
        if (std::find(names.begin(), names.end(), it->path().filename().string()) == names.end())
            return false;
    return !ec;
}

std::string os_error() {
    return std::strerror(errno);
}

/// Removes a leftover of a dead run with our PID, only when crosslight made it.
Status remove_stale(const fs::path& p) {
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(p, ec))) return Ok{};
    if (!fs::exists(p / k_output_marker, ec))
        return io_error(p.string(), "exists and was not made by crosslight: refusing to remove it");
    fs::remove_all(p, ec);
    if (ec)
        return io_error(p.string(), "cannot remove a leftover of an earlier run: " + ec.message());
    return Ok{};
}

} // namespace

std::string terminal_safe(std::string_view s) {
    std::string out;
    out.reserve(s.size());
    for (size_t i = 0; i < s.size();) {
        uint32_t cp = 0;
        const size_t n = utf8_sequence(s, i, cp);
        const bool control =
            n > 0 && ((cp < 0x20 && cp != '\n' && cp != '\t') || (cp >= 0x7F && cp <= 0x9F));
        if (n == 0 || control) {
            const size_t len = std::max<size_t>(n, 1);
            for (size_t k = 0; k < len; ++k)
                out += fmt::format("\\x{:02x}", static_cast<unsigned char>(s[i + k]));
            i += len;
        } else {
            out.append(s.substr(i, n));
            i += n;
        }
    }
    return out;
}

void print_error(std::string_view text) {
    std::fputs(terminal_safe(text).c_str(), stderr);
}

int fail_with(const Diagnostic& d) {
    print_error(d.format());
    return exit_code(d.kind);
}

bool is_valid_utf8(std::string_view s) {
    for (size_t i = 0; i < s.size();) {
        uint32_t cp = 0;
        const size_t n = utf8_sequence(s, i, cp);
        if (n == 0) return false;
        i += n;
    }
    return true;
}

bool path_within(const fs::path& inner, const fs::path& outer) {
    const auto i = components(inner), o = components(outer);
    return o.size() <= i.size() && std::equal(o.begin(), o.end(), i.begin());
}

Status check_output_folder(const fs::path& out, const std::vector<fs::path>& keep,
                           const std::string& flag, const std::vector<std::string>& legacy_names) {
    if (out.empty() || normalized(out) == normalized(out).root_path())
        return refuse(flag, out, "is not a folder crosslight can replace");
    for (const fs::path& k : keep) {
        const bool inside = path_within(out, k), contains = path_within(k, out);
        if (inside || contains)
            return refuse(flag, out,
                          fmt::format("{} '{}', which this run reads or writes",
                                      inside && contains ? "is"
                                      : contains         ? "contains"
                                                         : "lies inside",
                                      k.string()));
    }
    std::error_code ec;
    const fs::file_status st = fs::status(out, ec);
    if (fs::exists(st)) {
        if (!fs::is_directory(st))
            return refuse(flag, out,
                          "is a file, not a folder: crosslight writes a whole folder there");
        if (!fs::is_empty(out, ec) && !fs::exists(out / k_output_marker, ec) &&
            !is_legacy_output(out, legacy_names))
            return refuse(
                flag, out,
                fmt::format(
                    "is not empty and was not made by crosslight (it has no {}): refusing to "
                    "replace it; choose a new folder or empty this one",
                    k_output_marker));
    }
    return Ok{};
}

Status check_output_file(const fs::path& out, const std::vector<fs::path>& keep,
                         const std::string& flag, const std::vector<fs::path>& replaced) {
    std::error_code ec;
    if (out.empty() || !out.has_filename()) return refuse(flag, out, "is not a file name");
    if (fs::is_directory(out, ec)) return refuse(flag, out, "is a folder, not a file");
    const fs::path parent = normalized(out).parent_path();
    if (!fs::is_directory(parent, ec))
        return refuse(flag, out, fmt::format("its folder '{}' does not exist", parent.string()));
    for (const fs::path& k : keep)
        if (path_within(out, k))
            return refuse(flag, out,
                          fmt::format("would overwrite '{}', which this run reads", k.string()));
    for (const fs::path& r : replaced)
        if (path_within(out, r))
            return refuse(
                flag, out,
                fmt::format("lies inside '{}', which this run replaces whole", r.string()));
    return Ok{};
}

StagedFolder::StagedFolder(fs::path target, fs::path staging)
    : m_target(std::move(target)), m_staging(std::make_unique<TempPath>(std::move(staging))) {}

Expected<std::unique_ptr<StagedFolder>> StagedFolder::create(const fs::path& target) {
    const fs::path t = normalized(target);
    const fs::path staging = t.string() + fmt::format(".tmp{}", ::getpid());
    if (Status s = remove_stale(staging); !s) return s.error();
    if (Status s = make_folders(t.parent_path()); !s) return s.error();
    std::unique_ptr<StagedFolder> folder(
        new StagedFolder(t, staging)); // registered before it exists
    std::error_code ec;
    if (!fs::create_directory(staging, ec) || ec) {
        folder->m_staging->release(); // not ours to remove
        return io_error(staging.string(),
                        "cannot create the staging folder: " +
                            (ec ? ec.message() : std::string("it appeared meanwhile")));
    }
    if (Status s = write_text_atomic(staging / k_output_marker,
                                     "Made by crosslight: it may replace this folder whole.\n");
        !s)
        return s.error();
    return folder;
}

Status StagedFolder::commit() {
    const InterruptDeferral defer; // the two renames of the fallback happen both or neither
    const fs::path staging = m_staging->path();
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(m_target, ec))) {
        fs::rename(staging, m_target, ec);
        if (ec)
            return io_error(m_target.string(),
                            "cannot move the new folder into place: " + ec.message());
        m_staging->release();
        return Ok{};
    }
    if (::renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, m_target.c_str(), RENAME_EXCHANGE) == 0) {
        m_staging.reset(); // the previous folder, now under the staging name, goes
        return Ok{};
    }
    if (errno != EINVAL && errno != ENOSYS)
        return io_error(m_target.string(), "cannot move the new folder into place: " + os_error());
    // A filesystem without the exchange (NFS): move the old one aside, then the new one in.
    const fs::path old = m_target.string() + fmt::format(".old{}", ::getpid());
    if (Status s = remove_stale(old); !s) return s.error();
    fs::rename(m_target, old, ec);
    if (ec)
        return io_error(m_target.string(),
                        "cannot move the previous folder aside: " + ec.message());
    fs::rename(staging, m_target, ec);
    if (ec) {
        std::error_code back;
        fs::rename(old, m_target, back);
        return io_error(m_target.string(),
                        "cannot move the new folder into place: " + ec.message());
    }
    m_staging->release();
    fs::remove_all(old, ec);
    return Ok{};
}

Status write_text(const fs::path& path, const std::string& text) {
    return write_file(path, text);
}

Status write_text_atomic(const fs::path& path, const std::string& text) {
    TempPath tmp(path.string() + fmt::format(".tmp{}", ::getpid()));
    if (Status s = write_text(tmp.path(), text); !s)
        return io_error(path.string(), s.error().message);
    std::error_code ec;
    fs::rename(tmp.path(), path, ec);
    if (ec) return io_error(path.string(), "cannot move into place: " + ec.message());
    tmp.release();
    return Ok{};
}

Status make_folders(const fs::path& dir) {
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) return io_error(dir.string(), "cannot create the folder: " + ec.message());
    return Ok{};
}

} // namespace cl
