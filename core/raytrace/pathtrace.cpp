/// The `pathtrace` method: unbiased Monte Carlo path tracing (Kajiya, "The Rendering
/// Equation", SIGGRAPH 1986) with next-event estimation, for diffuse global illumination.
///
/// Parameter block (knob names are CLI contract, ARCHITECTURE.md "Methods and knobs"; `depth` is added here)
/// | knob     | type   | default | meaning                                                      |
/// |----------|--------|---------|--------------------------------------------------------------|
/// | spp      | int    | 64      | paths per pixel (1 .. 65536); the pixel value is their mean    |
/// | bounces  | int or "all" | 4 | diffuse (BRDF) continuation rays after the first hit, 0 .. 1000, or "all": unbounded, paths ended by Russian roulette (below). The same meaning as radiosity's knob (issue 11): k = direct light + exactly k indirect bounces, 0 = direct only. With point lights bounces k = direct + k indirect reflections (POV recursion_limit k, Cycles max_bounces k, oracles/CONVENTIONS.md "Diffuse GI and bounce counting"); with emissive SURFACES the path sees emission after 0..k reflections: L = E sum_{i=0..k} rho^i in a furnace (k+1 series terms, as POV recursion_limit k and Cycles max_bounces k-1 in the furnace measurements of oracles/CONVENTIONS.md "Diffuse GI and bounce counting": Cycles adds NEE to emitters at the last vertex, we do not); "all" gives E / (1 - rho) |
/// | seed     | int    | 0       | decorrelates renders: enters every random stream and every Sobol scramble |
/// | sampler  | choice | sobol   | sobol: shuffled Owen-scrambled 2-D Sobol (0,2)-sequence per sample dimension pair (Burley, "Practical Hash-based Owen Scrambling", JCGT 9(4), 2020); random: PCG32 Rng::for_sample(x, y, sample, seed) |
/// | depth    | int    | 8       | specular (mirror / glass) bounces allowed along a path, as raytrace's `depth`; they do NOT consume `bounces`. A branch past it contributes 0 and counts in max_depth_reached |
///
/// Estimator, per path vertex on a BRDF surface (lambert, oren-nayar, cook-torrance, phong,
/// blinn-phong):
/// - emission (front face only) of every surface a camera or BRDF-sampled ray hits;
/// - next-event estimation to EVERY scene light: delta lights (point, spot, directional) with
///   their one sample; area lights with one point uniform by area, converted to solid angle
///   (E_perp = L cos(theta_l) A / r^2, lights.h), i.e. pdf_w = r^2 / (A cos theta_l);
/// - then, while fewer than `bounces` continuation rays were spawned, one cosine-weighted
///   direction about the shading normal (Malley's method, pdf cos/pi), throughput times
///   f cos / pdf: exactly albedo for lambert (cancelled analytically, so a furnace path
///   carries E sum rho^i with no rounding spread), pi * reflected_radiance(wi, E_perp=1) / cos
///   for the other models (brdf.h; the empirical models' per-light formula read as f cos).
/// No MIS is needed and none is applied: each emitter is reached by exactly one strategy.
/// Scene lights are not geometry (as in raytrace), so only NEE reaches them; emissive objects
/// are not sampled as lights, so only camera / BRDF / specular rays reach them. Each
/// contribution is therefore counted once and the estimator is unbiased. With an integer
/// `bounces` Russian roulette is off: bounce counts are exact. With bounces = "all" every path
/// continues for roulette_start bounces, then survives each bounce with probability
/// p = min(max_survival, max over channels of its throughput) and is reweighted by 1/p
/// (Tracer::survives says why that stays unbiased). Either way a path with zero throughput is
/// not continued (a zero weight times any finite radiance is zero). The roulette draws one
/// extra dimension pair per roulette vertex, after the direction's pair.
///
/// Specular surfaces follow raytrace exactly: mirror = reflectance times the reflected ray;
/// glass traces BOTH Fresnel branches (reflection F, refraction (1-F) tint; TIR reflection
/// 1), deterministic splitting, not a random choice, so the glass and mirror calibration
/// scenes stay noise-free. No NEE at specular vertices (delta BSDF). Shadow rays are binary
/// and every object, glass included, blocks them (as raytrace and Cycles with delta lights).
///
/// Pixel model (as the scene says, the same as raytrace and the analytic oracle):
/// image.samples = 1: every path starts at the pixel centre (spp averages light transport
/// only); image.samples > 1: path starts uniform over the pixel (box filter), from the sampler.
///
/// Shading conventions (as raytrace): two-sided shading (normals turned toward the incoming
/// ray), one-sided emission, world.background for rays that escape, at any bounce.
/// The phong / blinn-phong ambient term stands in for indirect light; a path tracer computes
/// that light, so a scene with world.ambient != 0 and such a material is unsupported (adding
/// both would count indirect light twice).
///
/// Random numbers: every 2-D request of a path (pixel position, each area light at each vertex,
/// each continuation direction) takes the next "dimension pair" index g = 0, 1, 2, ... in the
/// fixed depth-first order of the path; sobol draws point `sample` of the sequence shuffled
/// and scrambled by hash(pixel, seed, g); random draws two doubles from the sample's PCG
/// stream. Nothing depends on the thread: the image is bitwise identical for any thread count.
///
/// Textures: as raytrace (texturing.h): the texel multiplies the albedo at every vertex;
/// camera rays and the specular chains that follow them carry ray differentials for
/// trilinear filtering; a ray after a diffuse bounce has no pixel footprint, so a trilinear
/// lookup there is magnification (level 0, GL_LINEAR).
///
/// Counters: rays_camera, rays_shadow, rays_bounce (diffuse continuation), rays_reflection,
/// rays_refraction, rays_escaped (any ray that met nothing), nan_samples, inf_samples,
/// max_depth_reached, triangles, texture_lookups.
/// AOVs: variance: per channel, the sample variance of the pixel mean, s^2 / spp with s^2 the
/// unbiased sample variance of the spp path values (Welford's update, in double). For the
/// sobol sampler it is the variance the mean would have with independent samples: an upper
/// estimate of the QMC error, not the error itself. Written only when spp >= 2 (undefined
/// from one sample). NaN and Inf samples are counted and stay in the image and the AOV.

#include "core/raytrace/pathtrace.h"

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
#include "core/scene/knob.h"
#include "core/shading/brdf.h"
#include "core/shading/lights.h"
#include "core/shading/optics.h"

#include <fmt/format.h>

#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

namespace cl {

// ---- Sobol -----------------------------------------------------------------------------------

namespace sobol {

namespace {

/// Direction numbers v_k (k = 1..32) as 32-bit fractions, from a primitive polynomial of degree
/// s with inner coefficients a and initial m_1..m_s (Bratley and Fox, ACM TOMS 14(1), 1988,
/// algorithm 659: v_k = m_k 2^-k for k <= s, then
/// v_k = a_1 v_{k-1} ^ ... ^ a_{s-1} v_{k-s+1} ^ v_{k-s} ^ (v_{k-s} >> s)).
constexpr std::array<uint32_t, 32> direction_numbers(int s, uint32_t a, std::array<uint32_t, 8> m) {
    std::array<uint32_t, 32> v{};
    for (int k = 0; k < 32; ++k) {
        if (k < s) {
            v[size_t(k)] = m[size_t(k)] << (31 - k);
            continue;
        }
        uint32_t x = v[size_t(k - s)] ^ (v[size_t(k - s)] >> s);
        for (int j = 1; j < s; ++j)
            if ((a >> (s - 1 - j)) & 1u) x ^= v[size_t(k - j)];
        v[size_t(k)] = x;
    }
    return v;
}

/// Dimension 0: the van der Corput sequence (identity generator matrix, bit reversal).
/// Dimension 1: Joe and Kuo, "Constructing Sobol sequences with better two-dimensional
/// projections", SIAM J. Sci. Comput. 30 (2008), table new-joe-kuo-6.21201, row d = 2:
/// s = 1, a = 0, m_1 = 1 (polynomial x + 1). Together they form a (0,2)-sequence in base 2:
/// every aligned block of 2^m points has one point in each elementary interval of area 2^-m.
constexpr std::array<uint32_t, 32> identity_directions() {
    std::array<uint32_t, 32> v{};
    for (int k = 0; k < 32; ++k)
        v[size_t(k)] = 1u << (31 - k);
    return v;
}
constexpr std::array<uint32_t, 32> dirs[2] = {identity_directions(), direction_numbers(1, 0, {1})};

/// A scramble seed from two values (SplitMix64, core/base/rng.h).
uint32_t hash_seed(uint64_t a, uint64_t b) {
    return uint32_t(splitmix64(a ^ splitmix64(b)) >> 32);
}

} // namespace

uint32_t sample(uint32_t index, int dim) {
    uint32_t x = 0;
    const auto& v = dirs[dim == 0 ? 0 : 1];
    for (int k = 0; index != 0; ++k, index >>= 1)
        if (index & 1u) x ^= v[size_t(k)];
    return x;
}

uint32_t owen_scramble(uint32_t x, uint32_t seed) {
    // Burley 2020, listing 3 (after Laine and Karras 2011): on the bit-reversed value each step
    // changes a bit only as a function of the bits below it, i.e. of the MORE significant bits
    // of the fraction: a nested uniform (Owen) scramble, seeded by `seed`.
    uint32_t r = 0;
    for (int i = 0; i < 32; ++i)
        r |= ((x >> i) & 1u) << (31 - i);
    r += seed;
    r ^= r * 0x6c50b47cu;
    r ^= r * 0xb82f1e52u;
    r ^= r * 0xc7afe638u;
    r ^= r * 0x8d22f6e6u;
    uint32_t out = 0;
    for (int i = 0; i < 32; ++i)
        out |= ((r >> i) & 1u) << (31 - i);
    return out;
}

void scrambled_2d(uint32_t index, uint32_t seed, double& u, double& v) {
    // Burley 2020 section 4: Owen-scrambling the INDEX shuffles the points; for any aligned
    // power-of-two prefix the low index bits are only permuted and the flipped high bits move
    // the coordinates below the net's resolution, so the (0,m,2)-net property is kept.
    const uint32_t i = owen_scramble(index, hash_seed(seed, 0x51u));
    u = owen_scramble(sample(i, 0), hash_seed(seed, 0x52u)) * 0x1p-32; // < 1: max (2^32-1) 2^-32
    v = owen_scramble(sample(i, 1), hash_seed(seed, 0x53u)) * 0x1p-32;
}

} // namespace sobol

/// Cosine-weighted direction about unit n (Malley's method: uniform on the disc, projected up;
/// the frame is Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017).
Vec3 cosine_direction(const Vec3& n, double u1, double u2, double& cos_theta) {
    const double sign = std::copysign(1.0, n.z);
    const double a = -1.0 / (sign + n.z);
    const double b = n.x * n.y * a;
    const Vec3 t(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x);
    const Vec3 bt(b, sign + n.y * n.y * a, -n.y);
    const double r = std::sqrt(u1), phi = 2.0 * std::numbers::pi * u2;
    cos_theta = std::sqrt(std::max(0.0, 1.0 - u1));
    return normalize(t * (r * std::cos(phi)) + bt * (r * std::sin(phi)) + n * cos_theta);
}

namespace {

constexpr int default_spp = 64;
constexpr int default_bounces = 4;
constexpr int default_depth = 8;
constexpr int max_spp_knob = 1 << 16;
constexpr int max_bounces_knob = 1000; // an integer bound; "all" is the unbounded setting
// Russian roulette (bounces = "all"): the first 3 bounces always continue (the short paths that
// carry most of the light of an open scene get no roulette noise), and a path survives a
// bounce with probability at most 0.999, so its expected length is at most 1000 bounces past
// them (the mean of the 99.9% closed box, scenes/stress/closed-box-999.toml) whatever albedo.
constexpr int roulette_start = 3;
constexpr double max_survival = 0.999;
constexpr int max_depth_knob = 1000;
constexpr int64_t max_seed_knob = 0xffffffffLL; // seeds are uint32 streams
constexpr int tile_size = 16;

enum Counter {
    camera,
    shadow,
    bounce,
    reflection,
    refraction,
    escaped,
    nan_s,
    inf_s,
    depth_cap,
    tex_lookups,
    counter_count
};
/// The counters' names in RenderResult::counters, in the order of Counter.
constexpr const char* k_counter_names[counter_count] = {
    "rays_camera",  "rays_shadow", "rays_bounce", "rays_reflection",   "rays_refraction",
    "rays_escaped", "nan_samples", "inf_samples", "max_depth_reached", "texture_lookups"};

struct Counts {
    int64_t n[counter_count] = {};
};

using rt::CameraSetup;
using rt::Ray;
using rt::uses_material;

class Tracer {
  public:
    Tracer(const Scene& scene, const EmbreeScene& rt, const rt::SceneTextures& textures,
           int bounces, int depth)
        : m_scene(scene), m_rt(rt), m_textures(textures), m_bounces(bounces), m_depth(depth) {
        for (const auto& o : scene.objects)
            m_material.push_back(scene.material_index_of(o));
    }

    /// Radiance along `ray`; `bounce` continuation rays and `spec` specular bounces so far.
    /// The diffuse continuations are a loop, not a recursion (an unbounded path is ~1/(1 - rho)
    /// bounces long: 1000 in a 99.9% box), and the chain is folded back to front at the end,
    /// L = a_0 + w_0 (a_1 + w_1 (...)), the same operations in the same order as the recursion
    /// this replaced, so bounded images are bit for bit what they were.
    Rgb trace(Ray ray, int bounce, int spec, PathSampler& smp, Counts& c) const {
        std::vector<std::pair<Rgb, Rgb>> chain; // (a_k, w_k) of every vertex continued from
        Rgb beta(1.0);                          // throughput of the chain, for the roulette
        Rgb tail(0.0);
        for (;;) {
            const RtHit h = m_rt.intersect(ray.embree(), bounce == 0 && spec == 0);
            if (h.object < 0) {
                ++c.n[escaped];
                tail = m_scene.world.background;
                break;
            }
            const SurfaceHit s = m_rt.surface(ray.o, ray.d, h);
            const rt::ShadedHit hit(m_scene, m_textures, m_rt, m_material, ray, h, s);
            const Vec3 &d = ray.d, &ng = hit.ng, &ns = hit.ns, &wo = hit.wo;
            const bool front = hit.front;
            const Material& mat = hit.mat;
            const MaterialModel* model = hit.model;
            Rgb L = hit.emission();
            if (hit.looked_up) ++c.n[tex_lookups];

            if (const auto* m = std::get_if<Mirror>(&mat.model)) {
                L += m->reflectance * specular(s.p, ng, reflect(d, ns), bounce, spec, smp, c,
                                               reflection,
                                               rt::reflected_differential(ray.diff, d, s.t, ns));
            } else if (const auto* g = std::get_if<Glass>(&mat.model)) {
                const double eta = front ? g->ior : 1.0 / g->ior; // n_t / n_i
                const double f = fresnel_dielectric(dot(wo, ns), eta);
                Vec3 t;
                const bool refracts = refract(d, ns, eta, t);
                if (f > 0.0)
                    L += specular(s.p, ng, reflect(d, ns), bounce, spec, smp, c, reflection,
                                  rt::reflected_differential(ray.diff, d, s.t, ns)) *
                         f;
                if (refracts && f < 1.0)
                    L += g->tint *
                         specular(s.p, ng, t, bounce, spec, smp, c, refraction,
                                  rt::refracted_differential(ray.diff, d, s.t, ns, eta, t)) *
                         (1.0 - f);
            } else {
                L += direct(*model, s.p, ng, ns, wo, smp, c);
                Vec3 wi;
                Rgb w(0.0);
                if (continues(bounce) && diffuse_weight(*model, ns, wo, smp, wi, w) &&
                    survives(bounce, beta, w, smp)) {
                    ++c.n[Counter::bounce];
                    chain.emplace_back(L, w);
                    beta = beta * w;
                    ray = Ray{Vec3(offset_ray_origin(Vec3f(s.p), Vec3f(ng), Vec3f(wi),
                                                     m_rt.ray_offset())),
                              wi};
                    ++bounce;
                    continue;
                }
            }
            tail = L;
            break;
        }
        for (auto it = chain.rbegin(); it != chain.rend(); ++it)
            tail = it->first + it->second * tail;
        return tail;
    }

  private:
    Rgb specular(const Vec3& p, const Vec3& ng, const Vec3& dir, int bounce, int spec,
                 PathSampler& smp, Counts& c, Counter kind, const rt::RayDifferential& diff) const {
        if (spec >= m_depth) {
            ++c.n[depth_cap];
            return Rgb(0.0);
        }
        ++c.n[kind];
        Ray r{Vec3(offset_ray_origin(Vec3f(p), Vec3f(ng), Vec3f(dir), m_rt.ray_offset())),
              normalize(dir)};
        r.diff = diff;
        return trace(r, bounce, spec + 1, smp, c);
    }

    /// Shadow ray from p (leaving the side of ng that wi points to) to the light sample; the
    /// same construction as raytrace's.
    bool visible(const Vec3& p, const Vec3& ng, const LightSample& ls, Counts& c) const {
        ++c.n[shadow];
        return !m_rt.occluded(shadow_ray_to(p, ng, ls, m_rt.ray_offset()), false);
    }

    /// Next-event estimation to every light: one sample each (area: uniform by area).
    Rgb direct(const MaterialModel& model, const Vec3& p, const Vec3& ng, const Vec3& ns,
               const Vec3& wo, PathSampler& smp, Counts& c) const {
        Rgb L(0.0);
        for (const Light& light : m_scene.lights) {
            double jx = 0.5, jy = 0.5;
            if (!is_delta_light(light.shape)) smp.next_2d(jx, jy);
            const LightSample ls = sample_light(light.shape, p, StrataGrid{}, 0, jx, jy);
            if (ls.e_perp == Rgb(0.0) || !(dot(ns, ls.wi) > 0.0)) continue;
            if (light.shadows && !visible(p, ng, ls, c)) continue;
            L += reflected_radiance(model, ns, wo, ls.wi, ls.e_perp);
        }
        return L;
    }

    /// Whether a vertex after `bounce` continuation rays may spawn another.
    bool continues(int bounce) const { return m_bounces == int(all_bounces) || bounce < m_bounces; }

    /// One cosine-weighted direction wi about ns and its weight f cos / pdf; false for a zero
    /// weight (a path with zero throughput is not continued). The pair is drawn even then, so
    /// the pair order stays fixed.
    bool diffuse_weight(const MaterialModel& model, const Vec3& ns, const Vec3& wo,
                        PathSampler& smp, Vec3& wi, Rgb& w) const {
        double u1 = 0, u2 = 0;
        smp.next_2d(u1, u2);
        double cos_t = 0;
        wi = cosine_direction(ns, u1, u2, cos_t);
        w = Rgb(0.0);
        if (const auto* l = std::get_if<Lambert>(&model))
            w = l->albedo; // (rho/pi) cos / (cos/pi)
        else if (cos_t > 0.0)
            w = reflected_radiance(model, ns, wo, wi, Rgb(1.0)) * (std::numbers::pi / cos_t);
        return !(w == Rgb(0.0));
    }

    /// Russian roulette (bounces = "all" only, after roulette_start guaranteed bounces): the
    /// path continues with probability p = min(max_survival, max_c (beta w)_c) and its weight w
    /// becomes w / p. Unbiased: the continued estimate is (w/p) L_rest with probability p and
    /// 0 otherwise, whose expectation is w E[L_rest], exactly the untruncated term, at every
    /// vertex, so the expectation of the whole path is the infinite series (Arvo and Kirk,
    /// "Particle transport and image synthesis", SIGGRAPH 1990). p from the throughput keeps
    /// the weights near 1 (in a furnace beta w / p = 1 after the first roulette), so the
    /// roulette adds little variance; max_survival < 1 bounds the expected path length by
    /// 1 / (1 - max_survival) even where the throughput never falls (albedo 1).
    bool survives(int bounce, const Rgb& beta, Rgb& w, PathSampler& smp) const {
        if (m_bounces != int(all_bounces) || bounce < roulette_start) return true;
        double u = 0, unused = 0;
        smp.next_2d(u, unused);
        const double p = std::min(max_survival, max_component(beta * w));
        if (!(u < p)) return false;
        w = w / p;
        return true;
    }

    const Scene& m_scene;
    const EmbreeScene& m_rt;
    const rt::SceneTextures& m_textures;
    int m_bounces;
    int m_depth;
    std::vector<int> m_material;
};

bool is_empirical(const Material& m) {
    return std::holds_alternative<Phong>(m.model) || std::holds_alternative<BlinnPhong>(m.model);
}

bool is_nonfinite(const Rgb& L, bool (*pred)(double)) {
    return pred(L.x) || pred(L.y) || pred(L.z);
}

} // namespace

std::string PathtraceMethod::description() const {
    return "unbiased path tracer on Embree 3 (robust): next-event estimation to every light, "
           "cosine-sampled diffuse bounces (exact count, or unbounded with Russian roulette), "
           "specular "
           "mirror/glass splitting, Owen-scrambled Sobol or random sampling";
}

std::vector<Knob> PathtraceMethod::knobs() const {
    return {
        Knob::integer("spp", 1, max_spp_knob, fmt::format("{}", default_spp), "paths per pixel")
            .per_pixel()
            .costly()
            .with_unit("paths per pixel"),
        Knob::integer("bounces", 0, max_bounces_knob, fmt::format("{}", default_bounces),
                      "k: direct + exactly k indirect bounces (0: direct only); all: unbounded, "
                      "Russian roulette")
            .or_word("all")
            .costly(),
        Knob::integer("seed", 0, max_seed_knob, "0", "random seed (streams and Sobol scrambles)"),
        Knob::choice("sampler", {"sobol", "random"}, "sobol",
                     "sobol (Owen-scrambled, shuffled 2-D Sobol) or random (PCG32)"),
        Knob::integer("depth", 0, max_depth_knob, fmt::format("{}", default_depth),
                      "max specular bounces (mirror/glass) along a path; not counted in bounces")
            .costly(),
        precision_knob("the hit point (Embree's float32 t re-solved in double, or not)"),
    };
}

std::vector<std::string> PathtraceMethod::unsupported(const Scene& scene) const {
    return rt::unsupported_common(
        scene, "pathtrace", [&](const Material& m, std::vector<std::string>& why) {
            if (is_empirical(m) && !(scene.world.ambient == Rgb(0.0)))
                why.push_back(fmt::format(
                    "material '{}' is phong/blinn-phong and world.ambient is not 0: the ambient "
                    "term stands in for the indirect light a path tracer computes, adding both "
                    "would count it twice",
                    m.name));
        });
}

std::vector<Pass> PathtraceMethod::passes(const Scene& scene) const {
    std::vector<Pass> p;
    p.push_back({"camera rays", true,
                 fmt::format("{} x {} pixels x spp paths", scene.image.width, scene.image.height)});
    std::vector<std::string> areas;
    for (size_t i = 0; i < scene.lights.size(); ++i)
        if (std::holds_alternative<AreaLight>(scene.lights[i].shape))
            areas.push_back(scene.lights[i].name.empty() ? fmt::format("{}", i)
                                                         : scene.lights[i].name);
    p.push_back({"next-event estimation", !scene.lights.empty(),
                 scene.lights.empty() ? "the scene has no lights (emission and background only)"
                                      : fmt::format("{} light(s), one sample each per vertex",
                                                    scene.lights.size())});
    p.push_back({"area light sampling", !areas.empty(),
                 areas.empty() ? "no area lights"
                               : fmt::format("area light(s) {}: uniform by area, solid-angle pdf",
                                             fmt::join(areas, ", "))});
    const bool diffuse =
        uses_material(scene, [](const Material& m) { return !is_specular(m.model); });
    p.push_back({"diffuse bounces", diffuse,
                 diffuse ? "an object has a BRDF material: `bounces` cosine-sampled continuations"
                         : "every object is mirror or glass: no BRDF vertex to continue from"});
    const bool specular =
        uses_material(scene, [](const Material& m) { return is_specular(m.model); });
    p.push_back({"specular paths", specular,
                 specular ? "an object uses a mirror or glass material (both glass branches)"
                          : "no object uses a mirror or glass material"});
    p.push_back(rt::texture_pass(scene));
    const int spp = scene.image.samples;
    p.push_back({"anti-aliasing", spp > 1,
                 spp > 1 ? "image.samples > 1: paths start uniform over the pixel (box filter)"
                         : "image.samples = 1: every path starts at the pixel centre"});
    return p;
}

namespace {

/// What every pixel of the camera stage reads.
struct PixelStage {
    const Tracer& tracer;
    const CameraSetup& cam;
    int samples = 1;
    bool jitter = false;        ///< image.samples > 1: paths start anywhere in the pixel
    bool differentials = false; ///< the scene samples textures
    double footprint = 1.0;     ///< the texture footprint of one path, in pixels
    bool use_sobol = true;
    uint32_t seed = 0;
};

/// Pixel (x, y)'s N paths: their mean and the variance of that mean (Welford's running mean and
/// sum of squared deviations, per channel; never clamped: a NaN sample makes a NaN pixel and a
/// NaN variance).
std::pair<Rgb, Rgb> trace_pixel(const PixelStage& st, int x, int y, Counts& c) {
    const int N = st.samples;
    Rgb mean(0.0), m2(0.0);
    for (int k = 0; k < N; ++k) {
        PathSampler smp(st.use_sobol, uint32_t(x), uint32_t(y), uint32_t(k), st.seed);
        double sx = 0.5, sy = 0.5;
        if (st.jitter) smp.next_2d(sx, sy);
        ++c.n[camera];
        Ray ray = st.cam.ray(x + sx, y + sy);
        if (st.differentials)
            ray.diff = st.cam.differential(x + sx, y + sy, st.footprint, st.footprint);
        const Rgb L = st.tracer.trace(ray, 0, 0, smp, c);
        if (is_nonfinite(L, [](double v) { return std::isnan(v); }))
            ++c.n[nan_s];
        else if (is_nonfinite(L, [](double v) { return std::isinf(v); }))
            ++c.n[inf_s];
        const Rgb delta = L - mean;
        mean += delta / double(k + 1);
        m2 += delta * (L - mean);
    }
    return {mean, N > 1 ? m2 / (double(N - 1) * double(N)) : Rgb(0.0)};
}

} // namespace

Expected<RenderResult> PathtraceMethod::render(const Scene& scene, const Options& options) const {
    const Stopwatch clock;
    if (Status ok = check_renderable(*this, scene, options); !ok) return ok.error();
    const Expected<KnobValues> knob = knob_values(*this, options);
    if (!knob) return knob.error();
    // Parsed and checked by the declarations in knobs(); optionals keep the names render reads.
    const std::optional<int64_t> spp = knob->integer("spp");
    const std::optional<int64_t> bounces =
        knob->is_word("bounces") ? all_bounces : knob->integer("bounces");
    const std::optional<int64_t> seed = knob->integer("seed");
    const std::optional<std::string> sampler = knob->choice("sampler");
    const std::optional<int64_t> depth = knob->integer("depth");
    const Expected<rt::TracedScene> traced = rt::build_traced_scene(scene);
    if (!traced) return traced.error();
    traced->embree->set_precision(precision_from(knob->choice("precision")));
    const EmbreeScene& rt = *traced->embree;
    const Tracer tracer(scene, rt, traced->textures, int(*bounces), int(*depth));
    const CameraSetup cam(scene);
    const int W = scene.image.width, H = scene.image.height, N = int(*spp);
    const bool jitter = scene.image.samples > 1;
    // N jittered paths sample a pixel about 1/sqrt(N) pixels apart: the texture footprint of
    // one (pbrt's camera-ray scaling; without jitter every path starts at the pixel centre).
    const PixelStage stage{tracer,
                           cam,
                           N,
                           jitter,
                           traced->textures.any(),
                           jitter ? 1.0 / std::sqrt(double(N)) : 1.0,
                           *sampler == "sobol",
                           uint32_t(*seed)};

    RenderResult res;
    res.image = Image(W, H, 3);
    Image variance(W, H, 3);
    std::atomic<int64_t> totals[counter_count] = {};
    parallel_tiles(W, H, tile_size, [&](int x0, int y0, int x1, int y1) {
        Counts c;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const auto [mean, var] = trace_pixel(stage, x, y, c);
                res.image.set_rgb(x, y, Vec3f(mean));
                if (N > 1) variance.set_rgb(x, y, Vec3f(var));
            }
        for (int i = 0; i < counter_count; ++i)
            totals[i] += c.n[i];
    });
    if (auto e = rt.check_errors(); !e) return e.error();

    if (N > 1) res.aovs["variance"] = std::move(variance);
    rt::write_counters(k_counter_names, totals, rt, res);
    echo_knobs(*knob, res.settings);
    res.settings["spp"] = fmt::format("{}", N); // as used
    res.settings["threads"] = fmt::format("{}", thread_count());
    res.wall_seconds = clock.wall_seconds();
    res.cpu_seconds = clock.cpu_seconds();
    return res;
}

std::unique_ptr<Method> make_pathtrace_method() {
    return std::make_unique<PathtraceMethod>();
}

} // namespace cl
