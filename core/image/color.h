#pragma once
/// sRGB transfer functions (IEC 61966-2-1), exact piecewise form, and luminance.

#include "core/math/vec.h"

namespace cl {

/// Encoded sRGB value in [0,1] -> linear.
double srgb_to_linear(double v);
/// Linear -> encoded sRGB (values outside [0,1] are extended by the same formula's sign rule).
double linear_to_srgb(double v);
/// Rec. 709 / sRGB primaries luminance Y of a linear colour.
inline double luminance(const Vec3& c) {
    return 0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z;
}

} // namespace cl
