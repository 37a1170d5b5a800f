#pragma once
/// The scene loader: one TOML file (scenes/FORMAT.md, version 1) into a Scene, or the first
/// error as FILE:LINE:COL. Unknown keys, wrong types, NaN/Inf, out-of-range values, unknown
/// or duplicate names, and missing or escaping files are errors. OBJ meshes are loaded here.

#include "core/base/diagnostics.h"
#include "core/scene/scene.h"

#include <filesystem>
#include <string_view>

namespace cl {

/// Loads and validates a scene file. Reads nothing outside the scene's folder tree.
Expected<Scene> load_scene(const std::filesystem::path& file);

/// Same, from text (file is used for diagnostics and as the base of relative paths).
Expected<Scene> load_scene_from_string(std::string_view text, const std::filesystem::path& file);

} // namespace cl
