/// The `raster` method: a sort-middle tiled rasterizer. Vertices are transformed to GL clip
/// space, triangles are clipped, culled and set up in fixed point in parallel chunks, binned to
/// screen tiles, and each tile resolves visibility (z-buffer or painter) into a visibility
/// buffer that is then shaded once per visible sample (deferred), and box-resolved to pixels.
/// Deferred shading gives the same image as GL's forward shading with an opaque depth test
/// (the surviving fragment is the same), and shades each visible sample exactly once.
/// The exact definitions shared with the OpenGL twin are at the top of shading.h.
///
/// Parameter block (knob names are CLI contract, DESIGN.md section 3)
/// | knob       | values                                  | default | meaning |
/// |------------|-----------------------------------------|---------|---------|
/// | shading    | flat, gouraud, phong                    | phong   | shading.h |
/// | visibility | zbuffer, painter                        | zbuffer | depth test, or depth sort
/// without test | | depth      | standard, reversed                      | reversed| z-buffer
/// format, shading.h | | filter     | scene, nearest, bilinear, trilinear     | scene   | texture
/// filter (scene: each material's) | | samples    | N                                       | scene
/// | ordered nx x ny grid per pixel, box resolve | | wireframe  | off, on | off     | adds the
/// wireframe AOV (Bresenham lines) |
///
/// Counters: triangles_in, triangles_outside (all vertices outside one plane), triangles_clipped
/// (went through the clipper), triangles_culled_backface, triangles_culled_degenerate (snapped
/// area 0), triangles_nonfinite (NaN/Inf clip coordinates: dropped, counted), triangles_setup
/// (triangles rasterized, after clipping and fanning), fragments_rasterized (covered samples),
/// fragments_shaded (visible samples shaded), nan_samples, inf_samples, lod_nonfinite.
/// AOVs: coverage, depth, and wireframe (knob), as shading.h defines them.

#include "core/raster/raster.h"

#include "core/base/parallel.h"
#include "core/base/timing.h"
#include "core/image/texture.h"
#include "core/math/transform.h"
#include "core/raster/pipeline.h"
#include "core/raster/shading.h"
#include "core/scene/tessellate.h"
#include "core/shading/brdf.h"
#include "core/shading/lights.h"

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

std::string light_label(const Scene& scene, size_t i) {
    const Light& l = scene.lights[i];
    return l.name.empty() ? fmt::format("{}", i) : l.name;
}

int material_of(const Scene& scene, const Object& o) {
    if (o.material_index >= 0 && size_t(o.material_index) < scene.materials.size())
        return o.material_index;
    return scene.find_material(o.material);
}

bool is_closed(const Object& o) {
    return std::holds_alternative<Sphere>(o.shape) || std::holds_alternative<Box>(o.shape);
}

bool textured(const Scene& scene) {
    for (const auto& o : scene.objects) {
        const int mi = material_of(scene, o);
        if (mi >= 0 && scene.materials[size_t(mi)].texture) return true;
    }
    return false;
}

TexFilter to_tex(TextureFilter f) {
    switch (f) {
    case TextureFilter::nearest:
        return TexFilter::nearest;
    case TextureFilter::bilinear:
        return TexFilter::bilinear;
    case TextureFilter::trilinear:
        return TexFilter::trilinear;
    }
    return TexFilter::bilinear;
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

/// Everything the per-tile stages read.
struct Frame {
    const Scene* scene = nullptr;
    ShadingMode shading = ShadingMode::phong;
    bool painter = false;
    DepthMode depth = DepthMode::reversed;
    std::optional<TexFilter> filter_override;
    int nx = 1, ny = 1, sw = 1, sh = 1; ///< samples per pixel per axis, sample raster size
    bool ortho = false;
    Vec3 eye, forward;
    std::vector<TriangleMesh> meshes;    ///< per object, world space
    std::vector<int> material;           ///< per object
    std::vector<const Texture*> texture; ///< per material, null when untextured
    // Vertices (the meshes' own, then the clipper's), structure of arrays to keep memory low.
    int n_attr = base_attributes;
    std::vector<Vec4> clip;
    std::vector<double> attr; ///< n_attr per vertex
    std::vector<WindowVertex> wins;
    std::vector<SetupTri> tris;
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

/// Shades the visible sample (x, y) of triangle t.
Rgb shade_sample(const Frame& f, const SetupTri& t, int x, int y, Counts& c) {
    const Scene& scene = *f.scene;
    const Material& mat = scene.materials[size_t(f.material[t.object])];
    const WindowVertex &a = f.wins[t.v[0]], &b = f.wins[t.v[1]], &cc = f.wins[t.v[2]];
    const double px = x + 0.5, py = y + 0.5;
    double bary[3], w[3] = {1.0 / 3, 1.0 / 3, 1.0 / 3};
    const double inv_w[3] = {a.inv_w, b.inv_w, cc.inv_w};
    // Snapped area != 0 but unsnapped 0 is not possible for a covered sample in practice; if it
    // happens the centroid weights stand in (finite, documented here).
    if (screen_barycentrics(a, b, cc, px, py, bary)) perspective_weights(bary, inv_w, w);
    auto attr = [&](int k) {
        return w[0] * f.at(t.v[0], k) + w[1] * f.at(t.v[1], k) + w[2] * f.at(t.v[2], k);
    };
    const Vec3 p(attr(a_pos), attr(a_pos + 1), attr(a_pos + 2));

    Rgb tex(1.0);
    const Texture* texture = f.texture[size_t(f.material[t.object])];
    if (texture) {
        // Coarse derivatives of the 2x2 quad (shading.h), from the triangle's plane.
        const int x0 = x & ~1, y0 = y & ~1;
        Vec2 uv(attr(a_uv), attr(a_uv + 1)), q00, q10, q01;
        const bool ok = uv_at(f, t, x0 + 0.5, y0 + 0.5, q00) &&
                        uv_at(f, t, x0 + 1.5, y0 + 0.5, q10) &&
                        uv_at(f, t, x0 + 0.5, y0 + 1.5, q01);
        Vec2 dx = q10 - q00, dy = q01 - q00;
        const double inf = std::numeric_limits<double>::infinity();
        if (!ok || !std::isfinite(dx.x) || !std::isfinite(dx.y) || !std::isfinite(dy.x) ||
            !std::isfinite(dy.y)) {
            ++c.n[c_lod];
            dx = Vec2(inf, inf);
            dy = Vec2(inf, inf);
        }
        const TexFilter filter = f.filter_override ? *f.filter_override : to_tex(mat.filter);
        const TexWrap wrap = mat.wrap == TextureWrap::repeat ? TexWrap::repeat : TexWrap::clamp;
        tex = Rgb(texture->sample(uv, dx, dy, filter, wrap));
    }

    Rgb L(0.0);
    if (f.shading == ShadingMode::phong) {
        Vec3 n(attr(a_nrm), attr(a_nrm + 1), attr(a_nrm + 2));
        n = normalize(t.front ? n : -n);
        const MaterialModel m = texture ? with_albedo_scaled(mat.model, tex) : mat.model;
        L = local_radiance(m, scene, p, n, view_direction(f, p));
    } else if (f.shading == ShadingMode::gouraud) {
        const int o = a_gouraud + (t.front ? 0 : 6);
        const Rgb D(attr(o), attr(o + 1), attr(o + 2)), S(attr(o + 3), attr(o + 4), attr(o + 5));
        L = tex * D + S;
    } else {
        const TriangleMesh& mesh = f.meshes[t.object];
        Vec3 q[3];
        for (int k = 0; k < 3; ++k)
            q[k] = Vec3(mesh.positions[mesh.indices[3 * t.source + size_t(k)]]);
        const Vec3 centroid = (q[0] + q[1] + q[2]) / 3.0;
        Vec3 ng = normalize(cross(q[1] - q[0], q[2] - q[0]));
        if (!t.front) ng = -ng;
        const Vec3 wo = view_direction(f, centroid);
        if (texture) {
            const SplitRadiance s = split_radiance(mat.model, scene, centroid, ng, wo);
            L = tex * s.diffuse + s.rest;
        } else {
            L = local_radiance(mat.model, scene, centroid, ng, wo);
        }
    }
    if (t.front) L += mat.emission;
    return L;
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
            if (!ok) {
                ++out.counts.n[c_nonfinite];
                continue;
            }
            for (const ClipVertex& v : poly) {
                fan[fan_n++] = uint32_t(out.clip.size()) | extra_bit;
                out.clip.push_back(v.clip);
                out.attr.insert(out.attr.end(), v.attr.begin(), v.attr.begin() + n_attr);
                out.wins.push_back(to_window(v.clip, vp, f.depth));
            }
        }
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
            if (!front && is_closed(f.scene->objects[object])) {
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
}

} // namespace

std::string RasterMethod::description() const {
    return "tiled software rasterizer: homogeneous clipping, 8-bit sub-pixel fixed-point edge "
           "functions with the top-left rule, z-buffer (standard/reversed float) or painter, "
           "flat/Gouraud/Phong shading, mipmapped textures, supersampling";
}

std::vector<Knob> RasterMethod::knobs() const {
    return {
        {"shading", "phong", "flat, gouraud, phong"},
        {"visibility", "zbuffer", "zbuffer, painter (depth sort, no depth test)"},
        {"depth", "reversed",
         "standard (LESS, clear 1) or reversed (GREATER, clear 0) float depth"},
        {"filter", "scene", "texture filter: scene, nearest, bilinear, trilinear"},
        {"samples", "scene",
         "pixel samples: ordered nx x ny grid (lights.h strata_grid), box resolve"},
        {"wireframe", "off", "on: add the wireframe AOV (Bresenham lines of every drawn triangle)"},
    };
}

std::vector<std::string> RasterMethod::unsupported(const Scene& scene) const {
    std::vector<std::string> why;
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        if (l.shadows)
            why.push_back(fmt::format("light {}: raster shadows (shadow maps/volumes) are not "
                                      "implemented yet",
                                      light_label(scene, i)));
        if (std::holds_alternative<AreaLight>(l.shape))
            why.push_back(fmt::format("light {} is an area light: raster evaluates only point, "
                                      "spot and directional lights",
                                      light_label(scene, i)));
    }
    std::vector<bool> reported(scene.materials.size(), false);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        const int mi = material_of(scene, o);
        if (mi < 0) {
            why.push_back(fmt::format("object {} uses unknown material '{}'", i, o.material));
            continue;
        }
        const Material& m = scene.materials[size_t(mi)];
        if (!reported[size_t(mi)] && is_specular(m.model)) {
            reported[size_t(mi)] = true;
            why.push_back(
                fmt::format("material '{}' is {}: a rasterizer has no recursion", m.name,
                            std::holds_alternative<Mirror>(m.model) ? "a mirror" : "glass"));
        }
        if (std::holds_alternative<Csg>(o.shape))
            why.push_back(fmt::format("object {} is CSG: it has no tessellation", i));
        if (const auto* mesh = std::get_if<Mesh>(&o.shape); mesh && !mesh->data)
            why.push_back(fmt::format("object {}: mesh '{}' was not loaded", i, mesh->file));
    }
    return why;
}

std::vector<Pass> RasterMethod::passes(const Scene& scene) const {
    std::vector<Pass> p;
    p.push_back(
        {"transform and clip", true, "every object is tessellated and clipped in clip space"});
    bool closed = false;
    for (const auto& o : scene.objects)
        closed = closed || is_closed(o);
    p.push_back({"back-face culling", closed,
                 closed ? "the scene has closed objects (sphere, box)"
                        : "no closed objects: quads and meshes are two-sided"});
    p.push_back({"rasterization", true,
                 fmt::format("{} x {} pixels x {} sample(s)", scene.image.width, scene.image.height,
                             scene.image.samples)});
    p.push_back({"shadows", false, "raster shadows are not implemented yet (issue 6)"});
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

Expected<RenderResult> RasterMethod::render(const Scene& scene, const Options& options) const {
    const Stopwatch clock;
    if (auto k = check_knobs(*this, options); !k) return k.error();
    if (const auto why = unsupported(scene); !why.empty()) {
        Diagnostic d = make_error(SourceLoc{scene.file.string(), 0, 0},
                                  "raster cannot render this scene: " + why.front());
        for (size_t i = 1; i < why.size(); ++i)
            d.notes.push_back(why[i]);
        return d;
    }
    auto shading = options.get_choice("shading", "phong", {"flat", "gouraud", "phong"});
    if (!shading) return shading.error();
    auto visibility = options.get_choice("visibility", "zbuffer", {"zbuffer", "painter"});
    if (!visibility) return visibility.error();
    auto depth = options.get_choice("depth", "reversed", {"standard", "reversed"});
    if (!depth) return depth.error();
    auto filter =
        options.get_choice("filter", "scene", {"scene", "nearest", "bilinear", "trilinear"});
    if (!filter) return filter.error();
    auto wireframe = options.get_choice("wireframe", "off", {"off", "on"});
    if (!wireframe) return wireframe.error();
    Options opt = options;
    if (auto it = opt.values.find("samples"); it != opt.values.end() && it->second.text == "scene")
        opt.values.erase(it);
    auto spp = opt.get_int("samples", scene.image.samples, 1, max_samples_knob);
    if (!spp) return spp.error();
    const int W = scene.image.width, H = scene.image.height;
    if (W < 1 || H < 1) return make_error(scene.camera.loc, "image size must be at least 1 x 1");

    Frame f;
    f.scene = &scene;
    f.shading = *shading == "flat"      ? ShadingMode::flat
                : *shading == "gouraud" ? ShadingMode::gouraud
                                        : ShadingMode::phong;
    f.painter = *visibility == "painter";
    f.depth = *depth == "standard" ? DepthMode::standard : DepthMode::reversed;
    if (*filter == "nearest") f.filter_override = TexFilter::nearest;
    if (*filter == "bilinear") f.filter_override = TexFilter::bilinear;
    if (*filter == "trilinear") f.filter_override = TexFilter::trilinear;
    const StrataGrid grid = strata_grid(int(*spp));
    f.nx = grid.nx;
    f.ny = grid.ny;
    f.sw = W * f.nx;
    f.sh = H * f.ny;
    const int N = f.nx * f.ny;
    const Camera& cam = scene.camera;
    const CameraFrame frame = camera_frame(cam.position, cam.look_at, cam.up);
    f.ortho = cam.type == CameraType::orthographic;
    f.eye = cam.position;
    f.forward = frame.forward;
    const double aspect = double(W) / double(H);
    const Mat4 view = look_at(cam.position, cam.look_at, cam.up);
    const Mat4 proj = f.ortho ? orthographic(cam.height, aspect, cam.near, cam.far)
                              : perspective(cam.fov, aspect, cam.near, cam.far);
    const Mat4 view_proj = proj * view;
    const Mat4 vp = viewport(f.sw, f.sh);

    // Geometry and textures.
    std::vector<Texture> textures;
    textures.reserve(scene.materials.size());
    f.texture.assign(scene.materials.size(), nullptr);
    for (size_t i = 0; i < scene.materials.size(); ++i) {
        const Material& m = scene.materials[i];
        if (!m.texture) continue;
        auto t = Texture::load(m.texture->path);
        if (!t) {
            Diagnostic d = t.error();
            if (!d.loc.known()) d.loc = m.texture->loc;
            return d;
        }
        textures.push_back(std::move(*t));
        f.texture[i] = &textures.back();
    }
    std::vector<uint32_t> vertex_base;
    std::vector<std::pair<uint32_t, uint32_t>> sources;
    size_t vertex_count = 0;
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        auto mesh = tessellate(scene.objects[i]);
        if (!mesh) {
            Diagnostic d = mesh.error();
            if (!d.loc.known()) d.loc = scene.objects[i].loc;
            return d;
        }
        f.meshes.push_back(std::move(*mesh));
        f.material.push_back(material_of(scene, scene.objects[i]));
        vertex_base.push_back(uint32_t(vertex_count));
        vertex_count += f.meshes.back().positions.size();
        for (size_t t = 0; t < f.meshes.back().triangle_count(); ++t)
            sources.push_back({uint32_t(i), uint32_t(t)});
    }
    if (vertex_count >= extra_bit)
        return make_error(SourceLoc{scene.file.string(), 0, 0},
                          fmt::format("{} vertices: raster indexes at most 2^31", vertex_count));

    // Vertex stage.
    const int n_attr = f.shading == ShadingMode::gouraud ? max_attributes : base_attributes;
    f.n_attr = n_attr;
    f.clip.resize(vertex_count);
    f.attr.resize(vertex_count * size_t(n_attr));
    f.wins.resize(vertex_count);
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
                f.clip[vi] = view_proj * Vec4(p, 1.0);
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
                            s = split_radiance(mat.model, scene, p, ns, wo);
                        else
                            s.diffuse = local_radiance(mat.model, scene, p, ns, wo);
                        for (int k = 0; k < 3; ++k) {
                            attr[a_gouraud + 6 * side + k] = s.diffuse[k];
                            attr[a_gouraud + 6 * side + 3 + k] = s.rest[k];
                        }
                    }
                }
                // Only vertices inside the clip volume are ever used unclipped (a triangle with
                // a vertex outside goes through the clipper): never divide by w <= 0.
                if (outcode(f.clip[vi]) == 0) f.wins[vi] = to_window(f.clip[vi], vp, f.depth);
            }
        });
    }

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
    size_t n_tris = 0;
    for (const ChunkOut& ch : chunks) {
        n_tris += ch.tris.size();
        for (int k = 0; k < counter_count; ++k)
            totals.n[k] += ch.counts.n[k];
    }
    f.tris.reserve(n_tris);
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

    RenderResult res;
    res.image = Image(W, H, 3);
    Image coverage(W, H, 1), depth_aov(W, H, 1);
    std::vector<Counts> tile_counts(bins.size());
    parallel_for(int64_t(bins.size()), 1, [&](int64_t b, int64_t e) {
        // Per-thread tile buffers, reused across tiles and frames (contents never carry over:
        // every tile clears them), so no allocation per tile.
        thread_local std::vector<float> zbuf;
        thread_local std::vector<uint32_t> ids;
        thread_local std::vector<Rgb> colour;
        zbuf.resize(size_t(tile_sx) * size_t(tile_sy));
        ids.resize(zbuf.size());
        colour.resize(zbuf.size());
        for (int64_t tile = b; tile < e; ++tile) {
            Counts& c = tile_counts[size_t(tile)];
            const int tx = int(tile % tiles_x), ty = int(tile / tiles_x);
            const int sx0 = tx * tile_sx, sy0 = ty * tile_sy;
            const int sx1 = std::min(f.sw, sx0 + tile_sx) - 1,
                      sy1 = std::min(f.sh, sy0 + tile_sy) - 1;
            std::fill(zbuf.begin(), zbuf.end(), depth_clear(f.depth));
            std::fill(ids.begin(), ids.end(), no_triangle);
            for (uint32_t ti : bins[size_t(tile)]) {
                const SetupTri& t = f.tris[ti];
                const WindowVertex &va = f.wins[t.v[0]], &vb = f.wins[t.v[1]], &vc = f.wins[t.v[2]];
                // Depth plane d = d_a + gx (x - x_a) + gy (y - y_a), from the unsnapped positions.
                const double area = (vb.x - va.x) * (vc.y - va.y) - (vb.y - va.y) * (vc.x - va.x);
                double gx = 0, gy = 0;
                if (area != 0.0) {
                    gx = ((vb.depth - va.depth) * (vc.y - va.y) -
                          (vc.depth - va.depth) * (vb.y - va.y)) /
                         area;
                    gy = ((vc.depth - va.depth) * (vb.x - va.x) -
                          (vb.depth - va.depth) * (vc.x - va.x)) /
                         area;
                }
                const EdgeSetup edges = setup_edges(va, vb, vc, f.sw, f.sh);
                c.n[c_frag_raster] +=
                    for_each_covered(edges, sx0, sy0, sx1, sy1, [&](int x, int y) {
                        const size_t k = size_t(y - sy0) * size_t(tile_sx) + size_t(x - sx0);
                        const float d =
                            float(va.depth + gx * (x + 0.5 - va.x) + gy * (y + 0.5 - va.y));
                        if (f.painter || depth_passes(d, zbuf[k], f.depth)) {
                            zbuf[k] = d;
                            ids[k] = ti;
                        }
                    });
            }
            // Deferred shading of the visible samples, then the box resolve.
            for (int y = sy0; y <= sy1; ++y)
                for (int x = sx0; x <= sx1; ++x) {
                    const size_t k = size_t(y - sy0) * size_t(tile_sx) + size_t(x - sx0);
                    if (ids[k] == no_triangle) {
                        colour[k] = scene.world.background;
                        continue;
                    }
                    const Rgb L = shade_sample(f, f.tris[ids[k]], x, y, c);
                    ++c.n[c_frag_shaded];
                    if (std::isnan(L.x) || std::isnan(L.y) || std::isnan(L.z))
                        ++c.n[c_nan];
                    else if (std::isinf(L.x) || std::isinf(L.y) || std::isinf(L.z))
                        ++c.n[c_inf];
                    colour[k] = L; // never clamped: a NaN sample makes a NaN pixel
                }
            const int px0 = tx * tile_pixels, py0 = ty * tile_pixels;
            const int px1 = std::min(W, px0 + tile_pixels), py1 = std::min(H, py0 + tile_pixels);
            const double inv = 1.0 / N;
            for (int py = py0; py < py1; ++py)
                for (int px = px0; px < px1; ++px) {
                    Rgb sum(0.0);
                    double cov = 0, dsum = 0;
                    for (int j = 0; j < f.ny; ++j)
                        for (int i = 0; i < f.nx; ++i) {
                            const size_t k = size_t(py * f.ny + j - sy0) * size_t(tile_sx) +
                                             size_t(px * f.nx + i - sx0);
                            sum += colour[k];
                            cov += ids[k] != no_triangle ? 1.0 : 0.0;
                            dsum += zbuf[k];
                        }
                    res.image.set_rgb(px, py, Vec3f(sum * inv));
                    coverage.at(px, py, 0) = float(cov * inv);
                    depth_aov.at(px, py, 0) = float(dsum * inv);
                }
        }
    });
    for (const Counts& c : tile_counts)
        for (int k = 0; k < counter_count; ++k)
            totals.n[k] += c.n[k];

    if (*wireframe == "on") {
        Image wire(W, H, 1);
        std::vector<std::array<int, 2>> px;
        for (const SetupTri& t : f.tris)
            for (int k = 0; k < 3; ++k) {
                const WindowVertex &a = f.wins[t.v[k]], &b = f.wins[t.v[(k + 1) % 3]];
                px.clear();
                bresenham(a.x / f.nx, a.y / f.ny, b.x / f.nx, b.y / f.ny, px);
                for (const auto& q : px)
                    if (q[0] >= 0 && q[0] < W && q[1] >= 0 && q[1] < H)
                        wire.at(q[0], q[1], 0) = 1.0f;
            }
        res.aovs["wireframe"] = std::move(wire);
    }
    res.aovs["coverage"] = std::move(coverage);
    res.aovs["depth"] = std::move(depth_aov);
    for (int k = 0; k < counter_count; ++k)
        res.counters[counter_names[k]] = double(totals.n[k]);
    res.settings["shading"] = *shading;
    res.settings["visibility"] = *visibility;
    res.settings["depth"] = *depth;
    res.settings["filter"] = *filter;
    res.settings["samples"] = fmt::format("{}", N);
    res.settings["wireframe"] = *wireframe;
    res.settings["threads"] = fmt::format("{}", thread_count());
    res.wall_seconds = clock.wall_seconds();
    res.cpu_seconds = clock.cpu_seconds();
    return res;
}

std::unique_ptr<Method> make_raster_method() {
    return std::make_unique<RasterMethod>();
}

} // namespace cl
