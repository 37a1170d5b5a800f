#include "core/base/diagnostics.h"

#include <fmt/format.h>

#include <fstream>

namespace cl {

namespace {

/// Line `line` (1-based) of `file`, without its newline; empty when unreadable.
std::string read_source_line(const std::string& file, int line) {
    std::ifstream in(file, std::ios::binary);
    std::string text;
    for (int i = 1; i <= line && std::getline(in, text); ++i) {
        if (i == line) {
            if (!text.empty() && text.back() == '\r') text.pop_back();
            return text;
        }
    }
    return {};
}

} // namespace

std::string Diagnostic::format() const {
    std::string out;
    if (!loc.file.empty() && loc.known())
        out =
            fmt::format("{}:{}:{}: error: {}\n", loc.file, loc.line, std::max(loc.col, 1), message);
    else if (!loc.file.empty())
        out = fmt::format("{}: error: {}\n", loc.file, message);
    else
        out = fmt::format("error: {}\n", message);
    if (loc.known()) {
        std::string src = read_source_line(loc.file, loc.line);
        if (!src.empty()) {
            // Keep tabs in the caret line so the caret stays under the column in a terminal.
            std::string pad;
            for (int i = 0; i + 1 < loc.col && i < static_cast<int>(src.size()); ++i)
                pad += src[static_cast<size_t>(i)] == '\t' ? '\t' : ' ';
            out += fmt::format("    {}\n    {}^\n", src, pad);
        }
    }
    for (const auto& n : notes)
        out += fmt::format("  note: {}\n", n);
    return out;
}

int exit_code(ErrorKind kind) {
    switch (kind) {
    case ErrorKind::bad_input:
        return 2;
    case ErrorKind::io:
        return 2;
    case ErrorKind::tool:
        return 3;
    }
    return 2;
}

Diagnostic make_error(SourceLoc loc, std::string message, ErrorKind kind) {
    return Diagnostic{kind, std::move(loc), std::move(message), {}};
}

Diagnostic io_error(std::string path, std::string message) {
    return Diagnostic{ErrorKind::io, SourceLoc{std::move(path), 0, 0}, std::move(message), {}};
}

} // namespace cl
