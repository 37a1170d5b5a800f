#pragma once
/// What crosslight writes, and the rules that keep it from destroying what it did not make:
/// output folders (report, study, maps, AOVs) are built beside their target and swapped in
/// whole, and only a missing folder, an empty one, or one crosslight made (it carries
/// k_output_marker) is ever replaced; output files are written through a same-folder temporary
/// and a rename; terminal text is escaped.

#include "core/base/diagnostics.h"
#include "oracles/common/process.h"

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace cl {

/// The file crosslight puts in every folder it makes: such a folder may be replaced whole.
inline constexpr const char* k_output_marker = ".crosslight-report";

/// `s` with control characters (C0 but newline and tab, DEL, C1) and bytes that are not UTF-8
/// as \xNN escapes, so a name or path echoed to a terminal cannot drive it.
std::string terminal_safe(std::string_view s);

/// fputs(terminal_safe(text), stderr).
void print_error(std::string_view text);

/// Prints the diagnostic and returns the exit code of its kind (2 bad input, 3 tool, ...): how
/// a verb ends on an error.
int fail_with(const Diagnostic& d);

/// Whether `s` is well-formed UTF-8 (no overlongs, no surrogates, nothing above U+10FFFF).
bool is_valid_utf8(std::string_view s);

/// Whether `inner` is `outer` or lies inside it, comparing absolute, normalized paths with
/// symbolic links resolved as far as they exist.
bool path_within(const std::filesystem::path& inner, const std::filesystem::path& outer);

/// Whether `out` may become a folder that crosslight replaces whole: it is missing, an empty
/// folder, or a folder it made (the marker; for `validate` also a report of an older crosslight:
/// it holds legacy_names[0] and no entry that is not in `legacy_names`); and it neither is,
/// contains, nor lies inside one of `keep` (inputs, the history file). Else bad input naming
/// the folder.
Status check_output_folder(const std::filesystem::path& out,
                           const std::vector<std::filesystem::path>& keep, const std::string& flag,
                           const std::vector<std::string>& legacy_names = {});

/// Whether `out` may be written as one file: its folder exists, it is not a folder, it is none
/// of `keep`, and it lies inside none of `replaced` (folders this run swaps out). Bad input else.
Status check_output_file(const std::filesystem::path& out,
                         const std::vector<std::filesystem::path>& keep, const std::string& flag,
                         const std::vector<std::filesystem::path>& replaced = {});

/// A folder built as TARGET.tmpPID (with the marker) and swapped in place of TARGET by
/// commit(); removed, by its destructor or by an interrupt, when the run does not get there.
class StagedFolder {
  public:
    /// Creates the staging folder (and TARGET's parent folders). A stale one of a dead run with
    /// the same PID is removed only when it has the marker.
    static Expected<std::unique_ptr<StagedFolder>> create(const std::filesystem::path& target);
    const std::filesystem::path& path() const { return m_staging->path(); }
    /// Replaces TARGET by the staging folder in one rename (an exchange where the filesystem
    /// has it), then removes the previous TARGET. A reader sees the old folder or the new one.
    Status commit();

  private:
    StagedFolder(std::filesystem::path target, std::filesystem::path staging);
    std::filesystem::path m_target;
    std::unique_ptr<TempPath> m_staging;
};

/// Writes `text` to `path` (created or truncated); the error names the file and the OS error.
Status write_text(const std::filesystem::path& path, const std::string& text);

/// Writes `text` to `path` through PATH.tmpPID and a rename; the error names the file and the
/// OS error (a full disk is a failure, not a short file).
Status write_text_atomic(const std::filesystem::path& path, const std::string& text);

/// create_directories with the error naming the folder and the OS error.
Status make_folders(const std::filesystem::path& dir);

} // namespace cl
