#pragma once
// Small programmatic scenes for the raster tests (no files unless a texture needs one).

#include "core/raster/raster.h"
#include "core/scene/scene.h"

#include <gtest/gtest.h>

#include <map>
#include <memory>
#include <string>

namespace cl::raster_test {

inline Material material(std::string name, MaterialModel model, Rgb emission = Rgb(0.0)) {
    Material m;
    m.name = std::move(name);
    m.model = model;
    m.emission = emission;
    return m;
}

inline Object object(Shape shape, int material_index) {
    Object o;
    o.shape = std::move(shape);
    o.material_index = material_index;
    return o;
}

inline Light light(LightShape shape, std::string name = "") {
    Light l;
    l.name = std::move(name);
    l.shadows = false; // unshadowed unless a test asks (shadow tests set it)
    l.shape = shape;
    return l;
}

/// A mesh object from explicit world-space triangles (identity transform).
inline Object mesh_object(std::shared_ptr<TriangleMesh> mesh, int material_index,
                          bool smooth = true) {
    Mesh m;
    m.smooth = smooth;
    m.data = std::move(mesh);
    return object(m, material_index);
}

/// Perspective camera at `eye` looking at `at`, W x H, one sample.
inline Scene base_scene(int w, int h, Vec3 eye, Vec3 at, double fov = 60.0) {
    Scene s;
    s.name = "raster-test";
    s.image = {w, h, 1};
    s.camera.position = eye;
    s.camera.look_at = at;
    s.camera.up = {0, 1, 0};
    s.camera.fov = fov;
    s.camera.near = 0.1;
    s.camera.far = 100.0;
    return s;
}

inline RenderResult render(const Scene& s, std::map<std::string, std::string> knobs = {}) {
    Options o;
    for (const auto& [k, v] : knobs)
        o.values[k] = SettingValue{v, {}};
    auto m = make_raster_method();
    auto r = m->render(s, o);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : RenderResult{};
}

} // namespace cl::raster_test
