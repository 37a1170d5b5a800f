#pragma once
/// Texturing for both ray tracers (raytrace, pathtrace): the textures of a scene loaded once
/// per render, the texel that multiplies a material's albedo at a hit, and the ray
/// differentials that give trilinear filtering its footprint.
///
/// Footprint (Igehy, "Tracing Ray Differentials", SIGGRAPH 1999):
/// - a camera ray carries the derivatives of its origin and direction for one pixel step in x
///   and y (CameraSetup::differential);
/// - at a hit at distance t along unit d, they are transferred to the tangent plane of the
///   surface, normal n (Igehy eq. 10-12): dp = (do + t dd) + dt d, dt = -((do + t dd) . n) / (d .
///   n);
/// - du, dv solve dp = dp/du du + dp/dv dv in the least-squares sense (the normal equations
///   of the 2x2 system, exact since dp lies in the tangent plane); a degenerate
///   parameterisation (a sphere's pole) gives du = dv = 0 there, i.e. magnification;
/// - a non-finite result (a ray grazing the plane, d . n = 0) is an unbounded footprint: the
///   texture's coarsest level (du = dv = inf), never a NaN in the level select;
/// - reflected and refracted rays carry transferred differentials (Igehy eq. 14-17) with the
///   surface treated as locally flat (dn = 0): exact for quads, boxes and flat triangles; on
///   curved mirrors or glass the footprint of what is seen through them is underestimated.

#include "core/base/diagnostics.h"
#include "core/image/texture.h"
#include "core/raytrace/camera.h"
#include "core/raytrace/embree_scene.h"
#include "core/scene/method.h"
#include "core/scene/scene.h"

#include <memory>
#include <vector>

namespace cl::rt {

/// Every texture of the scene, each file loaded once; indexed by material.
class SceneTextures {
  public:
    /// Loads every texture a material in use refers to. A file that cannot be read is the
    /// texture's Diagnostic at the scene's `texture = ...` location.
    static Expected<SceneTextures> load(const Scene& scene);
    /// The texture of material mi, or null.
    const Texture* of_material(int mi) const {
        return mi >= 0 && size_t(mi) < m_per_material.size() ? m_per_material[size_t(mi)].get()
                                                             : nullptr;
    }
    bool any() const { return m_any; }

  private:
    std::vector<std::shared_ptr<const Texture>> m_per_material;
    bool m_any = false;
};

/// The uv derivatives per pixel step at a hit (see the header comment). `n` is the
/// geometric normal of the hit, `t` the double ray's parameter.
void uv_derivatives(const RayDifferential& rd, const Vec3& d, double t, const Vec3& n,
                    const SurfaceUv& su, Vec2& duv_dx, Vec2& duv_dy);

/// Differentials of the ray spawned at a hit (origin = the transferred dp; dn = 0).
/// reflect: r = d - 2 (d . n) n, dr = dd - 2 (dd . n) n.
RayDifferential reflected_differential(const RayDifferential& rd, const Vec3& d, double t,
                                       const Vec3& n);
/// refract (n on the incident side, eta = n_t / n_i, t_dir the refracted unit direction):
/// t_dir = mu d + (mu c - cos_t) n with mu = 1 / eta, c = -d . n, cos_t = -t_dir . n; then
/// dt_dir = mu dd + (mu - mu^2 c / cos_t) dc n, dc = -dd . n.
RayDifferential refracted_differential(const RayDifferential& rd, const Vec3& d, double t,
                                       const Vec3& n, double eta, const Vec3& t_dir);

/// The material's model with its albedo multiplied by `texel` (lambert, phong, blinn-phong,
/// cook-torrance, oren-nayar; mirror and glass are unsupported with a texture).
MaterialModel textured_model(const MaterialModel& model, const Rgb& texel);

/// The "texture sampling" pass of both ray tracers: needed only when an object uses a
/// textured material.
Pass texture_pass(const Scene& scene);

/// The model to shade a hit of material `mi` with, for both ray tracers: the material's own
/// model when it has no texture, else its model with the albedo multiplied by the texel at the
/// hit (filtered with the ray's footprint), stored in `storage`. `looked_up` says whether a
/// texel was read (the texture_lookups counter).
const MaterialModel& hit_model(const SceneTextures& textures, const EmbreeScene& rt, const Ray& ray,
                               const RtHit& h, const SurfaceHit& s, int mi, const Material& mat,
                               MaterialModel& storage, bool& looked_up);

/// A hit as both ray tracers shade it: the side the ray sees, the normals turned toward the
/// ray (two-sided surfaces, core/shading/brdf.h), the hit's material and the model to shade it
/// with (hit_model). Not copyable: `model` may point at the textured model it holds.
class ShadedHit {
  public:
    /// `material` is the material index of every scene object.
    ShadedHit(const Scene& scene, const SceneTextures& textures, const EmbreeScene& rt,
              const std::vector<int>& material, const Ray& ray, const RtHit& h,
              const SurfaceHit& s);
    ShadedHit(const ShadedHit&) = delete;
    ShadedHit& operator=(const ShadedHit&) = delete;

    bool front;          ///< the ray arrives on the side the geometric normal points to
    Vec3 ng, ns, wo;     ///< normals toward the ray, and -d
    int mi;              ///< material index
    const Material& mat; ///< the hit's material
    const MaterialModel* model = nullptr;
    bool looked_up = false; ///< a texel was read (the texture_lookups counter)
    /// The emitted radiance toward the ray (emission is front-only).
    Rgb emission() const { return front ? mat.emission : Rgb(0.0); }

  private:
    MaterialModel m_textured;
};

} // namespace cl::rt
