#include "core/shading/brdf.h"
#include "core/base/overloaded.h"

#include "core/shading/optics.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cl {

namespace {

constexpr double inv_pi = std::numbers::inv_pi;

// Oren-Nayar constants of eq. 30 (Oren and Nayar 1994): A = 1 - 0.5 s/(s + 0.33),
// B = 0.45 s/(s + 0.09), s = sigma^2.
constexpr double on_a_half = 0.5, on_a_denominator = 0.33;
constexpr double on_b_scale = 0.45, on_b_denominator = 0.09;

/// sin^2 of an angle from its cosine without the 1 - c^2 cancellation near c = 1.
double sin2_from_cos(double c) {
    return std::max(0.0, (1.0 - c) * (1.0 + c));
}

} // namespace

double clamped_power(double x, double h) {
    return x > 0.0 ? std::pow(x, h) : 0.0;
}

Rgb lambert_brdf(const Lambert& m) {
    return m.albedo * inv_pi;
}

double ggx_distribution(double cos_h, double alpha) {
    if (cos_h <= 0.0 || alpha == 0.0) return 0.0;
    // (n.h)^2 (alpha^2 - 1) + 1 rewritten as sin^2 + alpha^2 cos^2: the same value, without
    // the cancellation of 1 - (n.h)^2 when alpha is small and h is near n.
    const double a2 = alpha * alpha;
    const double c2 = cos_h * cos_h;
    const double k = sin2_from_cos(cos_h) + a2 * c2;
    return a2 / (std::numbers::pi * k * k);
}

double smith_g1_ggx(double cos_w, double alpha) {
    if (cos_w <= 0.0) return 0.0;
    // alpha^2 + (1 - alpha^2) c^2 = c^2 + alpha^2 s^2 (same value, no cancellation).
    const double root = std::sqrt(cos_w * cos_w + alpha * alpha * sin2_from_cos(cos_w));
    return 2.0 * cos_w / (cos_w + root);
}

Rgb cook_torrance_brdf(const CookTorrance& m, const Vec3& n, const Vec3& wo, const Vec3& wi) {
    const Rgb diffuse = m.albedo * inv_pi;
    const double cos_i = dot(n, wi), cos_o = dot(n, wo);
    if (cos_i <= 0.0 || cos_o <= 0.0) return diffuse;
    const double alpha = m.roughness * m.roughness;
    if (alpha == 0.0) return diffuse; // delta lobe: see the header's conventions
    const Vec3 h = normalize(wi + wo);
    const double d = ggx_distribution(dot(n, h), alpha);
    const double g = smith_g1_ggx(cos_i, alpha) * smith_g1_ggx(cos_o, alpha);
    const double f = fresnel_schlick(dot(wo, h), schlick_f0(m.ior));
    return diffuse + m.specular * (d * g * f / (4.0 * cos_i * cos_o));
}

Rgb oren_nayar_brdf(const OrenNayar& m, const Vec3& n, const Vec3& wo, const Vec3& wi) {
    const double s2 = m.roughness * m.roughness;
    const double a = 1.0 - on_a_half * s2 / (s2 + on_a_denominator);
    const double b = on_b_scale * s2 / (s2 + on_b_denominator);
    const double cos_i = dot(n, wi), cos_o = dot(n, wo);
    if (cos_i <= 0.0 || cos_o <= 0.0) return m.albedo * (inv_pi * a);
    const double sin_i = std::sqrt(sin2_from_cos(cos_i)), sin_o = std::sqrt(sin2_from_cos(cos_o));
    double term = 0.0;
    if (sin_i > 0.0 && sin_o > 0.0) {
        // cos(phi_i - phi_r) from the tangent-plane projections of wi and wo.
        const Vec3 ti = wi - n * cos_i, to = wo - n * cos_o;
        const double cos_phi = std::clamp(dot(ti, to) / (sin_i * sin_o), -1.0, 1.0);
        // sin(alpha) tan(beta) with alpha = max(theta), beta = min(theta):
        // = sin_i sin_o / cos(min theta) = sin_i sin_o / max(cos_i, cos_o).
        term = std::max(0.0, cos_phi) * sin_i * sin_o / std::max(cos_i, cos_o);
    }
    return m.albedo * (inv_pi * (a + b * term));
}

Rgb phong_radiance(const Phong& m, const Vec3& n, const Vec3& wo, const Vec3& wi,
                   const Rgb& e_perp) {
    const double cos_i = dot(n, wi);
    if (cos_i <= 0.0) return Rgb(0.0);
    const Vec3 r = reflect(-wi, n);
    const double lobe = clamped_power(dot(r, wo), m.exponent);
    return m.albedo * e_perp * (inv_pi * cos_i) + m.specular * e_perp * (inv_pi * lobe);
}

Rgb blinn_phong_radiance(const BlinnPhong& m, const Vec3& n, const Vec3& wo, const Vec3& wi,
                         const Rgb& e_perp) {
    const double cos_i = dot(n, wi);
    if (cos_i <= 0.0) return Rgb(0.0);
    const Vec3 hv = wi + wo;
    const double hl = length(hv);
    // wi = -wo exactly: the half vector is undefined and n.h has no maximum; the lobe is off.
    const double lobe = hl > 0.0 ? clamped_power(dot(n, hv / hl), m.exponent) : 0.0;
    return m.albedo * e_perp * (inv_pi * cos_i) + m.specular * e_perp * (inv_pi * lobe);
}

bool is_specular(const MaterialModel& m) {
    return std::holds_alternative<Mirror>(m) || std::holds_alternative<Glass>(m);
}

bool has_brdf(const MaterialModel& m) {
    return std::holds_alternative<Lambert>(m) || std::holds_alternative<CookTorrance>(m) ||
           std::holds_alternative<OrenNayar>(m);
}

Rgb brdf(const MaterialModel& model, const Vec3& n, const Vec3& wo, const Vec3& wi) {
    return std::visit(Overloaded{
                          [&](const Lambert& m) { return lambert_brdf(m); },
                          [&](const CookTorrance& m) { return cook_torrance_brdf(m, n, wo, wi); },
                          [&](const OrenNayar& m) { return oren_nayar_brdf(m, n, wo, wi); },
                          [&](const Phong&) { return Rgb(0.0); },
                          [&](const BlinnPhong&) { return Rgb(0.0); },
                          [&](const Mirror&) { return Rgb(0.0); },
                          [&](const Glass&) { return Rgb(0.0); },
                      },
                      model);
}

Rgb reflected_radiance(const MaterialModel& model, const Vec3& n, const Vec3& wo, const Vec3& wi,
                       const Rgb& e_perp) {
    const double cos_i = dot(n, wi);
    return std::visit(
        Overloaded{
            [&](const Phong& m) { return phong_radiance(m, n, wo, wi, e_perp); },
            [&](const BlinnPhong& m) { return blinn_phong_radiance(m, n, wo, wi, e_perp); },
            [&](const Lambert& m) {
                return cos_i > 0.0 ? lambert_brdf(m) * e_perp * cos_i : Rgb(0.0);
            },
            [&](const CookTorrance& m) {
                return cos_i > 0.0 ? cook_torrance_brdf(m, n, wo, wi) * e_perp * cos_i : Rgb(0.0);
            },
            [&](const OrenNayar& m) {
                return cos_i > 0.0 ? oren_nayar_brdf(m, n, wo, wi) * e_perp * cos_i : Rgb(0.0);
            },
            [&](const Mirror&) { return Rgb(0.0); },
            [&](const Glass&) { return Rgb(0.0); },
        },
        model);
}

Rgb ambient_radiance(const MaterialModel& model, const Rgb& ambient) {
    return std::visit(Overloaded{
                          [&](const Phong& m) { return m.albedo * ambient; },
                          [&](const BlinnPhong& m) { return m.albedo * ambient; },
                          [&](const Lambert&) { return Rgb(0.0); },
                          [&](const CookTorrance&) { return Rgb(0.0); },
                          [&](const OrenNayar&) { return Rgb(0.0); },
                          [&](const Mirror&) { return Rgb(0.0); },
                          [&](const Glass&) { return Rgb(0.0); },
                      },
                      model);
}

Rgb model_albedo(const MaterialModel& model) {
    return std::visit(Overloaded{
                          [](const Phong& m) { return m.albedo; },
                          [](const BlinnPhong& m) { return m.albedo; },
                          [](const Lambert& m) { return m.albedo; },
                          [](const CookTorrance& m) { return m.albedo; },
                          [](const OrenNayar& m) { return m.albedo; },
                          [](const Mirror& m) { return m.reflectance; },
                          [](const Glass& m) { return m.tint; },
                      },
                      model);
}

} // namespace cl
