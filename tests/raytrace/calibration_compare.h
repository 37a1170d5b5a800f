#pragma once
/// The comparison the report makes for "raytrace:analytic", by the metrics library itself
/// (reports/metrics/metrics.h: max_rel = max over compared pixels and channels of |a - b| / max(|b|,
/// rel_floor)), and the known-wrong input the calibration tests feed it.

#include "core/image/image.h"
#include "core/scene/scene.h"
#include "reports/metrics/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <type_traits>
#include <variant>

namespace cl::testing {

/// The report's max_rel of ours against the closed form where its mask is defined. NaN when a
/// pixel is NaN or Inf (compare_images leaves such pixels out and counts them; here a
/// non-finite pixel must fail the test, not vanish) or when the images cannot be compared.
inline double max_rel(const Image& ours, const Image& truth, const Image& mask) {
    CompareOptions o;
    o.mask = mask;
    o.maps = false;
    const Expected<Comparison> c = compare_images(ours, truth, o);
    if (!c) {
        ADD_FAILURE() << c.error().format();
        return NAN;
    }
    if (c->metrics.at("nonfinite_pixels") > 0) return NAN;
    return c->metrics.at("max_rel");
}

inline double defined_fraction(const Image& mask) {
    if (mask.empty()) return 1.0;
    double n = 0;
    for (float v : mask.data())
        n += v;
    return n / double(mask.pixel_count());
}

/// Every light and every emission scaled by k: the known-wrong input a tolerance must catch.
inline Scene brighter(Scene s, double k) {
    for (auto& l : s.lights)
        std::visit(
            [&](auto& shape) {
                using T = std::decay_t<decltype(shape)>;
                if constexpr (std::is_same_v<T, PointLight> || std::is_same_v<T, SpotLight>)
                    shape.intensity *= k;
                else if constexpr (std::is_same_v<T, DirectionalLight>)
                    shape.irradiance *= k;
                else
                    shape.radiance *= k;
            },
            l.shape);
    for (auto& m : s.materials)
        m.emission *= k;
    return s;
}

} // namespace cl::testing
