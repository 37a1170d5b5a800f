/// The `raster` method: a sort-middle tiled rasterizer. Vertices are transformed to GL clip
/// space, triangles are clipped, culled and set up in fixed point in parallel chunks, binned to
/// screen tiles, and each tile resolves visibility (z-buffer or painter) into a visibility
/// buffer that is then shaded once per visible sample (deferred), and box-resolved to pixels.
/// Tiles run in parallel on the one TBB pool (core/base/parallel.h), each tile's triangles in
/// submission order, so the image is the same for any thread count; coverage, depth and the
/// interpolation weights are computed a row segment at a time, several samples at once
/// (simd_rows.cpp, bit-identical to the per-sample definitions of pipeline.h).
/// Deferred shading gives the same image as GL's forward shading with an opaque depth test
/// (the surviving fragment is the same), and shades each visible sample exactly once.
/// The exact definitions shared with the OpenGL twin are at the top of shading.h.
///
/// Knobs: declared once, typed, in raster_knobs() below (names are CLI contract; `crosslight
/// methods raster` lists them with ranges and defaults): shading, visibility, depth, filter,
/// samples, wireframe, the shadow knobs of core/shadows/shadows.h and volume_mode.
/// render() runs the stages named after passes(): decode_knobs, load_geometry, shadow_passes,
/// transform_vertices, set_up_triangles, bin_triangles, rasterize_and_shade, assemble. Settings
/// echo every knob as used, and the technique used per light ("shadows:<light>", with the reason
/// of any fallback).
///
/// Counters: triangles_in, triangles_outside (all vertices outside one plane), triangles_clipped
/// (went through the clipper), triangles_culled_backface, triangles_culled_degenerate (snapped
/// area 0), triangles_nonfinite (NaN/Inf clip coordinates: dropped, counted), triangles_setup
/// (triangles rasterized, after clipping and fanning), fragments_rasterized (covered samples),
/// fragments_shaded (visible samples shaded), nan_samples, inf_samples, lod_nonfinite.
/// shadow_volume_open_meshes (shadows = volume: meshes that were not closed 2-manifolds and got
/// per-triangle volumes, summed over lights).
/// AOVs: coverage, depth, and wireframe (knob), as shading.h defines them; shadow:<light name or
/// index> per shadow-casting light (fraction of the pixel's samples lit, shadow_pass.h).

#include "core/raster/raster.h"

#include "core/base/parallel.h"
#include "core/base/timing.h"
#include "core/image/texture.h"
#include "core/math/precision.h"
#include "core/math/transform.h"
#include "core/raster/pipeline.h"
#include "core/raster/shading.h"
#include "core/raster/shadow_pass.h"
#include "core/scene/tessellate.h"
#include "core/shading/brdf.h"
#include "core/shading/lights.h"
#include "core/shadows/planar.h"
#include "core/shadows/shadow_volume.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>

namespace cl {

namespace {

using namespace cl::raster;

constexpr int tile_pixels = 32;           // tile side in pixels (binning and parallel unit)
constexpr int run_span = 64;              // samples of one triangle's run shaded together (stack)
constexpr int64_t chunk_triangles = 8192; // triangles per parallel chunk of the setup stage
constexpr int max_samples_knob = 256;     // 16 x 16 per pixel: beyond any useful supersampling
constexpr uint32_t no_triangle = std::numeric_limits<uint32_t>::max();
constexpr uint32_t extra_bit = 0x80000000u; // chunk-local vertex index before the merge

// Attribute layout of ClipVertex::attr and of the per-vertex attribute arrays (stride n_attr).
constexpr int a_pos = 0, a_nrm = 3, a_uv = 6, a_gouraud = 8; // front D, S then back D, S
constexpr int base_attributes = 8;

enum class ShadingMode { flat, gouraud, phong };

enum Counter {
    c_in,
    c_outside,
    c_clipped,
    c_backface,
    c_degenerate,
    c_nonfinite,
    c_setup,
    c_frag_raster,
    c_frag_shaded,
    c_nan,
    c_inf,
    c_lod,
    counter_count
};
const char* const counter_names[counter_count] = {"triangles_in",
                                                  "triangles_outside",
                                                  "triangles_clipped",
                                                  "triangles_culled_backface",
                                                  "triangles_culled_degenerate",
                                                  "triangles_nonfinite",
                                                  "triangles_setup",
                                                  "fragments_rasterized",
                                                  "fragments_shaded",
                                                  "nan_samples",
                                                  "inf_samples",
                                                  "lod_nonfinite"};

struct Counts {
    int64_t n[counter_count] = {};
};

bool textured(const Scene& scene) {
    for (const auto& o : scene.objects) {
        const int mi = scene.material_index_of(o);
        if (mi >= 0 && scene.materials[size_t(mi)].texture) return true;
    }
    return false;
}

/// One triangle after clipping and setup, in positive (clockwise on screen) vertex order.
struct SetupTri {
    uint32_t v[3];      ///< into the vertex arrays (after the merge)
    uint32_t object;    ///< index into scene.objects
    uint32_t source;    ///< triangle index within the object's mesh
    bool front;         ///< gl_FrontFacing
    double key;         ///< painter: mean eye distance of the source triangle
    int x0, y0, x1, y1; ///< sample bounding box (EdgeSetup's), for binning
};

struct ChunkOut {
    std::vector<SetupTri> tris;
    std::vector<Vec4> clip;
    std::vector<double> attr; ///< stride n_attr
    std::vector<WindowVertex> wins;
    Counts counts;
};

/// One shadow-casting light as the shading stage sees it (shadow_pass.h).
struct ShadowSlot {
    int light = -1;
    shadows::Technique technique = shadows::Technique::map;
    std::string fallback; ///< why another technique than the knob's is used; empty if none
    std::optional<shadows::ShadowMap> map;
    shadows::BiasSettings bias;
    shadows::FilterSettings filter;
    std::vector<uint8_t> stencil;             ///< volume: per sample, != 0 shadowed
    std::vector<std::vector<uint8_t>> planar; ///< planar: per receiver, per sample, 1 shadowed
    std::vector<double> vertex;               ///< gouraud: 12 per vertex (front D, S, back D, S)
};

/// Everything the per-tile stages read.
struct Frame {
    const Scene* scene = nullptr;
    ShadingMode shading = ShadingMode::phong;
    bool painter = false;
    DepthMode depth = DepthMode::reversed;
    Precision precision = Precision::f64; ///< the vertex transform and the depth plane
    std::optional<TextureFilter> filter_override;
    int nx = 1, ny = 1, sw = 1, sh = 1; ///< samples per pixel per axis, sample raster size
    bool ortho = false;
    Vec3 eye, forward;
    std::vector<TriangleMesh> meshes;    ///< per object, world space
    std::vector<int> material;           ///< per object
    std::vector<uint8_t> cull;           ///< per object: back faces culled (culls_back_faces)
    std::vector<const Texture*> texture; ///< per material, null when untextured
    // Vertices (the meshes' own, then the clipper's), structure of arrays to keep memory low.
    int n_attr = base_attributes;
    std::vector<Vec4> clip;
    std::vector<double> attr; ///< n_attr per vertex
    std::vector<WindowVertex> wins;
    std::vector<SetupTri> tris;
    std::vector<uint32_t> vertex_base; ///< per object, its first vertex
    std::vector<uint8_t> shadow_light; ///< per scene light: 1 when shaded through a slot
    std::vector<ShadowSlot> slots;     ///< shadow-casting lights
    std::vector<int> receiver;         ///< per object: planar receiver index, or -1
    // Decoded knobs and the camera (decode_knobs, set_up_camera).
    shadows::ShadowSettings shadow_settings;
    VolumeMode volume_mode = VolumeMode::zfail;
    int width = 0, height = 0; ///< pixels
    double aspect = 1.0;
    Mat4 view, view_proj, vp; ///< world to eye, to clip; clip to the sample raster
    // Geometry (load_geometry).
    size_t vertex_count = 0;                              ///< the meshes' own vertices
    std::vector<std::pair<uint32_t, uint32_t>> sources;   ///< (object, triangle) per triangle
    std::vector<std::shared_ptr<const Texture>> textures; ///< owns what `texture` points to
    int open_meshes = 0; ///< shadows = volume: meshes with per-triangle volumes, over lights
    double at(uint32_t v, int k) const { return attr[size_t(v) * size_t(n_attr) + size_t(k)]; }
};

Vec3 view_direction(const Frame& f, const Vec3& p) {
    return f.ortho ? -f.forward : normalize(f.eye - p);
}

/// The perspective-correct uv of triangle t at sample-raster point (px, py), or false.
bool uv_at(const Frame& f, const SetupTri& t, double px, double py, Vec2& uv) {
    const WindowVertex &a = f.wins[t.v[0]], &b = f.wins[t.v[1]], &c = f.wins[t.v[2]];
    double bary[3], w[3];
    const double inv_w[3] = {a.inv_w, b.inv_w, c.inv_w};
    if (!screen_barycentrics(a, b, c, px, py, bary) || !perspective_weights(bary, inv_w, w))
        return false;
    uv = Vec2(0, 0);
    for (int k = 0; k < 2; ++k)
        for (int i = 0; i < 3; ++i)
            uv[k] += w[i] * f.at(t.v[i], a_uv + k);
    return true;
}

/// Unit direction from p toward a light (its centre for an area light).
Vec3 toward_light(const Light& light, const Vec3& p) {
    if (const auto* d = std::get_if<DirectionalLight>(&light.shape)) return -d->direction;
    if (const auto* a = std::get_if<PointLight>(&light.shape)) return normalize(a->position - p);
    if (const auto* a = std::get_if<SpotLight>(&light.shape)) return normalize(a->position - p);
    return normalize(std::get<AreaLight>(light.shape).position - p);
}

/// V of slot s at sample (x, y) of a fragment at p on a triangle of geometric normal ng.
double slot_visibility(const Frame& f, const ShadowSlot& s, const SetupTri& t, int x, int y,
                       const Vec3& p, const Vec3& ng) {
    const size_t k = size_t(y) * size_t(f.sw) + size_t(x);
    const Light& light = f.scene->lights[size_t(s.light)];
    const Vec3 wi = toward_light(light, p);
    // A triangle turned away from the light is its own occluder (shadow_pass.h).
    if (!(dot(ng, wi) > 0)) return 0.0;
    switch (s.technique) {
    case shadows::Technique::volume:
        return s.stencil[k] != 0 ? 0.0 : 1.0;
    case shadows::Technique::planar: {
        const int r = f.receiver[t.object];
        return r >= 0 && s.planar[size_t(r)][k] ? 0.0 : 1.0;
    }
    default:
        return shadows::shadow_visibility(*s.map, p, ng, s.bias, s.filter).visibility;
    }
}

/// World-space barycentrics of p in the triangle q (p on its plane): the perspective-correct
/// weights of the source triangle's vertices, independent of clipping.
void world_barycentrics(const Vec3 q[3], const Vec3& p, double out[3]) {
    const Vec3 v0 = q[1] - q[0], v1 = q[2] - q[0], v2 = p - q[0];
    const double d00 = dot(v0, v0), d01 = dot(v0, v1), d11 = dot(v1, v1);
    const double d20 = dot(v2, v0), d21 = dot(v2, v1);
    const double den = d00 * d11 - d01 * d01;
    out[1] = den != 0.0 ? (d11 * d20 - d01 * d21) / den : 1.0 / 3;
    out[2] = den != 0.0 ? (d00 * d21 - d01 * d20) / den : 1.0 / 3;
    out[0] = 1.0 - out[1] - out[2];
}

/// The filtered texel at the visible sample (x, y) of triangle t, interpolated uv `uv`: coarse
/// derivatives of the 2x2 quad (shading.h), from the triangle's plane.
Rgb texel_at(const Frame& f, const SetupTri& t, const Material& mat, const Texture& texture,
             Vec2 uv, int x, int y, Counts& c) {
    const int x0 = x & ~1, y0 = y & ~1; // the 2x2 quad (shading.h)
    Vec2 q00, q10, q01;
    const bool ok = uv_at(f, t, x0 + 0.5, y0 + 0.5, q00) && uv_at(f, t, x0 + 1.5, y0 + 0.5, q10) &&
                    uv_at(f, t, x0 + 0.5, y0 + 1.5, q01);
    Vec2 dx = q10 - q00, dy = q01 - q00;
    const double inf = std::numeric_limits<double>::infinity();
    if (!ok || !std::isfinite(dx.x) || !std::isfinite(dx.y) || !std::isfinite(dy.x) ||
        !std::isfinite(dy.y)) {
        ++c.n[c_lod];
        dx = Vec2(inf, inf);
        dy = Vec2(inf, inf);
    }
    const TextureFilter filter = f.filter_override ? *f.filter_override : mat.filter;
    return Rgb(texture.sample(uv, dx, dy, filter, mat.wrap));
}

/// Gouraud with shadow slots: each lit slot's per-vertex direct terms (diffuse into D,
/// specular into S) at p's world barycentrics in the source triangle q, times its visibility.
void add_gouraud_slots(const Frame& f, const SetupTri& t, const TriangleMesh& mesh, const Vec3 q[3],
                       const Vec3& p, const double* vis, Rgb& D, Rgb& S) {
    double lambda[3];
    world_barycentrics(q, p, lambda);
    const size_t side = t.front ? 0 : 6;
    for (size_t s = 0; s < f.slots.size(); ++s) {
        if (!(vis[s] > 0)) continue;
        Rgb Dl(0.0), Sl(0.0);
        for (int i = 0; i < 3; ++i) {
            const size_t vi = f.vertex_base[t.object] + mesh.indices[3 * t.source + size_t(i)];
            const double* lv = &f.slots[s].vertex[vi * 12 + side];
            Dl += lambda[i] * Rgb(lv[0], lv[1], lv[2]);
            Sl += lambda[i] * Rgb(lv[3], lv[4], lv[5]);
        }
        D += vis[s] * Dl;
        S += vis[s] * Sl;
    }
}

/// Flat shading: the lighting at the source triangle's centroid with its normal ng (each
/// shadow slot's light times its visibility), the texel multiplying the diffuse part only.
Rgb flat_radiance(const Frame& f, const Material& mat, const Vec3 q[3], const Vec3& ng,
                  const Texture* texture, const Rgb& tex, const double* vis) {
    const Scene& scene = *f.scene;
    const std::vector<uint8_t>& skip = f.shadow_light;
    const Vec3 centroid = (q[0] + q[1] + q[2]) / 3.0;
    const Vec3 wo = view_direction(f, centroid);
    if (texture) {
        SplitRadiance sr = split_radiance_without(mat.model, scene, centroid, ng, wo, skip);
        for (size_t s = 0; s < f.slots.size(); ++s)
            if (vis[s] > 0) {
                const SplitRadiance l = split_light_radiance(
                    mat.model, scene.lights[size_t(f.slots[s].light)], centroid, ng, wo);
                sr.diffuse += vis[s] * l.diffuse;
                sr.rest += vis[s] * l.rest;
            }
        return tex * sr.diffuse + sr.rest;
    }
    Rgb L = local_radiance_without(mat.model, scene, centroid, ng, wo, skip);
    for (size_t s = 0; s < f.slots.size(); ++s)
        if (vis[s] > 0)
            L += vis[s] * light_radiance(mat.model, scene.lights[size_t(f.slots[s].light)],
                                         centroid, ng, wo);
    return L;
}

/// What shading needs of a drawn triangle's source triangle, the same for all its samples (made
/// once per run of samples): its material and texture, and its world corners and geometric
/// normal (flat shading, the shadow lookups' receiver normal, Gouraud's per-light weights).
struct SourceTri {
    const Material* mat = nullptr;
    const Texture* texture = nullptr;
    const TriangleMesh* mesh = nullptr;
    Vec3 q[3];
    Vec3 ng; ///< facing the viewer's side (gl_FrontFacing)
};

SourceTri source_triangle(const Frame& f, const SetupTri& t) {
    SourceTri s;
    s.mat = &f.scene->materials[size_t(f.material[t.object])];
    s.texture = f.texture[size_t(f.material[t.object])];
    s.mesh = &f.meshes[t.object];
    for (int k = 0; k < 3; ++k)
        s.q[k] = Vec3(s.mesh->positions[s.mesh->indices[3 * t.source + size_t(k)]]);
    s.ng = normalize(cross(s.q[1] - s.q[0], s.q[2] - s.q[0]));
    if (!t.front) s.ng = -s.ng;
    return s;
}

/// Shades the visible sample (x, y) of triangle t (source src), w its perspective-correct
/// weights (interpolation_weights_row); vis[s] receives each slot's visibility.
Rgb shade_sample(const Frame& f, const SetupTri& t, const SourceTri& src, int x, int y,
                 const double w[3], Counts& c, double* vis) {
    const Scene& scene = *f.scene;
    const Material& mat = *src.mat;
    auto attr = [&](int k) {
        return w[0] * f.at(t.v[0], k) + w[1] * f.at(t.v[1], k) + w[2] * f.at(t.v[2], k);
    };
    const Vec3 p(attr(a_pos), attr(a_pos + 1), attr(a_pos + 2));

    Rgb tex(1.0);
    const Texture* texture = src.texture;
    if (texture) tex = texel_at(f, t, mat, *texture, Vec2(attr(a_uv), attr(a_uv + 1)), x, y, c);
    const Vec3* q = src.q;
    const Vec3& ng = src.ng;
    for (size_t s = 0; s < f.slots.size(); ++s)
        vis[s] = slot_visibility(f, f.slots[s], t, x, y, p, ng);
    const std::vector<uint8_t>& skip = f.shadow_light;

    Rgb L(0.0);
    if (f.shading == ShadingMode::phong) {
        Vec3 n(attr(a_nrm), attr(a_nrm + 1), attr(a_nrm + 2));
        n = normalize(t.front ? n : -n);
        MaterialModel scaled; // only a textured material is copied (its albedo scaled)
        if (texture) scaled = with_albedo_scaled(mat.model, tex);
        const MaterialModel& m = texture ? scaled : mat.model;
        const Vec3 wo = view_direction(f, p);
        L = local_radiance_without(m, scene, p, n, wo, skip);
        for (size_t s = 0; s < f.slots.size(); ++s)
            if (vis[s] > 0)
                L += vis[s] * light_radiance(m, scene.lights[size_t(f.slots[s].light)], p, n, wo);
    } else if (f.shading == ShadingMode::gouraud) {
        const int o = a_gouraud + (t.front ? 0 : 6);
        Rgb D(attr(o), attr(o + 1), attr(o + 2)), S(attr(o + 3), attr(o + 4), attr(o + 5));
        if (!f.slots.empty()) add_gouraud_slots(f, t, *src.mesh, q, p, vis, D, S);
        L = tex * D + S;
    } else {
        L = flat_radiance(f, mat, q, ng, texture, tex, vis);
    }
    if (t.front) L += mat.emission;
    return L;
}

/// Clips a source triangle that straddles the clip volume (vertices idx) and appends the
/// polygon's vertices to out's extra vertices, their references (extra_bit set) to the fan;
/// false when a clipped vertex is not finite or not in front of the eye.
bool clip_to_fan(const Frame& f, const uint32_t idx[3], int n_attr, const Mat4& vp,
                 std::vector<ClipVertex>& poly, std::vector<ClipVertex>& scratch, ChunkOut& out,
                 uint32_t* fan, int& fan_n) {
    poly.resize(3);
    for (int k = 0; k < 3; ++k) {
        poly[size_t(k)].clip = f.clip[idx[k]];
        for (int a = 0; a < n_attr; ++a)
            poly[size_t(k)].attr[size_t(a)] = f.at(idx[k], a);
    }
    clip_polygon(poly, n_attr, scratch);
    bool ok = true;
    for (const ClipVertex& v : poly)
        ok = ok && v.clip.w > 0.0 && std::isfinite(v.clip.w);
    if (!ok) return false;
    for (const ClipVertex& v : poly) {
        fan[fan_n++] = uint32_t(out.clip.size()) | extra_bit;
        out.clip.push_back(v.clip);
        out.attr.insert(out.attr.end(), v.attr.begin(), v.attr.begin() + n_attr);
        out.wins.push_back(to_window(v.clip, vp, f.depth));
    }
    return true;
}

/// The fan's triangles that are neither degenerate (zero fixed-point area) nor culled back
/// faces, set up (counter-clockwise, edge bounds) into out.tris.
void set_up_fan(const Frame& f, const uint32_t* fan, int fan_n, uint32_t object, uint32_t tri,
                double key, ChunkOut& out) {
    auto win = [&](uint32_t i) -> const WindowVertex& {
        return (i & extra_bit) ? out.wins[i & ~extra_bit] : f.wins[i];
    };
    for (int k = 1; k + 1 < fan_n; ++k) {
        uint32_t v[3] = {fan[0], fan[k], fan[k + 1]};
        const int64_t area2 = fixed_area2(win(v[0]), win(v[1]), win(v[2]));
        if (area2 == 0) {
            ++out.counts.n[c_degenerate];
            continue;
        }
        const bool front = area2 < 0; // counter-clockwise in NDC (y up)
        if (!front && f.cull[object]) {
            ++out.counts.n[c_backface];
            continue;
        }
        if (area2 < 0) std::swap(v[1], v[2]);
        SetupTri t;
        std::copy(v, v + 3, t.v);
        t.object = object;
        t.source = tri;
        t.front = front;
        t.key = key;
        const EdgeSetup e = setup_edges(win(v[0]), win(v[1]), win(v[2]), f.sw, f.sh);
        t.x0 = e.x0, t.y0 = e.y0, t.x1 = e.x1, t.y1 = e.y1;
        out.tris.push_back(t);
        ++out.counts.n[c_setup];
    }
}

/// Triangle stage for source triangles [begin, end) of the global list.
void setup_chunk(const Frame& f, const std::vector<std::pair<uint32_t, uint32_t>>& sources,
                 const std::vector<uint32_t>& vertex_base, const Mat4& view, const Mat4& vp,
                 int n_attr, int64_t begin, int64_t end, ChunkOut& out) {
    std::vector<ClipVertex> poly, scratch;
    out.tris.reserve(size_t(end - begin));
    for (int64_t s = begin; s < end; ++s) {
        const auto [object, tri] = sources[size_t(s)];
        ++out.counts.n[c_in];
        const TriangleMesh& mesh = f.meshes[object];
        uint32_t idx[3];
        bool finite = true;
        for (int k = 0; k < 3; ++k) {
            idx[k] = vertex_base[object] + mesh.indices[3 * tri + size_t(k)];
            const Vec4& cv = f.clip[idx[k]];
            finite = finite && std::isfinite(cv.x) && std::isfinite(cv.y) && std::isfinite(cv.z) &&
                     std::isfinite(cv.w);
        }
        if (!finite) {
            ++out.counts.n[c_nonfinite];
            continue;
        }
        // Painter key: mean eye distance of the source triangle (-z_eye).
        double key = 0;
        for (int k = 0; k < 3; ++k) {
            const Vec3 pw(mesh.positions[mesh.indices[3 * tri + size_t(k)]]);
            key -= (view * Vec4(pw, 1.0)).z;
        }
        key /= 3.0;
        const unsigned o0 = outcode(f.clip[idx[0]]), o1 = outcode(f.clip[idx[1]]),
                       o2 = outcode(f.clip[idx[2]]);
        if (o0 & o1 & o2) {
            ++out.counts.n[c_outside];
            continue;
        }
        // Fan of the (clipped) polygon, as vertex references.
        uint32_t fan[9 + 3];
        int fan_n = 0;
        if ((o0 | o1 | o2) == 0) {
            fan[0] = idx[0], fan[1] = idx[1], fan[2] = idx[2];
            fan_n = 3;
        } else {
            ++out.counts.n[c_clipped];
            if (!clip_to_fan(f, idx, n_attr, vp, poly, scratch, out, fan, fan_n)) {
                ++out.counts.n[c_nonfinite];
                continue;
            }
        }
        set_up_fan(f, fan, fan_n, object, tri, key, out);
    }
}

} // namespace

std::string RasterMethod::description() const {
    return "tiled software rasterizer: homogeneous clipping, 8-bit sub-pixel fixed-point edge "
           "functions with the top-left rule, z-buffer (standard/reversed float) or painter, "
           "flat/Gouraud/Phong shading, mipmapped textures, supersampling";
}

std::vector<Knob> raster_knobs() {
    std::vector<Knob> k = {
        Knob::choice("shading", {"flat", "gouraud", "phong"}, "phong", "shading model (shading.h)"),
        Knob::choice("visibility", {"zbuffer", "painter"}, "zbuffer",
                     "zbuffer, or painter (depth sort, no depth test)"),
        Knob::choice("depth", {"standard", "reversed"}, "reversed",
                     "standard (LESS, clear 1) or reversed (GREATER, clear 0) float depth"),
        Knob::choice("filter", {"scene", "nearest", "bilinear", "trilinear"}, "scene",
                     "texture filter (scene: each material's own)"),
        Knob::integer("samples", 1, max_samples_knob, "scene",
                      "pixel samples: ordered nx x ny grid (lights.h strata_grid), box resolve; "
                      "scene: image.samples")
            .or_word("scene")
            .per_pixel()
            .costly()
            .with_unit("samples per pixel"),
        Knob::boolean("wireframe", false,
                      "on: add the wireframe AOV (Bresenham lines of every drawn triangle)"),
        precision_knob("the vertex transform (world to clip) and the depth plane"),
    };
    for (Knob& s : shadows::shadow_knobs())
        k.push_back(std::move(s));
    k.push_back(Knob::choice("volume_mode", {"zfail", "zpass"}, "zfail",
                             "stencil counting of shadows = volume (shadow_pass.h)"));
    return k;
}

std::vector<Knob> RasterMethod::knobs() const {
    return raster_knobs();
}

/// The scene's [check.settings.raster] value of a knob, or "".
std::string scene_setting(const Scene& scene, const std::string& knob) {
    if (auto m = scene.check.settings.find("raster"); m != scene.check.settings.end())
        if (auto v = m->second.find(knob); v != m->second.end()) return v->second.text;
    return "";
}
bool scene_asks_pcss(const Scene& scene) {
    return scene_setting(scene, "soft") == "pcss" &&
           (scene_setting(scene, "shadows") == "" || scene_setting(scene, "shadows") == "map");
}

std::vector<std::string> RasterMethod::unsupported(const Scene& scene) const {
    std::vector<std::string> why;
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        if (std::holds_alternative<AreaLight>(l.shape) && !(l.shadows && scene_asks_pcss(scene)))
            why.push_back(fmt::format("light {} is an area light: raster evaluates area lights "
                                      "only as soft shadow-mapped lights (shadows = true and "
                                      "[check.settings.raster] soft = \"pcss\")",
                                      light_label(scene, i)));
    }
    object_reasons(scene, why, [&](size_t i, const Object& o, int mi, bool first_use) {
        const Material& m = scene.materials[size_t(mi)];
        if (first_use && is_specular(m.model))
            why.push_back(
                fmt::format("material '{}' is {}: a rasterizer has no recursion", m.name,
                            std::holds_alternative<Mirror>(m.model) ? "a mirror" : "glass"));
        if (std::holds_alternative<Csg>(o.shape))
            why.push_back(fmt::format("object {} is CSG: it has no tessellation", i));
    });
    return why;
}

std::vector<Pass> RasterMethod::passes(const Scene& scene) const {
    std::vector<Pass> p;
    p.push_back(
        {"transform and clip", true, "every object is tessellated and clipped in clip space"});
    bool closed = false;
    for (const auto& o : scene.objects)
        closed = closed || std::holds_alternative<Sphere>(o.shape) ||
                 std::holds_alternative<Box>(o.shape);
    p.push_back({"back-face culling", closed,
                 closed ? "closed objects (sphere, box) wholly beyond the near plane; one the "
                          "camera is inside or the near plane cuts is two-sided"
                        : "no closed objects: quads and meshes are two-sided"});
    p.push_back({"rasterization", true,
                 fmt::format("{} x {} pixels x {} sample(s)", scene.image.width, scene.image.height,
                             scene.image.samples)});
    {
        // The technique the scene asks for ([check.settings.raster] shadows; --set can change it
        // at render time, where the settings record the technique used per light).
        std::string tech = scene_setting(scene, "shadows");
        if (tech.empty()) tech = "map";
        if (tech == "map" && scene_setting(scene, "soft") == "pcss") tech = "map (soft = pcss)";
        std::vector<std::string> casters;
        for (size_t i = 0; i < scene.lights.size(); ++i)
            if (scene.lights[i].shadows) casters.push_back(light_label(scene, i));
        if (casters.empty())
            p.push_back({"shadows", false, "no light casts shadows (all have shadows = false)"});
        else if (tech == "none")
            p.push_back({"shadows", false, "shadows = none: direct light unshadowed"});
        else
            p.push_back(
                {"shadows", true,
                 fmt::format("shadows = {} for light(s) {}{}", tech, fmt::join(casters, ", "),
                             tech.rfind("map", 0) == 0 ? " (depth-only pass per light face)"
                             : tech == "volume"
                                 ? " (stencil volumes, infinite far plane, 8-bit wrap)"
                                 : " (projection onto the quads, false-shadow guard)")});
    }
    const bool tex = textured(scene);
    p.push_back(
        {"texture sampling", tex,
         tex ? "an object uses a textured material" : "no object uses a textured material"});
    p.push_back(
        {"anti-aliasing", scene.image.samples > 1,
         scene.image.samples > 1
             ? fmt::format("image.samples = {}: ordered-grid supersampling", scene.image.samples)
             : "image.samples = 1: one sample at each pixel centre"});
    return p;
}

namespace {

// ---- the stages of render(), in the order of passes() -----------------------------------------

/// Knob decoding: the frame's modes and sample grid from raster's parsed knobs.
void decode_knobs(Frame& f, const KnobValues& k, const Scene& scene) {
    const std::string& shading = k.choice("shading");
    f.shading = shading == "flat"      ? ShadingMode::flat
                : shading == "gouraud" ? ShadingMode::gouraud
                                       : ShadingMode::phong;
    f.painter = k.choice("visibility") == "painter";
    f.depth = k.choice("depth") == "standard" ? DepthMode::standard : DepthMode::reversed;
    f.precision = precision_from(k.choice("precision"));
    const std::string& filter = k.choice("filter");
    if (filter == "nearest") f.filter_override = TextureFilter::nearest;
    if (filter == "bilinear") f.filter_override = TextureFilter::bilinear;
    if (filter == "trilinear") f.filter_override = TextureFilter::trilinear;
    const int64_t spp = k.is_word("samples") ? scene.image.samples : k.integer("samples");
    const StrataGrid grid = strata_grid(int(spp));
    f.nx = grid.nx;
    f.ny = grid.ny;
    f.width = scene.image.width;
    f.height = scene.image.height;
    f.sw = f.width * f.nx;
    f.sh = f.height * f.ny;
    f.shadow_settings = shadows::shadow_settings_from(k);
    f.volume_mode = k.choice("volume_mode") == "zpass" ? VolumeMode::zpass : VolumeMode::zfail;
}

/// The camera's transforms for the sample raster.
void set_up_camera(Frame& f, const Scene& scene) {
    const Camera& cam = scene.camera;
    const CameraFrame frame = camera_frame(cam.position, cam.look_at, cam.up);
    f.ortho = cam.type == CameraType::orthographic;
    f.eye = cam.position;
    f.forward = frame.forward;
    f.aspect = double(f.width) / double(f.height);
    f.view = look_at(cam.position, cam.look_at, cam.up);
    const Mat4 proj = f.ortho ? orthographic(cam.height, f.aspect, cam.near, cam.far)
                              : perspective(cam.fov, f.aspect, cam.near, cam.far);
    f.view_proj = proj * f.view;
    f.vp = viewport(f.sw, f.sh);
}

/// "transform and clip", first half: every object tessellated (world space), textures decoded.
Status load_geometry(Frame& f, const Scene& scene) {
    f.texture.assign(scene.materials.size(), nullptr);
    for (size_t i = 0; i < scene.materials.size(); ++i) {
        const Material& m = scene.materials[i];
        if (!m.texture) continue;
        auto t = texture_of(*m.texture); // the loader's decoded copy
        if (!t) return t.error();
        f.textures.push_back(*t);
        f.texture[i] = f.textures.back().get();
    }
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        auto mesh = tessellate(scene.objects[i]);
        if (!mesh) {
            Diagnostic d = mesh.error();
            if (!d.loc.known()) d.loc = scene.objects[i].loc;
            return d;
        }
        f.meshes.push_back(std::move(*mesh));
        f.material.push_back(scene.material_index_of(scene.objects[i]));
        f.cull.push_back(culls_back_faces(scene, scene.objects[i], f.meshes.back()) ? 1 : 0);
        f.vertex_base.push_back(uint32_t(f.vertex_count));
        f.vertex_count += f.meshes.back().positions.size();
        for (size_t t = 0; t < f.meshes.back().triangle_count(); ++t)
            f.sources.push_back({uint32_t(i), uint32_t(t)});
    }
    if (f.vertex_count >= extra_bit)
        return make_error(SourceLoc{scene.file.string(), 0, 0},
                          fmt::format("{} vertices: raster indexes at most 2^31", f.vertex_count));
    return Ok{};
}

/// The homogeneous position of a light for volumes and planar projection (an area light has
/// none: the zero vector, never used, as area lights always fall back to maps).
Vec4 light_h(const Light& light) {
    if (const auto* d = std::get_if<DirectionalLight>(&light.shape))
        return shadows::directional_light_h(d->direction);
    if (const auto* pl = std::get_if<PointLight>(&light.shape))
        return shadows::point_light_h(pl->position);
    if (const auto* sl = std::get_if<SpotLight>(&light.shape))
        return shadows::point_light_h(sl->position);
    return Vec4();
}

/// "shadows", planning: the technique a light's slot uses (a fallback with its reason), or a
/// bad_input error for an area light under a technique raster cannot draw it with.
Expected<ShadowSlot> plan_shadow_slot(const Frame& f, const Scene& scene, size_t li) {
    const Light& light = scene.lights[li];
    const shadows::ShadowSettings& settings = f.shadow_settings;
    ShadowSlot slot;
    slot.light = int(li);
    slot.technique = settings.technique;
    const bool area = std::holds_alternative<AreaLight>(light.shape);
    if (area && settings.technique != shadows::Technique::map)
        return make_error(light.loc.known() ? light.loc : SourceLoc{scene.file.string(), 0, 0},
                          fmt::format("light {} is an area light: raster renders it only "
                                      "with shadows = map (soft = pcss for penumbrae)",
                                      light_label(scene, li)));
    if (slot.technique == shadows::Technique::volume && (area || f.ortho)) {
        slot.technique = shadows::Technique::map;
        slot.fallback = area ? "volume: an area light has no single centre of projection"
                             : "volume: an orthographic camera has no infinite far plane";
    }
    if (slot.technique == shadows::Technique::planar && area) {
        slot.technique = shadows::Technique::map;
        slot.fallback = "planar: an area light has no single centre of projection";
    }
    return slot;
}

/// The scene's depth under the infinite-far projection, made once for all volume slots.
struct InfiniteDepth {
    std::vector<float> depth;
    Mat4 view_proj;
};

/// "shadows", planar: one mask per receiver quad of the samples the light's projection of every
/// other object's triangles covers.
void fill_planar_slot(const Frame& f, const std::vector<int>& receivers, const Vec4& lh,
                      ShadowSlot& slot) {
    const Mat4& view_proj = f.view_proj;
    const Mat4 vpp = viewport(f.sw, f.sh);
    std::vector<ClipVertex> poly, scratch;
    for (const int r : receivers) {
        // The receiver's plane from its tessellated (world-space) triangle.
        const TriangleMesh& rm = f.meshes[size_t(r)];
        const Vec3 r0(rm.positions[rm.indices[0]]), r1(rm.positions[rm.indices[1]]),
            r2(rm.positions[rm.indices[2]]);
        const shadows::Plane plane = shadows::plane_through(r0, normalize(cross(r1 - r0, r2 - r0)));
        std::vector<uint8_t> mask(size_t(f.sw) * size_t(f.sh), 0);
        for (size_t o = 0; o < f.meshes.size(); ++o) {
            if (int(o) == r) continue;
            const TriangleMesh& m = f.meshes[o];
            for (size_t t = 0; t < m.triangle_count(); ++t) {
                std::array<Vec3, 3> tri;
                for (int k = 0; k < 3; ++k)
                    tri[size_t(k)] = Vec3(m.positions[m.indices[3 * t + size_t(k)]]);
                // The lit side: the plane's side the light is on.
                shadows::Plane lit = plane;
                if (lit.eval(lh) < 0) lit = {-plane.n, -plane.d};
                const std::vector<Vec3> poly3 = shadows::planar_shadow_polygon(tri, lit, lh, true);
                for (size_t k = 1; k + 1 < poly3.size(); ++k) {
                    const Vec4 c[3] = {view_proj * Vec4(poly3[0], 1.0),
                                       view_proj * Vec4(poly3[k], 1.0),
                                       view_proj * Vec4(poly3[k + 1], 1.0)};
                    rasterize_clip_triangle(c, vpp, f.sw, f.sh, f.depth, poly, scratch,
                                            [&](int x, int y, double, bool) {
                                                mask[size_t(y) * size_t(f.sw) + size_t(x)] = 1;
                                            });
                }
            }
        }
        slot.planar.push_back(std::move(mask));
    }
}

/// "shadows": shadow-slot planning and the passes before shading (shadow_pass.h): maps,
/// stencils, planar masks, one slot per shadow-casting light.
Status shadow_passes(Frame& f, const Scene& scene) {
    const shadows::ShadowSettings& settings = f.shadow_settings;
    f.shadow_light.assign(scene.lights.size(), 0);
    f.receiver.assign(scene.objects.size(), -1);
    for (size_t li = 0; li < scene.lights.size(); ++li)
        if (std::holds_alternative<AreaLight>(scene.lights[li].shape) &&
            settings.technique == shadows::Technique::none)
            return make_error(scene.lights[li].loc,
                              fmt::format("light {} is an area light: raster renders it only "
                                          "with shadows = map and soft = pcss",
                                          light_label(scene, li)));
    if (settings.technique == shadows::Technique::none) return Ok{};
    const shadows::Bounds3 bounds = shadows::bounds_of(f.meshes);
    InfiniteDepth inf;
    std::vector<int> receivers; // object indices of the quads
    for (size_t i = 0; i < scene.objects.size(); ++i)
        if (std::holds_alternative<Quad>(scene.objects[i].shape)) {
            f.receiver[i] = int(receivers.size());
            receivers.push_back(int(i));
        }
    for (size_t li = 0; li < scene.lights.size(); ++li) {
        const Light& light = scene.lights[li];
        if (!light.shadows) continue;
        Expected<ShadowSlot> slot = plan_shadow_slot(f, scene, li);
        if (!slot) return slot.error();
        const Vec4 lh = light_h(light);
        if (slot->technique == shadows::Technique::map) {
            Expected<shadows::LightView> lv = shadows::light_view_for(light, bounds);
            if (!lv) return lv.error();
            slot->map.emplace(std::move(*lv), settings.map_size);
            fill_shadow_map(*slot->map, f.meshes);
            slot->bias = shadows::bias_for(*slot->map, settings);
            slot->filter = shadows::filter_for(scene, int(li), settings);
        } else if (slot->technique == shadows::Technique::volume) {
            if (inf.depth.empty()) {
                const Camera& cam = scene.camera;
                inf.view_proj = shadows::infinite_perspective(cam.fov, f.aspect, cam.near) * f.view;
                inf.depth = render_depth(f.meshes, inf.view_proj, f.sw, f.sh, DepthMode::standard);
            }
            slot->stencil = stencil_shadow_pass(f.meshes, lh, inf.view_proj, f.sw, f.sh, inf.depth,
                                                f.volume_mode, &f.open_meshes);
        } else {
            fill_planar_slot(f, receivers, lh, *slot);
        }
        f.shadow_light[li] = 1;
        f.slots.push_back(std::move(*slot));
    }
    return Ok{};
}

/// "transform and clip", vertex stage: clip positions, attributes and, under Gouraud shading, the
/// per-vertex light (each shadow-casting light apart).
void transform_vertices(Frame& f, const Scene& scene) {
    const size_t vertex_count = f.vertex_count;
    const std::vector<uint32_t>& vertex_base = f.vertex_base;
    const Mat4& view_proj = f.view_proj;
    const Mat4& vp = f.vp;
    const int n_attr = f.shading == ShadingMode::gouraud ? max_attributes : base_attributes;
    f.n_attr = n_attr;
    f.clip.resize(vertex_count);
    f.attr.resize(vertex_count * size_t(n_attr));
    f.wins.resize(vertex_count);
    if (f.shading == ShadingMode::gouraud)
        for (ShadowSlot& slot : f.slots)
            slot.vertex.assign(vertex_count * 12, 0.0);
    for (size_t o = 0; o < f.meshes.size(); ++o) {
        const TriangleMesh& mesh = f.meshes[o];
        const Material& mat = scene.materials[size_t(f.material[o])];
        const bool tex = f.texture[size_t(f.material[o])] != nullptr;
        parallel_for(int64_t(mesh.positions.size()), 4096, [&](int64_t b, int64_t e) {
            for (int64_t i = b; i < e; ++i) {
                const size_t vi = vertex_base[o] + size_t(i);
                double* attr = &f.attr[vi * size_t(n_attr)];
                const Vec3 p(mesh.positions[size_t(i)]);
                const Vec3 n = mesh.normals.empty() ? Vec3(0, 0, 1) : Vec3(mesh.normals[size_t(i)]);
                const Vec2 uv = mesh.uvs.empty() ? Vec2(0, 0) : Vec2(mesh.uvs[size_t(i)]);
                f.clip[vi] = transform_in(f.precision, view_proj, Vec4(p, 1.0));
                for (int k = 0; k < 3; ++k) {
                    attr[a_pos + k] = p[k];
                    attr[a_nrm + k] = n[k];
                }
                attr[a_uv] = uv.x;
                attr[a_uv + 1] = uv.y;
                if (f.shading == ShadingMode::gouraud) {
                    const Vec3 wo = view_direction(f, p);
                    for (int side = 0; side < 2; ++side) {
                        const Vec3 ns = normalize(side == 0 ? n : -n);
                        SplitRadiance s;
                        if (tex)
                            s = split_radiance_without(mat.model, scene, p, ns, wo, f.shadow_light);
                        else
                            s.diffuse =
                                local_radiance_without(mat.model, scene, p, ns, wo, f.shadow_light);
                        for (int k = 0; k < 3; ++k) {
                            attr[a_gouraud + 6 * side + k] = s.diffuse[k];
                            attr[a_gouraud + 6 * side + 3 + k] = s.rest[k];
                        }
                        // Each shadow-casting light apart (shadow_pass.h), same D/S split.
                        for (ShadowSlot& slot : f.slots) {
                            const Light& light = scene.lights[size_t(slot.light)];
                            SplitRadiance l;
                            if (tex)
                                l = split_light_radiance(mat.model, light, p, ns, wo);
                            else
                                l.diffuse = light_radiance(mat.model, light, p, ns, wo);
                            double* v = &slot.vertex[vi * 12 + size_t(6 * side)];
                            for (int k = 0; k < 3; ++k) {
                                v[k] = l.diffuse[k];
                                v[3 + k] = l.rest[k];
                            }
                        }
                    }
                }
                // Only vertices inside the clip volume are ever used unclipped (a triangle with
                // a vertex outside goes through the clipper): never divide by w <= 0.
                if (outcode(f.clip[vi]) == 0) f.wins[vi] = to_window(f.clip[vi], vp, f.depth);
            }
        });
    }
}

/// "transform and clip" and "back-face culling", triangle stage: clipping, culling and fixed-point
/// setup in parallel chunks, merged in order; the painter's sort. Returns the stage's counts.
Expected<Counts> set_up_triangles(Frame& f, const Scene& scene) {
    const auto& sources = f.sources;
    const std::vector<uint32_t>& vertex_base = f.vertex_base;
    const Mat4& view = f.view;
    const Mat4& vp = f.vp;
    const int n_attr = f.n_attr;
    // Triangle stage: fixed chunks, merged in chunk order (deterministic for any thread count).
    const int64_t n_chunks = (int64_t(sources.size()) + chunk_triangles - 1) / chunk_triangles;
    std::vector<ChunkOut> chunks(static_cast<size_t>(n_chunks));
    parallel_for(n_chunks, 1, [&](int64_t b, int64_t e) {
        for (int64_t ch = b; ch < e; ++ch)
            setup_chunk(f, sources, vertex_base, view, vp, n_attr, ch * chunk_triangles,
                        std::min<int64_t>(int64_t(sources.size()), (ch + 1) * chunk_triangles),
                        chunks[size_t(ch)]);
    });
    Counts totals;
    size_t n_tris = 0, n_extra = 0;
    for (const ChunkOut& ch : chunks) {
        n_tris += ch.tris.size();
        n_extra += ch.clip.size();
        for (int k = 0; k < counter_count; ++k)
            totals.n[k] += ch.counts.n[k];
    }
    // One allocation each: growing the vertex arrays chunk by chunk reallocated and copied all
    // of them (tens of MB on the 1M-triangle scene) and faulted in twice the pages.
    f.tris.reserve(n_tris);
    f.clip.reserve(f.clip.size() + n_extra);
    f.attr.reserve(f.attr.size() + n_extra * size_t(n_attr));
    f.wins.reserve(f.wins.size() + n_extra);
    for (ChunkOut& ch : chunks) {
        const uint32_t base = uint32_t(f.clip.size());
        if (f.clip.size() + ch.clip.size() >= extra_bit)
            return make_error(SourceLoc{scene.file.string(), 0, 0}, "too many clipped vertices");
        f.clip.insert(f.clip.end(), ch.clip.begin(), ch.clip.end());
        f.attr.insert(f.attr.end(), ch.attr.begin(), ch.attr.end());
        f.wins.insert(f.wins.end(), ch.wins.begin(), ch.wins.end());
        for (SetupTri t : ch.tris) {
            for (uint32_t& v : t.v)
                if (v & extra_bit) v = base + (v & ~extra_bit);
            f.tris.push_back(t);
        }
        ch = ChunkOut{};
    }
    if (f.painter)
        std::stable_sort(f.tris.begin(), f.tris.end(),
                         [](const SetupTri& a, const SetupTri& b) { return a.key > b.key; });

    return totals;
}

/// Triangle indices per screen tile, in draw order.
struct Bins {
    int tiles_x = 0, tiles_y = 0;
    int tile_sx = 0, tile_sy = 0; ///< tile size in samples
    std::vector<std::vector<uint32_t>> bins;
};

/// "rasterization", binning: each set-up triangle into the tiles its bounding box touches.
Bins bin_triangles(const Frame& f) {
    const int W = f.width, H = f.height;
    // Binning: triangle indices per tile, in draw order.
    const int tiles_x = (W + tile_pixels - 1) / tile_pixels,
              tiles_y = (H + tile_pixels - 1) / tile_pixels;
    const int tile_sx = tile_pixels * f.nx, tile_sy = tile_pixels * f.ny; // tile size in samples
    std::vector<std::vector<uint32_t>> bins(size_t(tiles_x) * size_t(tiles_y));
    for (size_t i = 0; i < f.tris.size(); ++i) {
        const SetupTri& e = f.tris[i];
        if (e.x1 < e.x0 || e.y1 < e.y0) continue;
        for (int ty = e.y0 / tile_sy; ty <= e.y1 / tile_sy; ++ty)
            for (int tx = e.x0 / tile_sx; tx <= e.x1 / tile_sx; ++tx)
                bins[size_t(ty) * size_t(tiles_x) + size_t(tx)].push_back(uint32_t(i));
    }

    return {tiles_x, tiles_y, tile_sx, tile_sy, std::move(bins)};
}

/// The frame's per-pixel outputs.
struct Target {
    Image image, coverage, depth;
    std::vector<Image> shadow; ///< per slot
};

/// One tile's sample buffers (tile_sx x tile_sy samples; light_vis holds n_slots per sample).
struct TileBuffers {
    std::vector<float> zbuf;
    std::vector<uint32_t> ids;
    std::vector<Rgb> colour;
    std::vector<double> light_vis;
};

/// A tile: its index (tx, ty) and its samples [sx0, sx1] x [sy0, sy1] (inclusive).
struct TileRect {
    int tx = 0, ty = 0, sx0 = 0, sy0 = 0, sx1 = 0, sy1 = 0;
};

/// depth_at evaluated in T: precision = "float" runs it in float32, to measure what double buys
/// (T = double is depth_at itself, operation for operation).
template <class T> float plane_depth(const DepthPlane& p, int x, int y) {
    return float(T(p.d0) + T(p.gx) * (T(x) + T(0.5) - T(p.x0)) +
                 T(p.gy) * (T(y) + T(0.5) - T(p.y0)));
}

/// One triangle's covered samples of the tile through the depth test (or painter's order) into
/// zbuf and ids, a row segment at a time (coverage and depth several samples at once,
/// simd_rows.cpp). Returns the number of covered samples.
int64_t draw_triangle(const Frame& f, uint32_t ti, const TileRect& r, int tile_sx,
                      TileBuffers& buf) {
    const SetupTri& t = f.tris[ti];
    const WindowVertex &va = f.wins[t.v[0]], &vb = f.wins[t.v[1]], &vc = f.wins[t.v[2]];
    const DepthPlane plane = depth_plane(va, vb, vc);
    const EdgeSetup e = setup_edges(va, vb, vc, f.sw, f.sh);
    const int xa = std::max(e.x0, r.sx0), xb = std::min(e.x1, r.sx1);
    const int ya = std::max(e.y0, r.sy0), yb = std::min(e.y1, r.sy1);
    constexpr int span = 64; // samples per row segment (stack buffers, no allocation)
    uint8_t mask[span];
    float depth[span];
    int64_t n = 0;
    for (int y = ya; y <= yb; ++y)
        for (int s0 = xa; s0 <= xb; s0 += span) {
            const int s1 = std::min(xb, s0 + span - 1);
            const int covered = cover_depth_row(e, plane, y, s0, s1, mask, depth);
            if (covered == 0) continue;
            if (f.precision == Precision::f32)
                for (int i = 0; i <= s1 - s0; ++i)
                    depth[i] = plane_depth<float>(plane, s0 + i, y);
            n += covered;
            const size_t k0 = size_t(y - r.sy0) * size_t(tile_sx) + size_t(s0 - r.sx0);
            float* z = &buf.zbuf[k0];
            uint32_t* id = &buf.ids[k0];
            for (int i = 0; i <= s1 - s0; ++i)
                if (mask[i] && (f.painter || depth_passes(depth[i], z[i], f.depth))) {
                    z[i] = depth[i];
                    id[i] = ti;
                }
        }
    return n;
}

/// "rasterization" of one tile: every binned triangle, in draw order, into zbuf and ids.
void rasterize_tile(const Frame& f, const std::vector<uint32_t>& bin, const TileRect& r,
                    int tile_sx, TileBuffers& buf, Counts& c) {
    std::fill(buf.zbuf.begin(), buf.zbuf.end(), depth_clear(f.depth));
    std::fill(buf.ids.begin(), buf.ids.end(), no_triangle);
    for (uint32_t ti : bin)
        c.n[c_frag_raster] += draw_triangle(f, ti, r, tile_sx, buf);
}

/// Shades the samples [x0, x1] of row y, all visible samples of triangle id (or background).
void shade_run(const Frame& f, const Scene& scene, const TileRect& r, int tile_sx, int y, int x0,
               int x1, uint32_t id, TileBuffers& buf, Counts& c) {
    const size_t n_slots = f.slots.size();
    const size_t k0 = size_t(y - r.sy0) * size_t(tile_sx) + size_t(x0 - r.sx0);
    if (id == no_triangle) {
        std::fill(buf.colour.begin() + long(k0), buf.colour.begin() + long(k0) + (x1 - x0 + 1),
                  scene.world.background);
        // as the ray tracer's AOV
        std::fill(buf.light_vis.begin() + long(k0 * n_slots),
                  buf.light_vis.begin() + long((k0 + size_t(x1 - x0 + 1)) * n_slots), 0.0);
        return;
    }
    const SetupTri& t = f.tris[id];
    const SourceTri src = source_triangle(f, t);
    double w[3][run_span];
    interpolation_weights_row(f.wins[t.v[0]], f.wins[t.v[1]], f.wins[t.v[2]], y, x0, x1, w[0], w[1],
                              w[2]);
    for (int x = x0; x <= x1; ++x) {
        const size_t k = k0 + size_t(x - x0);
        const double wx[3] = {w[0][x - x0], w[1][x - x0], w[2][x - x0]};
        const Rgb L = shade_sample(f, t, src, x, y, wx, c, buf.light_vis.data() + k * n_slots);
        ++c.n[c_frag_shaded];
        if (std::isnan(L.x) || std::isnan(L.y) || std::isnan(L.z))
            ++c.n[c_nan];
        else if (std::isinf(L.x) || std::isinf(L.y) || std::isinf(L.z))
            ++c.n[c_inf];
        buf.colour[k] = L; // never clamped: a NaN sample makes a NaN pixel
    }
}

/// Deferred shading of the tile's visible samples (background where nothing is drawn), a run of
/// one triangle's samples at a time so that its weights are interpolated several at once.
void shade_tile(const Frame& f, const Scene& scene, const TileRect& r, int tile_sx,
                TileBuffers& buf, Counts& c) {
    for (int y = r.sy0; y <= r.sy1; ++y) {
        const uint32_t* ids = &buf.ids[size_t(y - r.sy0) * size_t(tile_sx)];
        for (int x = r.sx0; x <= r.sx1;) {
            const uint32_t id = ids[x - r.sx0];
            int end = x;
            while (end < r.sx1 && end - x + 1 < run_span && ids[end + 1 - r.sx0] == id)
                ++end;
            shade_run(f, scene, r, tile_sx, y, x, end, id, buf, c);
            x = end + 1;
        }
    }
}

/// "anti-aliasing": the box resolve of the tile's nx x ny samples per pixel into the outputs.
void resolve_tile(const Frame& f, const TileRect& r, int tile_sx, const TileBuffers& buf,
                  Target& out) {
    const size_t n_slots = f.slots.size();
    const int N = f.nx * f.ny;
    const int px0 = r.tx * tile_pixels, py0 = r.ty * tile_pixels;
    const int px1 = std::min(f.width, px0 + tile_pixels),
              py1 = std::min(f.height, py0 + tile_pixels);
    const double inv = 1.0 / N;
    for (int py = py0; py < py1; ++py)
        for (int px = px0; px < px1; ++px) {
            Rgb sum(0.0);
            double cov = 0, dsum = 0;
            double vsum[16] = {};
            for (int j = 0; j < f.ny; ++j)
                for (int i = 0; i < f.nx; ++i) {
                    const size_t k = size_t(py * f.ny + j - r.sy0) * size_t(tile_sx) +
                                     size_t(px * f.nx + i - r.sx0);
                    sum += buf.colour[k];
                    cov += buf.ids[k] != no_triangle ? 1.0 : 0.0;
                    dsum += buf.zbuf[k];
                    for (size_t s = 0; s < n_slots && s < 16; ++s)
                        vsum[s] += buf.light_vis[k * n_slots + s];
                }
            for (size_t s = 0; s < n_slots && s < 16; ++s)
                out.shadow[s].at(px, py, 0) = float(vsum[s] * inv);
            out.image.set_rgb(px, py, Vec3f(sum * inv));
            out.coverage.at(px, py, 0) = float(cov * inv);
            out.depth.at(px, py, 0) = float(dsum * inv);
        }
}

/// "rasterization", "texture sampling" and "anti-aliasing", per tile: visibility into the tile's
/// sample buffer, deferred shading of the visible samples, then the box resolve to pixels.
/// Returns the stage's counts.
Counts rasterize_and_shade(const Frame& f, const Scene& scene, const Bins& binned, Target& out) {
    const int tiles_x = binned.tiles_x, tile_sx = binned.tile_sx, tile_sy = binned.tile_sy;
    const auto& bins = binned.bins;
    const size_t n_slots = f.slots.size();
    std::vector<Counts> tile_counts(bins.size());
    parallel_for(int64_t(bins.size()), 1, [&](int64_t b, int64_t e) {
        // Per-thread tile buffers, reused across tiles and frames (contents never carry over:
        // every tile clears them), so no allocation per tile.
        thread_local TileBuffers buf;
        buf.zbuf.resize(size_t(tile_sx) * size_t(tile_sy));
        buf.ids.resize(buf.zbuf.size());
        buf.colour.resize(buf.zbuf.size());
        buf.light_vis.resize(buf.zbuf.size() * n_slots);
        for (int64_t tile = b; tile < e; ++tile) {
            Counts& c = tile_counts[size_t(tile)];
            TileRect r;
            r.tx = int(tile % tiles_x);
            r.ty = int(tile / tiles_x);
            r.sx0 = r.tx * tile_sx;
            r.sy0 = r.ty * tile_sy;
            r.sx1 = std::min(f.sw, r.sx0 + tile_sx) - 1;
            r.sy1 = std::min(f.sh, r.sy0 + tile_sy) - 1;
            rasterize_tile(f, bins[size_t(tile)], r, tile_sx, buf, c);
            shade_tile(f, scene, r, tile_sx, buf, c);
            resolve_tile(f, r, tile_sx, buf, out);
        }
    });
    Counts totals;
    for (const Counts& c : tile_counts)
        for (int k = 0; k < counter_count; ++k)
            totals.n[k] += c.n[k];
    return totals;
}

/// The wireframe AOV: Bresenham lines of every drawn triangle, in pixels.
Image wireframe_aov(const Frame& f) {
    const int W = f.width, H = f.height;
    Image wire(W, H, 1);
    std::vector<std::array<int, 2>> px;
    for (const SetupTri& t : f.tris)
        for (int k = 0; k < 3; ++k) {
            const WindowVertex &a = f.wins[t.v[k]], &b = f.wins[t.v[(k + 1) % 3]];
            px.clear();
            bresenham(a.x / f.nx, a.y / f.ny, b.x / f.nx, b.y / f.ny, px);
            for (const auto& q : px)
                if (q[0] >= 0 && q[0] < W && q[1] >= 0 && q[1] < H) wire.at(q[0], q[1], 0) = 1.0f;
        }
    return wire;
}

/// Every knob as it was used: the declarations' echo, samples as the grid's count (a "scene"
/// resolved), and the technique each shadow-casting light got.
void echo_settings(const Frame& f, const Scene& scene, const KnobValues& knobs, RenderResult& res) {
    echo_knobs(knobs, res.settings);
    res.settings["samples"] = fmt::format("{}", f.nx * f.ny);
    const char* const tech_names[] = {"none", "map", "volume", "planar"};
    for (const ShadowSlot& slot : f.slots) {
        std::string v = tech_names[int(slot.technique)];
        if (!slot.fallback.empty()) v += " (fallback from " + slot.fallback + ")";
        res.settings["shadows:" + light_label(scene, size_t(slot.light))] = v;
    }
    res.settings["threads"] = fmt::format("{}", thread_count());
}

/// The outputs, counters and settings of a finished frame.
RenderResult assemble(const Frame& f, const Scene& scene, const KnobValues& knobs, Target& out,
                      const Counts& totals) {
    RenderResult res;
    res.image = std::move(out.image);
    if (knobs.boolean("wireframe")) res.aovs["wireframe"] = wireframe_aov(f);
    res.aovs["coverage"] = std::move(out.coverage);
    for (size_t s = 0; s < f.slots.size() && s < 16; ++s)
        res.aovs["shadow:" + light_label(scene, size_t(f.slots[s].light))] =
            std::move(out.shadow[s]);
    res.aovs["depth"] = std::move(out.depth);
    for (int k = 0; k < counter_count; ++k)
        res.counters[counter_names[k]] = double(totals.n[k]);
    echo_settings(f, scene, knobs, res);
    if (f.open_meshes > 0) res.counters["shadow_volume_open_meshes"] = double(f.open_meshes);
    return res;
}

} // namespace

Expected<RenderResult> RasterMethod::render(const Scene& scene, const Options& options) const {
    const Stopwatch clock;
    if (Status ok = check_renderable(*this, scene, options); !ok) return ok.error();
    const Expected<KnobValues> knobs = knob_values(*this, options);
    if (!knobs) return knobs.error();
    if (scene.image.width < 1 || scene.image.height < 1)
        return make_error(scene.camera.loc, "image size must be at least 1 x 1");
    Frame f;
    f.scene = &scene;
    decode_knobs(f, *knobs, scene);
    set_up_camera(f, scene);
    if (Status s = load_geometry(f, scene); !s) return s.error();
    if (Status s = shadow_passes(f, scene); !s) return s.error();
    transform_vertices(f, scene);
    Expected<Counts> totals = set_up_triangles(f, scene);
    if (!totals) return totals.error();
    const Bins bins = bin_triangles(f);
    const int W = f.width, H = f.height;
    Target out{Image(W, H, 3), Image(W, H, 1), Image(W, H, 1), {}};
    for (size_t s = 0; s < f.slots.size(); ++s) // no prototype image when there is no slot
        out.shadow.emplace_back(W, H, 1);
    const Counts shaded = rasterize_and_shade(f, scene, bins, out);
    for (int k = 0; k < counter_count; ++k)
        totals->n[k] += shaded.n[k];
    RenderResult res = assemble(f, scene, *knobs, out, *totals);
    res.wall_seconds = clock.wall_seconds();
    res.cpu_seconds = clock.cpu_seconds();
    return res;
}

std::unique_ptr<Method> make_raster_method() {
    return std::make_unique<RasterMethod>();
}

} // namespace cl
