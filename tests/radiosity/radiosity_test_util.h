#pragma once
// Helpers the radiosity test files share: a scene from a file or from text, and a render
// with knobs given as text (each a failed EXPECT when it does not work, never a crash).

#include "core/scene/loader.h"
#include "core/scene/method.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

namespace cl::radiosity_test {

inline Options options_of(const std::map<std::string, std::string>& knobs) {
    Options o;
    for (const auto& [k, v] : knobs)
        o.values[k] = SettingValue{v, SourceLoc{"cli", 1, 1}};
    return o;
}

inline RenderResult render_with(const Method& m, const Scene& s,
                                const std::map<std::string, std::string>& knobs) {
    auto r = m.render(s, options_of(knobs));
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : RenderResult{};
}

/// A scene under the source tree.
inline Scene load(const std::string& relative) {
    auto s = load_scene(std::string(CL_SOURCE_DIR) + "/" + relative);
    EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().format());
    return s ? std::move(*s) : Scene{};
}

inline Scene from_text(const std::string& text) {
    auto s = load_scene_from_string(text, "test.toml");
    EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().format());
    return s ? std::move(*s) : Scene{};
}

} // namespace cl::radiosity_test
