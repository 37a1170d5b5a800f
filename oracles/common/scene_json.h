#pragma once
/// The scene as JSON: the data (never code) that crosses into an oracle's loader
/// (ARCHITECTURE.md principle 7), and what `crosslight export --to json` writes. Paths are written
/// relative to the scene's folder, as the scene file has them.

#include "core/scene/scene.h"

#include <nlohmann/json_fwd.hpp>

namespace cl {

nlohmann::json scene_to_json(const Scene& scene);

/// The inverse of scene_to_json, for a process that is given the scene as data (the opengl
/// oracle's crosslight-gl): every parameter scene_to_json writes, nothing it does not (no
/// [check], no mesh data, texture and mesh paths as their file names only). A missing key or
/// a wrong type is a bad_input Diagnostic naming it; scene_to_json(scene_from_json(j)) == j.
Expected<Scene> scene_from_json(const nlohmann::json& j);

} // namespace cl
