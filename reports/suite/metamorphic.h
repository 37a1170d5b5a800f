#pragma once
/// Metamorphic relations ([[check.metamorphic]], core/scene/scene.h MetamorphicSpec): what a
/// renderer's image must do when the scene is transformed, whatever the true image is. Each
/// relation is a set of derived scenes with weights: sum_k w_k I(scene_k) must equal
/// base_weight x I(scene), judged with the relation's tolerance. They need no truth, so they
/// check every method and oracle alike, including where no closed form exists.

#include "core/image/image.h"
#include "core/scene/scene.h"

#include <string>
#include <vector>

namespace cl {

struct MetamorphicCase {
    std::vector<Scene> scenes;
    std::vector<double> weights;
    double base_weight = 1.0;
    /// Each derived image is flipped left to right before the sum (mirror: a mirrored camera's
    /// right vector, cross(forward, up) of mirrored vectors, is the mirror of -right).
    bool flip = false;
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
/// The scene with its camera mirrored across the plane through the origin with normal along
/// `axis` (0 = x, 1 = y, 2 = z): positions, directions, the camera's up, every object's
/// transform. A mirror flips handedness; how each part keeps its front side is in the .cpp.
Scene mirrored_scene(const Scene& scene, int axis);
/// The image flipped left to right (column x becomes width - 1 - x).
Image flipped_left_right(const Image& image);

} // namespace cl
