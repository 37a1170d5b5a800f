#pragma once
// One oracle render in a work folder of its own, for the oracle integration tests.

#include "oracles/common/oracle.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <unistd.h>

namespace cl::oracle_test {

/// `oracle` renders `scene` in a fresh folder (named by the oracle and the process, so tests
/// running at once do not share it), which is removed afterwards; a failure is a test failure
/// with the oracle's diagnostic.
inline Expected<Reference> render_fresh(const Oracle& oracle, const Scene& scene,
                                        Quality quality = Quality::ci) {
    namespace fs = std::filesystem;
    const fs::path work = fs::temp_directory_path() /
                          ("cl-oracle-" + oracle.name() + "-" + std::to_string(::getpid()));
    fs::remove_all(work);
    fs::create_directories(work);
    Expected<Reference> r = oracle.render(scene, quality, work);
    std::error_code ec;
    fs::remove_all(work, ec);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r;
}

} // namespace cl::oracle_test
