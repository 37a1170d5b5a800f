#include "oracles/analytic/closed_forms.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cl::analytic {

double fresnel_unpolarised(double cos_i, double n1, double n2) {
    cos_i = std::min(1.0, std::max(0.0, cos_i));
    const double sin_i = std::sqrt((1.0 - cos_i) * (1.0 + cos_i));
    const double sin_t = n1 / n2 * sin_i;
    if (sin_t >= 1.0) return 1.0;
    const double cos_t = std::sqrt((1.0 - sin_t) * (1.0 + sin_t));
    const double rs = (n1 * cos_i - n2 * cos_t) / (n1 * cos_i + n2 * cos_t);
    const double rp = (n2 * cos_i - n1 * cos_t) / (n2 * cos_i + n1 * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

double point_irradiance_on_plane(double intensity, double h, double x) {
    const double r2 = h * h + x * x;
    return intensity * h / (r2 * std::sqrt(r2));
}

double smoothstep01(double t) {
    t = std::min(1.0, std::max(0.0, t));
    return t * t * (3.0 - 2.0 * t);
}

double spot_factor(double cos_alpha, double cone_degrees, double blend) {
    const double cos_cone = std::cos(cone_degrees * (3.14159265358979323846 / 180.0));
    if (cos_alpha < cos_cone) return 0.0;
    const double band = (1.0 - cos_cone) * blend;
    if (!(band > 0.0)) return 0.0;
    return smoothstep01((cos_alpha - cos_cone) / band);
}

double slab_transmittance(double f, double tint) {
    return tint * tint * (1.0 - f) / (1.0 + f);
}

double slab_back_reflectance(double f, double tint) {
    return tint * tint * f * (1.0 - f) / (1.0 + f);
}

double furnace_radiance(double emission, double rho) {
    return emission / (1.0 - rho);
}

double furnace_radiance_truncated(double emission, double rho, int bounces) {
    double sum = 0, term = emission;
    for (int i = 0; i <= bounces; ++i, term *= rho)
        sum += term;
    return sum;
}

double corner_view_factor(double x, double y, double h) {
    const double a = x / h, b = y / h;
    const double sa = std::sqrt(1.0 + a * a), sb = std::sqrt(1.0 + b * b);
    return (a / sa * std::atan(b / sa) + b / sb * std::atan(a / sb)) / (2.0 * std::numbers::pi);
}

double parallel_rectangle_view_factor(double x0, double x1, double y0, double y1, double h) {
    return corner_view_factor(x1, y1, h) - corner_view_factor(x0, y1, h) -
           corner_view_factor(x1, y0, h) + corner_view_factor(x0, y0, h);
}

double ao_segment(double c) {
    if (!(c < 1.0)) return 0.0;
    c = std::max(0.0, c);
    return (std::acos(c) - c * std::sqrt((1.0 - c) * (1.0 + c))) / std::numbers::pi;
}

double ao_quadrant(double a, double b) {
    a = std::max(0.0, a);
    b = std::max(0.0, b);
    if (!(a * a + b * b < 1.0)) return 0.0;
    const auto g = [](double u) {
        return 0.5 * (u * std::sqrt((1.0 - u) * (1.0 + u)) + std::asin(u));
    };
    const double u1 = std::sqrt((1.0 - b) * (1.0 + b));
    return (g(u1) - g(a) - b * (u1 - a)) / std::numbers::pi;
}

double ao_cap(double c) {
    c = std::clamp(c, 0.0, 1.0);
    return (1.0 - c) * (1.0 + c);
}

double ao_polygon(const Vec3& p, const Vec3& n, const Vec3* v, int count) {
    double sum = 0.0;
    for (int i = 0; i < count; ++i) {
        const Vec3 a = v[i] - p, b = v[(i + 1) % count] - p;
        const Vec3 c = cross(a, b);
        const double len = length(c);
        if (!(len > 0.0)) continue; // p on the edge's line: the edge adds nothing
        sum += std::atan2(len, dot(a, b)) * dot(n, c) / len;
    }
    return std::abs(sum) / (2.0 * std::numbers::pi);
}

} // namespace cl::analytic
