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

/// The mirror M across the plane through the origin with normal along `axis`: the axis'
/// coordinate negated.
Vec3 mirror_point(Vec3 p, int axis) {
    p[axis] = -p[axis];
    return p;
}

/// M T R S as a Transform (R = Rz Ry Rx, core/math/transform.h): M T = T(M t) M;
/// M R M = R with the angles about the two other axes negated (a rotation about the mirror's
/// normal commutes with M; one about an axis in the plane turns the other way); M S = S with
/// the axis' scale negated. So M T R S = T(M t) (M R M) (M S): a mirroring transform
/// (determinant < 0), which every renderer already handles by keeping front faces
/// (tessellate.cpp transformed(), embree_scene.cpp, radiosity.cpp).
Transform mirrored(Transform t, int axis) {
    t.translate = mirror_point(t.translate, axis);
    for (int i = 0; i < 3; ++i)
        if (i != axis) t.rotate[i] = -t.rotate[i];
    t.scale[axis] = -t.scale[axis];
    return t;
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

Scene mirrored_scene(const Scene& scene, int axis) {
    Scene s = scene;
    // Objects: the mirror goes into the object's transform (shapes, CSG operands and mesh
    // vertices stay in the object's frame). Its determinant is negative, and every renderer
    // keeps front faces under such a transform: the tessellation swaps two corners of every
    // triangle, so counter-clockwise winding (raster's back-face culling, the GL oracle) and
    // the outward normals agree again; Embree's quads swap u and v; radiosity's faces flip.
    for (Object& o : s.objects)
        o.transform = mirrored(o.transform, axis);
    for (Light& l : s.lights)
        std::visit(Overloaded{
                       [&](PointLight& p) { p.position = mirror_point(p.position, axis); },
                       [&](DirectionalLight& d) { d.direction = mirror_point(d.direction, axis); },
                       [&](SpotLight& sp) {
                           sp.position = mirror_point(sp.position, axis);
                           sp.direction = mirror_point(sp.direction, axis);
                       },
                       [&](AreaLight& a) {
                           // Emits along u x v; M u x M v = -M (u x v), so u and v swap to keep
                           // the emitting side (the stratified samples are transposed: the
                           // same set of points, mirrored).
                           a.position = mirror_point(a.position, axis);
                           const Vec3 u = mirror_point(a.u, axis);
                           a.u = mirror_point(a.v, axis);
                           a.v = u;
                       },
                   },
                   l.shape);
    s.camera.position = mirror_point(s.camera.position, axis);
    s.camera.look_at = mirror_point(s.camera.look_at, axis);
    s.camera.up = mirror_point(s.camera.up, axis);
    return s;
}

Image flipped_left_right(const Image& image) {
    Image out(image.width(), image.height(), image.channels());
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x)
            for (int c = 0; c < image.channels(); ++c)
                out.at(image.width() - 1 - x, y, c) = image.at(x, y, c);
    return out;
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
    } else if (spec.relation == "uniform-scale") {
        c.scenes = {scaled_scene(scene, spec.factor)};
        c.weights = {1.0};
        c.expected = fmt::format("I(every length x {}, radiometry compensated) = I", spec.factor);
    } else { // mirror
        const char axis = char('x' + spec.axis);
        c.scenes = {mirrored_scene(scene, spec.axis)};
        c.weights = {1.0};
        c.flip = spec.flip;
        c.expected = spec.flip ? fmt::format("I(scene and camera mirrored in {0} = 0) flipped left "
                                             "to right = I",
                                             axis)
                               : fmt::format("I(scene and camera mirrored in {} = 0), not "
                                             "flipped = I (deliberately wrong)",
                                             axis);
    }
    if (spec.expect_weight) {
        c.base_weight = *spec.expect_weight;
        c.expected +=
            fmt::format(", judged against {} I (expect_weight, not the relation's)", c.base_weight);
    }
    return c;
}

} // namespace cl
