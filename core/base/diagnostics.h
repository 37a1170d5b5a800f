#pragma once
/// Diagnostics: where a problem is (SourceLoc), what it is (Diagnostic), and the value-or-error
/// return type (Expected) used for every failure that bad input or the outside world can cause.
/// Broken invariants are CHECKs (check.h), not diagnostics.

#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace cl {

/// A position in a source file. line and col are 1-based; 0 means "unknown".
struct SourceLoc {
    std::string file;
    int line = 0;
    int col = 0;

    bool known() const { return line > 0; }
};

/// What kind of failure: decides the CLI exit code (ARCHITECTURE.md "Command line").
enum class ErrorKind {
    bad_input, ///< scene, image or command line is wrong: exit 2
    tool,      ///< an external tool crashed, hung or is missing: exit 3
    io,        ///< reading or writing a file failed: exit 2
};

struct Diagnostic {
    ErrorKind kind = ErrorKind::bad_input;
    SourceLoc loc;
    std::string message;
    std::vector<std::string> notes; ///< extra lines printed after the caret

    /// "file:line:col: error: message", then the source line and a caret under the column
    /// when the file can be read, then the notes.
    std::string format() const;
};

/// Exit code for a diagnostic kind.
int exit_code(ErrorKind kind);

Diagnostic make_error(SourceLoc loc, std::string message, ErrorKind kind = ErrorKind::bad_input);
Diagnostic io_error(std::string path, std::string message);

/// A value or the Diagnostic that explains why there is none. (std::expected is C++23.)
template <class T> class [[nodiscard]] Expected {
  public:
    Expected(T value) : m_v(std::in_place_index<0>, std::move(value)) {}
    Expected(Diagnostic error) : m_v(std::in_place_index<1>, std::move(error)) {}

    bool has_value() const { return m_v.index() == 0; }
    explicit operator bool() const { return has_value(); }
    T& value() & { return std::get<0>(m_v); }
    const T& value() const& { return std::get<0>(m_v); }
    T&& value() && { return std::get<0>(std::move(m_v)); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }
    const Diagnostic& error() const { return std::get<1>(m_v); }

  private:
    std::variant<T, Diagnostic> m_v;
};

/// Expected<void>: success or a Diagnostic.
struct Ok {};
using Status = Expected<Ok>;

} // namespace cl
