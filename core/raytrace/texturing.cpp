#include "core/raytrace/texturing.h"

#include "core/base/check.h"

#include <cmath>
#include <limits>
#include <map>

namespace cl::rt {

Expected<SceneTextures> SceneTextures::load(const Scene& scene) {
    SceneTextures out;
    out.m_per_material.resize(scene.materials.size());
    std::vector<bool> used(scene.materials.size(), false);
    for (const Object& o : scene.objects) {
        const int mi = scene.material_index_of(o);
        if (mi >= 0) used[size_t(mi)] = true;
    }
    std::map<std::filesystem::path, std::shared_ptr<const Texture>> by_file;
    for (size_t mi = 0; mi < scene.materials.size(); ++mi) {
        const Material& m = scene.materials[mi];
        if (!m.texture || !used[mi]) continue;
        auto& slot = by_file[m.texture->path];
        if (!slot) {
            auto t = texture_of(*m.texture); // the loader's decoded copy
            if (!t) {
                Diagnostic d = t.error(); // keeps the kind (io or bad_input)
                d.message = "cannot load texture '" + m.texture->file + "' of material '" + m.name +
                            "': " + d.message;
                d.loc = m.texture->loc;
                return d;
            }
            slot = *t;
        }
        out.m_per_material[mi] = slot;
        out.m_any = true;
    }
    return out;
}

namespace {

/// dp of one differential direction transferred to the plane (n) of the hit at t along d.
Vec3 transfer(const Vec3& d_o, const Vec3& d_d, const Vec3& d, double t, const Vec3& n) {
    const Vec3 a = d_o + d_d * t;
    const double dt = -dot(a, n) / dot(d, n);
    return a + d * dt;
}

/// Least-squares (du, dv) of dp = dpdu du + dpdv dv (normal equations).
Vec2 solve_uv(const SurfaceUv& su, const Vec3& dp) {
    const double a11 = dot(su.dpdu, su.dpdu), a12 = dot(su.dpdu, su.dpdv),
                 a22 = dot(su.dpdv, su.dpdv);
    const double r1 = dot(su.dpdu, dp), r2 = dot(su.dpdv, dp);
    const double det = a11 * a22 - a12 * a12;
    if (!(det > 0.0)) return Vec2(0, 0); // degenerate parameterisation: magnification
    return Vec2((a22 * r1 - a12 * r2) / det, (a11 * r2 - a12 * r1) / det);
}

bool finite2(const Vec2& v) {
    return std::isfinite(v.x) && std::isfinite(v.y);
}

} // namespace

void uv_derivatives(const RayDifferential& rd, const Vec3& d, double t, const Vec3& n,
                    const SurfaceUv& su, Vec2& duv_dx, Vec2& duv_dy) {
    if (!rd.valid) {
        duv_dx = duv_dy = Vec2(0, 0);
        return;
    }
    duv_dx = solve_uv(su, transfer(rd.dodx, rd.dddx, d, t, n));
    duv_dy = solve_uv(su, transfer(rd.dody, rd.dddy, d, t, n));
    if (!finite2(duv_dx) || !finite2(duv_dy)) {
        constexpr double inf = std::numeric_limits<double>::infinity();
        duv_dx = duv_dy = Vec2(inf, inf); // unbounded footprint: the coarsest level
    }
}

RayDifferential reflected_differential(const RayDifferential& rd, const Vec3& d, double t,
                                       const Vec3& n) {
    if (!rd.valid) return {};
    RayDifferential out;
    out.valid = true;
    out.dodx = transfer(rd.dodx, rd.dddx, d, t, n);
    out.dody = transfer(rd.dody, rd.dddy, d, t, n);
    out.dddx = rd.dddx - n * (2.0 * dot(rd.dddx, n));
    out.dddy = rd.dddy - n * (2.0 * dot(rd.dddy, n));
    return out;
}

RayDifferential refracted_differential(const RayDifferential& rd, const Vec3& d, double t,
                                       const Vec3& n, double eta, const Vec3& t_dir) {
    if (!rd.valid) return {};
    RayDifferential out;
    out.valid = true;
    out.dodx = transfer(rd.dodx, rd.dddx, d, t, n);
    out.dody = transfer(rd.dody, rd.dddy, d, t, n);
    const double mu = 1.0 / eta, c = -dot(d, n), cos_t = -dot(t_dir, n);
    const double k = mu - mu * mu * c / cos_t;
    out.dddx = rd.dddx * mu + n * (k * -dot(rd.dddx, n));
    out.dddy = rd.dddy * mu + n * (k * -dot(rd.dddy, n));
    return out;
}

MaterialModel textured_model(const MaterialModel& model, const Rgb& texel) {
    MaterialModel m = model;
    std::visit(
        [&](auto& mm) {
            if constexpr (requires { mm.albedo; }) mm.albedo = mm.albedo * texel;
        },
        m);
    return m;
}

const MaterialModel& hit_model(const SceneTextures& textures, const EmbreeScene& rt, const Ray& ray,
                               const RtHit& h, const SurfaceHit& s, int mi, const Material& mat,
                               MaterialModel& storage, bool& looked_up) {
    const Texture* tex = textures.of_material(mi);
    looked_up = tex != nullptr;
    if (!tex) return mat.model;
    SurfaceUv su;
    CL_CHECK(rt.surface_uv(h, s, su)); // unsupported() rejects shapes without uv
    Vec2 dx, dy;
    uv_derivatives(ray.diff, ray.d, s.t, s.ng, su, dx, dy);
    const Vec3f texel = tex->sample(su.uv, dx, dy, mat.filter, mat.wrap);
    storage = textured_model(mat.model, Rgb(texel));
    return storage;
}

ShadedHit::ShadedHit(const Scene& scene, const SceneTextures& textures, const EmbreeScene& rt,
                     const std::vector<int>& material, const Ray& ray, const RtHit& h,
                     const SurfaceHit& s)
    : front(dot(ray.d, s.ng) < 0.0), ng(front ? s.ng : -s.ng), ns(front ? s.ns : -s.ns), wo(-ray.d),
      mi(material[size_t(h.object)]), mat(scene.materials[size_t(mi)]) {
    model = &hit_model(textures, rt, ray, h, s, mi, mat, m_textured, looked_up);
}

Pass texture_pass(const Scene& scene) {
    const bool textured =
        uses_material(scene, [](const Material& m) { return m.texture.has_value(); });
    return {"texture sampling", textured,
            textured ? "an object uses a textured material" : "no object uses a textured material"};
}

} // namespace cl::rt
