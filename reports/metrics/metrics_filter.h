#pragma once
/// Internal to cl_metrics (metrics.cpp and flip.cpp): planar double images and separable
/// convolution. Not public API; nothing outside reports/metrics* and reports/flip* includes it.
///
/// Double precision throughout: the metrics are the yardstick for renderers that work in
/// float, so the yardstick's own rounding should stay far below what it measures.

#include "core/base/check.h"
#include "core/base/parallel.h"

#include <algorithm>
#include <cstdint>
#include <vector>

namespace cl::metrics_detail {

/// One channel of an image, row-major, row 0 at the top.
struct Plane {
    int width = 0, height = 0;
    std::vector<double> v;

    Plane() = default;
    Plane(int w, int h, double fill = 0.0) : width(w), height(h), v(size_t(w) * size_t(h), fill) {}
    /// Gives the plane this size, keeping its storage when it is already that size (values are
    /// then left as they are: callers overwrite them). Reusing planes matters: a 1080p plane is
    /// 16 MB, and fresh allocations of that size cost page faults on every FLIP exposure.
    void reshape(int w, int h) {
        width = w;
        height = h;
        v.resize(size_t(w) * size_t(h));
    }
    double& at(int x, int y) { return v[size_t(y) * size_t(width) + size_t(x)]; }
    double at(int x, int y) const { return v[size_t(y) * size_t(width) + size_t(x)]; }
};

/// What a kernel sees past the image edge.
enum class Border {
    clamp, ///< the edge pixel repeated (FLIP's reference implementations pad this way)
    zero,  ///< nothing: taps outside contribute 0 (used with normalised convolution in SSIM)
};

/// A 1-D kernel of odd length 2r+1; tap i applies to offset i - r.
using Kernel = std::vector<double>;

inline int kernel_radius(const Kernel& k) {
    CL_CHECK_EQ(k.size() % 2, size_t(1));
    return int(k.size() / 2);
}

/// Rows per parallel work item: rows are independent, so the result does not depend on the
/// split or the thread count (each output value is one fixed-order sum).
inline constexpr int64_t filter_rows_per_task = 8;

/// dst(x, y) = sum_i k[i] src(x + i - r, y), summed in order of i. dst must not be src.
inline void convolve_x(const Plane& src, const Kernel& k, Border border, Plane& dst) {
    CL_CHECK(&src != &dst);
    const int r = kernel_radius(k), w = src.width;
    dst.reshape(src.width, src.height);
    parallel_for(src.height, filter_rows_per_task, [&](int64_t y0, int64_t y1) {
        for (int y = int(y0); y < int(y1); ++y) {
            const double* row = &src.v[size_t(y) * size_t(w)];
            double* out = &dst.v[size_t(y) * size_t(w)];
            for (int x = 0; x < w; ++x) {
                double s = 0.0;
                if (x >= r && x + r < w) { // interior: no border test in the hot loop
                    const double* p = row + (x - r);
                    for (int i = 0; i <= 2 * r; ++i)
                        s += k[size_t(i)] * p[i];
                } else {
                    for (int i = -r; i <= r; ++i) {
                        int xx = x + i;
                        if (xx < 0 || xx >= w) {
                            if (border == Border::zero) continue;
                            xx = std::clamp(xx, 0, w - 1);
                        }
                        s += k[size_t(i + r)] * row[xx];
                    }
                }
                out[x] = s;
            }
        }
    });
}

/// dst(x, y) = sum_i k[i] src(x, y + i - r), summed in order of i. Whole rows are accumulated
/// at a time (cache-friendly); each output value still sees the taps in the same order.
/// dst must not be src.
inline void convolve_y(const Plane& src, const Kernel& k, Border border, Plane& dst) {
    CL_CHECK(&src != &dst);
    const int r = kernel_radius(k), w = src.width, h = src.height;
    dst.reshape(src.width, src.height);
    parallel_for(src.height, filter_rows_per_task, [&](int64_t y0, int64_t y1) {
        for (int y = int(y0); y < int(y1); ++y) {
            double* out = &dst.v[size_t(y) * size_t(w)];
            std::fill(out, out + w, 0.0);
            for (int i = -r; i <= r; ++i) {
                int yy = y + i;
                if (yy < 0 || yy >= h) {
                    if (border == Border::zero) continue;
                    yy = std::clamp(yy, 0, h - 1);
                }
                const double* row = &src.v[size_t(yy) * size_t(w)];
                const double ki = k[size_t(i + r)];
                for (int x = 0; x < w; ++x)
                    out[x] += ki * row[x];
            }
        }
    });
}

/// The separable 2-D convolution with kernel kx(i) * ky(j); tmp holds the first pass.
inline void convolve(const Plane& src, const Kernel& kx, const Kernel& ky, Border border,
                     Plane& tmp, Plane& dst) {
    convolve_x(src, kx, border, tmp);
    convolve_y(tmp, ky, border, dst);
}

/// As above, allocating.
inline Plane convolve(const Plane& src, const Kernel& kx, const Kernel& ky, Border border) {
    Plane tmp, dst;
    convolve(src, kx, ky, border, tmp, dst);
    return dst;
}

} // namespace cl::metrics_detail
