#include "reports/metrics/metrics.h"

#include "core/image/color.h"
#include "reports/metrics/flip.h"
#include "reports/metrics/metrics_filter.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

namespace cl {

namespace {

using metrics_detail::Border;
using metrics_detail::convolve;
using metrics_detail::Kernel;
using metrics_detail::Plane;

constexpr double nan_value = std::numeric_limits<double>::quiet_NaN();
constexpr double inf_value = std::numeric_limits<double>::infinity();

// ---- SSIM constants: Wang et al. 2004 (metrics.h), as in the paper and its reference code ----
constexpr double ssim_sigma = 1.5;
constexpr int ssim_radius = 5; // 11 x 11 window
constexpr double ssim_k1 = 0.01, ssim_k2 = 0.03;
constexpr double ssim_range = 1.0; // L: see compare_images() in metrics.h

std::string shape(const Image& img) {
    return fmt::format("{}x{} ({} channel{})", img.width(), img.height(), img.channels(),
                       img.channels() == 1 ? "" : "s");
}

bool finite3(const Vec3f& v) {
    return std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z);
}
bool has_nan(const Vec3f& v) {
    return std::isnan(v.x) || std::isnan(v.y) || std::isnan(v.z);
}
bool has_inf(const Vec3f& v) {
    return std::isinf(v.x) || std::isinf(v.y) || std::isinf(v.z);
}

/// What each pixel is to the comparison.
enum class PixelKind : uint8_t {
    masked_out, ///< the mask leaves it out
    nonfinite,  ///< selected, but a value on either side is NaN or Inf: counted, not compared
    compared,
};

/// Running sums and maxima of the pixelwise metrics, over compared values only.
struct PixelStats {
    double max_abs = 0.0, sum_abs = 0.0, sum_sq = 0.0;
    double max_rel = 0.0, sum_rel = 0.0, sum_rel_sq = 0.0;
    int64_t over = 0;
    double sum_tr = 0.0, sum_tt = 0.0; // for the least-squares gain
};

/// One pass over the pixels comparing scale * test with reference. The sums are plain double
/// sums in a fixed order (deterministic); their rounding error, ~n * 1e-16 relative, is far
/// below anything a metric threshold means.
PixelStats pixel_stats(const Image& test, const Image& ref, double scale,
                       const std::vector<PixelKind>& kind, const CompareOptions& o,
                       std::map<std::string, Image>* maps) {
    PixelStats s;
    const int w = test.width(), h = test.height();
    Image *abs_map = nullptr, *rel_map = nullptr, *sq_map = nullptr, *over_map = nullptr;
    if (maps) {
        for (const char* name : {"abs", "rel", "sq", "over"})
            (*maps)[name] = Image(w, h, 1, 0.0f);
        abs_map = &(*maps)["abs"];
        rel_map = &(*maps)["rel"];
        sq_map = &(*maps)["sq"];
        over_map = &(*maps)["over"];
    }
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const PixelKind k = kind[size_t(y) * size_t(w) + size_t(x)];
            if (k == PixelKind::nonfinite && maps) {
                for (Image* m : {abs_map, rel_map, sq_map, over_map})
                    m->at(x, y, 0) = std::numeric_limits<float>::quiet_NaN();
            }
            if (k != PixelKind::compared) continue;
            const Vec3f a = test.rgb(x, y), b = ref.rgb(x, y);
            double p_abs = 0.0, p_rel = 0.0, p_sq = 0.0, p_rel_max = 0.0;
            for (int c = 0; c < 3; ++c) {
                const double av = scale * double(a[c]), bv = double(b[c]);
                const double d = av - bv, ad = std::abs(d);
                const double rel = ad / std::max(std::abs(bv), o.rel_floor);
                s.max_abs = std::max(s.max_abs, ad);
                s.sum_abs += ad;
                s.sum_sq += d * d;
                s.max_rel = std::max(s.max_rel, rel);
                s.sum_rel += rel;
                s.sum_rel_sq += d * d / (bv * bv + o.rel_floor * o.rel_floor);
                s.sum_tr += av * bv;
                s.sum_tt += av * av;
                p_abs += ad;
                p_rel += rel;
                p_sq += d * d;
                p_rel_max = std::max(p_rel_max, rel);
            }
            const bool over = p_rel_max > o.threshold;
            s.over += over ? 1 : 0;
            if (maps) {
                abs_map->at(x, y, 0) = float(p_abs / 3.0);
                rel_map->at(x, y, 0) = float(p_rel / 3.0);
                sq_map->at(x, y, 0) = float(p_sq / 3.0);
                over_map->at(x, y, 0) = over ? 1.0f : 0.0f;
            }
        }
    return s;
}

double psnr_from(double mse, double peak) {
    if (mse == 0.0) return inf_value; // identical: documented +inf, not a sentinel
    return 10.0 * std::log10(peak * peak / mse);
}

/// The pixelwise metrics from their sums over n compared pixels (3n values).
std::map<std::string, double> pixel_metrics(const PixelStats& s, int64_t n, double peak) {
    std::map<std::string, double> m;
    if (n == 0) {
        for (const char* k : {"max_abs", "mean_abs", "rmse", "max_rel", "mean_rel", "rel_mse",
                              "psnr", "fraction_over"})
            m[k] = nan_value;
        return m;
    }
    const double values = 3.0 * double(n);
    const double mse = s.sum_sq / values;
    m["max_abs"] = s.max_abs;
    m["mean_abs"] = s.sum_abs / values;
    m["rmse"] = std::sqrt(mse);
    m["max_rel"] = s.max_rel;
    m["mean_rel"] = s.sum_rel / values;
    m["rel_mse"] = s.sum_rel_sq / values;
    m["psnr"] = psnr_from(mse, peak);
    m["fraction_over"] = double(s.over) / double(n);
    return m;
}

/// Mean of a map over the compared pixels, and the map with the other pixels set to the
/// documented values (masked out: no_difference; non-finite: NaN).
double finish_map(Image& map, const std::vector<PixelKind>& kind, int64_t n, float no_difference) {
    double sum = 0.0;
    for (int y = 0; y < map.height(); ++y)
        for (int x = 0; x < map.width(); ++x) {
            const PixelKind k = kind[size_t(y) * size_t(map.width()) + size_t(x)];
            float& v = map.at(x, y, 0);
            if (k == PixelKind::compared)
                sum += double(v);
            else if (k == PixelKind::masked_out)
                v = no_difference;
            else
                v = std::numeric_limits<float>::quiet_NaN();
        }
    return n > 0 ? sum / double(n) : nan_value;
}

/// SSIM map, Wang et al.'s
///   SSIM(x, y) = (2 mx my + C1)(2 cxy + C2) / ((mx^2 + my^2 + C1)(vx + vy + C2))
/// with Gaussian-weighted local means, variances and covariance, computed with normalised
/// convolution so only compared pixels enter any window.
Image ssim_map(const Image& test, const Image& ref, const std::vector<PixelKind>& kind) {
    const int w = test.width(), h = test.height();
    // The display transform of metrics.h: same curve on both sides, values in [0, 1].
    const auto display = [](const Vec3f& rgb) {
        return linear_to_srgb(aces_fitted(luminance(Vec3(rgb))));
    };
    Plane weight(w, h), xs(w, h), ys(w, h), xx(w, h), yy(w, h), xy(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (kind[size_t(y) * size_t(w) + size_t(x)] != PixelKind::compared) continue;
            const double a = display(test.rgb(x, y)), b = display(ref.rgb(x, y));
            weight.at(x, y) = 1.0;
            xs.at(x, y) = a;
            ys.at(x, y) = b;
            xx.at(x, y) = a * a;
            yy.at(x, y) = b * b;
            xy.at(x, y) = a * b;
        }
    Kernel g(2 * ssim_radius + 1);
    double gsum = 0.0;
    for (int i = -ssim_radius; i <= ssim_radius; ++i) {
        g[size_t(i + ssim_radius)] = std::exp(-double(i * i) / (2.0 * ssim_sigma * ssim_sigma));
        gsum += g[size_t(i + ssim_radius)];
    }
    for (double& v : g)
        v /= gsum;
    const auto blur = [&](const Plane& p) { return convolve(p, g, g, Border::zero); };
    const Plane sw = blur(weight), sx = blur(xs), sy = blur(ys), sxx = blur(xx), syy = blur(yy),
                sxy = blur(xy);

    const double c1 = (ssim_k1 * ssim_range) * (ssim_k1 * ssim_range);
    const double c2 = (ssim_k2 * ssim_range) * (ssim_k2 * ssim_range);
    Image out(w, h, 1, 0.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (kind[size_t(y) * size_t(w) + size_t(x)] != PixelKind::compared) continue;
            // Weighted moments over the compared pixels of the window; sw > 0 because the
            // window's own centre is compared. Variances can come out a rounding error below 0;
            // C2 > 0 keeps the quotient finite and that error is far below what SSIM resolves.
            const double norm = sw.at(x, y);
            const double mx = sx.at(x, y) / norm, my = sy.at(x, y) / norm;
            const double vx = sxx.at(x, y) / norm - mx * mx, vy = syy.at(x, y) / norm - my * my;
            const double cxy = sxy.at(x, y) / norm - mx * my;
            const double v = ((2.0 * mx * my + c1) * (2.0 * cxy + c2)) /
                             ((mx * mx + my * my + c1) * (vx + vy + c2));
            out.at(x, y, 0) = float(v);
        }
    return out;
}

/// Copies of both images on which FLIP's filters can run: where either side has a non-finite
/// value, both sides get the same finite value (per channel the reference's if finite, else the
/// test's, else 0), so the pixel adds no difference of its own. Those pixels are excluded from
/// the FLIP means and marked NaN in the maps; this substitution only feeds the filters.
void flip_inputs(const Image& test, const Image& ref, Image& t_out, Image& r_out) {
    const int w = test.width(), h = test.height();
    t_out = Image(w, h, 3);
    r_out = Image(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            Vec3f a = test.rgb(x, y), b = ref.rgb(x, y);
            if (!finite3(a) || !finite3(b)) {
                for (int c = 0; c < 3; ++c) {
                    const float v = std::isfinite(b[c]) ? b[c] : std::isfinite(a[c]) ? a[c] : 0.0f;
                    a[c] = v;
                    b[c] = v;
                }
            }
            t_out.set_rgb(x, y, a);
            r_out.set_rgb(x, y, b);
        }
}

// ---- heatmap colormap: magma, entries 0, 16, ..., 240, 255 of matplotlib's 256 (sRGB-encoded)
constexpr std::array<std::array<double, 3>, 17> magma = {{
    {0.001462, 0.000466, 0.013866},
    {0.039608, 0.031090, 0.133515},
    {0.113094, 0.065492, 0.276784},
    {0.211718, 0.061992, 0.418647},
    {0.316654, 0.071690, 0.485380},
    {0.414709, 0.110431, 0.504662},
    {0.512831, 0.148179, 0.507648},
    {0.613617, 0.181811, 0.498536},
    {0.716387, 0.214982, 0.475290},
    {0.816914, 0.255895, 0.436461},
    {0.904281, 0.319610, 0.388137},
    {0.960949, 0.418323, 0.359630},
    {0.986700, 0.535582, 0.382210},
    {0.996096, 0.653659, 0.446213},
    {0.996898, 0.769591, 0.534892},
    {0.992440, 0.884330, 0.640099},
    {0.987053, 0.991438, 0.749504},
}};
/// Table position (in units of the 256-entry map) of each entry above.
constexpr std::array<double, 17> magma_pos = {0,   16,  32,  48,  64,  80,  96,  112, 128,
                                              144, 160, 176, 192, 208, 224, 240, 255};

} // namespace

std::vector<std::string> metric_names() {
    return {"max_abs", "max_rel", "mean_abs", "mean_rel", "rmse",          "rel_mse",
            "psnr",    "ssim",    "flip_ldr", "flip_hdr", "fraction_over", "nonfinite_pixels"};
}

bool higher_is_better(const std::string& metric) {
    return metric == "psnr" || metric == "ssim";
}

namespace {

/// The inputs compare_images refuses: empty images, different shapes, a mask of another
/// size, non-finite or out-of-range options.
Status check_inputs(const Image& test, const Image& reference, const CompareOptions& o) {
    const auto bad = [](std::string msg) { return make_error(SourceLoc{}, std::move(msg)); };
    if (test.empty() || reference.empty())
        return bad(fmt::format("cannot compare an empty image: test {}, reference {}", shape(test),
                               shape(reference)));
    const bool channels_ok = test.channels() == reference.channels() ||
                             (test.channels() >= 3 && reference.channels() >= 3);
    if (test.width() != reference.width() || test.height() != reference.height() || !channels_ok)
        return bad(fmt::format("image shapes differ: test {}, reference {}", shape(test),
                               shape(reference)));
    if (!o.mask.empty() && (o.mask.width() != test.width() || o.mask.height() != test.height() ||
                            o.mask.channels() != 1))
        return bad(fmt::format("mask must be 1 channel of {}x{}: got {}", test.width(),
                               test.height(), shape(o.mask)));
    if (!(std::isfinite(o.rel_floor) && o.rel_floor > 0.0))
        return bad(fmt::format("rel_floor must be a positive number, got {}", o.rel_floor));
    if (!(std::isfinite(o.threshold) && o.threshold >= 0.0))
        return bad(fmt::format("threshold must be a number >= 0, got {}", o.threshold));
    if (!(std::isfinite(o.flip_ppd) && o.flip_ppd > 0.0))
        return bad(fmt::format("flip_ppd must be a positive number, got {}", o.flip_ppd));
    if (!std::isfinite(o.peak)) return bad(fmt::format("peak must be finite, got {}", o.peak));

    return Ok{};
}

/// Each pixel's kind (masked out, compared, or non-finite on either side), the NaN and Inf
/// counts of both images into r, and the largest compared reference value.
std::vector<PixelKind> classify_pixels(const Image& test, const Image& reference, const Image& mask,
                                       Comparison& r, int64_t& selected, int64_t& nonfinite,
                                       double& ref_max) {
    const int w = test.width(), h = test.height();
    std::vector<PixelKind> kind(size_t(w) * size_t(h), PixelKind::masked_out);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (!mask.empty() && !(mask.at(x, y, 0) > 0.5f)) continue;
            ++selected;
            const Vec3f a = test.rgb(x, y), b = reference.rgb(x, y);
            r.nan_test += has_nan(a) ? 1 : 0;
            r.inf_test += has_inf(a) ? 1 : 0;
            r.nan_reference += has_nan(b) ? 1 : 0;
            r.inf_reference += has_inf(b) ? 1 : 0;
            const bool ok = finite3(a) && finite3(b);
            kind[size_t(y) * size_t(w) + size_t(x)] =
                ok ? PixelKind::compared : PixelKind::nonfinite;
            if (ok) {
                ++r.compared_pixels;
                ref_max = std::max({ref_max, double(b.x), double(b.y), double(b.z)});
            } else {
                ++nonfinite;
            }
        }
    return kind;
}

} // namespace

Expected<Comparison> compare_images(const Image& test, const Image& reference,
                                    const CompareOptions& o) {
    if (Status s = check_inputs(test, reference, o); !s) return s.error();
    const int w = test.width(), h = test.height();
    Comparison r;
    int64_t selected = 0, nonfinite = 0;
    double ref_max = -inf_value;
    const std::vector<PixelKind> kind =
        classify_pixels(test, reference, o.mask, r, selected, nonfinite, ref_max);
    if (selected == 0)
        return make_error(SourceLoc{}, "mask selects no pixel (compare where mask > 0.5)");
    const int64_t n = r.compared_pixels;
    r.psnr_peak = o.peak > 0.0 ? o.peak : (n > 0 ? ref_max : nan_value);

    // Raw pixelwise errors, then the gain and what is left after it.
    std::map<std::string, Image> maps;
    const PixelStats raw = pixel_stats(test, reference, 1.0, kind, o, o.maps ? &maps : nullptr);
    r.metrics = pixel_metrics(raw, n, r.psnr_peak);
    r.gain = raw.sum_tt > 0.0 ? raw.sum_tr / raw.sum_tt : nan_value;
    const double scale = std::isnan(r.gain) ? 1.0 : r.gain;
    r.after_gain =
        pixel_metrics(pixel_stats(test, reference, scale, kind, o, nullptr), n, r.psnr_peak);

    // SSIM.
    Image ssim = ssim_map(test, reference, kind);
    r.metrics["ssim"] = finish_map(ssim, kind, n, 1.0f);

    // FLIP, LDR and HDR. The HDR exposure range comes from the compared reference pixels.
    Image t_in, r_in;
    flip_inputs(test, reference, t_in, r_in);
    std::vector<double> lum;
    lum.reserve(size_t(n));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            if (kind[size_t(y) * size_t(w) + size_t(x)] == PixelKind::compared)
                lum.push_back(luminance(Vec3(reference.rgb(x, y))));
    r.flip_hdr_exposures = flip_hdr_exposure_range(std::move(lum));
    Image fl = flip_ldr(t_in, r_in, o.flip_ppd);
    Image fh = flip_hdr(t_in, r_in, o.flip_ppd, r.flip_hdr_exposures);
    r.metrics["flip_ldr"] = finish_map(fl, kind, n, 0.0f);
    r.metrics["flip_hdr"] = finish_map(fh, kind, n, 0.0f);
    r.metrics["nonfinite_pixels"] = double(nonfinite);

    if (o.maps) {
        maps["ssim"] = std::move(ssim);
        maps["flip_ldr"] = std::move(fl);
        maps["flip_hdr"] = std::move(fh);
        r.maps = std::move(maps);
    }
    return r;
}

Image heatmap(const Image& map, double vmax) {
    const int w = map.width(), h = map.height();
    if (!(std::isfinite(vmax) && vmax > 0.0)) {
        vmax = 0.0;
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) {
                const double v = map.at(x, y, 0);
                if (std::isfinite(v)) vmax = std::max(vmax, v);
            }
        if (vmax == 0.0) vmax = 1.0;
    }
    Image out(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double v = map.at(x, y, 0);
            if (std::isnan(v)) {
                out.set_rgb(x, y, Vec3f(0.0f, 1.0f, 0.0f));
                continue;
            }
            const double pos = std::clamp(v / vmax, 0.0, 1.0) * 255.0;
            size_t i = 0;
            while (i + 2 < magma_pos.size() && pos > magma_pos[i + 1])
                ++i;
            const double t = (pos - magma_pos[i]) / (magma_pos[i + 1] - magma_pos[i]);
            Vec3f rgb;
            for (int c = 0; c < 3; ++c) {
                const double enc =
                    magma[i][size_t(c)] + t * (magma[i + 1][size_t(c)] - magma[i][size_t(c)]);
                rgb[c] = float(srgb_to_linear(enc));
            }
            out.set_rgb(x, y, rgb);
        }
    return out;
}

Image difference_image(const Image& test, const Image& reference) {
    if (test.width() != reference.width() || test.height() != reference.height()) return {};
    Image out(test.width(), test.height(), 3);
    for (int y = 0; y < test.height(); ++y)
        for (int x = 0; x < test.width(); ++x) {
            const Vec3f a = test.rgb(x, y), b = reference.rgb(x, y);
            out.set_rgb(x, y, Vec3f(std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)));
        }
    return out;
}

} // namespace cl
