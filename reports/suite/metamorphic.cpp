#include "reports/suite/metamorphic.h"

#include "core/base/overloaded.h"
#include "oracles/common/scene_scale.h"

#include <fmt/format.h>

namespace cl {

namespace {

void scale_light_power(Light& l, double k) {
    std::visit(Overloaded{
                   [&](PointLight& p) { p.intensity *= k; },
                   [&](DirectionalLight& d) { d.irradiance *= k; },
                   [&](SpotLight& s) { s.intensity *= k; },
                   [&](AreaLight& a) { a.radiance *= k; },
               },
               l.shape);
}

/// Emission, background and ambient times k (the sources that are not lights).
void scale_other_sources(Scene& s, double k) {
    for (Material& m : s.materials)
        m.emission *= k;
    s.world.background *= k;
    s.world.ambient *= k;
}

} // namespace

Scene with_sources_scaled(const Scene& scene, double k) {
    Scene s = scene;
    for (Light& l : s.lights)
        scale_light_power(l, k);
    scale_other_sources(s, k);
    return s;
}

Scene with_only_light(const Scene& scene, size_t index) {
    Scene s = scene;
    s.lights = {scene.lights.at(index)};
    scale_other_sources(s, 0.0);
    return s;
}

Scene without_lights(const Scene& scene) {
    Scene s = scene;
    s.lights.clear();
    return s;
}

Scene translated_scene(const Scene& scene, const Vec3& d) {
    Scene s = scene;
    // An object's world position is T(translate) R S p: moving its translation moves it whole
    // (CSG operands and mesh vertices are in the object's frame).
    for (Object& o : s.objects)
        o.transform.translate += d;
    for (Light& l : s.lights)
        std::visit(Overloaded{
                       [&](PointLight& p) { p.position += d; },
                       [&](DirectionalLight&) {},
                       [&](SpotLight& sp) { sp.position += d; },
                       [&](AreaLight& a) { a.position += d; },
                   },
                   l.shape);
    s.camera.position += d;
    s.camera.look_at += d;
    return s;
}

MetamorphicCase metamorphic_case(const Scene& scene, const MetamorphicSpec& spec) {
    MetamorphicCase c;
    if (spec.relation == "light-power") {
        c.scenes = {with_sources_scaled(scene, spec.factor)};
        c.weights = {1.0};
        c.base_weight = spec.factor;
        c.expected = fmt::format("I(every source x {}) = {} I", spec.factor, spec.factor);
    } else if (spec.relation == "superposition") {
        for (size_t i = 0; i < scene.lights.size(); ++i) {
            c.scenes.push_back(with_only_light(scene, i));
            c.weights.push_back(1.0);
        }
        c.scenes.push_back(without_lights(scene));
        c.weights.push_back(1.0);
        c.expected = fmt::format("sum of the {} one-light images + the image without lights = I",
                                 scene.lights.size());
    } else if (spec.relation == "translation") {
        c.scenes = {translated_scene(scene, spec.offset)};
        c.weights = {1.0};
        c.expected = fmt::format("I(scene and camera moved by ({}, {}, {})) = I", spec.offset.x,
                                 spec.offset.y, spec.offset.z);
    } else { // uniform-scale
        c.scenes = {scaled_scene(scene, spec.factor)};
        c.weights = {1.0};
        c.expected = fmt::format("I(every length x {}, radiometry compensated) = I", spec.factor);
    }
    return c;
}

} // namespace cl
