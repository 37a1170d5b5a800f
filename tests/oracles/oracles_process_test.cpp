// The process runner: timeouts kill the whole process group, signals and exit codes are
// reported as tool failures, a missing binary is a tool error, output is captured.

#include "oracles/common/process.h"

#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using namespace cl;
namespace fs = std::filesystem;

namespace {
fs::path work_dir(const std::string& name) {
    const fs::path d =
        fs::temp_directory_path() / ("cl-proc-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}
} // namespace

TEST(Process, CapturesOutputAndExitCode) {
    const fs::path d = work_dir("ok");
    auto r = run_process({{"sh", "-c", "echo hello; echo oops >&2; exit 4"}, d, 10.0, {}, {}});
    ASSERT_TRUE(r) << r.error().format();
    EXPECT_EQ(r->exit_code, 4);
    EXPECT_NE(r->log.find("hello"), std::string::npos);
    EXPECT_NE(r->log.find("oops"), std::string::npos);
    EXPECT_EQ(process_failure("sh", *r).kind, ErrorKind::tool);
    fs::remove_all(d);
}

TEST(Process, RunsInItsWorkFolderWithExtraEnvironment) {
    const fs::path d = work_dir("cwd");
    auto r = run_process({{"sh", "-c", "pwd; echo $CL_TEST_VAR"}, d, 10.0, {}, {"CL_TEST_VAR=42"}});
    ASSERT_TRUE(r);
    EXPECT_NE(r->log.find(fs::canonical(d).string()), std::string::npos) << r->log;
    EXPECT_NE(r->log.find("42"), std::string::npos);
    fs::remove_all(d);
}

TEST(Process, TimeoutKillsTheWholeProcessGroup) {
    const fs::path d = work_dir("timeout");
    // The child starts a grandchild that would outlive a kill of the child alone.
    auto r = run_process(
        {{"sh", "-c", "sleep 30 & echo $! > grandchild.pid; sleep 30"}, d, 0.5, {}, {}});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().kind, ErrorKind::tool);
    EXPECT_NE(r.error().message.find("timed out"), std::string::npos);
    std::ifstream f(d / "grandchild.pid");
    pid_t grandchild = 0;
    f >> grandchild;
    ASSERT_GT(grandchild, 0);
    usleep(200000);
    // Gone, or a zombie waiting for its (re-)parent to reap it: either way no longer running.
    std::ifstream stat("/proc/" + std::to_string(grandchild) + "/stat");
    std::string pid_field, comm, state;
    if (stat >> pid_field >> comm >> state) EXPECT_EQ(state, "Z") << "grandchild still running";
    fs::remove_all(d);
}

TEST(Process, SignalIsReported) {
    const fs::path d = work_dir("signal");
    auto r = run_process({{"sh", "-c", "kill -9 $$"}, d, 10.0, {}, {}});
    ASSERT_TRUE(r);
    EXPECT_EQ(r->signal, SIGKILL);
    EXPECT_NE(process_failure("sh", *r).message.find("signal 9"), std::string::npos);
    fs::remove_all(d);
}

TEST(Process, MissingBinaryIsAToolError) {
    const fs::path d = work_dir("missing");
    auto r = run_process({{"crosslight-no-such-tool"}, d, 10.0, {}, {}});
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().kind, ErrorKind::tool);
    EXPECT_NE(r.error().message.find("not found"), std::string::npos);
    fs::remove_all(d);
}

TEST(Process, ChildrenGetTheTemporaryFolderAsTmpdir) {
    const fs::path d = work_dir("tmpdir");
    auto r = run_process({{"sh", "-c", "echo \"$TMPDIR\""}, d, 10.0, {}, {}});
    ASSERT_TRUE(r);
    EXPECT_NE(r->log.find(fs::absolute(d).string()), std::string::npos) << r->log;
    fs::remove_all(d);
}

TEST(TempPath, RemovedWhenItGoesUnlessReleased) {
    const fs::path a = work_dir("temp-a"), b = work_dir("temp-b");
    { const TempPath t(a); }
    EXPECT_FALSE(fs::exists(a));
    {
        TempPath t(b);
        t.release();
    }
    EXPECT_TRUE(fs::exists(b));
    fs::remove_all(b);
}

class Interrupt : public ::testing::TestWithParam<int> {};

// In a child process (the handler ends the process): SIGINT or SIGTERM while a tool runs kills
// the tool's whole process group, removes the live TempPaths, and exits with 128 + signal.
TEST_P(Interrupt, KillsToolGroupsRemovesTempPathsAndExitsWith128PlusSignal) {
    const int sig = GetParam();
    const fs::path d = work_dir("interrupt" + std::to_string(sig));
    const fs::path temp = d / "staging";
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
        install_interrupt_handling();
        const TempPath t(temp);
        fs::create_directories(temp);
        (void)run_process(
            {{"sh", "-c", "sleep 60 & echo $! > grandchild.pid; sleep 60"}, d, 120.0, {}, {}});
        _exit(0); // not reached: the interrupt ends the process first
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    pid_t grandchild = 0;
    while (grandchild == 0 && std::chrono::steady_clock::now() < deadline) {
        std::ifstream f(d / "grandchild.pid");
        f >> grandchild;
        if (grandchild == 0) std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_GT(grandchild, 0);
    ASSERT_EQ(::kill(pid, sig), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + sig);
    EXPECT_FALSE(fs::exists(temp));
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    std::ifstream stat("/proc/" + std::to_string(grandchild) + "/stat");
    std::string pid_field, comm, state;
    if (stat >> pid_field >> comm >> state) {
        EXPECT_EQ(state, "Z") << "the tool's grandchild still runs";
    }
    fs::remove_all(d);
}

INSTANTIATE_TEST_SUITE_P(Signals, Interrupt, ::testing::Values(SIGINT, SIGTERM),
                         [](const ::testing::TestParamInfo<int>& i) {
                             return i.param == SIGINT ? "SIGINT" : "SIGTERM";
                         });
