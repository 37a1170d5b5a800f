#include "core/image/texture.h"

#include "core/base/check.h"
#include "core/image/image_io.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <limits>
#include <utility>

namespace cl {

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// Copies any 1..4-channel image into 3-channel RGB (grey replicated, alpha dropped).
Image to_rgb(const Image& src) {
    Image out(src.width(), src.height(), 3);
    const bool grey = src.channels() < 3;
    for (int y = 0; y < src.height(); ++y)
        for (int x = 0; x < src.width(); ++x)
            for (int c = 0; c < 3; ++c)
                out.at(x, y, c) = src.at(x, y, grey ? 0 : c);
    return out;
}

/// 1D weights of the exact-footprint box filter from `fine` texels to `coarse` texels: texel i
/// covers [i r, (i + 1) r), r = fine / coarse; fine texel k weighs |[k, k+1) n [i r, (i+1) r)| / r.
struct Tap {
    int index;
    double weight;
};
std::vector<std::vector<Tap>> box_taps(int fine, int coarse) {
    const double r = double(fine) / double(coarse);
    std::vector<std::vector<Tap>> taps(static_cast<size_t>(coarse));
    for (int i = 0; i < coarse; ++i) {
        const double lo = i * r, hi = (i + 1) * r;
        for (int k = int(std::floor(lo)); k < fine && double(k) < hi; ++k) {
            const double overlap = std::min(hi, double(k + 1)) - std::max(lo, double(k));
            if (overlap > 0) taps[size_t(i)].push_back({k, overlap / r});
        }
    }
    return taps;
}

Image reduce(const Image& fine, int cw, int ch) {
    const auto tx = box_taps(fine.width(), cw);
    const auto ty = box_taps(fine.height(), ch);
    Image out(cw, ch, 3);
    for (int j = 0; j < ch; ++j)
        for (int i = 0; i < cw; ++i) {
            double acc[3] = {0, 0, 0};
            for (const Tap& b : ty[size_t(j)])
                for (const Tap& a : tx[size_t(i)])
                    for (int c = 0; c < 3; ++c)
                        acc[c] += a.weight * b.weight * double(fine.at(a.index, b.index, c));
            for (int c = 0; c < 3; ++c)
                out.at(i, j, c) = float(acc[c]);
        }
    return out;
}

/// Wraps a (possibly huge) texel coordinate already floored, in double so that no value of
/// u * size can overflow an int before the wrap.
int wrap_index(double i, int size, TextureWrap w) {
    if (w == TextureWrap::clamp) return int(std::clamp(i, 0.0, double(size - 1)));
    double m = std::fmod(i, double(size)); // exact
    if (m < 0) m += double(size);
    return int(m);
}

Vec3f nan3() {
    return Vec3f(kNaN);
}

} // namespace

int Texture::level_count(int w, int h) {
    int n = 1;
    for (int s = std::max(w, h); s > 1; s /= 2)
        ++n;
    return n;
}

int Texture::level_size(int size, int l) {
    return std::max(1, size >> l);
}

Texture Texture::from_image(Image level0) {
    CL_CHECK(!level0.empty());
    Texture t;
    if (level0.channels() != 3) level0 = to_rgb(level0);
    const int w = level0.width(), h = level0.height();
    const int n = level_count(w, h);
    t.m_levels.reserve(size_t(n));
    t.m_levels.push_back(std::move(level0));
    for (int l = 1; l < n; ++l)
        t.m_levels.push_back(reduce(t.m_levels.back(), level_size(w, l), level_size(h, l)));
    return t;
}

int64_t Texture::decoded_bytes(int w, int h) {
    int64_t texels = 0;
    for (int l = 0; l < level_count(w, h); ++l)
        texels += int64_t(level_size(w, l)) * level_size(h, l);
    return texels * 3 * int64_t(sizeof(float));
}

namespace {

std::string mib(int64_t bytes) {
    if (bytes < (int64_t(1) << 20)) return fmt::format("{} bytes", bytes);
    return fmt::format("{:.0f} MiB", double(bytes) / double(1 << 20));
}

/// Rows reversed in place: file order (top-down) to texture order (bottom-up).
void flip_rows(Image& img) {
    const size_t row = size_t(img.width()) * size_t(img.channels());
    auto& d = img.data();
    for (int y = 0; y < img.height() / 2; ++y)
        std::swap_ranges(d.begin() + std::ptrdiff_t(size_t(y) * row),
                         d.begin() + std::ptrdiff_t(size_t(y + 1) * row),
                         d.begin() + std::ptrdiff_t(size_t(img.height() - 1 - y) * row));
}

} // namespace

Expected<Texture> Texture::load(const std::filesystem::path& file, const std::string& name,
                                int64_t max_bytes) {
    const std::string shown = name.empty() ? file.filename().string() : name;
    auto prefixed = [&](Diagnostic d) {
        d.message = fmt::format("texture '{}': {}", shown, d.message);
        return d;
    };
    auto header = read_image_header(file.string());
    if (!header) return prefixed(header.error());
    const int w = header->width, h = header->height;
    if (w > k_max_texture_side || h > k_max_texture_side)
        return make_error({file.string()},
                          fmt::format("texture '{}' is {} x {} texels: over {} on a side (OpenGL "
                                      "4.5 guarantees GL_MAX_TEXTURE_SIZE >= {} and no more)",
                                      shown, w, h, k_max_texture_side, k_max_texture_side));
    if (const int64_t bytes = decoded_bytes(w, h); bytes > max_bytes)
        return make_error({file.string()},
                          fmt::format("texture '{}' is {} x {} texels: {} decoded (RGB float with "
                                      "its mip chain), over the {} it may use",
                                      shown, w, h, mib(bytes), mib(max_bytes)));
    ReadOptions ro;
    ro.max_channels = 3; // alpha is ignored: never decoded
    auto img = read_image(file.string(), ro);
    if (!img) return prefixed(img.error());
    if (img->empty())
        return make_error({file.string()}, fmt::format("texture '{}' has no pixels", shown));
    const int64_t bad = img->nan_count() + img->inf_count();
    if (bad > 0)
        return make_error({file.string()},
                          fmt::format("texture '{}' holds {} non-finite texel values", shown, bad));
    flip_rows(*img);
    return from_image(std::move(*img));
}

const Image& Texture::level(int l) const {
    CL_CHECK(l >= 0 && l < levels());
    return m_levels[size_t(l)];
}

Vec3f Texture::fetch(int l, int i, int j, TextureWrap w) const {
    const Image& img = level(l);
    return img.rgb(wrap_index(double(i), img.width(), w), wrap_index(double(j), img.height(), w));
}

// GL 4.5 section 8.14.2: i = wrap(floor(u)), j = wrap(floor(v)), u = s * w_l, v = t * h_l.
Vec3f Texture::sample_nearest(Vec2 uv, int l, TextureWrap w) const {
    if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) return nan3();
    const Image& img = level(l);
    const int i = wrap_index(std::floor(uv.x * img.width()), img.width(), w);
    const int j = wrap_index(std::floor(uv.y * img.height()), img.height(), w);
    return img.rgb(i, j);
}

// GL 4.5 section 8.14.2 (LINEAR): i0 = wrap(floor(u - 1/2)), i1 = wrap(floor(u - 1/2) + 1),
// alpha = frac(u - 1/2), likewise j and beta; tau = sum of the four texels with weights
// (1 - alpha)(1 - beta), alpha (1 - beta), (1 - alpha) beta, alpha beta.
Vec3f Texture::sample_bilinear(Vec2 uv, int l, TextureWrap w) const {
    if (!std::isfinite(uv.x) || !std::isfinite(uv.y)) return nan3();
    const Image& img = level(l);
    const double x = uv.x * img.width() - 0.5, y = uv.y * img.height() - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const double a = x - fx, b = y - fy;
    const int i0 = wrap_index(fx, img.width(), w), i1 = wrap_index(fx + 1, img.width(), w);
    const int j0 = wrap_index(fy, img.height(), w), j1 = wrap_index(fy + 1, img.height(), w);
    Vec3f out;
    for (int c = 0; c < 3; ++c) {
        const double v = (1 - a) * (1 - b) * img.at(i0, j0, c) + a * (1 - b) * img.at(i1, j0, c) +
                         (1 - a) * b * img.at(i0, j1, c) + a * b * img.at(i1, j1, c);
        out[c] = float(v);
    }
    return out;
}

// GL 4.5 eq. 8.7 (rho = max of the two derivative lengths, the exact form; not the 8.8
// approximation) and 8.9's lambda_base = log2(rho). Derivatives are scaled to level-0 texels.
double Texture::lod(Vec2 duv_dx, Vec2 duv_dy) const {
    const double w = width(), h = height();
    const double rx = std::hypot(duv_dx.x * w, duv_dx.y * h);
    const double ry = std::hypot(duv_dy.x * w, duv_dy.y * h);
    if (std::isnan(rx) || std::isnan(ry)) return std::numeric_limits<double>::quiet_NaN();
    return std::log2(std::max(rx, ry));
}

// GL 4.5 sections 8.14.3 (mipmapping, LINEAR_MIPMAP_LINEAR: d1 = floor(lambda), d2 = d1 + 1,
// or d1 = d2 = q when lambda >= q; tau = (1 - frac(lambda)) tau1 + frac(lambda) tau2) and 8.15
// (magnification when lambda <= c, c = 0 for mag LINEAR with a LINEAR_MIPMAP_LINEAR min filter).
Vec3f Texture::sample(Vec2 uv, Vec2 duv_dx, Vec2 duv_dy, TextureFilter f, TextureWrap w) const {
    if (f == TextureFilter::nearest) return sample_nearest(uv, 0, w);
    if (f == TextureFilter::bilinear) return sample_bilinear(uv, 0, w);
    const double lambda = lod(duv_dx, duv_dy);
    if (std::isnan(lambda)) return nan3(); // never let NaN reach the level select
    if (lambda <= 0) return sample_bilinear(uv, 0, w);
    const int q = levels() - 1;
    if (lambda >= q) return sample_bilinear(uv, q, w); // also lambda = +inf
    const int d1 = int(std::floor(lambda));
    const double t = lambda - d1;
    const Vec3f s1 = sample_bilinear(uv, d1, w);
    const Vec3f s2 = sample_bilinear(uv, d1 + 1, w);
    Vec3f out;
    for (int c = 0; c < 3; ++c)
        out[c] = float((1 - t) * double(s1[c]) + t * double(s2[c]));
    return out;
}

} // namespace cl
