/// The `ao` method: ray-traced ambient occlusion (Zhukov, Iones and Kronin, "An ambient light
/// illumination model", EGWR 1998; the cosine-weighted form of Landis, "Production-ready global
/// illumination", SIGGRAPH 2002 course 16).
///
/// Parameter block (knob names are CLI contract, ARCHITECTURE.md "Methods and knobs")
/// | knob    | type   | default | meaning                                                        |
/// |---------|--------|---------|----------------------------------------------------------------|
/// | samples | int    | 64      | occlusion rays per pixel (1 .. 65536); the pixel is their mean   |
/// | seed    | int    | 0       | decorrelates renders (every random stream and Sobol scramble)    |
/// | sampler | choice | sobol   | sobol or random, pathtrace's PathSampler (pathtrace.h)          |
///
/// The maximum distance is not a knob: it is part of the quantity the scene asks for
/// (`[ambient_occlusion] max_distance`, scenes/FORMAT.md), which every oracle must render
/// with the same value, so a knob could only make the method disagree with its references.
///
/// Estimator. The image is A(p) = (1/pi) int_{H(n)} V(p, w, d) cos(theta) dw, V = 1 when the
/// ray from p along w meets nothing closer than d = max_distance. Sampling w with the cosine
/// pdf cos(theta)/pi (pathtrace's cosine_direction, Malley's method) makes each sample's
/// weight exactly V, 0 or 1: the pixel is the fraction of unoccluded rays, grey in all three
/// channels. Each of the `samples` paths of a pixel is one camera ray (at the pixel centre
/// when image.samples = 1, uniform over the pixel otherwise: the box filter of every method)
/// and one occlusion ray from its hit. n is the shading normal turned toward the viewer (two-
/// sided, as every method shades); the occlusion ray starts at offset_ray_origin on that side.
/// A camera ray that meets nothing gives 0 (no surface, nothing to occlude; the oracles'
/// backgrounds are black the same way). Materials are ignored: geometry alone occludes.
///
/// Random numbers: PathSampler (pathtrace.h) for (pixel, sample, seed): dimension pair 0 is
/// the pixel position (only when image.samples > 1), the next pair the direction. Nothing
/// depends on the thread: the image is bitwise identical for any thread count.
///
/// Counters: rays_camera, rays_ao, rays_escaped (camera rays that met nothing), nan_samples,
/// inf_samples (a NaN hit point or normal makes a NaN sample, counted and kept), triangles.
/// AOV variance: per channel, the variance of the pixel mean, s^2 / N with s^2 the unbiased
/// sample variance of the N values (for 0/1 values m (1 - m) / (N - 1)); the sobol sampler's
/// is an upper estimate of its error. Written only when samples >= 2.

#include "core/raytrace/ao.h"
#include "core/raytrace/traced_scene.h"

#include "core/base/parallel.h"
#include "core/base/timing.h"
#include "core/math/robust.h"
#include "core/raytrace/camera.h"
#include "core/raytrace/embree_scene.h"
#include "core/raytrace/pathtrace.h"
#include "core/scene/knob.h"

#include <fmt/format.h>

#include <atomic>
#include <cmath>
#include <limits>

namespace cl {

namespace {

constexpr int default_samples = 64;
constexpr int max_samples_knob = 1 << 16;       // as pathtrace's spp
constexpr int64_t max_seed_knob = 0xffffffffLL; // seeds are uint32 streams
constexpr int tile_size = 16;

enum Counter { camera, occlusion, escaped, nan_s, inf_s, counter_count };
/// The counters' names in RenderResult::counters, in the order of Counter.
constexpr const char* k_counter_names[counter_count] = {"rays_camera", "rays_ao", "rays_escaped",
                                                        "nan_samples", "inf_samples"};

struct Counts {
    int64_t n[counter_count] = {};
};

/// What every pixel reads.
struct AoStage {
    const EmbreeScene& embree;
    const rt::CameraSetup& cam;
    float max_distance = 0;
    int samples = 1;
    bool jitter = false;
    bool use_sobol = true;
    uint32_t seed = 0;
};

/// One path: 1 if the occlusion ray from the camera ray's hit escapes, 0 if it is blocked
/// (and 0 for a camera ray that meets nothing); NaN propagates from a NaN hit.
double ao_sample(const AoStage& st, int x, int y, int k, Counts& c) {
    PathSampler smp(st.use_sobol, uint32_t(x), uint32_t(y), uint32_t(k), st.seed);
    double sx = 0.5, sy = 0.5;
    if (st.jitter) smp.next_2d(sx, sy);
    ++c.n[camera];
    const rt::Ray ray = st.cam.ray(x + sx, y + sy);
    const RtHit h = st.embree.intersect(ray.embree(), true);
    if (h.object < 0) {
        ++c.n[escaped];
        return 0.0;
    }
    const SurfaceHit s = st.embree.surface(ray.o, ray.d, h);
    const Vec3 ns = dot(s.ng, ray.d) > 0.0 ? -s.ns : s.ns; // two-sided: toward the viewer
    double u1 = 0, u2 = 0, cos_t = 0;
    smp.next_2d(u1, u2);
    const Vec3 wi = cosine_direction(ns, u1, u2, cos_t);
    if (!std::isfinite(wi.x + wi.y + wi.z + s.p.x + s.p.y + s.p.z))
        return std::numeric_limits<double>::quiet_NaN();
    ++c.n[occlusion];
    const RtRay r{offset_ray_origin(Vec3f(s.p), Vec3f(s.ng), Vec3f(wi), st.embree.ray_offset()),
                  Vec3f(wi), 0.0f, st.max_distance};
    return st.embree.occluded(r, false) ? 0.0 : 1.0;
}

/// Pixel (x, y): the mean of its samples and the variance of that mean.
std::pair<double, double> ao_pixel(const AoStage& st, int x, int y, Counts& c) {
    double sum = 0, sum_sq = 0;
    for (int k = 0; k < st.samples; ++k) {
        const double v = ao_sample(st, x, y, k, c);
        if (std::isnan(v)) ++c.n[nan_s];
        if (std::isinf(v)) ++c.n[inf_s];
        sum += v;
        sum_sq += v * v;
    }
    const double N = st.samples, mean = sum / N;
    // Two-pass-free form is exact here: the values are 0 or 1, so sum_sq = sum and no
    // cancellation beyond one rounding of mean (1 - mean).
    const double var = N > 1 ? (sum_sq - N * mean * mean) / ((N - 1) * N) : 0.0;
    return {mean, var};
}

} // namespace

std::string AoMethod::description() const {
    return "ray-traced ambient occlusion on Embree 3 (robust): the cosine-weighted unoccluded "
           "fraction of the hemisphere within [ambient_occlusion] max_distance, grey";
}

std::vector<Knob> AoMethod::knobs() const {
    return {
        Knob::integer("samples", 1, max_samples_knob, fmt::format("{}", default_samples),
                      "occlusion rays per pixel")
            .per_pixel()
            .costly()
            .with_unit("rays per pixel"),
        Knob::integer("seed", 0, max_seed_knob, "0", "random seed (streams and Sobol scrambles)"),
        Knob::choice("sampler", {"sobol", "random"}, "sobol",
                     "sobol (Owen-scrambled, shuffled 2-D Sobol) or random (PCG32)"),
    };
}

std::vector<std::string> AoMethod::unsupported(const Scene& scene) const {
    std::vector<std::string> why;
    if (!scene.ambient_occlusion)
        why.push_back("the scene asks for radiance (no [ambient_occlusion] table); the ao method "
                      "renders ambient occlusion only");
    for (size_t i = 0; i < scene.objects.size(); ++i)
        if (const auto* m = std::get_if<Mesh>(&scene.objects[i].shape); m && !m->data)
            why.push_back(fmt::format("object {}: mesh '{}' was not loaded", i, m->file));
    return why;
}

std::vector<Pass> AoMethod::passes(const Scene& scene) const {
    const bool finite =
        scene.ambient_occlusion && std::isfinite(scene.ambient_occlusion->max_distance);
    return {
        {"camera rays", true,
         fmt::format("{} x {} pixels x samples", scene.image.width, scene.image.height)},
        {"occlusion rays", true,
         finite ? fmt::format("one cosine-weighted ray per sample, up to {} m",
                              scene.ambient_occlusion->max_distance)
                : "one cosine-weighted ray per sample, unbounded"},
        {"anti-aliasing", scene.image.samples > 1,
         scene.image.samples > 1 ? "image.samples > 1: paths start uniform over the pixel"
                                 : "image.samples = 1: every path starts at the pixel centre"},
    };
}

Expected<RenderResult> AoMethod::render(const Scene& scene, const Options& options) const {
    const Stopwatch clock;
    if (Status ok = check_renderable(*this, scene, options); !ok) return ok.error();
    const Expected<KnobValues> knob = knob_values(*this, options);
    if (!knob) return knob.error();
    if (scene.image.width < 1 || scene.image.height < 1)
        return make_error(scene.camera.loc, "image size must be at least 1 x 1");
    auto rt = EmbreeScene::build(scene);
    if (!rt) return rt.error();
    const rt::CameraSetup cam(scene);
    // float(inf) stays inf; a finite distance rounds to float as Embree reads every t (2^-24
    // relative, far below any tolerance of a Monte Carlo estimate).
    const AoStage stage{**rt,
                        cam,
                        float(scene.ambient_occlusion->max_distance),
                        int(knob->integer("samples")),
                        scene.image.samples > 1,
                        knob->choice("sampler") == "sobol",
                        uint32_t(knob->integer("seed"))};
    const int W = scene.image.width, H = scene.image.height;
    RenderResult res;
    res.image = Image(W, H, 3);
    Image variance(W, H, 3);
    std::atomic<int64_t> totals[counter_count] = {};
    parallel_tiles(W, H, tile_size, [&](int x0, int y0, int x1, int y1) {
        Counts c;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const auto [mean, var] = ao_pixel(stage, x, y, c);
                res.image.set_rgb(x, y, Vec3f(float(mean)));
                variance.set_rgb(x, y, Vec3f(float(var)));
            }
        for (int i = 0; i < counter_count; ++i)
            totals[i] += c.n[i];
    });
    if (auto e = (*rt)->check_errors(); !e) return e.error();
    if (stage.samples > 1) res.aovs["variance"] = std::move(variance);
    rt::write_counters(k_counter_names, totals, **rt, res);
    echo_knobs(*knob, res.settings);
    res.settings["max_distance"] = fmt::format("{}", scene.ambient_occlusion->max_distance);
    res.settings["threads"] = fmt::format("{}", thread_count());
    res.wall_seconds = clock.wall_seconds();
    res.cpu_seconds = clock.cpu_seconds();
    return res;
}

std::unique_ptr<Method> make_ao_method() {
    return std::make_unique<AoMethod>();
}

} // namespace cl
