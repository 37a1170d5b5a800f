#pragma once
/// What crosses from the `opengl` oracle (the parent, oracles/opengl/opengl.cpp) into the
/// drawing executable crosslight-gl (gl_main.cpp) and back. Data only (ARCHITECTURE.md principle 7).
///
///   crosslight-gl --version
///       prints GL_VERSION=..., GL_RENDERER=..., GLSL=..., PROFILE=... lines and exits 0.
///   crosslight-gl render SCENE_JSON GEOMETRY SETTINGS.json OUT_DIR
///       draws the scene given as data (issue 12: a scene changed in memory draws as well as a
///       file): SCENE_JSON is the parent's scene_to_json() (the parameters: camera, lights,
///       materials, image, world, each object's shape kind), GEOMETRY the tessellation of every
///       object in world space, in object order (write_geometry below), and each textured
///       material k's level 0 is OUT_DIR/texture_<k>.exr (RGB float, rows bottom-up as
///       core/image/texture.h stores them; the child builds its mip chain with
///       glGenerateMipmap). Writes OUT_DIR/color.exr (RGB radiance, row 0 at the top),
///       aov_coverage.exr, aov_depth.exr, aov_distance.exr, aov_fragments.exr (1 channel each),
///       aov_shadow_<slot>.exr per shadow-casting light, and OUT_DIR/info.json (GL strings,
///       timings, counters, shadow_slots: [{aov, file, technique, fallback}]).
///       What the child shares with the methods it checks is exactly this input: it computes
///       its matrices, culling, light frusta, bias, volumes and planar projections itself
///       (gl_geometry.h) and links none of cl_raster, cl_shadows, cl_shading.
/// Exit codes: 0 drawn; 2 bad input (scene, settings); 3 GL failure (no context, shader
/// compile/link error, incomplete framebuffer, glGetError).

#include <nlohmann/json.hpp>

#include "core/scene/scene.h"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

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
    /// The raster method's shadow knobs, every one of them, as canonical text after the parent
    /// parsed them with raster's declarations ([check.settings.raster] overlaid by
    /// [check.settings.opengl], defaults filled in): shadows (none|map|volume|planar),
    /// map_size (texels), bias (constant|slope|normal|receiver), pcf (texels), soft (off|pcss),
    /// volume_mode (zfail|zpass). The child only reads them (gl_main.cpp plan_shadows).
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

/// The GEOMETRY file: "CLGLGEO1", the object count (uint64), then per object its vertex count
/// and index count (uint64 each), whether it has normals and uvs (one byte each), positions
/// (3 float per vertex), normals (3 float, if any), uvs (2 float, if any), indices (uint32);
/// native byte order (parent and child are the same build on the same machine).
static_assert(sizeof(Vec3f) == 12 && sizeof(Vec2f) == 8, "the GEOMETRY file packs floats");
constexpr char geometry_magic[8] = {'C', 'L', 'G', 'L', 'G', 'E', 'O', '1'};

/// The bytes of the GEOMETRY file of `meshes` (the parent hashes them into the cache key).
inline std::string geometry_bytes(const std::vector<TriangleMesh>& meshes) {
    std::string out;
    auto put = [&](const void* p, size_t n) { out.append(static_cast<const char*>(p), n); };
    put(geometry_magic, sizeof geometry_magic);
    const uint64_t count = meshes.size();
    put(&count, sizeof count);
    for (const TriangleMesh& m : meshes) {
        const uint64_t nv = m.positions.size(), ni = m.indices.size();
        const uint8_t flags[2] = {uint8_t(m.normals.size() == nv && nv > 0),
                                  uint8_t(m.uvs.size() == nv && nv > 0)};
        put(&nv, sizeof nv);
        put(&ni, sizeof ni);
        put(flags, sizeof flags);
        put(m.positions.data(), nv * sizeof(Vec3f));
        if (flags[0]) put(m.normals.data(), nv * sizeof(Vec3f));
        if (flags[1]) put(m.uvs.data(), nv * sizeof(Vec2f));
        put(m.indices.data(), ni * sizeof(uint32_t));
    }
    return out;
}

/// Reads a GEOMETRY file, or nullopt with `why` set: a short or long file, a count beyond the
/// file's size, a triangle list not a multiple of 3 or an index out of range never reaches GL.
inline std::optional<std::vector<TriangleMesh>> read_geometry(const std::filesystem::path& file,
                                                              std::string& why) {
    std::ifstream f(file, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(f)), {});
    if (!f.good() && !f.eof()) {
        why = "cannot read " + file.string();
        return std::nullopt;
    }
    size_t at = 0;
    auto take = [&](void* out, uint64_t n) {
        if (n > bytes.size() - at) return false;
        std::memcpy(out, bytes.data() + at, size_t(n));
        at += size_t(n);
        return true;
    };
    char magic[8] = {};
    uint64_t count = 0;
    if (!take(magic, 8) || std::memcmp(magic, geometry_magic, 8) != 0 || !take(&count, 8)) {
        why = file.string() + " is not a crosslight-gl geometry file";
        return std::nullopt;
    }
    std::vector<TriangleMesh> meshes;
    for (uint64_t o = 0; o < count; ++o) {
        uint64_t nv = 0, ni = 0;
        uint8_t flags[2] = {};
        TriangleMesh m;
        // Every count is checked against the bytes left before anything is allocated.
        const uint64_t left = bytes.size() - at;
        bool ok = take(&nv, 8) && take(&ni, 8) && take(flags, 2) && nv <= left / 12 &&
                  ni <= left / 4 && ni % 3 == 0;
        if (ok) {
            m.positions.resize(size_t(nv));
            m.indices.resize(size_t(ni));
            ok = take(m.positions.data(), nv * sizeof(Vec3f));
            if (ok && flags[0])
                m.normals.resize(size_t(nv)), ok = take(m.normals.data(), nv * sizeof(Vec3f));
            if (ok && flags[1])
                m.uvs.resize(size_t(nv)), ok = take(m.uvs.data(), nv * sizeof(Vec2f));
            ok = ok && take(m.indices.data(), ni * sizeof(uint32_t));
        }
        for (size_t k = 0; ok && k < m.indices.size(); ++k)
            ok = m.indices[k] < nv;
        if (!ok) {
            why = file.string() + ": object " + std::to_string(o) +
                  " is cut short or indexes past its vertices";
            return std::nullopt;
        }
        meshes.push_back(std::move(m));
    }
    if (at != bytes.size()) {
        why = file.string() + " has bytes after its last object";
        return std::nullopt;
    }
    return meshes;
}

} // namespace cl::gl
