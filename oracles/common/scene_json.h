#pragma once
/// The scene as JSON: the data (never code) that crosses into an oracle's loader
/// (ARCHITECTURE.md principle 7), and what `crosslight export --to json` writes. Paths are written
/// relative to the scene's folder, as the scene file has them.

#include "core/scene/scene.h"

#include <nlohmann/json_fwd.hpp>

namespace cl {

nlohmann::json scene_to_json(const Scene& scene);

} // namespace cl
