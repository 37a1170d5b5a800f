#include "core/image/image.h"

#include "core/base/check.h"

#include <cmath>

namespace cl {

Image::Image(int width, int height, int channels, float fill)
    : m_width(width), m_height(height), m_channels(channels),
      m_data(size_t(width) * size_t(height) * size_t(channels), fill) {
    CL_CHECK_GE(width, 0);
    CL_CHECK_GE(height, 0);
    CL_CHECK(channels >= 1 && channels <= 4);
}

Vec3f Image::rgb(int x, int y) const {
    if (m_channels < 3) {
        const float g = at(x, y, 0);
        return {g, g, g};
    }
    return {at(x, y, 0), at(x, y, 1), at(x, y, 2)};
}

void Image::set_rgb(int x, int y, const Vec3f& v) {
    const int n = std::min(m_channels, 3);
    for (int c = 0; c < n; ++c)
        at(x, y, c) = v[c];
}

int64_t Image::nan_count() const {
    int64_t n = 0;
    for (float v : m_data)
        n += std::isnan(v) ? 1 : 0;
    return n;
}

int64_t Image::inf_count() const {
    int64_t n = 0;
    for (float v : m_data)
        n += std::isinf(v) ? 1 : 0;
    return n;
}

} // namespace cl
