#pragma once
/// What both ray tracers (raytrace, pathtrace) share: the double-precision camera ray of
/// scenes/FORMAT.md (vertical fov, pixel (i, j) spans [i, i+1) x [j, j+1), row 0 at the top,
/// rays clipped to near/far like a rasterizer), and material lookup. One copy, so the two
/// methods cannot drift apart; the analytic oracle keeps its own on purpose.

#include "core/math/transform.h"
#include "core/raytrace/embree_scene.h"
#include "core/scene/method.h"
#include "core/scene/scene.h"

#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

namespace cl::rt {

/// Ray differentials (Igehy, "Tracing Ray Differentials", SIGGRAPH 1999): the derivatives of
/// the origin and the unit direction with respect to one pixel step in x and in y. Only set
/// (valid) when a scene samples textures; a ray without them (pathtrace after a diffuse
/// bounce) has no footprint, and the texture lookup treats it as magnification (level 0).
struct RayDifferential {
    bool valid = false;
    Vec3 dodx, dddx, dody, dddy;
};

/// A ray in double; Embree traces its float rounding (embree_scene.h's precision model).
struct Ray {
    Vec3 o, d; ///< d unit
    float t_near = 0.0f;
    float t_far = std::numeric_limits<float>::infinity();
    RayDifferential diff;
    RtRay embree() const { return {Vec3f(o), Vec3f(d), t_near, t_far}; }
};

struct CameraSetup {
    CameraFrame frame;
    Vec3 eye;
    bool ortho = false;
    double half_h = 1.0, aspect = 1.0; ///< tan(fov/2) or height/2
    double near = 0.01, far = 100.0;
    int width = 1, height = 1;

    explicit CameraSetup(const Scene& s) {
        frame = camera_frame(s.camera.position, s.camera.look_at, s.camera.up);
        eye = s.camera.position;
        ortho = s.camera.type == CameraType::orthographic;
        half_h = ortho ? 0.5 * s.camera.height
                       : std::tan(0.5 * s.camera.fov * (std::numbers::pi / 180.0));
        width = s.image.width;
        height = s.image.height;
        aspect = double(width) / double(height);
        near = s.camera.near;
        far = s.camera.far;
    }

    /// The ray through image point (px, py) in pixel units (pixel (i, j) spans [i, i+1) x [j, j+1)).
    Ray ray(double px, double py) const {
        const double x = (2.0 * px / width - 1.0) * half_h * aspect;
        const double y = (1.0 - 2.0 * py / height) * half_h;
        Ray r;
        if (ortho) {
            r.o = eye + frame.right * x + frame.up * y;
            r.d = frame.forward;
            r.t_near = float(near);
            r.t_far = float(far);
        } else {
            const Vec3 d = normalize(frame.forward + frame.right * x + frame.up * y);
            r.o = eye;
            r.d = d;
            const double cz = dot(d, frame.forward);
            r.t_near = float(near / cz);
            r.t_far = float(far / cz);
        }
        return r;
    }

    /// Differentials of ray(px, py) for a step of `step_x` pixels in px and `step_y` in py: the
    /// spacing of the pixel's samples, so that a supersampled pixel's texture footprint shrinks
    /// with its samples as the supersampling rasterizer's and GL's derivatives do (they are taken
    /// between neighbouring sub-samples of the ordered grid); 1 x 1 is one sample per pixel.
    /// Orthographic: the origin moves by 2 half_h aspect / W along right and -2 half_h / H along
    /// up, the direction is fixed. Perspective: d = w / |w| with w = forward + x right + y up, so
    /// dd = (|w|^2 dw - (w . dw) w) / |w|^3 (Igehy eq. 6), dw = right dx or up dy.
    RayDifferential differential(double px, double py, double step_x_pixels = 1.0,
                                 double step_y_pixels = 1.0) const {
        RayDifferential rd;
        rd.valid = true;
        const Vec3 step_x = frame.right * (2.0 * half_h * aspect * step_x_pixels / width);
        const Vec3 step_y = frame.up * (-2.0 * half_h * step_y_pixels / height);
        if (ortho) {
            rd.dodx = step_x;
            rd.dody = step_y;
            return rd;
        }
        const double x = (2.0 * px / width - 1.0) * half_h * aspect;
        const double y = (1.0 - 2.0 * py / height) * half_h;
        const Vec3 w = frame.forward + frame.right * x + frame.up * y;
        const double ww = dot(w, w), inv = 1.0 / (ww * std::sqrt(ww));
        rd.dddx = (step_x * ww - w * dot(w, step_x)) * inv;
        rd.dddy = (step_y * ww - w * dot(w, step_y)) * inv;
        return rd;
    }
};

inline bool uses_material(const Scene& scene, bool (*pred)(const Material&)) {
    for (const auto& o : scene.objects) {
        const int mi = scene.material_index_of(o);
        if (mi >= 0 && pred(scene.materials[size_t(mi)])) return true;
    }
    return false;
}

/// The reasons both ray tracers share for not rendering a scene: an unresolved material, a
/// texture on a material without an albedo (mirror, glass) or on a shape without uv (CSG, a
/// mesh without vt), an unloaded mesh. `per_material` adds a method's own reasons, once per
/// material in use.
inline std::vector<std::string> unsupported_common(
    const Scene& scene, const std::string& method,
    const std::function<void(const Material&, std::vector<std::string>&)>& per_material = {}) {
    std::vector<std::string> why;
    object_reasons(scene, why, [&](size_t i, const Object& o, int mi, bool first_use) {
        const Material& m = scene.materials[size_t(mi)];
        if (first_use) {
            if (m.texture &&
                (std::holds_alternative<Mirror>(m.model) || std::holds_alternative<Glass>(m.model)))
                why.push_back(fmt::format(
                    "material '{}' is textured ('{}') but a {} material has "
                    "no albedo for the texture to multiply ({})",
                    m.name, m.texture->file,
                    std::holds_alternative<Mirror>(m.model) ? "mirror" : "glass", method));
            if (per_material) per_material(m, why);
        }
        if (m.texture && !shape_has_uv(o) &&
            !(std::holds_alternative<Mesh>(o.shape) && !std::get<Mesh>(o.shape).data))
            why.push_back(fmt::format(
                "object {} has textured material '{}' but {} has no texture coordinates ({})", i,
                m.name,
                std::holds_alternative<Csg>(o.shape) ? "a CSG object"
                                                     : "its mesh (no vt in the OBJ)",
                method));
    });
    return why;
}

} // namespace cl::rt
