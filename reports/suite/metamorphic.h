#pragma once
/// Metamorphic relations ([[check.metamorphic]], core/scene/scene.h MetamorphicSpec): what a
/// renderer's image must do when the scene is transformed, whatever the true image is. Each
/// relation is a set of derived scenes with weights: sum_k w_k I(scene_k) must equal
/// base_weight x I(scene), judged with the relation's tolerance. They need no truth, so they
/// check every method and oracle alike, including where no closed form exists.

#include "core/scene/scene.h"

#include <string>
#include <vector>

namespace cl {

struct MetamorphicCase {
    std::vector<Scene> scenes;
    std::vector<double> weights;
    double base_weight = 1.0;
    std::string expected; ///< the relation in words, e.g. "I(sources x 2) = 2 I"
};

MetamorphicCase metamorphic_case(const Scene& scene, const MetamorphicSpec& spec);

/// Every source (lights, material emission, background, Phong ambient) times k.
Scene with_sources_scaled(const Scene& scene, double k);
/// The scene with only light `index` and no other source (emission, background, ambient 0).
Scene with_only_light(const Scene& scene, size_t index);
/// The scene without its lights (emission, background and ambient kept).
Scene without_lights(const Scene& scene);
/// Every object, light and the camera moved by d; directions unchanged.
Scene translated_scene(const Scene& scene, const Vec3& d);

} // namespace cl
