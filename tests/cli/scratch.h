#pragma once
// A scratch folder per test that runs the real crosslight binary inside it (for the CLI test
// executables; CL_CROSSLIGHT_BIN is the binary's path).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>
#include <sys/wait.h>
#include <unistd.h>

namespace cl::cli_test {

struct Result {
    int code = -1;
    std::string out, err;
};

inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream f(p, std::ios::binary);
    std::stringstream s;
    s << f.rdbuf();
    return s.str();
}

/// A folder under the system temp dir named by test and process, removed afterwards.
class Scratch {
  public:
    Scratch() {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = std::string("cl-cli-") + info->test_suite_name() + "-" + info->name() +
                           "-" + std::to_string(::getpid());
        for (char& c : name)
            if (c == '/') c = '_';
        m_dir = std::filesystem::temp_directory_path() / name;
        std::filesystem::remove_all(m_dir);
        std::filesystem::create_directories(m_dir);
    }
    ~Scratch() {
        std::error_code ec;
        std::filesystem::remove_all(m_dir, ec);
    }
    Scratch(const Scratch&) = delete;
    Scratch& operator=(const Scratch&) = delete;

    const std::filesystem::path& dir() const { return m_dir; }
    std::filesystem::path operator/(const std::string& s) const { return m_dir / s; }

    /// Runs crosslight with `args` (already shell-quoted where needed) in the folder, with a
    /// cache of its own (.cache); `env` ("NAME=VALUE ...") is set for that run only.
    Result crosslight(const std::string& args, const std::string& env = "") const {
        const std::string cmd = "cd '" + m_dir.string() + "' && " +
                                (env.empty() ? "" : "/usr/bin/env " + env + " ") + "'" CL_CROSSLIGHT_BIN
                                "' --cache .cache " + args + " >'" + (m_dir / ".stdout").string() +
                                "' 2>'" + (m_dir / ".stderr").string() + "'";
        const int status = std::system(cmd.c_str());
        Result r;
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        r.out = slurp(m_dir / ".stdout");
        r.err = slurp(m_dir / ".stderr");
        return r;
    }

  private:
    std::filesystem::path m_dir;
};

/// Copies scenes/TOPIC of the source tree into the scratch folder, without its goldens (a test
/// must not depend on the images accepted last), and returns the copy's folder.
inline std::filesystem::path copy_scenes(const Scratch& s, const std::string& topic) {
    namespace fs = std::filesystem;
    const fs::path dst = s / ("scenes/" + topic);
    fs::create_directories(dst);
    fs::copy(fs::path(CL_SOURCE_DIR) / "scenes" / topic, dst, fs::copy_options::recursive);
    std::vector<fs::path> goldens; // collected first: removing while iterating invalidates the iterator
    for (auto& e : fs::recursive_directory_iterator(dst))
        if (e.is_directory() && e.path().filename() == "golden") goldens.push_back(e.path());
    for (const auto& g : goldens) fs::remove_all(g);
    return dst;
}

} // namespace cl::cli_test
