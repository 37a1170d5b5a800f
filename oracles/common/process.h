#pragma once
/// Runs an external tool (POV-Ray, Blender) the way an oracle must: in its own work folder and
/// process group, with a timeout after which the whole group is killed, its output captured to
/// a log, and every way it can go wrong (missing binary, crash, non-zero exit, timeout)
/// reported as a tool Diagnostic (exit code 3) carrying the log's tail.

#include "core/base/diagnostics.h"

#include <filesystem>
#include <string>
#include <vector>

namespace cl {

struct ProcessSpec {
    std::vector<std::string> argv;  ///< argv[0] is looked up on PATH when it has no '/'
    std::filesystem::path work_dir; ///< the child's current folder
    double timeout_seconds = 600.0;
    std::filesystem::path log_file; ///< stdout and stderr, interleaved; default work_dir/tool.log
    std::vector<std::string> env;   ///< extra NAME=VALUE entries for the child's environment
};

struct ProcessResult {
    int exit_code = -1; ///< when exited normally
    int signal = 0;     ///< when killed by a signal
    bool timed_out = false;
    double wall_seconds = 0.0;
    std::string log; ///< the captured output (whole)
};

/// Runs the process to completion. Returns the result when the tool could be started and
/// finished by itself (whatever its exit code); a tool Diagnostic when it could not be found or
/// started, or was killed by the timeout.
Expected<ProcessResult> run_process(const ProcessSpec& spec);

/// A tool Diagnostic for a process that ran but failed (non-zero exit or a signal), with the
/// last lines of its log.
Diagnostic process_failure(const std::string& tool, const ProcessResult& r);

/// The last `lines` lines of a log.
std::string log_tail(const std::string& log, int lines = 20);

/// The version a tool prints for `tool --version`: the first capture group of `pattern` in its
/// output, asked once per process and remembered; empty when the tool is missing or silent.
/// HOME points at a scratch folder so no user configuration is read or created.
std::string tool_version(const std::string& tool, const std::string& pattern);

/// Absolute path of an executable on PATH, or empty.
std::string find_executable(const std::string& name);

/// Interrupts (SIGINT, SIGTERM). Call once, first thing in main, before any thread exists: it
/// blocks both signals in every thread and starts one thread that waits for them. On a signal
/// that thread kills the process group of every tool run_process is running, removes every
/// live TempPath, and exits with 128 + signal. Outputs already in place stay as they were.
void install_interrupt_handling();

/// A name no other writer uses at the same time: host, process and thread. The host matters
/// where several nodes share one folder (shards on shared storage), since they can reuse a pid.
std::string writer_id();

/// A temporary file or folder (a staging folder, a tool's work folder) that an interrupt
/// removes. The guard removes it too when it dies, unless release()d after a rename into place.
class TempPath {
  public:
    explicit TempPath(std::filesystem::path path);
    ~TempPath();
    TempPath(const TempPath&) = delete;
    TempPath& operator=(const TempPath&) = delete;
    const std::filesystem::path& path() const { return m_path; }
    /// Forget it: it is not temporary any more (renamed into place), or already gone.
    void release();

  private:
    std::filesystem::path m_path;
    bool m_owned = true;
};

/// While one is alive an interrupt waits for it to end, so that a group of writes (the history
/// commit and the report swap) happens whole or not at all. May nest (same thread).
class InterruptDeferral {
  public:
    InterruptDeferral();
    ~InterruptDeferral();
    InterruptDeferral(const InterruptDeferral&) = delete;
    InterruptDeferral& operator=(const InterruptDeferral&) = delete;
};

} // namespace cl
