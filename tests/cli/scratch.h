#pragma once
// A scratch folder per test that runs the real crosslight binary inside it (for the CLI test
// executables; CL_CROSSLIGHT_BIN is the binary's path).

#include "tests/scratch_dir.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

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

/// Replaces the first `what` in `text` by `with`; a fatal failure when `what` is not there (wrap
/// the call in ASSERT_NO_FATAL_FAILURE to stop the test there).
inline void replace_once(std::string& text, const std::string& what, const std::string& with) {
    const size_t at = text.find(what);
    ASSERT_NE(at, std::string::npos) << what;
    text.replace(at, what.size(), with);
}

/// A scratch folder (tests/scratch_dir.h) that runs crosslight inside it.
class Scratch : public cl::testing::ScratchDir {
  public:
    /// own_cache: every run gets `--cache .cache`, a cache of the folder's own (the default);
    /// given_flags: runs get exactly the flags the test gives (tests of --cache itself).
    enum class Flags { own_cache, given_flags };

    explicit Scratch(Flags flags = Flags::own_cache) : ScratchDir("cl-cli"), m_flags(flags) {}

    /// Runs crosslight with `args` (already shell-quoted where needed) in the folder, with a
    /// cache of its own (.cache) unless the flags are given; `env` ("NAME=VALUE ...") is set for
    /// that run only.
    Result crosslight(const std::string& args, const std::string& env = "") const {
        const std::string flags = m_flags == Flags::own_cache ? "--cache .cache " : "";
        const std::string cmd =
            "cd '" + dir().string() + "' && " + (env.empty() ? "" : "/usr/bin/env " + env + " ") +
            "'" CL_CROSSLIGHT_BIN "' " + flags + args + " >'" + (dir() / ".stdout").string() +
            "' 2>'" + (dir() / ".stderr").string() + "'";
        const int status = std::system(cmd.c_str());
        Result r;
        r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
        r.out = slurp(dir() / ".stdout");
        r.err = slurp(dir() / ".stderr");
        return r;
    }

  private:
    Flags m_flags;
};

/// Copies scenes/TOPIC of the source tree into the scratch folder, without its goldens (a test
/// must not depend on the images accepted last), and returns the copy's folder.
inline std::filesystem::path copy_scenes(const Scratch& s, const std::string& topic) {
    namespace fs = std::filesystem;
    const fs::path dst = s / ("scenes/" + topic);
    fs::create_directories(dst);
    fs::copy(fs::path(CL_SOURCE_DIR) / "scenes" / topic, dst, fs::copy_options::recursive);
    std::vector<fs::path>
        goldens; // collected first: removing while iterating invalidates the iterator
    for (auto& e : fs::recursive_directory_iterator(dst))
        if (e.is_directory() && e.path().filename() == "golden") goldens.push_back(e.path());
    for (const auto& g : goldens)
        fs::remove_all(g);
    return dst;
}

} // namespace cl::cli_test
