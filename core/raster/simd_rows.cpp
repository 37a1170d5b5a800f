/// The rasterizer's per-row kernels (pipeline.h), several samples at once with Google Highway:
/// cover_row and cover_depth_row (the integer edge functions and the window depth) and
/// interpolation_weights_row (screen-space barycentrics and perspective-correct weights).
/// Highway compiles this file once per x86 target (SSE4, AVX2, AVX-512, ...) and picks the best
/// one the CPU has at run time, so the build needs no -march and no intrinsics for one ISA.
///
/// Bit-identical to the scalar definitions (pipeline.h), lane by lane:
/// - edge values are int64 and stepped by exact integer adds, as the scalar loop did;
/// - depth and weights are the same IEEE double operations in the same order as the scalar
///   formulas (depth_at; screen_barycentrics then perspective_weights), divisions kept as
///   divisions, then depth rounded to float (round to nearest, as a C++ cast): no FMA
///   (Highway's Mul and Add are separate instructions, and cl_fp_strict's -ffp-contract=off keeps
///   the compiler from fusing them), no reassociation.

// Highway re-includes this file once per target through foreach_target.h.
#undef HWY_TARGET_INCLUDE
#define HWY_TARGET_INCLUDE "core/raster/simd_rows.cpp"
#include <hwy/foreach_target.h> // must come before highway.h

#include "core/raster/pipeline.h"

#include <hwy/highway.h>

#include <cmath>
#include <cstring>

HWY_BEFORE_NAMESPACE();
namespace cl::raster {
namespace HWY_NAMESPACE {
namespace hn = hwy::HWY_NAMESPACE;

/// Samples xa .. xa + n - 1 of row y: mask[i] = covered (0/1); with a plane, depth[i] its float
/// depth at the sample's centre. Returns the number covered.
int cover_depth_lanes(const EdgeSetup& e, int y, int xa, int n, uint8_t* mask,
                      const DepthPlane* plane, float* depth) {
    const hn::ScalableTag<int64_t> di;
    const hn::Rebind<double, decltype(di)> dd; // the same lane count as the edge values
    const hn::Rebind<float, decltype(di)> df;
    const size_t N = hn::Lanes(di);
    constexpr size_t max_lanes = hn::MaxLanes(di);
    // The first N samples' values, then each vector steps by N samples (exact integer adds).
    HWY_ALIGN int64_t start[3][max_lanes];
    HWY_ALIGN double px0[max_lanes];
    int64_t step[3];
    for (int k = 0; k < 3; ++k) {
        const int m = (k + 1) % 3;
        step[k] = -(e.fy[m] - e.fy[k]) * subpixel_one; // dE/dx per sample
        int64_t v = edge_value(e, k, xa, y);
        for (size_t i = 0; i < N; ++i, v += step[k])
            start[k][i] = v;
    }
    for (size_t i = 0; i < N; ++i)
        px0[i] = double(xa + int(i)) + 0.5; // as the scalar x + 0.5: exact
    auto e0 = hn::Load(di, start[0]), e1 = hn::Load(di, start[1]), e2 = hn::Load(di, start[2]);
    const auto s0 = hn::Set(di, step[0] * int64_t(N)), s1 = hn::Set(di, step[1] * int64_t(N)),
               s2 = hn::Set(di, step[2] * int64_t(N));
    auto px = hn::Load(dd, px0);
    const auto lanes = hn::Set(dd, double(N));
    const DepthPlane p = plane ? *plane : DepthPlane{};
    const double row_term = p.gy * ((y + 0.5) - p.y0); // the scalar formula's last addend
    const auto d0 = hn::Set(dd, p.d0), gx = hn::Set(dd, p.gx), x0 = hn::Set(dd, p.x0),
               row = hn::Set(dd, row_term);
    HWY_ALIGN int64_t in[max_lanes];
    HWY_ALIGN float z[max_lanes];
    int count = 0;
    for (int i = 0; i < n; i += int(N)) {
        // Covered <=> all three values >= 0 <=> their OR has no sign bit.
        const auto any_neg = hn::Or(hn::Or(e0, e1), e2);
        hn::Store(
            hn::ShiftRight<63>(hn::BitCast(hn::RebindToUnsigned<decltype(di)>(), hn::Not(any_neg))),
            hn::RebindToUnsigned<decltype(di)>(), reinterpret_cast<uint64_t*>(in));
        const int m = std::min(int(N), n - i);
        for (int k = 0; k < m; ++k) {
            mask[i + k] = uint8_t(in[k]);
            count += int(in[k]);
        }
        if (plane) {
            const auto d = hn::Add(hn::Add(d0, hn::Mul(gx, hn::Sub(px, x0))), row);
            hn::Store(hn::DemoteTo(df, d), df, z);
            std::memcpy(depth + i, z, size_t(m) * sizeof(float));
            px = hn::Add(px, lanes);
        }
        e0 = hn::Add(e0, s0);
        e1 = hn::Add(e1, s1);
        e2 = hn::Add(e2, s2);
    }
    return count;
}

/// interpolation_weights_row for n samples from xa (pipeline.h), `area` its triangle's
/// nonzero finite unsnapped area (screen_barycentrics' own).
void weights_lanes(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c, double area,
                   int y, int xa, int n, double* w0, double* w1, double* w2) {
    const hn::ScalableTag<double> d;
    const size_t N = hn::Lanes(d);
    constexpr size_t max_lanes = hn::MaxLanes(d);
    const double py = y + 0.5;
    // e = (q.x - p.x) * (py - p.y) - (q.y - p.y) * (px - p.x) per edge p -> q: the first
    // product is the same for the whole row (computed once, the same double product).
    const double row_bc = (c.x - b.x) * (py - b.y), row_ca = (a.x - c.x) * (py - c.y),
                 row_ab = (b.x - a.x) * (py - a.y);
    const auto rbc = hn::Set(d, row_bc), rca = hn::Set(d, row_ca), rab = hn::Set(d, row_ab);
    const auto dbc = hn::Set(d, c.y - b.y), dca = hn::Set(d, a.y - c.y),
               dab = hn::Set(d, b.y - a.y);
    const auto bx = hn::Set(d, b.x), cx = hn::Set(d, c.x), ax = hn::Set(d, a.x);
    const auto ar = hn::Set(d, area), zero = hn::Zero(d), third = hn::Set(d, 1.0 / 3);
    const auto iwa = hn::Set(d, a.inv_w), iwb = hn::Set(d, b.inv_w), iwc = hn::Set(d, c.inv_w);
    HWY_ALIGN double px0[max_lanes];
    for (size_t i = 0; i < N; ++i)
        px0[i] = double(xa + int(i)) + 0.5; // as the scalar x + 0.5: exact
    auto px = hn::Load(d, px0);
    const auto lanes = hn::Set(d, double(N));
    HWY_ALIGN double out[3][max_lanes];
    for (int i = 0; i < n; i += int(N)) {
        const auto b0 = hn::Div(hn::Sub(rbc, hn::Mul(dbc, hn::Sub(px, bx))), ar);
        const auto b1 = hn::Div(hn::Sub(rca, hn::Mul(dca, hn::Sub(px, cx))), ar);
        const auto b2 = hn::Div(hn::Sub(rab, hn::Mul(dab, hn::Sub(px, ax))), ar);
        const auto q0 = hn::Mul(b0, iwa), q1 = hn::Mul(b1, iwb), q2 = hn::Mul(b2, iwc);
        const auto sum = hn::Add(hn::Add(q0, q1), q2);
        // perspective_weights' test: sum > 0 and finite, else the centroid weights.
        const auto ok = hn::And(hn::Gt(sum, zero), hn::IsFinite(sum));
        hn::Store(hn::IfThenElse(ok, hn::Div(q0, sum), third), d, out[0]);
        hn::Store(hn::IfThenElse(ok, hn::Div(q1, sum), third), d, out[1]);
        hn::Store(hn::IfThenElse(ok, hn::Div(q2, sum), third), d, out[2]);
        const size_t m = size_t(std::min(int(N), n - i));
        std::memcpy(w0 + i, out[0], m * sizeof(double));
        std::memcpy(w1 + i, out[1], m * sizeof(double));
        std::memcpy(w2 + i, out[2], m * sizeof(double));
        px = hn::Add(px, lanes);
    }
}

} // namespace HWY_NAMESPACE
} // namespace cl::raster
HWY_AFTER_NAMESPACE();

#if HWY_ONCE
namespace cl::raster {

HWY_EXPORT(cover_depth_lanes);
HWY_EXPORT(weights_lanes);

namespace {

// Rows shorter than this go one sample at a time: filling the first vectors costs about as much
// as stepping 8 samples, and most rows of a 1M-triangle frame are 1 to 3 samples long.
constexpr int min_vector_samples = 8;

/// The same as cover_depth_lanes, one sample at a time (the definition of pipeline.h).
int cover_depth_scalar(const EdgeSetup& e, int y, int xa, int n, uint8_t* mask,
                       const DepthPlane* plane, float* depth) {
    int64_t e0 = edge_value(e, 0, xa, y), e1 = edge_value(e, 1, xa, y),
            e2 = edge_value(e, 2, xa, y);
    // dE/dx per sample: exact integer steps, so stepping equals direct evaluation bit for bit.
    const int64_t s0 = -(e.fy[1] - e.fy[0]) * subpixel_one,
                  s1 = -(e.fy[2] - e.fy[1]) * subpixel_one,
                  s2 = -(e.fy[0] - e.fy[2]) * subpixel_one;
    int count = 0;
    for (int i = 0; i < n; ++i) {
        // Branch-free: all three values >= 0 <=> their OR has no sign bit.
        const uint8_t in = uint8_t((uint64_t(e0 | e1 | e2) >> 63) ^ 1u);
        mask[i] = in;
        count += in;
        if (plane) depth[i] = depth_at(*plane, xa + i, y);
        e0 += s0;
        e1 += s1;
        e2 += s2;
    }
    return count;
}

int cover_depth(const EdgeSetup& e, int y, int xa, int xb, uint8_t* mask, const DepthPlane* plane,
                float* depth) {
    const int n = xb - xa + 1;
    if (n < min_vector_samples) return cover_depth_scalar(e, y, xa, n, mask, plane, depth);
    return HWY_DYNAMIC_DISPATCH(cover_depth_lanes)(e, y, xa, n, mask, plane, depth);
}

} // namespace

int cover_row(const EdgeSetup& e, int y, int xa, int xb, uint8_t* mask) {
    return cover_depth(e, y, xa, xb, mask, nullptr, nullptr);
}

int cover_depth_row(const EdgeSetup& e, const DepthPlane& plane, int y, int xa, int xb,
                    uint8_t* mask, float* depth) {
    return cover_depth(e, y, xa, xb, mask, &plane, depth);
}

void interpolation_weights_row(const WindowVertex& a, const WindowVertex& b, const WindowVertex& c,
                               int y, int xa, int xb, double* w0, double* w1, double* w2) {
    const int n = xb - xa + 1;
    const double area = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    if (n >= min_vector_samples && area != 0.0 && std::isfinite(area)) {
        HWY_DYNAMIC_DISPATCH(weights_lanes)(a, b, c, area, y, xa, n, w0, w1, w2);
        return;
    }
    const double inv_w[3] = {a.inv_w, b.inv_w, c.inv_w};
    for (int i = 0; i < n; ++i) {
        double bary[3], w[3] = {1.0 / 3, 1.0 / 3, 1.0 / 3};
        if (screen_barycentrics(a, b, c, xa + i + 0.5, y + 0.5, bary))
            perspective_weights(bary, inv_w, w);
        w0[i] = w[0], w1[i] = w[1], w2[i] = w[2];
    }
}

} // namespace cl::raster
#endif
