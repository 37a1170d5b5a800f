/// The `raytrace` method (Whitted, "An improved illumination model for shaded display",
/// CACM 23(6), 1980; area lights by distribution ray tracing, Cook, Porter, Carpenter,
/// SIGGRAPH 1984).
///
/// Knobs (declared, typed, in RaytraceMethod::knobs(): ranges and defaults there; `crosslight
/// methods raytrace` lists them). What they mean:
/// | knob          | meaning |
/// |---------------|---------|
/// | depth         | max number of specular bounces (reflection/refraction) after the camera ray; a branch that would exceed it contributes 0 and counts in max_depth_reached |
/// | samples       | pixel samples: 1 = the pixel centre (i+1/2, j+1/2); N > 1 = one jittered point in each cell of a stratified nx x ny grid of the pixel (nx ny = N, lights.h strata_grid), box filter |
/// | light_samples | points per area light per shading point: stratified nx x ny grid over the parallelogram, jittered |
///
/// Camera (scenes/FORMAT.md): perspective with full vertical field of view `fov`, pixel (i, j)
/// (j = 0 top) at image-plane point x = (2(i+sx)/W - 1) tan(fov/2) W/H, y = (1 - 2(j+sy)/H)
/// tan(fov/2) along the look-at frame; orthographic with full vertical extent `height`, rays
/// parallel to the view axis from the eye plane. Camera rays are clipped to near <= z_eye <=
/// far (planes, as a rasterizer clips), i.e. t in [near, far] / (d . forward).
///
/// Random numbers: Rng::for_sample(i, j, sample, 0); one stream per pixel sample, drawn in a
/// fixed order along the ray tree, so the image is identical for any thread count.
///
/// Shading conventions (documented, since the format is silent):
/// - Two-sided shading: the normal is turned toward the incoming ray. Emission is one-sided
///   (front face only, as the format says).
/// - Lights are not geometry: camera and specular rays never see a light, only emissive
///   objects. Emissive objects light nothing directly (Whitted: no diffuse interreflection).
/// - Shadow rays are binary: every object, glass included, blocks them (as Cycles does for
///   delta lights through sharp glass, oracles/CONVENTIONS.md "POV-Ray finishes"; POV-Ray lets light through).
/// - Glass: both Fresnel branches are traced (reflection weight F, refraction weight
///   (1 - F) tint); under TIR the reflection has weight 1. No 1/eta^2 radiance scaling (it
///   cancels on any path that enters and leaves, and POV-Ray does not apply it either).
///   `tint` multiplies the refracted branch at every crossing of the surface. The medium
///   outside every glass object is air (ior 1): nested or touching dielectrics are not tracked.
/// - NaN and Inf samples are counted (nan_samples, inf_samples) and stay in the image.
///
/// Textures (texturing.h): a material's texture multiplies its albedo (ambient term included)
/// at the hit's uv, filtered as the material says (GL semantics, core/image/texture.h);
/// trilinear takes its footprint from ray differentials for one pixel step, carried from the
/// camera through reflections and refractions. Each file is loaded once per render.
///
/// Counters: rays_camera, rays_shadow, rays_reflection, rays_refraction, nan_samples,
/// inf_samples, max_depth_reached, triangles, texture_lookups.
/// AOVs (averaged over pixel samples; 0 where a sample hits nothing):
/// - coverage: fraction of the pixel's samples whose camera ray hits something;
/// - depth: distance from the camera ray's origin to the first hit, metres;
/// - normal: world unit shading normal at the first hit, on the geometry's front side;
/// - shadow:<light name, or index when unnamed>: fraction of that light's samples visible from
///   the first hit (1 lit, 0 shadowed), for every light that casts shadows.

#include "core/raytrace/whitted.h"

#include "core/raytrace/camera.h"

#include "core/base/check.h"
#include "core/base/parallel.h"
#include "core/base/rng.h"
#include "core/base/timing.h"
#include "core/math/robust.h"
#include "core/math/transform.h"
#include "core/raytrace/embree_scene.h"
#include "core/raytrace/texturing.h"
#include "core/raytrace/traced_scene.h"
#include "core/shading/brdf.h"
#include "core/shading/lights.h"
#include "core/shading/optics.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

namespace cl {

namespace {

constexpr int default_depth = 8;
constexpr int default_light_samples = 16;
constexpr int max_depth_knob = 1000;      // far beyond any useful Whitted depth
constexpr int max_samples_knob = 1 << 16; // per pixel, and per area light
constexpr int tile_size = 16;             // pixels per tile side (parallel_tiles)
constexpr double inf = std::numeric_limits<double>::infinity();

enum Counter {
    camera,
    shadow,
    reflection,
    refraction,
    nan_s,
    inf_s,
    depth_cap,
    tex_lookups,
    counter_count
};
/// The counters' names in RenderResult::counters, in the order of Counter.
constexpr const char* k_counter_names[counter_count] = {
    "rays_camera", "rays_shadow", "rays_reflection",   "rays_refraction",
    "nan_samples", "inf_samples", "max_depth_reached", "texture_lookups"};

struct Counts {
    int64_t n[counter_count] = {};
};

/// What the first hit of one camera sample reports to the AOVs.
struct FirstHit {
    bool hit = false;
    double depth = 0;
    Vec3 normal;
    std::vector<double> shadow; ///< per shadow-casting light, fraction of its samples visible
};

/// A ray in double; Embree traces its float rounding (embree_scene.h's precision model).
using rt::CameraSetup;
using rt::Ray;
using rt::uses_material;

class Tracer {
  public:
    Tracer(const Scene& scene, const EmbreeScene& rt, const rt::SceneTextures& textures,
           int max_depth, int light_samples)
        : m_scene(scene), m_rt(rt), m_textures(textures), m_max_depth(max_depth),
          m_area_grid(strata_grid(light_samples)) {
        for (const auto& o : scene.objects)
            m_material.push_back(scene.material_index_of(o));
        for (size_t i = 0; i < scene.lights.size(); ++i)
            if (scene.lights[i].shadows) m_shadow_slot.push_back(int(i));
    }

    const std::vector<int>& shadow_lights() const { return m_shadow_slot; }

    /// The first hit of a camera ray traced in a packet (render()): Embree's hit, the surface
    /// solved in double, and the visibility of every shadow-casting delta light (one shadow
    /// ray each, traced as a packet; index = light index, unused for other lights).
    struct Primary {
        RtHit hit;
        SurfaceHit s;
        std::vector<uint8_t> delta_visible;
    };

    /// Camera rays of one packet (<= 16): their hits by rtcIntersect16, the surfaces, then one
    /// rtcOccluded16 per shadow-casting delta light over the lanes that hit. The rays and the
    /// per-lane answers are exactly those trace() would compute one by one, so the image is
    /// bit-identical; only the Embree call batches them (stiff: Embree's packet and single-ray
    /// kernels give the same hits, checked in tests/raytrace).
    void primary_packet(const Ray* rays, int n, Primary* out) const {
        RtRay er[EmbreeScene::packet_size];
        RtHit hits[EmbreeScene::packet_size];
        for (int i = 0; i < n; ++i)
            er[i] = rays[i].embree();
        m_rt.intersect16(er, n, hits, true);
        int lane[EmbreeScene::packet_size];
        int m = 0;
        for (int i = 0; i < n; ++i) {
            out[i].hit = hits[i];
            out[i].delta_visible.assign(m_scene.lights.size(), 1);
            if (hits[i].object < 0) continue;
            out[i].s = m_rt.surface(rays[i].o, rays[i].d, hits[i]);
            lane[m++] = i;
        }
        if (m == 0) return;
        for (size_t li = 0; li < m_scene.lights.size(); ++li) {
            const Light& light = m_scene.lights[li];
            if (!light.shadows || !is_delta_light(light.shape)) continue;
            RtRay sr[EmbreeScene::packet_size];
            bool blocked[EmbreeScene::packet_size];
            for (int k = 0; k < m; ++k) {
                const Primary& pr = out[lane[k]];
                const bool front = dot(rays[lane[k]].d, pr.s.ng) < 0.0;
                const Vec3 ng = front ? pr.s.ng : -pr.s.ng;
                const LightSample ls = sample_light(light.shape, pr.s.p, StrataGrid{}, 0, 0.5, 0.5);
                sr[k] = shadow_ray_to(pr.s.p, ng, ls, m_rt.ray_offset());
            }
            m_rt.occluded16(sr, m, blocked, true);
            for (int k = 0; k < m; ++k)
                out[lane[k]].delta_visible[li] = blocked[k] ? 0 : 1;
        }
    }

    Rgb trace(const Ray& ray, int depth, Rng& rng, Counts& c, FirstHit* first,
              const Primary* pre = nullptr) const {
        const RtHit h = pre ? pre->hit : m_rt.intersect(ray.embree(), depth == 0);
        if (h.object < 0) return m_scene.world.background;
        const SurfaceHit s = pre ? pre->s : m_rt.surface(ray.o, ray.d, h);
        const uint8_t* pre_vis = pre ? pre->delta_visible.data() : nullptr;
        const rt::ShadedHit hit(m_scene, m_textures, m_rt, m_material, ray, h, s);
        const Vec3 &d = ray.d, &ng = hit.ng, &ns = hit.ns, &wo = hit.wo;
        const bool front = hit.front;
        const Material& mat = hit.mat;
        const MaterialModel* model = hit.model;
        Rgb L = hit.emission();
        if (hit.looked_up) ++c.n[tex_lookups];
        if (first) {
            first->hit = true;
            first->depth = length(s.p - ray.o);
            first->normal = s.ns;
        }

        if (const auto* m = std::get_if<Mirror>(&mat.model)) {
            if (first) lights(nullptr, s.p, ng, ns, wo, rng, c, first, pre_vis);
            L += m->reflectance * spawn(s.p, ng, reflect(d, ns), depth, rng, c, reflection,
                                        rt::reflected_differential(ray.diff, d, s.t, ns));
        } else if (const auto* g = std::get_if<Glass>(&mat.model)) {
            if (first) lights(nullptr, s.p, ng, ns, wo, rng, c, first, pre_vis);
            const double eta = front ? g->ior : 1.0 / g->ior; // n_t / n_i
            const double f = fresnel_dielectric(dot(wo, ns), eta);
            Vec3 t;
            const bool refracts = refract(d, ns, eta, t);
            if (f > 0.0)
                L += spawn(s.p, ng, reflect(d, ns), depth, rng, c, reflection,
                           rt::reflected_differential(ray.diff, d, s.t, ns)) *
                     f;
            if (refracts && f < 1.0)
                L += g->tint *
                     spawn(s.p, ng, t, depth, rng, c, refraction,
                           rt::refracted_differential(ray.diff, d, s.t, ns, eta, t)) *
                     (1.0 - f);
        } else {
            L += ambient_radiance(*model, m_scene.world.ambient);
            L += lights(model, s.p, ng, ns, wo, rng, c, first, pre_vis);
        }
        return L;
    }

  private:
    /// A reflection or refraction ray from p, or 0 (counted) at the depth cap.
    Rgb spawn(const Vec3& p, const Vec3& ng, const Vec3& dir, int depth, Rng& rng, Counts& c,
              Counter kind, const rt::RayDifferential& diff) const {
        if (depth >= m_max_depth) {
            ++c.n[depth_cap];
            return Rgb(0.0);
        }
        ++c.n[kind];
        Ray r{Vec3(offset_ray_origin(Vec3f(p), Vec3f(ng), Vec3f(dir), m_rt.ray_offset())),
              normalize(dir)};
        r.diff = diff;
        return trace(r, depth + 1, rng, c, nullptr);
    }

    /// Shadow ray from p (leaving the side of ng that wi points to) to the light sample.
    bool visible(const Vec3& p, const Vec3& ng, const LightSample& ls, Counts& c) const {
        ++c.n[shadow];
        return !m_rt.occluded(shadow_ray_to(p, ng, ls, m_rt.ray_offset()), true);
    }

    /// Direct light at p for a local model (null: only the shadow mask of a first hit).
    /// delta_visible: the packet-traced visibility of the delta lights at a camera hit (or null).
    Rgb lights(const MaterialModel* model, const Vec3& p, const Vec3& ng, const Vec3& ns,
               const Vec3& wo, Rng& rng, Counts& c, FirstHit* first,
               const uint8_t* delta_visible) const {
        Rgb L(0.0);
        size_t slot = 0;
        if (first) first->shadow.assign(m_shadow_slot.size(), 0.0);
        for (size_t li = 0; li < m_scene.lights.size(); ++li) {
            const Light& light = m_scene.lights[li];
            const bool delta = is_delta_light(light.shape);
            const StrataGrid grid = delta ? StrataGrid{} : m_area_grid;
            const bool want_mask = first && light.shadows;
            int visible_count = 0;
            for (int k = 0; k < grid.count(); ++k) {
                double jx = 0.5, jy = 0.5;
                if (!delta) {
                    jx = rng.next_double();
                    jy = rng.next_double();
                }
                const LightSample ls = sample_light(light.shape, p, grid, k, jx, jy);
                const bool contributes = model && !(ls.e_perp == Rgb(0.0)) && dot(ns, ls.wi) > 0.0;
                bool vis = true;
                if (light.shadows && (contributes || want_mask)) {
                    if (delta && delta_visible) {
                        ++c.n[shadow]; // traced in primary_packet(), the same ray
                        vis = delta_visible[li] != 0;
                    } else {
                        vis = visible(p, ng, ls, c);
                    }
                }
                visible_count += vis ? 1 : 0;
                if (contributes && vis) L += reflected_radiance(*model, ns, wo, ls.wi, ls.e_perp);
            }
            if (want_mask) first->shadow[slot] = double(visible_count) / grid.count();
            if (light.shadows) ++slot;
        }
        return L;
    }

    const Scene& m_scene;
    const EmbreeScene& m_rt;
    const rt::SceneTextures& m_textures;
    int m_max_depth;
    StrataGrid m_area_grid;
    std::vector<int> m_material;
    std::vector<int> m_shadow_slot; ///< light index of each shadow AOV
};

} // namespace

std::string RaytraceMethod::description() const {
    return "Whitted ray tracer on Embree 3 (robust) with exact analytic spheres, quads, boxes "
           "and CSG; shadow rays, mirrors, Fresnel glass, stratified area-light sampling";
}

std::vector<Knob> RaytraceMethod::knobs() const {
    return {
        Knob::integer("depth", 0, max_depth_knob, fmt::format("{}", default_depth),
                      "max specular bounces (reflection/refraction)")
            .costly(),
        Knob::integer("samples", 1, max_samples_knob, "scene",
                      "pixel samples (1 = pixel centre; N: stratified jittered); scene: "
                      "image.samples")
            .or_word("scene")
            .per_pixel()
            .costly()
            .with_unit("samples per pixel"),
        Knob::integer("light_samples", 1, max_samples_knob,
                      fmt::format("{}", default_light_samples),
                      "points per area light per shading point (stratified grid)")
            .costly()
            .with_unit("points per area light"),
        precision_knob("the hit point (Embree's float32 t re-solved in double, or not)"),
    };
}

std::vector<std::string> RaytraceMethod::unsupported(const Scene& scene) const {
    return rt::unsupported_common(scene, "raytrace");
}

std::vector<Pass> RaytraceMethod::passes(const Scene& scene) const {
    std::vector<Pass> p;
    const int spp = scene.image.samples;
    p.push_back(
        {"camera rays", true,
         fmt::format("{} x {} pixels x {} sample(s)", scene.image.width, scene.image.height, spp)});

    std::vector<std::string> casters, areas;
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        if (scene.lights[i].shadows) casters.push_back(light_label(scene, i));
        if (std::holds_alternative<AreaLight>(scene.lights[i].shape))
            areas.push_back(light_label(scene, i));
    }
    if (scene.lights.empty())
        p.push_back({"shadow rays", false, "the scene has no lights"});
    else if (casters.empty())
        p.push_back({"shadow rays", false, "no light casts shadows (all have shadows = false)"});
    else
        p.push_back({"shadow rays", true,
                     fmt::format("light(s) {} cast shadows", fmt::join(casters, ", "))});

    if (areas.empty())
        p.push_back({"area light sampling", false, "no area lights"});
    else
        p.push_back(
            {"area light sampling", true,
             fmt::format("area light(s) {}: light_samples points each", fmt::join(areas, ", "))});

    const bool specular =
        uses_material(scene, [](const Material& m) { return is_specular(m.model); });
    p.push_back({"reflection/refraction recursion", specular,
                 specular ? "an object uses a mirror or glass material"
                          : "no object uses a mirror or glass material"});

    bool csg = false;
    for (const auto& o : scene.objects)
        csg = csg || std::holds_alternative<Csg>(o.shape);
    p.push_back(
        {"CSG interval classification", csg, csg ? "the scene has CSG objects" : "no CSG objects"});

    p.push_back(rt::texture_pass(scene));

    p.push_back({"anti-aliasing", spp > 1,
                 spp > 1 ? fmt::format("image.samples = {}: stratified jittered pixel samples", spp)
                         : "image.samples = 1: one ray at each pixel centre"});
    return p;
}

namespace {

/// The image and its AOVs while the camera stage fills them.
struct Frame {
    Image image, coverage, depth, normal;
    std::vector<Image> shadow; ///< one per shadow-casting light (Tracer::shadow_lights)
    Frame(int w, int h, size_t shadow_lights)
        : image(w, h, 3), coverage(w, h, 1), depth(w, h, 1), normal(w, h, 3),
          shadow(shadow_lights, Image(w, h, 1)) {}
};

/// What every camera block reads.
struct CameraStage {
    const Tracer& tracer;
    const CameraSetup& cam;
    StrataGrid pixel_grid;
    int samples = 1;
    bool differentials = false;
};

// Camera rays go to Embree in 4 x 4 pixel packets (rtcIntersect16), one packet per pixel
// sample index k; each pixel still sums its samples in the order k = 0 .. N-1 with its own
// random stream, so the image does not depend on the packet layout or the thread count.
constexpr int block = 4; // 4 x 4 = EmbreeScene::packet_size
static_assert(block * block == EmbreeScene::packet_size);

/// One block's running sums and the packet it traces, allocated once per tile.
struct BlockScratch {
    struct Acc {
        int x = 0, y = 0;
        Rgb sum, nsum;
        double cov = 0, dsum = 0;
    };
    explicit BlockScratch(size_t shadow_lights)
        : lights(shadow_lights), ssum(shadow_lights * block * block, 0.0) {
        rngs.reserve(block * block);
    }
    size_t lights;
    Acc acc[block * block];
    std::vector<double> ssum; ///< per pixel and shadow light; reused, no allocation per block
    std::vector<Rng> rngs;
    Ray rays[block * block];
    Tracer::Primary primary[block * block];
    FirstHit first;
};

/// Sample k of every pixel of the block: its camera rays (stratified jitter, the footprint of
/// one stratum), one Embree packet, then each pixel's trace added to its sums.
void trace_sample(const CameraStage& st, int k, int n, BlockScratch& b, Counts& c) {
    const int N = st.samples;
    b.rngs.clear();
    for (int i = 0; i < n; ++i) {
        const int x = b.acc[i].x, y = b.acc[i].y;
        Rng& rng = b.rngs.emplace_back(Rng::for_sample(uint32_t(x), uint32_t(y), uint32_t(k)));
        double sx = 0.5, sy = 0.5;
        if (N > 1) {
            sx = ((k % st.pixel_grid.nx) + rng.next_double()) / st.pixel_grid.nx;
            sy = ((k / st.pixel_grid.nx) + rng.next_double()) / st.pixel_grid.ny;
        }
        b.rays[i] = st.cam.ray(x + sx, y + sy);
        // The footprint of one stratum: the samples' spacing.
        if (st.differentials)
            b.rays[i].diff =
                st.cam.differential(x + sx, y + sy, 1.0 / st.pixel_grid.nx, 1.0 / st.pixel_grid.ny);
    }
    st.tracer.primary_packet(b.rays, n, b.primary);
    for (int i = 0; i < n; ++i) {
        b.first.hit = false; // keeps the shadow vector's storage
        b.first.shadow.clear();
        ++c.n[camera];
        const Rgb L = st.tracer.trace(b.rays[i], 0, b.rngs[size_t(i)], c, &b.first, &b.primary[i]);
        if (std::isnan(L.x) || std::isnan(L.y) || std::isnan(L.z))
            ++c.n[nan_s];
        else if (std::isinf(L.x) || std::isinf(L.y) || std::isinf(L.z))
            ++c.n[inf_s];
        b.acc[i].sum += L; // never clamped: a NaN sample makes a NaN pixel
        if (b.first.hit) {
            b.acc[i].cov += 1;
            b.acc[i].dsum += b.first.depth;
            b.acc[i].nsum += b.first.normal;
            for (size_t l = 0; l < b.lights && l < b.first.shadow.size(); ++l)
                b.ssum[size_t(i) * b.lights + l] += b.first.shadow[l];
        }
    }
}

/// The block of pixels [bx, min(bx + 4, x1)) x [by, min(by + 4, y1)): every sample, then the
/// means into the frame.
void trace_block(const CameraStage& st, int bx, int by, int x1, int y1, BlockScratch& b, Frame& f,
                 Counts& c) {
    int n = 0;
    for (int y = by; y < std::min(by + block, y1); ++y)
        for (int x = bx; x < std::min(bx + block, x1); ++x)
            b.acc[n++] = BlockScratch::Acc{x, y, Rgb(0.0), Rgb(0.0), 0, 0};
    std::fill(b.ssum.begin(), b.ssum.end(), 0.0);
    for (int k = 0; k < st.samples; ++k)
        trace_sample(st, k, n, b, c);
    const double inv = 1.0 / st.samples;
    for (int i = 0; i < n; ++i) {
        const int x = b.acc[i].x, y = b.acc[i].y;
        f.image.set_rgb(x, y, Vec3f(b.acc[i].sum * inv));
        f.coverage.at(x, y, 0) = float(b.acc[i].cov * inv);
        f.depth.at(x, y, 0) = float(b.acc[i].dsum * inv);
        f.normal.set_rgb(x, y, Vec3f(b.acc[i].nsum * inv));
        for (size_t l = 0; l < b.lights; ++l)
            f.shadow[l].at(x, y, 0) = float(b.ssum[size_t(i) * b.lights + l] * inv);
    }
}

/// The AOVs and counters of a finished frame into the result.
void write_outputs(const Scene& scene, const Tracer& tracer, const EmbreeScene& rt, Frame& f,
                   const std::atomic<int64_t> (&totals)[counter_count], RenderResult& res) {
    res.image = std::move(f.image);
    res.aovs["coverage"] = std::move(f.coverage);
    res.aovs["depth"] = std::move(f.depth);
    res.aovs["normal"] = std::move(f.normal);
    for (size_t i = 0; i < f.shadow.size(); ++i)
        res.aovs["shadow:" + light_label(scene, size_t(tracer.shadow_lights()[i]))] =
            std::move(f.shadow[i]);
    rt::write_counters(k_counter_names, totals, rt, res);
}

} // namespace

Expected<RenderResult> RaytraceMethod::render(const Scene& scene, const Options& options) const {
    const Stopwatch clock;
    if (Status ok = check_renderable(*this, scene, options); !ok) return ok.error();
    const Expected<KnobValues> knobs = knob_values(*this, options);
    if (!knobs) return knobs.error();
    const int64_t depth = knobs->integer("depth");
    const int64_t spp = knobs->is_word("samples") ? scene.image.samples : knobs->integer("samples");
    const int64_t light_samples = knobs->integer("light_samples");
    const Expected<rt::TracedScene> traced = rt::build_traced_scene(scene);
    if (!traced) return traced.error();
    traced->embree->set_precision(precision_from(knobs->choice("precision")));
    const EmbreeScene& rt = *traced->embree;
    const Tracer tracer(scene, rt, traced->textures, int(depth), int(light_samples));
    const CameraSetup cam(scene);
    const CameraStage stage{tracer, cam, strata_grid(int(spp)), int(spp), traced->textures.any()};
    const int W = scene.image.width, H = scene.image.height;

    Frame frame(W, H, tracer.shadow_lights().size());
    std::atomic<int64_t> totals[counter_count] = {};
    parallel_tiles(W, H, tile_size, [&](int x0, int y0, int x1, int y1) {
        Counts c;
        BlockScratch scratch(frame.shadow.size());
        for (int by = y0; by < y1; by += block)
            for (int bx = x0; bx < x1; bx += block)
                trace_block(stage, bx, by, x1, y1, scratch, frame, c);
        for (int i = 0; i < counter_count; ++i)
            totals[i] += c.n[i];
    });
    if (auto e = rt.check_errors(); !e) return e.error();

    RenderResult res;
    write_outputs(scene, tracer, rt, frame, totals, res);
    echo_knobs(*knobs, res.settings);
    res.settings["samples"] = fmt::format("{}", spp); // "scene" resolved
    res.settings["threads"] = fmt::format("{}", thread_count());
    res.wall_seconds = clock.wall_seconds();
    res.cpu_seconds = clock.cpu_seconds();
    return res;
}

std::unique_ptr<Method> make_raytrace_method() {
    return std::make_unique<RaytraceMethod>();
}

} // namespace cl
