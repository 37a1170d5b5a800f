#pragma once
/// The local lighting models of scenes/FORMAT.md, exactly as it defines them, shared by every
/// method (ray tracer now; rasterizer and GLSL later must reproduce these formulas). All in
/// double: a shading evaluation is cheap next to a ray cast, and RT-12 (Phong exponent
/// extremes) needs the dot products in double.
///
/// Parameter block (per model; names as in the scene file)
/// | model         | parameters                                  | radiance toward wo from one light sample |
/// |---------------|---------------------------------------------|-------------------------------------------|
/// | lambert       | albedo rho                                  | (rho/pi) E_perp (n.l)                       |
/// | phong         | albedo rho, specular k_s, exponent h        | (rho/pi) E_perp max(0,n.l) + k_s (E_perp/pi) max(0,r.v)^h, r = reflect(-l, n) |
/// | blinn-phong   | same                                        | as phong with max(0, n.h)^h, h = normalize(l + v) |
/// | phong, blinn  | + world.ambient I_a                         | + rho (x) I_a once per shading point (not per light) |
/// | cook-torrance | albedo rho, specular s, roughness, ior      | [rho/pi + s D G F / (4 (n.l)(n.v))] E_perp (n.l) |
/// | oren-nayar    | albedo rho, roughness sigma (radians)       | (rho/pi)(A + B max(0,cos(phi_i - phi_r)) sin(alpha) tan(beta)) E_perp (n.l) |
/// | mirror, glass | -                                           | none locally: recursion (optics.h)          |
///
/// Sources: Phong, "Illumination for computer generated pictures", CACM 18(6), 1975; Blinn,
/// "Models of light reflection for computer synthesized pictures", SIGGRAPH 1977, in the
/// empirical form of scenes/FORMAT.md (the 1/pi on the highlight puts it in the same units as
/// the diffuse term). Cook and Torrance, ACM TOG 1(1), 1982, with the GGX distribution and
/// the separable Smith shadowing of Walter, Marschner, Li, Torrance, "Microfacet Models for
/// Refraction through Rough Surfaces", EGSR 2007, eqs. 33 (D) and 34 (G1):
///   D(h)  = alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2),   alpha = roughness^2
///   G1(w) = 2 (n.w) / ((n.w) + sqrt(alpha^2 + (1 - alpha^2)(n.w)^2)),  G = G1(l) G1(v)
///   F     = Schlick with F0 = ((ior-1)/(ior+1))^2, evaluated at (v.h)
/// Oren and Nayar, "Generalization of Lambert's Reflectance Model", SIGGRAPH 1994, eq. 30
/// (the qualitative model): A = 1 - 0.5 sigma^2/(sigma^2 + 0.33), B = 0.45 sigma^2/(sigma^2 +
/// 0.09), alpha = max(theta_i, theta_r), beta = min(theta_i, theta_r).
///
/// Conventions this file adds where scenes/FORMAT.md is silent (say so in reviews):
/// - A light below the shading horizon (n.l <= 0) contributes nothing to ANY term, including
///   the phong/blinn highlight (the formula's max(0,r.v) alone would let a light behind an
///   open surface paint a highlight on its front).
/// - max(0, x)^h is 0 where x <= 0 for every h, including h = 0 (the limit from h > 0); pow is
///   never called with a zero base, so pow(0, 0) = 1 cannot switch the lobe on (RT-12).
/// - roughness = 0 in cook-torrance is a delta lobe that a light sample hits with probability
///   zero: the lobe is 0 there (instead of the 0/0 the formula gives).
/// - n is the shading normal turned toward the viewer (two-sided shading); wo and wi are unit
///   vectors pointing away from the surface.

#include "core/math/vec.h"
#include "core/scene/scene.h"

namespace cl {

/// max(0, x)^h with the convention above.
double clamped_power(double x, double h);

/// BRDF values f(wo, wi) of the physical models (1/sr per channel).
Rgb lambert_brdf(const Lambert& m);
Rgb cook_torrance_brdf(const CookTorrance& m, const Vec3& n, const Vec3& wo, const Vec3& wi);
Rgb oren_nayar_brdf(const OrenNayar& m, const Vec3& n, const Vec3& wo, const Vec3& wi);

/// GGX (Trowbridge-Reitz) normal distribution D for cos of the half-vector angle.
double ggx_distribution(double cos_h, double alpha);
/// Smith G1 for GGX.
double smith_g1_ggx(double cos_w, double alpha);

/// The per-light terms of the empirical models (radiance, W m^-2 sr^-1).
Rgb phong_radiance(const Phong& m, const Vec3& n, const Vec3& wo, const Vec3& wi,
                   const Rgb& e_perp);
Rgb blinn_phong_radiance(const BlinnPhong& m, const Vec3& n, const Vec3& wo, const Vec3& wi,
                         const Rgb& e_perp);

/// True for mirror and glass: no local term; the method recurses instead.
bool is_specular(const MaterialModel& m);
/// True for the models defined as a BRDF (lambert, cook-torrance, oren-nayar).
bool has_brdf(const MaterialModel& m);
/// f(wo, wi) for has_brdf models; zero for the others.
Rgb brdf(const MaterialModel& m, const Vec3& n, const Vec3& wo, const Vec3& wi);

/// Radiance reflected toward wo from one light sample of irradiance e_perp (at normal
/// incidence) arriving from wi, for any model (zero for mirror and glass). Ambient excluded.
Rgb reflected_radiance(const MaterialModel& m, const Vec3& n, const Vec3& wo, const Vec3& wi,
                       const Rgb& e_perp);

/// The ambient term rho (x) I_a of the empirical models, added once per shading point; zero
/// for every other model (scenes/FORMAT.md: world.ambient is used only by empirical models).
Rgb ambient_radiance(const MaterialModel& m, const Rgb& ambient);

/// The albedo of a model that has one (mirror: reflectance, glass: tint), for AOVs and tests.
Rgb model_albedo(const MaterialModel& m);

} // namespace cl
