#pragma once
/// The calibration scenes of scenes/calibration/*.toml built in code, value for value, so the
/// raytrace-vs-analytic tests run without the TOML loader. Keep in sync with the files (the
/// file-based test, when the loader is built, checks the same numbers from the files).

#include "core/scene/scene.h"

#include <cmath>
#include <string>
#include <vector>

namespace cl::testing {

inline Material make_material(std::string name, MaterialModel model, Rgb emission = Rgb(0.0)) {
    Material m;
    m.name = std::move(name);
    m.model = model;
    m.emission = emission;
    return m;
}

inline Object make_object(Shape shape, std::string material, int index) {
    Object o;
    o.shape = std::move(shape);
    o.material = std::move(material);
    o.material_index = index;
    return o;
}

inline Light make_light(LightShape shape, std::string name = "", bool shadows = true) {
    Light l;
    l.shape = shape;
    l.name = std::move(name);
    l.shadows = shadows;
    return l;
}

/// Camera 2 m above the origin looking down, 64 x 64, fov 50; the floor of lambert-point.toml.
inline Scene floor_scene(std::string name) {
    Scene s;
    s.name = std::move(name);
    s.image = {64, 64, 1};
    s.camera.type = CameraType::perspective;
    s.camera.position = {0, 2, 0};
    s.camera.look_at = {0, 0, 0};
    s.camera.up = {0, 0, -1};
    s.camera.fov = 50;
    s.camera.near = 0.01;
    s.camera.far = 100;
    s.materials.push_back(make_material("floor", Lambert{{0.8, 0.5, 0.25}}));
    s.objects.push_back(make_object(Quad{{0, 0, -0.0145721}, {4, 0, 0}, {0, 0, -4}}, "floor", 0));
    return s;
}

inline Scene lambert_point() {
    Scene s = floor_scene("lambert-point");
    s.lights.push_back(make_light(PointLight{{0.3, 1.2, 0.2}, {6, 5, 4}}, "key"));
    return s;
}

inline Scene lambert_directional() {
    Scene s = floor_scene("lambert-directional");
    s.lights.push_back(make_light(DirectionalLight{{0.0, -0.8, -0.6}, {2, 1.5, 1}}, "sun"));
    return s;
}

inline Scene spot_light() {
    Scene s = floor_scene("spot-light");
    s.lights.push_back(
        make_light(SpotLight{{0.1, 1.5, -0.05}, {0, -1, 0}, {20, 16, 12}, 30.0, 0.4}, "spot"));
    return s;
}

/// phong-highlight.toml / blinn-phong-highlight.toml: the floor with an empirical highlight.
inline Scene highlight_scene(std::string name, MaterialModel model) {
    Scene s = floor_scene(std::move(name));
    s.world.ambient = {0.05, 0.05, 0.05};
    s.materials[0].model = model;
    s.lights.push_back(make_light(PointLight{{0.3, 1.2, 0.2}, {6, 5, 4}}, "key"));
    return s;
}

inline Scene phong_highlight() {
    return highlight_scene("phong-highlight", Phong{{0.6, 0.5, 0.4}, {0.5, 0.5, 0.5}, 40.0});
}

inline Scene blinn_phong_highlight() {
    return highlight_scene("blinn-phong-highlight",
                           BlinnPhong{{0.6, 0.5, 0.4}, {0.5, 0.5, 0.5}, 80.0});
}

inline Scene mirror_emitter() {
    Scene s;
    s.name = "mirror-emitter";
    s.image = {64, 64, 1};
    s.camera.position = {0, 0, 3};
    s.camera.look_at = {0, 0, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 45;
    s.world.background = {0.1, 0.2, 0.3};
    s.materials.push_back(make_material("chrome", Mirror{{0.7, 0.5, 0.3}}));
    s.materials.push_back(make_material("panel", Lambert{{0, 0, 0}}, {2, 3, 4}));
    s.objects.push_back(make_object(Quad{{0, 0.0194163, 0}, {2, 0, 0}, {0, 2, 0}}, "chrome", 0));
    s.objects.push_back(make_object(Quad{{-1, 0, 4}, {0, 6, 0}, {4, 0, 0}}, "panel", 1));
    return s;
}

inline Scene glass_slab_emitter() {
    Scene s;
    s.name = "glass-slab-emitter";
    s.image = {64, 64, 1};
    s.camera.position = {0, 0, 3};
    s.camera.look_at = {0, 0, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 30;
    s.world.background = {0.1, 0.2, 0.3};
    s.materials.push_back(make_material("glass", Glass{1.5, {1, 1, 1}}));
    s.materials.push_back(make_material("panel", Lambert{{0, 0, 0}}, {2, 3, 4}));
    s.objects.push_back(make_object(Box{{-2, -1.9878586, -0.1}, {2, 2.0121414, 0.1}}, "glass", 0));
    s.objects.push_back(make_object(Quad{{0, 0, -1}, {6, 0, 0}, {0, 6, 0}}, "panel", 1));
    return s;
}

/// scenes/calibration/furnace.toml: the camera inside the box [-1, 1]^3 of six 2.2 x 2.2 quads
/// with inward front faces, one lambert material (albedo rho, emission e), no lights. Not in
/// calibration_cases(): raytrace (Whitted) cannot match it; the file lists methods = pathtrace.
inline Scene furnace(Rgb rho = {0.5, 0.4, 0.25}, Rgb e = {1.0, 1.5, 3.0}) {
    Scene s;
    s.name = "furnace";
    s.image = {32, 32, 1};
    s.camera.type = CameraType::perspective;
    s.camera.position = {0.3, -0.2, 0.4};
    s.camera.look_at = {-0.5, 0.3, -1.0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 100;
    s.camera.near = 0.01;
    s.camera.far = 100;
    s.materials.push_back(make_material("wall", Lambert{rho}, e));
    const double w = 2.2;
    const Vec3 X{w, 0, 0}, Y{0, w, 0}, Z{0, 0, w};
    // File order: floor, ceiling, left, right, back, front; u x v points into the box.
    s.objects.push_back(make_object(Quad{{0, -1, 0}, Z, X}, "wall", 0));
    s.objects.push_back(make_object(Quad{{0, 1, 0}, X, Z}, "wall", 0));
    s.objects.push_back(make_object(Quad{{-1, 0, 0}, Y, Z}, "wall", 0));
    s.objects.push_back(make_object(Quad{{1, 0, 0}, Z, Y}, "wall", 0));
    s.objects.push_back(make_object(Quad{{0, 0, -1}, X, Y}, "wall", 0));
    s.objects.push_back(make_object(Quad{{0, 0, 1}, Y, X}, "wall", 0));
    return s;
}

/// scenes/calibration/area-light.toml: camera 0.8 m above the floor (below the light), fov 60;
/// a 0.8 x 0.5 m rectangle 1 m up emitting down, L_e = (3, 2.5, 2).
inline Scene area_light() {
    Scene s = floor_scene("area-light");
    s.camera.position = {0, 0.8, 0};
    s.camera.fov = 60;
    s.objects[0].shape = Quad{{0, 0, -0.00721688}, {4, 0, 0}, {0, 0, -4}};
    s.lights.push_back(
        make_light(AreaLight{{0.15, 1.0, -0.1}, {0.8, 0, 0}, {0, 0, 0.5}, {3, 2.5, 2}}, "panel"));
    return s;
}

/// One rectangle of camera-grid.toml: the pixels it covers and its depth along the view axis.
struct GridRect {
    int i0, i1, j0, j1; ///< pixel columns [i0, i1), rows [j0, j1)
    double depth;
    Rgb emission;
};

inline std::vector<GridRect> camera_grid_rects() {
    return {{10, 14, 8, 11, 2.0, {1.0, 0.2, 0.1}},  {40, 43, 30, 32, 3.5, {0.1, 0.9, 0.3}},
            {55, 60, 3, 7, 5.0, {0.2, 0.3, 1.2}},   {1, 3, 40, 41, 1.5, {0.7, 0.7, 0.2}},
            {28, 32, 21, 24, 4.2, {0.5, 0.5, 0.5}}, {60, 63, 44, 46, 2.7, {0.9, 0.1, 0.8}},
            {30, 35, 22, 26, 6.0, {0.3, 0.6, 0.9}}};
}

/// scenes/calibration/camera-grid.toml, its rectangles built here from the camera frame as the
/// file's were (the file holds 12 digits; every edge is 0.5 px from a pixel centre, so the
/// point-sampled images are identical).
inline Scene camera_grid() {
    Scene s;
    s.name = "camera-grid";
    s.image = {64, 48, 1};
    s.camera.type = CameraType::perspective;
    s.camera.position = {0.5, 0.8, 4.0};
    s.camera.look_at = {0.1, 0.2, 0.0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 40;
    s.camera.near = 0.01;
    s.camera.far = 100;
    s.world.background = {0.02, 0.03, 0.05};
    const Vec3 f = normalize(s.camera.look_at - s.camera.position);
    const Vec3 r = normalize(cross(f, s.camera.up));
    const Vec3 u = cross(r, f);
    const double t = std::tan(40.0 * 3.14159265358979323846 / 360.0), aspect = 64.0 / 48.0;
    const auto ix = [&](double px) { return (2 * px / 64 - 1) * t * aspect; };
    const auto iy = [&](double py) { return (1 - 2 * py / 48) * t; };
    int k = 0;
    for (const GridRect& g : camera_grid_rects()) {
        const double x0 = ix(g.i0), x1 = ix(g.i1), y0 = iy(g.j1), y1 = iy(g.j0);
        const Vec3 c =
            s.camera.position + (f + r * (0.5 * (x0 + x1)) + u * (0.5 * (y0 + y1))) * g.depth;
        const std::string name = "e" + std::to_string(k);
        s.materials.push_back(make_material(name, Lambert{{0, 0, 0}}, g.emission));
        s.objects.push_back(
            make_object(Quad{c, r * (g.depth * (x1 - x0)), u * (g.depth * (y1 - y0))}, name, k));
        ++k;
    }
    return s;
}

struct CalibrationCase {
    std::string name;
    Scene (*make)();
    double max_rel; ///< the "raytrace:analytic" tolerance written in the scene file
};

inline std::vector<CalibrationCase> calibration_cases() {
    return {
        {"lambert_point", &lambert_point, 1e-6},
        {"lambert_directional", &lambert_directional, 1e-6},
        {"spot_light", &spot_light, 1e-6},
        {"mirror_emitter", &mirror_emitter, 1e-6},
        {"glass_slab_emitter", &glass_slab_emitter, 1e-6},
        {"camera_grid", &camera_grid, 1e-6},
    };
}

/// Calibration scenes whose sampled methods are not exact (area lights: stratified light
/// samples), so they stay out of calibration_cases(), whose tests demand zero variance and
/// 1e-6; max_rel is still the file's "raytrace:analytic" tolerance (with its settings).
inline std::vector<CalibrationCase> sampled_calibration_cases() {
    return {{"area_light", &area_light, 3e-3}};
}

/// Calibration scenes of the empirical models with an ambient term: pathtrace refuses them
/// (ambient would count the indirect light twice), so they stay out of calibration_cases().
inline std::vector<CalibrationCase> highlight_calibration_cases() {
    return {{"phong_highlight", &phong_highlight, 1e-6},
            {"blinn_phong_highlight", &blinn_phong_highlight, 1e-6}};
}

/// Every calibration file's in-code copy (raytrace_calibration_files_test.cpp).
inline std::vector<CalibrationCase> all_calibration_cases() {
    auto all = calibration_cases();
    for (auto& c : sampled_calibration_cases())
        all.push_back(c);
    for (auto& c : highlight_calibration_cases())
        all.push_back(c);
    return all;
}

} // namespace cl::testing
