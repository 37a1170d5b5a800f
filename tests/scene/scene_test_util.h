#pragma once
// The scene tests' shared fixture: a scratch folder per test, a file writer and the smallest
// valid scene the tests append to.

#include "tests/scratch_dir.h"

#include <filesystem>
#include <fstream>
#include <string>

namespace cl::scene_test {

/// Writes text to p, creating its folder.
inline void write_text(const std::filesystem::path& p, const std::string& text) {
    std::filesystem::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << text;
}

/// A fresh folder per test, removed at the end (tests/scratch_dir.h).
struct TempDir : cl::testing::ScratchDir {
    TempDir() : ScratchDir("cl_scene") {}
};

/// The smallest valid scene; tests append to it.
inline constexpr const char* k_base = R"(format = 1
name = "base"
[image]
width = 8
height = 8
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
[material.white]
type = "lambert"
albedo = [0.5, 0.5, 0.5]
)";

} // namespace cl::scene_test
