#pragma once
/// What crosses from the `opengl` oracle (the parent, oracles/opengl/opengl.cpp) into the
/// drawing executable crosslight-gl (gl_main.cpp) and back. Data only (ARCHITECTURE.md principle 7).
///
///   crosslight-gl --version
///       prints GL_VERSION=..., GL_RENDERER=..., GLSL=..., PROFILE=... lines and exits 0.
///   crosslight-gl render SCENE.toml SETTINGS.json SCENE_JSON OUT_DIR
///       draws the scene, writes OUT_DIR/color.exr (RGB radiance, row 0 at the top),
///       aov_coverage.exr, aov_depth.exr, aov_distance.exr, aov_fragments.exr (1 channel each),
///       aov_shadow_<slot>.exr per shadow-casting light, and OUT_DIR/info.json (GL strings,
///       timings, counters, shadow_slots: [{aov, file, technique, fallback}]). SCENE_JSON is the
///       parent's scene_to_json(): the child re-loads SCENE.toml and refuses to draw (exit 2) when
///       its own export differs, so what is drawn is exactly what the cache key names. "-" skips
///       that check (for runs by hand, e.g. the speed figure; the oracle never passes it).
/// Exit codes: 0 drawn; 2 bad input (scene, settings); 3 GL failure (no context, shader
/// compile/link error, incomplete framebuffer, glGetError).

#include <nlohmann/json.hpp>

#include <map>
#include <string>

namespace cl::gl {

/// The drawing settings (the raster method's knobs where they exist, ARCHITECTURE.md "Methods and knobs").
struct Settings {
    std::string shading = "phong";  ///< flat | gouraud | phong
    std::string depth = "reversed"; ///< standard | reversed
    std::string filter = "scene";   ///< scene | nearest | bilinear | trilinear
    int samples = 1;                ///< pixel samples = grid_x * grid_y (ordered supersampling)
    int grid_x = 1, grid_y = 1; ///< core/shading/lights.h strata_grid(samples): 16 -> 4x4, 8 -> 2x4
    bool count_fragments = true; ///< the `fragments` AOV (costs early-z: see gl_main.cpp)
    int frames = 1;              ///< draws of the same frame (timing; the last is read back)
    /// The raster method's shadow knobs as the scene gives them (text, [check.settings.raster]
    /// overlaid by [check.settings.opengl];
    /// parsed on both sides by core/shadows/shadows.h parse_shadow_settings): shadows, map_size,
    /// bias, pcf, soft, and the stencil-volume knobs. Absent keys take the raster defaults.
    std::map<std::string, std::string> shadow_knobs;
    /// Shadow-map lookup: twin (core/shadows shadow_visibility transcribed, texelFetch) or
    /// hardware (sampler2DArrayShadow / samplerCubeArrayShadow with GL_LINEAR: GL's 2x2 PCF).
    std::string shadow_lookup = "twin";
};

inline nlohmann::json to_json(const Settings& s) {
    return {{"shading", s.shading},
            {"depth", s.depth},
            {"filter", s.filter},
            {"samples", s.samples},
            {"grid_x", s.grid_x},
            {"grid_y", s.grid_y},
            {"count_fragments", s.count_fragments},
            {"frames", s.frames},
            {"shadow_knobs", s.shadow_knobs},
            {"shadow_lookup", s.shadow_lookup}};
}

inline Settings settings_from_json(const nlohmann::json& j) {
    Settings s;
    s.shading = j.at("shading").get<std::string>();
    s.depth = j.at("depth").get<std::string>();
    s.filter = j.at("filter").get<std::string>();
    s.samples = j.at("samples").get<int>();
    s.grid_x = j.at("grid_x").get<int>();
    s.grid_y = j.at("grid_y").get<int>();
    s.count_fragments = j.at("count_fragments").get<bool>();
    s.frames = j.at("frames").get<int>();
    s.shadow_knobs = j.at("shadow_knobs").get<std::map<std::string, std::string>>();
    s.shadow_lookup = j.at("shadow_lookup").get<std::string>();
    return s;
}

/// Uniform array size of the shaders: scenes with more delta lights are n.a.
constexpr int max_lights = 16;
/// Lights with shadows = true that one draw can hold (shadow AOV attachments, 4 per RGBA32F
/// target; map layers): scenes with more are n.a.
constexpr int max_shadow_lights = 8;

/// Exit codes of crosslight-gl.
constexpr int exit_bad_input = 2;
constexpr int exit_gl_failure = 3;

} // namespace cl::gl
