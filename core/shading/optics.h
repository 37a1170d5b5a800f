#pragma once
/// Specular optics: perfect mirror reflection, Snell refraction, the exact unpolarised
/// dielectric Fresnel reflectance with total internal reflection, and Schlick's approximation
/// (only for the Cook-Torrance lobe, where scenes/FORMAT.md asks for it). All in double.
///
/// Parameter block
/// | name      | type   | meaning                                                          |
/// |-----------|--------|------------------------------------------------------------------|
/// | cos_i     | double | cosine of the incidence angle, measured on the incident side, >= 0 |
/// | eta       | double | relative index n_t / n_i across the interface (1.5: air -> glass) |
///
/// Formulas (Born and Wolf, "Principles of Optics", 7th ed., section 1.5.2; the same form as
/// pbrt-v4 FrDielectric, Pharr, Jakob, Humphreys, PBRT 4th ed., section 9.5):
///   sin^2 t = (1 - cos^2 i) / eta^2;  sin^2 t >= 1  =>  total internal reflection, R = 1
///   r_s = (cos i - eta cos t) / (cos i + eta cos t)
///   r_p = (eta cos i - cos t) / (eta cos i + cos t)
///   R   = (r_s^2 + r_p^2) / 2                        (unpolarised light)
///   Snell: t = d / eta + (cos i / eta - cos t) n      (n on the incident side, unit d)
/// Schlick (1994): F = F0 + (1 - F0)(1 - cos)^5 with F0 = ((ior - 1) / (ior + 1))^2.

#include "core/math/vec.h"

namespace cl {

/// Perfect mirror direction of the incident direction d about the unit normal n.
inline Vec3 mirror_direction(const Vec3& d, const Vec3& n) {
    return reflect(d, n);
}

/// cos t from cos i: the cosine of the refraction angle, or a negative value for TIR.
/// 1 - cos^2 i is formed as (1 - cos i)(1 + cos i) so it keeps its relative accuracy near
/// normal incidence, and the TIR test is on sin^2 t >= 1 in double (scenes/stress/STIFF-CASES.md RT-9:
/// in float32 the cancellation near the critical angle costs 26% in cos t).
double refracted_cosine(double cos_i, double eta);

/// Exact unpolarised Fresnel reflectance of a smooth dielectric interface; 1 under TIR.
/// cos_i is clamped to [0, 1] (its sign is the caller's business: it must be measured on the
/// incident side), eta > 0.
double fresnel_dielectric(double cos_i, double eta);

/// The s and p reflectances separately (for tests and the analytic oracle's derivations).
struct FresnelSP {
    double rs = 1.0, rp = 1.0; ///< intensity reflectances |r_s|^2, |r_p|^2
};
FresnelSP fresnel_dielectric_sp(double cos_i, double eta);

/// Refraction of unit incident direction d through the interface with unit normal n on the
/// incident side (dot(d, n) <= 0), relative index eta = n_t / n_i. Returns false under TIR.
bool refract(const Vec3& d, const Vec3& n, double eta, Vec3& t);

/// Schlick's approximation with F0 from the index of refraction.
double schlick_f0(double ior);
double fresnel_schlick(double cos_theta, double f0);

} // namespace cl
