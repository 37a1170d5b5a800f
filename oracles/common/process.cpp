#include "oracles/common/process.h"

#include "core/base/timing.h"

#include <fmt/format.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <map>
#include <mutex>
#include <pthread.h>
#include <regex>
#include <set>
#include <sstream>
#include <sys/stat.h>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

extern char** environ;

namespace cl {

namespace fs = std::filesystem;

namespace {

/// What an interrupt must undo: the process groups of the running tools and the temporary
/// paths. One mutex, held across fork() in run_process, so a tool cannot start unseen.
struct Cleanup {
    std::mutex mutex;
    std::set<pid_t> groups;
    std::multiset<std::string> paths;
};

Cleanup& cleanup() {
    static Cleanup c;
    return c;
}

std::recursive_mutex& deferral_mutex() { // recursive: a deferring caller may call one that defers
    static std::recursive_mutex m;
    return m;
}

[[noreturn]] void on_interrupt(int sig) {
    std::lock_guard defer(deferral_mutex()); // a history commit + report swap finishes first
    Cleanup& c = cleanup();
    c.mutex.lock(); // never unlocked: no tool starts and no guard lets go from now on
    for (pid_t g : c.groups)
        ::kill(-g, SIGKILL);
    std::error_code ec;
    for (const auto& p : c.paths)
        fs::remove_all(p, ec);
    std::fprintf(stderr,
                 "\ncrosslight: interrupted by %s: %zu tool process group(s) killed, %zu temporary "
                 "path(s) removed\n",
                 sig == SIGINT    ? "SIGINT"
                 : sig == SIGTERM ? "SIGTERM"
                                  : "a signal",
                 c.groups.size(), c.paths.size());
    std::fflush(stderr);
    // _exit, not exit: the other threads are still running, static destructors must not.
    ::_exit(128 + sig);
}

/// SIGINT and SIGTERM, less one the parent set to ignored (a background job's SIGINT, nohup):
/// a blocked signal is queued even when ignored, so keeping it would undo the parent's choice.
sigset_t interrupt_signals() {
    sigset_t set;
    sigemptyset(&set);
    for (int sig : {SIGINT, SIGTERM}) {
        struct sigaction old {};
        if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
        sigaddset(&set, sig);
    }
    return set;
}

} // namespace

void install_interrupt_handling() {
    const sigset_t set = interrupt_signals();
    ::pthread_sigmask(SIG_BLOCK, &set, nullptr); // inherited by every thread started later
    std::thread([set] {
        int sig = 0;
        while (::sigwait(&set, &sig) != 0) {
        }
        on_interrupt(sig);
    }).detach();
}

TempPath::TempPath(fs::path path) : m_path(std::move(path)) {
    std::lock_guard lock(cleanup().mutex);
    cleanup().paths.insert(m_path.string());
}

TempPath::~TempPath() {
    if (!m_owned) return;
    std::error_code ec;
    fs::remove_all(m_path, ec); // still registered meanwhile: an interrupt removes it too
    release();
}

void TempPath::release() {
    if (!m_owned) return;
    m_owned = false;
    std::lock_guard lock(cleanup().mutex);
    auto& paths = cleanup().paths;
    if (auto it = paths.find(m_path.string()); it != paths.end()) paths.erase(it);
}

InterruptDeferral::InterruptDeferral() {
    deferral_mutex().lock();
}
InterruptDeferral::~InterruptDeferral() {
    deferral_mutex().unlock();
}

std::string find_executable(const std::string& name) {
    if (name.find('/') != std::string::npos) return ::access(name.c_str(), X_OK) == 0 ? name : "";
    const char* path = std::getenv("PATH");
    std::stringstream ss(path ? path : "/usr/local/bin:/usr/bin:/bin");
    for (std::string dir; std::getline(ss, dir, ':');) {
        if (dir.empty()) continue;
        const std::string candidate = dir + "/" + name;
        struct stat st {};
        if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) &&
            ::access(candidate.c_str(), X_OK) == 0)
            return candidate;
    }
    return "";
}

std::string log_tail(const std::string& log, int lines) {
    // Walk back over `lines` line breaks (a trailing newline does not count as a line).
    size_t end = log.size();
    while (end > 0 && log[end - 1] == '\n')
        --end;
    size_t pos = end;
    for (int n = 0; n < lines && pos > 0; ++n) {
        const size_t nl = log.rfind('\n', pos - 1);
        if (nl == std::string::npos) return log.substr(0, end);
        pos = nl;
    }
    return log.substr(pos == 0 ? 0 : pos + 1, end - (pos == 0 ? 0 : pos + 1));
}

std::string tool_version(const std::string& tool, const std::string& pattern) {
    static std::mutex mutex;
    static std::map<std::string, std::string> known;
    std::lock_guard lock(mutex);
    if (auto it = known.find(tool); it != known.end()) return it->second;
    std::string version;
    if (!find_executable(tool).empty()) {
        const TempPath dir(fs::temp_directory_path() /
                           fmt::format("crosslight-version-{}-{}", tool, ::getpid()));
        std::error_code ec;
        fs::create_directories(dir.path(), ec);
        ProcessSpec spec{{tool, "--version"},
                         dir.path(),
                         60.0,
                         dir.path() / "version.log",
                         {"HOME=" + dir.path().string()}};
        if (auto r = run_process(spec)) {
            std::smatch m;
            if (std::regex_search(r->log, m, std::regex(pattern))) version = m[1];
        }
    }
    known[tool] = version;
    return version;
}

Diagnostic process_failure(const std::string& tool, const ProcessResult& r) {
    Diagnostic d = make_error(SourceLoc{},
                              r.signal ? fmt::format("{} was killed by signal {} ({})", tool,
                                                     r.signal, strsignal(r.signal))
                                       : fmt::format("{} exited with code {}", tool, r.exit_code),
                              ErrorKind::tool);
    d.notes.push_back("last lines of its log:\n" + log_tail(r.log));
    return d;
}

namespace {

/// The child's environment: ours, the spec's additions, and TMPDIR in its work folder unless
/// the spec sets one: a tool's own temporary files go with the folder (a killed Blender leaves
/// its session folder behind).
std::vector<std::string> child_environment(const ProcessSpec& spec) {
    std::vector<std::string> env_storage;
    for (char** e = environ; *e; ++e)
        env_storage.emplace_back(*e);
    env_storage.insert(env_storage.end(), spec.env.begin(), spec.env.end());
    if (std::none_of(spec.env.begin(), spec.env.end(),
                     [](const std::string& e) { return e.rfind("TMPDIR=", 0) == 0; }))
        env_storage.push_back("TMPDIR=" + fs::absolute(spec.work_dir).string());
    return env_storage;
}

/// Waits for the child, killing its whole group once `timeout` seconds have passed on `sw`;
/// true when it was killed for that. Polls with a short sleep: simple, and the timeout is
/// seconds, not microseconds.
bool wait_for(pid_t pid, const Stopwatch& sw, double timeout, int& status) {
    for (;;) {
        const pid_t w = ::waitpid(pid, &status, WNOHANG);
        if (w == pid) return false;
        if (w < 0 && errno != EINTR) return false;
        if (sw.wall_seconds() > timeout) {
            ::kill(-pid, SIGKILL);
            ::waitpid(pid, &status, 0);
            return true;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
}

std::string read_log(const fs::path& log_path) {
    std::ifstream f(log_path, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    return ss.str();
}

} // namespace

// Long on purpose: the registry lock is held from before fork() until the child's group is
// registered, and the child's code between fork() and execve() must stay in view (only
// async-signal-safe calls there); the steps around it are functions of their own.
Expected<ProcessResult> run_process(const ProcessSpec& spec) {
    if (spec.argv.empty()) return make_error(SourceLoc{}, "no command to run", ErrorKind::tool);
    const std::string exe = find_executable(spec.argv[0]);
    if (exe.empty())
        return make_error(SourceLoc{},
                          fmt::format("'{}' not found on PATH (is it installed?)", spec.argv[0]),
                          ErrorKind::tool);
    const fs::path log_path = spec.log_file.empty() ? spec.work_dir / "tool.log" : spec.log_file;
    const int log_fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
    if (log_fd < 0)
        return make_error(SourceLoc{log_path.string(), 0, 0},
                          fmt::format("cannot create the log: {}", std::strerror(errno)),
                          ErrorKind::tool);

    std::vector<std::string> env_storage = child_environment(spec);
    std::vector<char*> envp, argv;
    for (auto& e : env_storage)
        envp.push_back(e.data());
    envp.push_back(nullptr);
    std::vector<std::string> args = spec.argv;
    for (auto& a : args)
        argv.push_back(a.data());
    argv.push_back(nullptr);

    Stopwatch sw;
    std::unique_lock registry(cleanup().mutex); // an interrupt now waits until the group is known
    const pid_t pid = ::fork();
    if (pid < 0) {
        registry.unlock();
        ::close(log_fd);
        return make_error(SourceLoc{}, fmt::format("fork failed: {}", std::strerror(errno)),
                          ErrorKind::tool);
    }
    if (pid == 0) {
        // Child: own process group (so the timeout kills everything it spawns), stdin from
        // /dev/null (a tool must never wait for a keypress), stdout+stderr to the log.
        ::setpgid(0, 0);
        sigset_t none;
        sigemptyset(&none);
        ::pthread_sigmask(SIG_SETMASK, &none, nullptr); // the mask is inherited through execve
        const int devnull = ::open("/dev/null", O_RDONLY);
        if (devnull >= 0) ::dup2(devnull, 0);
        ::dup2(log_fd, 1);
        ::dup2(log_fd, 2);
        if (::chdir(spec.work_dir.c_str()) != 0) _exit(126);
        ::execve(exe.c_str(), argv.data(), envp.data());
        _exit(127);
    }
    ::setpgid(pid, pid); // also from the parent: no race with an early kill
    cleanup().groups.insert(pid);
    registry.unlock();
    ::close(log_fd);

    ProcessResult r;
    int status = 0;
    r.timed_out = wait_for(pid, sw, spec.timeout_seconds, status);
    r.wall_seconds = sw.wall_seconds();
    // Whatever the child left running in its group goes too.
    ::kill(-pid, SIGKILL);
    registry.lock();
    cleanup().groups.erase(pid);
    registry.unlock();
    r.log = read_log(log_path);
    if (r.timed_out) {
        Diagnostic d = make_error(SourceLoc{},
                                  fmt::format("{} timed out after {:.1f} s and was killed",
                                              spec.argv[0], spec.timeout_seconds),
                                  ErrorKind::tool);
        d.notes.push_back("last lines of its log:\n" + log_tail(r.log));
        return d;
    }
    if (WIFEXITED(status)) {
        r.exit_code = WEXITSTATUS(status);
        if (r.exit_code == 127 && r.log.empty())
            return make_error(SourceLoc{}, fmt::format("'{}' could not be executed", exe),
                              ErrorKind::tool);
    } else if (WIFSIGNALED(status)) {
        r.signal = WTERMSIG(status);
    }
    return r;
}

std::string writer_id() {
    char host[256] = {};
    if (::gethostname(host, sizeof host - 1) != 0) host[0] = '\0';
    return fmt::format("{}-{}-{}", host, ::getpid(),
                       std::hash<std::thread::id>{}(std::this_thread::get_id()));
}

} // namespace cl
