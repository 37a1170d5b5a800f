#pragma once
/// What the opengl tests share: a scratch folder per test that writes scenes to disk (the
/// oracle's drawing program reads the scene file) and draws them, and text substitution for
/// scene templates.

#include "core/scene/loader.h"
#include "oracles/opengl/opengl.h"
#include "tests/scratch_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace cl::gltest {

/// A scratch folder per test (tests/scratch_dir.h) that writes scenes and draws them.
struct Scratch : cl::testing::ScratchDir {
    Scratch() : ScratchDir("cl-gl") {}
    /// Writes `toml` as a scene file and loads it (the oracle draws from the file).
    Scene scene(const std::string& toml, const std::string& name = "scene") const {
        const std::filesystem::path p = dir() / (name + ".toml");
        std::ofstream(p) << toml;
        Expected<Scene> s = load_scene(p);
        EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().format());
        return s ? *s : Scene{};
    }
    /// Draws at ci quality in the work folder `work` (created).
    Expected<Reference> draw(const Scene& s, const OracleConfig& config,
                             const std::string& work = "work") const {
        const std::filesystem::path w = dir() / work;
        std::filesystem::create_directories(w);
        return make_opengl_oracle(config)->render(s, Quality::ci, w);
    }
    Expected<Reference> draw(const Scene& s, const std::string& work = "work") const {
        return draw(s, {}, work);
    }
};

/// `text` with every `key` replaced by `value`.
inline std::string with(std::string text, const std::string& key, const std::string& value) {
    for (size_t at; (at = text.find(key)) != std::string::npos;)
        text.replace(at, key.size(), value);
    return text;
}

} // namespace cl::gltest
