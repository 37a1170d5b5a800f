#pragma once
// The one scratch folder of the tests: a folder per test under the system temp dir, removed
// afterwards. Named by prefix, test suite, test and process, so tests (and ctest entries)
// running at once never share one.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>
#include <unistd.h>

namespace cl::testing {

class ScratchDir {
  public:
    explicit ScratchDir(const std::string& prefix) {
        const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
        std::string name = prefix + "-" + info->test_suite_name() + "-" + info->name() + "-" +
                           std::to_string(::getpid());
        std::replace(name.begin(), name.end(), '/', '_'); // parameterised tests' names
        m_dir = std::filesystem::temp_directory_path() / name;
        std::filesystem::remove_all(m_dir);
        std::filesystem::create_directories(m_dir);
    }
    ~ScratchDir() {
        std::error_code ec;
        std::filesystem::remove_all(m_dir, ec);
    }
    ScratchDir(const ScratchDir&) = delete;
    ScratchDir& operator=(const ScratchDir&) = delete;

    const std::filesystem::path& dir() const { return m_dir; }
    const std::filesystem::path& path() const { return m_dir; }
    std::filesystem::path operator/(const std::string& s) const { return m_dir / s; }

  private:
    std::filesystem::path m_dir;
};

} // namespace cl::testing
