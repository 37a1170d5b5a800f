// FLIP and HDR-FLIP. References in flip.h ([FLIP], [HDRFLIP], [RTG2]).
//
// Map from the method to the code, by the names of [FLIP]'s stages (we cite stages rather than
// equation numbers, which we could not check against the paper's text here):
//   colour pipeline
//     linear sRGB -> XYZ -> YCxCz, the opponent space of the CSF filters ... to_opponent()
//     contrast sensitivity functions as spatial filters, one per channel
//       S(x) = a1 sqrt(pi/b1) exp(-pi^2 x^2/b1) + a2 sqrt(pi/b2) exp(-pi^2 x^2/b2),
//       x in degrees, a/b per channel as published ....................... make_kernels()
//     filtered YCxCz -> linear RGB, clamped to [0,1] (back into the gamut) -> L*a*b*
//       with the Hunt adjustment a,b *= 0.01 L ........................... hunt_lab()
//     HyAB distance |dL| + ||(da, db)|| ................................... hyab()
//     ^qc, then redistribution to [0,1]: errors below pc*cmax map linearly to [0, pt],
//       the rest linearly to (pt, 1]; cmax = HyAB(green, blue)^qc, the largest
//       distance between two colours of the gamut in this space ........... redistribute()
//   feature pipeline
//     edge and point detectors: first and second derivatives of a Gaussian whose
//       peak-to-trough width is w = 0.082 deg (sigma = w/2), positive and negative weights
//       each normalised to +-1, on Y normalised to [0,1] ................... make_kernels()
//     dE_f = (max(| |edge_r| - |edge_t| |, | |point_r| - |point_t| |) / sqrt 2)^qf
//   combination: FLIP = dE_c^(1 - dE_f) .................................... ldr_flip()
//   HDR-FLIP ([HDRFLIP]): exposure range from the reference, ACES fitted tone
//     curve, LDR-FLIP per exposure, per-pixel maximum ........................ flip_hdr()
//
// Separable filtering (our derivation, exact up to rounding): every 2-D kernel here is a sum of
// products k(i) k(j). For the CSF, exp(-pi^2 (i^2 + j^2) d^2 / b) = g(i) g(j) with
// g(i) = exp(-pi^2 i^2 d^2 / b), so the normalised 2-D kernel
//   K(i,j) = sum_t w_t g_t(i) g_t(j) / S,  w_t = a_t sqrt(pi / b_t),
//   S = sum_t w_t (sum_i g_t(i))^2
// is applied as one separable pass per Gaussian term t (one for Y and Cx, two for Cz). The
// feature kernels, e.g. the edge detector -i G(i,j) with positive and negative parts normalised
// to +-1, factor into (-i g(i) / P) * (g(j) / sum g), since the positive part of the product is
// the positive part of the first factor times the (positive) second one.
//
// Borders replicate the edge pixel, as the reference implementations do. Everything is double.
//
// Cross-checked once against NVIDIA's reference C++ implementation (float) on synthetic and
// photographic pairs, LDR and HDR: means agreed to 4e-7, pixels to 3e-5, exposure ranges to the
// 4 decimals it prints. Flip.MatchesTheReferenceImplementation pins the reference's values.

#include "reports/metrics/flip.h"

#include "core/base/check.h"
#include "core/base/parallel.h"
#include "core/image/color.h"
#include "reports/metrics/metrics_filter.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace cl {

namespace {

using metrics_detail::Border;
using metrics_detail::convolve;
using metrics_detail::convolve_x;
using metrics_detail::convolve_y;
using metrics_detail::Kernel;
using metrics_detail::Plane;

// ---- [FLIP] constants (the same values in NVlabs/flip) ----
constexpr double qc = 0.7;  // exponent on the HyAB colour difference
constexpr double pc = 0.4;  // fraction of cmax where the redistribution changes slope
constexpr double pt = 0.95; // error value at pc * cmax
constexpr double qf = 0.5;  // exponent on the feature difference
constexpr double feature_width_deg = 0.082; // peak-to-trough width of the edge detector

/// Contrast sensitivity function parameters of one opponent channel: a sum of two Gaussians
/// (a2 = 0: one). b in degrees^2; the values are [FLIP]'s.
struct Csf {
    double a1, b1, a2, b2;
};
constexpr Csf csf_achromatic{1.0, 0.0047, 0.0, 0.0};
constexpr Csf csf_red_green{1.0, 0.0053, 0.0, 0.0};
constexpr Csf csf_blue_yellow{34.1, 0.04, 13.5, 0.025};

// ---- [HDRFLIP] constant ----
/// Tone-mapped value that the brightest pixel (start exposure) and the median pixel (stop
/// exposure) are mapped to.
constexpr double tone_target = 0.85;

// ---- colour spaces ----

using Mat3 = std::array<std::array<double, 3>, 3>;

Vec3 mul(const Mat3& m, const Vec3& v) {
    return {m[0][0] * v.x + m[0][1] * v.y + m[0][2] * v.z,
            m[1][0] * v.x + m[1][1] * v.y + m[1][2] * v.z,
            m[2][0] * v.x + m[2][1] * v.y + m[2][2] * v.z};
}

Mat3 inverse(const Mat3& m) {
    const double a = m[0][0], b = m[0][1], c = m[0][2];
    const double d = m[1][0], e = m[1][1], f = m[1][2];
    const double g = m[2][0], h = m[2][1], i = m[2][2];
    const double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    CL_CHECK_NE(det, 0.0);
    return {{{(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det},
             {(f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det},
             {(d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det}}};
}

/// Linear sRGB <-> CIE XYZ, built from the sRGB primaries (IEC 61966-2-1: R 0.64,0.33,
/// G 0.30,0.60, B 0.15,0.06) and the D65 white point at five decimals (0.31271, 0.32902), which is
/// the matrix FLIP's reference implementation uses. The reference white (Xn, Yn, Zn) for YCxCz and
/// L*a*b* is the XYZ of RGB (1,1,1), so white maps to L = 100, a = b = 0.
struct ColorSpace {
    Mat3 rgb_to_xyz{}, xyz_to_rgb{};
    Vec3 white;

    ColorSpace() {
        const double px[3] = {0.64, 0.30, 0.15}, py[3] = {0.33, 0.60, 0.06};
        const double wx = 0.31271, wy = 0.32902;
        Mat3 p{};
        for (int c = 0; c < 3; ++c) {
            p[0][c] = px[c] / py[c];
            p[1][c] = 1.0;
            p[2][c] = (1.0 - px[c] - py[c]) / py[c];
        }
        // Scale each primary so that R = G = B = 1 gives the white point with Y = 1.
        const Vec3 s = mul(inverse(p), Vec3(wx / wy, 1.0, (1.0 - wx - wy) / wy));
        for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
                rgb_to_xyz[r][c] = p[r][c] * s[c];
        xyz_to_rgb = inverse(rgb_to_xyz);
        white = mul(rgb_to_xyz, Vec3(1.0));
    }
};

const ColorSpace& color_space() {
    static const ColorSpace cs;
    return cs;
}

/// YCxCz (Zhang and Wandell's linearised CIELAB): Y = 116 Y/Yn - 16, Cx = 500 (X/Xn - Y/Yn),
/// Cz = 200 (Y/Yn - Z/Zn). Linear in XYZ, so spatial filtering in it is meaningful.
Vec3 xyz_to_ycxcz(const Vec3& xyz) {
    const Vec3& w = color_space().white;
    const double x = xyz.x / w.x, y = xyz.y / w.y, z = xyz.z / w.z;
    return {116.0 * y - 16.0, 500.0 * (x - y), 200.0 * (y - z)};
}

Vec3 ycxcz_to_xyz(const Vec3& o) {
    const Vec3& w = color_space().white;
    const double y = (o.x + 16.0) / 116.0;
    return {(y + o.y / 500.0) * w.x, y * w.y, (y - o.z / 200.0) * w.z};
}

/// CIE 1976 L*a*b* with the standard linear segment below (6/29)^3.
Vec3 xyz_to_lab(const Vec3& xyz) {
    const Vec3& w = color_space().white;
    constexpr double delta = 6.0 / 29.0;
    const auto f = [&](double t) {
        return t > delta * delta * delta ? std::cbrt(t) : t / (3.0 * delta * delta) + 4.0 / 29.0;
    };
    const double fx = f(xyz.x / w.x), fy = f(xyz.y / w.y), fz = f(xyz.z / w.z);
    return {116.0 * fy - 16.0, 500.0 * (fx - fy), 200.0 * (fy - fz)};
}

/// Hunt effect (colourfulness grows with luminance): a and b scaled by 0.01 L.
Vec3 hunt(const Vec3& lab) {
    return {lab.x, 0.01 * lab.x * lab.y, 0.01 * lab.x * lab.z};
}

/// Hunt-adjusted L*a*b* of a linear RGB colour.
Vec3 hunt_lab(const Vec3& rgb) {
    return hunt(xyz_to_lab(mul(color_space().rgb_to_xyz, rgb)));
}

/// HyAB (Abasi, Tehran, Fairchild 2020): city-block in L, Euclidean in (a, b).
double hyab(const Vec3& p, const Vec3& q) {
    const double da = p.y - q.y, db = p.z - q.z;
    return std::abs(p.x - q.x) + std::sqrt(da * da + db * db);
}

/// cmax = HyAB(green, blue)^qc in Hunt-adjusted L*a*b*: the paper's largest colour difference.
double color_cmax() {
    static const double cmax =
        std::pow(hyab(hunt_lab(Vec3(0.0, 1.0, 0.0)), hunt_lab(Vec3(0.0, 0.0, 1.0))), qc);
    return cmax;
}

/// [FLIP] colour pipeline: e = HyAB^qc mapped to [0,1], linearly in two pieces meeting at (pc cmax,
/// pt).
double redistribute(double e, double cmax) {
    const double knee = pc * cmax;
    if (e < knee) return e * (pt / knee);
    return pt + (e - knee) / (cmax - knee) * (1.0 - pt);
}

// ---- kernels ----

struct SeparableTerm {
    Kernel kx, ky;
};

struct FlipKernels {
    std::array<std::vector<SeparableTerm>, 3> csf; ///< per opponent channel Y, Cx, Cz
    Kernel gauss, edge, point;                     ///< feature detector factors
};

Kernel odd_kernel(int radius) {
    return Kernel(size_t(2 * radius + 1), 0.0);
}

FlipKernels make_kernels(double ppd) {
    CL_CHECK(std::isfinite(ppd) && ppd > 0.0);
    constexpr double pi = std::numbers::pi;
    FlipKernels k;

    // CSF radius: 3 standard deviations of the widest Gaussian (b = 0.04 deg^2). A term
    // exp(-pi^2 x^2 / b) has standard deviation sqrt(b / (2 pi^2)) degrees.
    const Csf csfs[3] = {csf_achromatic, csf_red_green, csf_blue_yellow};
    double b_max = 0.0;
    for (const Csf& c : csfs)
        b_max = std::max({b_max, c.b1, c.a2 != 0.0 ? c.b2 : 0.0});
    const int radius = int(std::ceil(3.0 * std::sqrt(b_max / (2.0 * pi * pi)) * ppd));
    const double deg_per_px = 1.0 / ppd;

    for (int ch = 0; ch < 3; ++ch) {
        const Csf& c = csfs[ch];
        struct Term {
            double a, b;
        };
        std::vector<Term> terms{{c.a1, c.b1}};
        if (c.a2 != 0.0) terms.push_back({c.a2, c.b2});
        double total = 0.0; // S: the sum of the 2-D kernel, for normalisation
        std::vector<Kernel> gs;
        std::vector<double> ws;
        for (const Term& t : terms) {
            Kernel g = odd_kernel(radius);
            double sum = 0.0;
            for (int i = -radius; i <= radius; ++i) {
                const double x = i * deg_per_px;
                g[size_t(i + radius)] = std::exp(-pi * pi * x * x / t.b);
                sum += g[size_t(i + radius)];
            }
            const double w = t.a * std::sqrt(pi / t.b);
            total += w * sum * sum;
            gs.push_back(std::move(g));
            ws.push_back(w);
        }
        for (size_t t = 0; t < gs.size(); ++t) {
            Kernel ky = gs[t];
            for (double& v : ky)
                v *= ws[t] / total;
            k.csf[size_t(ch)].push_back({gs[t], std::move(ky)});
        }
    }

    // Feature detectors: sigma = w/2 degrees, radius 3 sigma.
    const double sd = 0.5 * feature_width_deg * ppd;
    const int fr = int(std::ceil(3.0 * sd));
    k.gauss = odd_kernel(fr);
    k.edge = odd_kernel(fr);
    k.point = odd_kernel(fr);
    double gsum = 0.0, epos = 0.0, eneg = 0.0, ppos = 0.0, pneg = 0.0;
    for (int i = -fr; i <= fr; ++i) {
        const size_t j = size_t(i + fr);
        const double g = std::exp(-double(i) * i / (2.0 * sd * sd));
        k.gauss[j] = g;
        k.edge[j] = -double(i) * g;                         // first derivative (up to scale)
        k.point[j] = (double(i) * i / (sd * sd) - 1.0) * g; // second derivative (up to scale)
        gsum += g;
        (k.edge[j] > 0.0 ? epos : eneg) += std::abs(k.edge[j]);
        (k.point[j] > 0.0 ? ppos : pneg) += std::abs(k.point[j]);
    }
    for (size_t j = 0; j < k.gauss.size(); ++j) {
        k.gauss[j] /= gsum;
        k.edge[j] /= k.edge[j] > 0.0 ? epos : eneg;
        k.point[j] /= k.point[j] > 0.0 ? ppos : pneg;
    }
    return k;
}

// ---- the LDR-FLIP pipeline on planar linear RGB in [0,1] ----

struct RgbPlanes {
    std::array<Plane, 3> c;

    void reshape(int w, int h) {
        for (Plane& p : c)
            p.reshape(w, h);
    }
};

/// Planar copy of the RGB channels, each value passed through f.
template <class F> void to_planes(const Image& img, F f, RgbPlanes& p) {
    p.reshape(img.width(), img.height());
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) {
            const Vec3f v = img.rgb(x, y);
            for (int c = 0; c < 3; ++c)
                p.c[size_t(c)].at(x, y) = f(double(v[c]));
        }
}

/// Every plane one LDR-FLIP evaluation needs, kept across HDR-FLIP's exposures so the large
/// buffers are allocated once.
struct FlipWork {
    RgbPlanes opponent[2], filtered[2]; // [0] test, [1] reference
    Plane edge[2], point[2];
    Plane tmp, part, y, gx, dx, dy;
};

void to_opponent(const RgbPlanes& rgb, RgbPlanes& o) {
    o.reshape(rgb.c[0].width, rgb.c[0].height);
    const ColorSpace& cs = color_space();
    for (size_t i = 0; i < rgb.c[0].v.size(); ++i) {
        const Vec3 yc =
            xyz_to_ycxcz(mul(cs.rgb_to_xyz, Vec3(rgb.c[0].v[i], rgb.c[1].v[i], rgb.c[2].v[i])));
        for (int c = 0; c < 3; ++c)
            o.c[size_t(c)].v[i] = yc[c];
    }
}

/// CSF filtering of each opponent channel: the sum of the channel's separable terms.
void csf_filter(const RgbPlanes& o, const FlipKernels& k, FlipWork& w, RgbPlanes& f) {
    for (size_t ch = 0; ch < 3; ++ch) {
        const auto& terms = k.csf[ch];
        convolve(o.c[ch], terms[0].kx, terms[0].ky, Border::clamp, w.tmp, f.c[ch]);
        for (size_t t = 1; t < terms.size(); ++t) {
            convolve(o.c[ch], terms[t].kx, terms[t].ky, Border::clamp, w.tmp, w.part);
            for (size_t i = 0; i < w.part.v.size(); ++i)
                f.c[ch].v[i] += w.part.v[i];
        }
    }
}

/// Edge and point responses (magnitudes of the x/y detector pair) of Y normalised to [0,1].
void detect_features(const Plane& opponent_y, const FlipKernels& k, FlipWork& w, Plane& edge,
                     Plane& point) {
    w.y.reshape(opponent_y.width, opponent_y.height);
    for (size_t i = 0; i < w.y.v.size(); ++i)
        w.y.v[i] = (opponent_y.v[i] + 16.0) / 116.0;
    convolve_x(w.y, k.gauss, Border::clamp, w.gx);
    const auto magnitude = [&](const Kernel& detector, Plane& out) {
        convolve(w.y, detector, k.gauss, Border::clamp, w.tmp, w.dx); // d/dx, smoothed in y
        convolve_y(w.gx, detector, Border::clamp, w.dy);              // smoothed in x, d/dy
        out.reshape(w.y.width, w.y.height);
        for (size_t i = 0; i < out.v.size(); ++i)
            out.v[i] = std::hypot(w.dx.v[i], w.dy.v[i]);
    };
    magnitude(k.edge, edge);
    magnitude(k.point, point);
}

void ldr_flip(const RgbPlanes& test_rgb, const RgbPlanes& ref_rgb, const FlipKernels& k,
              FlipWork& w, Plane& out) {
    const RgbPlanes* in[2] = {&test_rgb, &ref_rgb};
    for (int s = 0; s < 2; ++s) {
        to_opponent(*in[s], w.opponent[s]);
        csf_filter(w.opponent[s], k, w, w.filtered[s]);
        detect_features(w.opponent[s].c[0], k, w, w.edge[s], w.point[s]);
    }
    const double cmax = color_cmax();
    const ColorSpace& cs = color_space();
    out.reshape(test_rgb.c[0].width, test_rgb.c[0].height);
    parallel_for(int64_t(out.v.size()), 4096, [&](int64_t b, int64_t e) {
        for (size_t i = size_t(b); i < size_t(e); ++i) {
            // Filtered colour back into the RGB cube: blurring the opponent channels with
            // different kernels can produce colours outside it.
            const auto lab = [&](const RgbPlanes& f) {
                Vec3 rgb =
                    mul(cs.xyz_to_rgb, ycxcz_to_xyz(Vec3(f.c[0].v[i], f.c[1].v[i], f.c[2].v[i])));
                for (int c = 0; c < 3; ++c)
                    rgb[c] = std::clamp(rgb[c], 0.0, 1.0);
                return hunt_lab(rgb);
            };
            const double de_c =
                redistribute(std::pow(hyab(lab(w.filtered[1]), lab(w.filtered[0])), qc), cmax);
            const double de_edge = std::abs(w.edge[1].v[i] - w.edge[0].v[i]);
            const double de_point = std::abs(w.point[1].v[i] - w.point[0].v[i]);
            // Each detector's response lies in [0, sqrt 2] for Y in [0,1] (x and y responses
            // each in [-1, 1]), so dividing by sqrt 2 puts dE_f in [0, 1].
            const double de_f = std::pow(std::max(de_edge, de_point) / std::numbers::sqrt2, qf);
            out.v[i] = std::pow(de_c, 1.0 - de_f);
        }
    });
}

Image to_image(const Plane& p) {
    Image img(p.width, p.height, 1);
    for (int y = 0; y < p.height; ++y)
        for (int x = 0; x < p.width; ++x)
            img.at(x, y, 0) = float(p.at(x, y));
    return img;
}

/// The input x >= 0 that aces_fitted() maps to t, solving f(0.6 x) = t for the ACES fit
/// f(u) = (2.51 u^2 + 0.03 u) / (2.43 u^2 + 0.59 u + 0.14):
/// (2.51 - 2.43 t) u^2 + (0.03 - 0.59 t) u - 0.14 t = 0, the positive root (for t < 2.51/2.43
/// the leading coefficient is positive and the constant negative, so exactly one).
double aces_inverse(double t) {
    const double a = 2.51 - 2.43 * t, b = 0.03 - 0.59 * t, c = -0.14 * t;
    CL_CHECK_GT(a, 0.0);
    // Stable form: q = -(b + sign(b) sqrt(disc)) / 2; the roots are q/a and c/q.
    const double q = -0.5 * (b + std::copysign(std::sqrt(b * b - 4.0 * a * c), b));
    const double u = std::max(q / a, c / q);
    return u / 0.6;
}

} // namespace

double aces_fitted(double x) {
    if (std::isnan(x)) return x; // never repaired here; callers count non-finite values
    if (x <= 0.0) return 0.0;
    const double u = 0.6 * x;
    // Above 1 the rational function is evaluated divided by u^2, so huge inputs (exposures far
    // above the reference's range) cannot overflow u^2 into inf / inf.
    const double y = u <= 1.0 ? (u * (2.51 * u + 0.03)) / (u * (2.43 * u + 0.59) + 0.14)
                              : (2.51 + 0.03 / u) / (2.43 + 0.59 / u + 0.14 / (u * u));
    return std::clamp(y, 0.0, 1.0);
}

Image flip_ldr(const Image& test, const Image& reference, double ppd) {
    CL_CHECK_EQ(test.width(), reference.width());
    CL_CHECK_EQ(test.height(), reference.height());
    const auto clamp01 = [](double v) { return std::clamp(v, 0.0, 1.0); };
    RgbPlanes t, r;
    to_planes(test, clamp01, t);
    to_planes(reference, clamp01, r);
    FlipWork work;
    Plane out;
    ldr_flip(t, r, make_kernels(ppd), work, out);
    return to_image(out);
}

FlipExposureRange flip_hdr_exposure_range(std::vector<double> lum) {
    FlipExposureRange r;
    for (double& y : lum)
        y = std::max(y, 0.0);
    const double y_max = lum.empty() ? 0.0 : *std::max_element(lum.begin(), lum.end());
    if (!(y_max > 0.0)) return r; // all black (or empty): start = stop = 0, count 2

    const auto median = [](std::vector<double>& v) {
        const auto mid = v.begin() + std::ptrdiff_t(v.size() / 2);
        std::nth_element(v.begin(), mid, v.end());
        return *mid;
    };
    double y_median = median(lum);
    if (!(y_median > 0.0)) {
        std::vector<double> positive;
        for (double y : lum)
            if (y > 0.0) positive.push_back(y);
        y_median = median(positive); // not empty: y_max > 0
    }
    const double x_t = aces_inverse(tone_target);
    r.start = std::log2(x_t / y_max);
    r.stop = std::log2(x_t / y_median);
    r.count = int(std::max(2.0, std::ceil(r.stop - r.start)));
    return r;
}

Image flip_hdr(const Image& test, const Image& reference, double ppd,
               const FlipExposureRange& exposures) {
    CL_CHECK_EQ(test.width(), reference.width());
    CL_CHECK_EQ(test.height(), reference.height());
    CL_CHECK_GE(exposures.count, 2);
    CL_CHECK_LE(exposures.start, exposures.stop);
    const FlipKernels k = make_kernels(ppd);
    const auto nonneg = [](double v) { return std::isnan(v) ? v : std::max(v, 0.0); };
    RgbPlanes lin[2], exposed[2]; // [0] test, [1] reference
    to_planes(test, nonneg, lin[0]);
    to_planes(reference, nonneg, lin[1]);

    FlipWork work;
    Plane err, result(test.width(), test.height(), 0.0);
    const double step = (exposures.stop - exposures.start) / double(exposures.count - 1);
    for (int e = 0; e < exposures.count; ++e) {
        const double scale = std::exp2(exposures.start + e * step);
        for (int s = 0; s < 2; ++s) {
            exposed[s].reshape(test.width(), test.height());
            for (size_t c = 0; c < 3; ++c)
                for (size_t i = 0; i < lin[s].c[c].v.size(); ++i)
                    exposed[s].c[c].v[i] = aces_fitted(scale * lin[s].c[c].v[i]);
        }
        ldr_flip(exposed[0], exposed[1], k, work, err);
        for (size_t i = 0; i < err.v.size(); ++i)
            // NaN-propagating maximum: a NaN at any exposure stays in the result.
            result.v[i] = std::isnan(err.v[i]) || err.v[i] > result.v[i] ? err.v[i] : result.v[i];
    }
    return to_image(result);
}

Image flip_hdr(const Image& test, const Image& reference, double ppd) {
    std::vector<double> lum;
    lum.reserve(size_t(reference.pixel_count()));
    for (int y = 0; y < reference.height(); ++y)
        for (int x = 0; x < reference.width(); ++x)
            lum.push_back(luminance(Vec3(reference.rgb(x, y))));
    return flip_hdr(test, reference, ppd, flip_hdr_exposure_range(std::move(lum)));
}

} // namespace cl
