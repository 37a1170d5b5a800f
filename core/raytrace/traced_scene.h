#pragma once
/// What both Embree ray tracers (raytrace, pathtrace) set up before tracing and write after:
/// one definition, so the two methods cannot drift apart in their checks or their counters.

#include "core/base/diagnostics.h"
#include "core/raytrace/embree_scene.h"
#include "core/raytrace/texturing.h"
#include "core/scene/method.h"
#include "core/scene/scene.h"

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

namespace cl::rt {

/// A scene as the ray tracers trace it: its Embree scene and the textures its materials use.
struct TracedScene {
    std::unique_ptr<EmbreeScene> embree;
    SceneTextures textures;
};

/// Checks the image size, then builds the Embree scene and loads the textures.
inline Expected<TracedScene> build_traced_scene(const Scene& scene) {
    if (scene.image.width < 1 || scene.image.height < 1)
        return make_error(scene.camera.loc, "image size must be at least 1 x 1");
    auto embree = EmbreeScene::build(scene);
    if (!embree) return embree.error();
    auto textures = SceneTextures::load(scene);
    if (!textures) return textures.error();
    return TracedScene{std::move(*embree), std::move(*textures)};
}

/// A render's counters into the result: `names` in the order of the method's Counter enum,
/// then the scene's triangle count.
template <size_t N>
void write_counters(const char* const (&names)[N], const std::atomic<int64_t> (&totals)[N],
                    const EmbreeScene& embree, RenderResult& res) {
    for (size_t i = 0; i < N; ++i)
        res.counters[names[i]] = double(totals[i].load());
    res.counters["triangles"] = double(embree.triangle_count());
}

} // namespace cl::rt
