#include "core/shadows/shadow_map.h"

#include "core/base/check.h"
#include "core/base/parallel.h"
#include "core/base/rng.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <mutex>

namespace cl::shadows {

namespace {
constexpr double k_inf = std::numeric_limits<double>::infinity();

int unorm_bits(DepthStorage s) {
    return s == DepthStorage::standard_unorm16 ? 16 : s == DepthStorage::standard_unorm24 ? 24 : 0;
}
} // namespace

// ---- depth encodings ----------------------------------------------------------------------

// GL window depth of a linear eye depth d (OpenGL gluPerspective / glOrtho z rows, followed by
// the viewport's z -> (z + 1) / 2): perspective z_w = f (d - n) / ((f - n) d).
double standard_window_depth(const LightFace& f, double d) {
    if (f.projection == LightProjection::orthographic) return (d - f.near) / (f.far - f.near);
    return f.far * (d - f.near) / ((f.far - f.near) * d);
}
double reversed_window_depth(const LightFace& f, double d) {
    if (f.projection == LightProjection::orthographic) return (f.far - d) / (f.far - f.near);
    return f.near * (f.far - d) / ((f.far - f.near) * d);
}
double linear_from_standard(const LightFace& f, double z) {
    if (f.projection == LightProjection::orthographic) return f.near + z * (f.far - f.near);
    return f.far * f.near / (f.far - z * (f.far - f.near));
}
double linear_from_reversed(const LightFace& f, double r) {
    if (f.projection == LightProjection::orthographic) return f.far - r * (f.far - f.near);
    return f.far * f.near / (f.near + r * (f.far - f.near));
}

ShadowMap::ShadowMap(LightView view, int size, DepthStorage storage)
    : m_view(std::move(view)), m_size(size), m_storage(storage) {
    CL_CHECK_GT(m_size, 0);
    CL_CHECK(!m_view.faces.empty());
    const int bits = unorm_bits(storage);
    m_clear = storage == DepthStorage::linear_float     ? float(k_inf)
              : storage == DepthStorage::reversed_float ? 0.0f
              : bits > 0                                ? float((uint32_t(1) << bits) - 1)
                                                        : 1.0f;
    m_texels.assign(size_t(m_size) * size_t(m_size) * m_view.faces.size(), m_clear);
}

void ShadowMap::clear() {
    std::fill(m_texels.begin(), m_texels.end(), m_clear);
}

float ShadowMap::encode(const LightFace& f, double d) const {
    if (!(d < k_inf)) return m_clear;
    const int bits = unorm_bits(m_storage);
    switch (m_storage) {
    case DepthStorage::linear_float:
        return float(d);
    case DepthStorage::standard_float:
        return float(std::clamp(standard_window_depth(f, d), 0.0, 1.0));
    case DepthStorage::reversed_float:
        return float(std::clamp(reversed_window_depth(f, d), 0.0, 1.0));
    default: {
        // Fixed point: round(z * (2^b - 1)), as GL converts depth to a UNORM buffer (GL 4.6,
        // section 2.3.5.1). The integer is exact in float for b <= 24.
        const double scale = double((uint32_t(1) << bits) - 1);
        return float(std::nearbyint(std::clamp(standard_window_depth(f, d), 0.0, 1.0) * scale));
    }
    }
}

double ShadowMap::decode(const LightFace& f, float s) const {
    if (s == m_clear) return k_inf;
    const int bits = unorm_bits(m_storage);
    switch (m_storage) {
    case DepthStorage::linear_float:
        return double(s);
    case DepthStorage::standard_float:
        return linear_from_standard(f, double(s));
    case DepthStorage::reversed_float:
        return linear_from_reversed(f, double(s));
    default:
        return linear_from_standard(f, double(s) / double((uint32_t(1) << bits) - 1));
    }
}

void ShadowMap::store(int face_index, int x, int y, double linear_depth) {
    CL_CHECK(x >= 0 && x < m_size && y >= 0 && y < m_size);
    const size_t i = (size_t(face_index) * size_t(m_size) + size_t(y)) * size_t(m_size) + size_t(x);
    m_texels.at(i) = encode(face(face_index), linear_depth);
}

void ShadowMap::store_window(int face_index, int x, int y, double z, bool reversed) {
    const LightFace& f = face(face_index);
    const bool direct = (reversed && m_storage == DepthStorage::reversed_float) ||
                        (!reversed && m_storage == DepthStorage::standard_float);
    if (direct) {
        const size_t i =
            (size_t(face_index) * size_t(m_size) + size_t(y)) * size_t(m_size) + size_t(x);
        m_texels.at(i) = float(z);
        return;
    }
    const bool cleared = reversed ? z <= 0.0 : z >= 1.0;
    store(face_index, x, y,
          cleared ? k_inf : (reversed ? linear_from_reversed(f, z) : linear_from_standard(f, z)));
}

double ShadowMap::depth(int face_index, int x, int y) const {
    const size_t i = (size_t(face_index) * size_t(m_size) + size_t(y)) * size_t(m_size) + size_t(x);
    return decode(face(face_index), m_texels.at(i));
}

void fill_by_ray_casting(ShadowMap& map, const std::vector<TriangleMesh>& meshes) {
    struct Tri {
        Vec3 a, e1, e2;
    };
    std::vector<Tri> tris;
    for (const TriangleMesh& m : meshes)
        for (size_t t = 0; t < m.triangle_count(); ++t) {
            const Vec3 a(m.positions[m.indices[3 * t]]), b(m.positions[m.indices[3 * t + 1]]),
                c(m.positions[m.indices[3 * t + 2]]);
            tris.push_back({a, b - a, c - a});
        }
    const int n = map.size();
    for (int f = 0; f < map.face_count(); ++f) {
        const LightFace& face = map.face(f);
        parallel_for(n, 8, [&](int64_t y0, int64_t y1) {
            for (int y = int(y0); y < int(y1); ++y)
                for (int x = 0; x < n; ++x) {
                    const Ray3 r = texel_ray(face, x + 0.5, y + 0.5, n);
                    double best = k_inf;
                    for (const Tri& t : tris) {
                        // Moller & Trumbore, "Fast, Minimum Storage Ray/Triangle Intersection",
                        // JGT 1997; both sides count (a depth pass does not cull).
                        const Vec3 pv = cross(r.direction, t.e2);
                        const double det = dot(t.e1, pv);
                        if (det == 0.0) continue;
                        const Vec3 tv = r.origin - t.a;
                        const double u = dot(tv, pv) / det;
                        if (u < 0 || u > 1) continue;
                        const Vec3 qv = cross(tv, t.e1);
                        const double v = dot(r.direction, qv) / det;
                        if (v < 0 || u + v > 1) continue;
                        const double s = dot(t.e2, qv) / det;
                        if (s > 0 && s < best) best = s;
                    }
                    map.store(f, x, y,
                              best < k_inf
                                  ? dot(r.origin + r.direction * best - face.eye, face.forward)
                                  : k_inf);
                }
        });
    }
}

// ---- bias models --------------------------------------------------------------------------

double receiver_plane_depth(const LightFace& f, int size, const Vec3& p, const Vec3& n,
                            const Vec2& texel) {
    // Plane n . (x - p) = 0 met by the texel ray o + t d: t = n . (p - o) / (n . d).
    const Ray3 r = texel_ray(f, texel.x, texel.y, size);
    const double own = dot(p - f.eye, f.forward);
    const double denom = dot(n, r.direction);
    if (denom == 0.0) return own; // parallel: the plane never meets this ray
    const double t = dot(n, p - r.origin) / denom;
    if (f.projection == LightProjection::perspective && !(t > 0)) return own;
    return dot(r.origin + r.direction * t - f.eye, f.forward);
}

double max_depth_slope(const LightFace& f, int size, const Vec3& p, const Vec3& n) {
    // Central differences of the receiver plane's depth over one texel in x and in y (exact
    // for an orthographic face, where depth is linear in the texel position).
    const ShadowCoord c = face_coord(f, 0, p, size);
    const Vec2 t = c.texel;
    const double dx = receiver_plane_depth(f, size, p, n, {t.x + 0.5, t.y}) -
                      receiver_plane_depth(f, size, p, n, {t.x - 0.5, t.y});
    const double dy = receiver_plane_depth(f, size, p, n, {t.x, t.y + 0.5}) -
                      receiver_plane_depth(f, size, p, n, {t.x, t.y - 0.5});
    return std::max(std::abs(dx), std::abs(dy));
}

double slope_scaled_bias(const BiasSettings& b, double max_slope) {
    return std::min(b.slope_clamp, b.constant + b.slope_scale * max_slope);
}

Vec3 normal_offset_point(const BiasSettings& b, const LightFace& f, int size, const Vec3& p,
                         const Vec3& n) {
    const double depth = std::max(dot(p - f.eye, f.forward), 0.0);
    return p + n * (b.normal_texels * texel_world_size(f, depth, size));
}

double pcss_penumbra_width(double d_r, double d_b, double w_light) {
    if (!(d_b > 0)) return std::numeric_limits<double>::infinity();
    return (d_r - d_b) * w_light / d_b;
}

// ---- Poisson disk -------------------------------------------------------------------------

const std::vector<Vec2>& poisson_disk(int count) {
    CL_CHECK(count >= 1 && count <= 64);
    static std::mutex mutex;
    static std::map<int, std::vector<Vec2>> cache;
    const std::lock_guard<std::mutex> lock(mutex);
    auto it = cache.find(count);
    if (it != cache.end()) return it->second;
    // Dart throwing (Cook 1986) with one fixed stream, so every run has the same pattern.
    constexpr int k_attempts = 4000;
    Rng rng(0x5eed, uint64_t(count));
    double r_min = 0.75 / std::sqrt(double(count));
    std::vector<Vec2> pts;
    while (int(pts.size()) < count) {
        int tries = 0;
        bool placed = false;
        while (tries++ < k_attempts && !placed) {
            const Vec2 q(2.0 * rng.next_double() - 1.0, 2.0 * rng.next_double() - 1.0);
            if (q.x * q.x + q.y * q.y > 1.0) continue;
            placed = std::all_of(pts.begin(), pts.end(), [&](const Vec2& o) {
                const Vec2 d = q - o;
                return d.x * d.x + d.y * d.y >= r_min * r_min;
            });
            if (placed) pts.push_back(q);
        }
        if (!placed) r_min *= 0.9; // too tight for this count: relax and continue
    }
    return cache.emplace(count, std::move(pts)).first->second;
}

// ---- lookups ------------------------------------------------------------------------------

namespace {

struct Tap {
    int face, x, y;
    bool valid; ///< false: beyond a single face's border (lit)
};

/// The texel (face, x, y) names, continued onto the neighbouring face of a cube map.
Tap resolve(const ShadowMap& m, int face, int x, int y) {
    const int n = m.size();
    if (x >= 0 && x < n && y >= 0 && y < n) return {face, x, y, true};
    if (!m.view().cube) return {face, x, y, false};
    const Ray3 r = texel_ray(m.face(face), x + 0.5, y + 0.5, n);
    const int f2 = cube_face_of(r.direction);
    const ShadowCoord c = face_coord(m.face(f2), f2, m.view().position + r.direction, n);
    return {f2, std::clamp(int(std::floor(c.texel.x)), 0, n - 1),
            std::clamp(int(std::floor(c.texel.y)), 0, n - 1), true};
}

struct Comparer {
    const ShadowMap& map;
    Vec3 p, n;
    bool plane;
    double bias;

    double receiver_depth(const Tap& t) const {
        const LightFace& f = map.face(t.face);
        if (plane) return receiver_plane_depth(f, map.size(), p, n, {t.x + 0.5, t.y + 0.5});
        return dot(p - f.eye, f.forward);
    }
    /// 1 lit, 0 shadowed. An empty texel (+inf) is lit for every receiver.
    double lit(int face, int x, int y) const {
        const Tap t = resolve(map, face, x, y);
        if (!t.valid) return 1.0;
        return receiver_depth(t) - bias <= map.depth(t.face, t.x, t.y) ? 1.0 : 0.0;
    }
    /// Blocker test and depth for PCSS: a texel nearer than the (biased) receiver.
    bool blocker(int face, int x, int y, double& depth) const {
        const Tap t = resolve(map, face, x, y);
        if (!t.valid) return false;
        depth = map.depth(t.face, t.x, t.y);
        return depth < receiver_depth(t) - bias;
    }
};

/// Overlap weights of the interval [c - w/2, c + w/2] with the unit cells [i, i+1], / w.
void box_weights(double c, double w, int& first, std::vector<double>& weights) {
    const double a = c - 0.5 * w, b = c + 0.5 * w;
    first = int(std::floor(a));
    const int last = int(std::ceil(b)) - 1;
    weights.clear();
    for (int i = first; i <= last; ++i)
        weights.push_back((std::min(b, double(i + 1)) - std::max(a, double(i))) / w);
}

/// Area-weighted box PCF of width w texels centred at texel position t.
double pcf_box(const Comparer& cmp, int face, const Vec2& t, double w) {
    int fx, fy;
    std::vector<double> wx, wy;
    box_weights(t.x, w, fx, wx);
    box_weights(t.y, w, fy, wy);
    // Normalised by the summed weights (1 up to rounding), so that a fully lit or fully
    // shadowed footprint gives exactly 1 or 0.
    double v = 0, total = 0;
    for (size_t j = 0; j < wy.size(); ++j)
        for (size_t i = 0; i < wx.size(); ++i)
            if (wx[i] > 0 && wy[j] > 0) {
                const double weight = wx[i] * wy[j];
                v += weight * cmp.lit(face, fx + int(i), fy + int(j));
                total += weight;
            }
    return v / total;
}

int floor_int(double v) {
    return int(std::floor(v));
}

} // namespace

namespace {

/// filter = pcss: s's visibility, filter width and blocker depth at coordinate c of face f0.
void pcss_visibility(const Comparer& cmp, const LightFace& f0, const ShadowCoord& c,
                     const FilterSettings& filter, int size, ShadowSample& s) {
    const Vec2 t = c.texel;
    // Fernando, "Percentage-Closer Soft Shadows" (NVIDIA 2005):
    // 1. blocker search over the map region through which the receiver sees the light:
    //    the cone receiver -> light cut at the near plane, width w_l (d - n) / d (world),
    //    i.e. that over one near-plane texel, in texels;
    // 2. penumbra w_p = (d - d_b) w_l / d_b (similar triangles, SM-5);
    // 3. PCF of width w_p / (texel size at the receiver's depth).
    const double d = c.depth;
    const bool ortho = f0.projection == LightProjection::orthographic;
    const double search =
        ortho ? filter.light_width * (d - f0.near) / texel_world_size(f0, d, size)
              : filter.light_width * (d - f0.near) / d / texel_world_size(f0, f0.near, size);
    const double ws = std::clamp(search, 1.0, filter.max_search_width);
    int fx, fy;
    std::vector<double> wx, wy;
    box_weights(t.x, ws, fx, wx);
    box_weights(t.y, ws, fy, wy);
    double sum = 0;
    int count = 0;
    for (size_t j = 0; j < wy.size(); ++j)
        for (size_t i = 0; i < wx.size(); ++i) {
            double zb = 0;
            if (cmp.blocker(c.face, fx + int(i), fy + int(j), zb)) {
                sum += zb;
                ++count;
            }
        }
    if (count == 0) { // no blocker: fully lit, no filtering needed
        s.filter_width = 0;
        s.visibility = 1.0;
        return;
    }
    const double db = sum / count;
    s.blocker_depth = db;
    const double penumbra =
        ortho ? (d - db) * filter.light_width : pcss_penumbra_width(d, db, filter.light_width);
    const double w = std::clamp(penumbra / texel_world_size(f0, d, size), 1.0, filter.max_width);
    s.filter_width = w;
    s.visibility = pcf_box(cmp, c.face, t, w);
}

} // namespace

ShadowSample shadow_visibility(const ShadowMap& map, const Vec3& p_in, const Vec3& n,
                               const BiasSettings& bias, const FilterSettings& filter) {
    ShadowSample s;
    const int size = map.size();
    ShadowCoord c = light_space_coord(map.view(), p_in, size);
    const LightFace& f0 = map.face(c.face);
    Vec3 p = p_in;
    double b = bias.constant;
    switch (bias.model) {
    case BiasModel::constant:
    case BiasModel::receiver:
        break;
    case BiasModel::slope:
        b = slope_scaled_bias(bias, max_depth_slope(f0, size, p_in, n));
        break;
    case BiasModel::normal:
        p = normal_offset_point(bias, f0, size, p_in, n);
        c = light_space_coord(map.view(), p, size);
        break;
    }
    s.status = c.status;
    s.face = c.face;
    if (c.status != LookupStatus::inside) return s; // SM-7: lit
    const Comparer cmp{map, p, n, bias.model == BiasModel::receiver, b};
    const Vec2 t = c.texel;
    switch (filter.kind) {
    case FilterKind::nearest:
        s.visibility = cmp.lit(c.face, floor_int(t.x), floor_int(t.y));
        break;
    case FilterKind::pcf:
        s.filter_width = filter.width;
        s.visibility = pcf_box(cmp, c.face, t, filter.width);
        break;
    case FilterKind::pcf_taps: {
        const int k = std::max(1, int(std::lround(filter.width)));
        double v = 0;
        for (int j = 0; j < k; ++j)
            for (int i = 0; i < k; ++i)
                v += cmp.lit(c.face, floor_int(t.x + (i - 0.5 * (k - 1))),
                             floor_int(t.y + (j - 0.5 * (k - 1))));
        s.filter_width = k;
        s.visibility = v / (k * k);
        break;
    }
    case FilterKind::poisson: {
        const std::vector<Vec2>& disk = poisson_disk(filter.poisson_taps);
        double v = 0;
        for (const Vec2& o : disk)
            v += cmp.lit(c.face, floor_int(t.x + 0.5 * filter.width * o.x),
                         floor_int(t.y + 0.5 * filter.width * o.y));
        s.filter_width = filter.width;
        s.visibility = v / double(disk.size());
        break;
    }
    case FilterKind::pcss:
        pcss_visibility(cmp, f0, c, filter, size, s);
        break;
    }
    return s;
}

} // namespace cl::shadows
