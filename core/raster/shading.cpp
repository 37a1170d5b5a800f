#include "core/raster/shading.h"

#include "core/shading/brdf.h"
#include "core/shading/lights.h"

#include <type_traits>

namespace cl::raster {

MaterialModel with_albedo_scaled(const MaterialModel& m, const Rgb& t) {
    return std::visit(
        [&](auto model) -> MaterialModel {
            using M = std::decay_t<decltype(model)>;
            if constexpr (std::is_same_v<M, Mirror> || std::is_same_v<M, Glass>)
                return model;
            else {
                model.albedo = model.albedo * t;
                return model;
            }
        },
        m);
}

MaterialModel without_specular(const MaterialModel& m) {
    return std::visit(
        [&](auto model) -> MaterialModel {
            using M = std::decay_t<decltype(model)>;
            if constexpr (std::is_same_v<M, Phong> || std::is_same_v<M, BlinnPhong> ||
                          std::is_same_v<M, CookTorrance>)
                model.specular = Rgb(0.0);
            return model;
        },
        m);
}

Rgb local_radiance(const MaterialModel& m, const Scene& scene, const Vec3& p, const Vec3& n,
                   const Vec3& wo) {
    Rgb L = ambient_radiance(m, scene.world.ambient);
    const StrataGrid one{};
    for (const Light& light : scene.lights) {
        if (!is_delta_light(light.shape)) continue;
        const LightSample ls = sample_light(light.shape, p, one, 0, 0.5, 0.5);
        // Same rule as the ray tracer: below the horizon or a zero sample adds nothing.
        if (ls.e_perp == Rgb(0.0) || !(dot(n, ls.wi) > 0.0)) continue;
        L += reflected_radiance(m, n, wo, ls.wi, ls.e_perp);
    }
    return L;
}

SplitRadiance split_radiance(const MaterialModel& m, const Scene& scene, const Vec3& p,
                             const Vec3& n, const Vec3& wo) {
    SplitRadiance r;
    r.diffuse = local_radiance(without_specular(m), scene, p, n, wo);
    r.rest = local_radiance(with_albedo_scaled(m, Rgb(0.0)), scene, p, n, wo);
    return r;
}

} // namespace cl::raster
