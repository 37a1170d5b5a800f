/// The `analytic` oracle: exact images of calibration scenes, computed per pixel in double
/// from scenes/FORMAT.md alone (its own camera, intersection and light code; see
/// CMakeLists.txt for why it shares none with the renderers).
///
/// Parameter block
/// | name            | value                         | meaning                                       |
/// |-----------------|-------------------------------|-----------------------------------------------|
/// | pixel model     | centre (image.samples = 1)    | the radiance along the ray through (i+1/2, j+1/2), as a one-sample renderer computes |
/// |                 | box filter (image.samples > 1)| the pixel's mean by 8x8 Gauss-Legendre quadrature (exact to ~1e-15 for the smooth integrands inside one region), masked where the pixel straddles two regions |
/// | series_cutoff   | 1e-12                         | glass slab: paths with m internal reflections are checked geometrically while F^m >= 1e-12; the unchecked tail weighs < 1e-12/(1-F), the oracle's stated error |
/// | quality         | ignored                       | a closed form has one quality                  |
///
/// Recognised scenes (anything else: unsupported() gives each recogniser's reason):
/// 1. lambert-plane: one quad, lambert (or phong / blinn-phong: see below) material (a
///    nearest/bilinear texture multiplies rho:
///    texture.h, GL 4.5 section 8.14.2, pixel centres only), any number of point, spot,
///    directional and area lights; area lights must be rectangles parallel to the plane.
///    A single plane cannot shadow itself or see itself, so the answer is exact for every
///    method (direct light = all light):
///      L = emission (front face seen) + sum_lights (rho/pi) E_perp max(0, n.l),
///    E_perp = I/r^2 (point), I smoothstep(t)/r^2 (spot), E (directional); n turned toward the
///    viewer (two-sided). Sources: scenes/FORMAT.md "Lights", Lambert's cosine law;
///    RT-11 for E = I h/(h^2+x^2)^1.5. Area light of radiance L_e: rho L_e F with F the
///    point-to-parallel-rectangle view factor (Howell B-3 summed over four signed
///    sub-rectangles, closed_forms.h); 0 behind the emitter's plane.
///    Empirical models (scenes/FORMAT.md "Materials"; Phong, CACM 18(6) 1975; Blinn, SIGGRAPH
///    1977) add rho (x) I_a once and, per delta light with n.l > 0, k_s (E_perp/pi)
///    max(0, r.v)^h (phong, r = 2(n.l)n - l) or k_s (E_perp/pi) max(0, n.h)^h (blinn-phong,
///    h = normalize(l + v)); v toward the eye. A highlight under an area light has no closed
///    form here (refused).
/// 2. mirror-emitter: two quads, one mirror (reflectance rho, optional emission), one emitter
///    (lambert, albedo 0, emission L_e), no lights. Per ray: the nearest quad; mirror pixels
///    are emission + rho * (L_e if the mirrored ray meets the emitter's front face, 0 on its
///    back, background if it misses). Albedo 0 makes this exact for GI methods as well (the
///    emitter absorbs what the mirror sends back).
/// 3. glass-slab: one box (glass, ior n, tint; a transform without rotation), one emitter
///    quad (lambert, albedo 0) that does not cut the box, no lights, camera outside the box.
///    A camera ray entering face k with unpolarised Fresnel F (n1 = 1, n2 = ior) gives
///      L = F L(reflected ray) + T L(transmitted ray) + R_back L(ray leaving the entry face)
///    with T = tint^2 (1-F)/(1+F), R_back = tint^2 F (1-F)/(1+F) (closed_forms.h), provided
///    every internal path down to series_cutoff stays between the two faces of axis k and all
///    rays of each family see the same radiance; otherwise the pixel is masked.
///    A Whitted tracer with depth d sums floor(d/2) transmitted terms: its truncation error is
///    below tint^2 (1-F)^2 F^(2 floor(d/2)) / (1 - F^2), 6.3e-12 relative at F = 0.04, d = 8.
/// 4. furnace: six axis-aligned quads, each covering one face of a box [lo, hi] with its front
///    face inward, all lambert with the same albedo rho (every channel < 1) and the same
///    emission E, no lights, the camera inside (near and far planes checked so every camera
///    ray starts inside and reaches a wall). Every ray then meets a front face whose outgoing
///    radiance is the same everywhere and in every direction, so L = E + rho L:
///      L = E / (1 - rho)  per channel, every pixel (infinitely many bounces).
///    A method that stops after b bounces gives E (1 - rho^(b+1)) / (1 - rho) (closed_forms.h
///    furnace_radiance_truncated): relative deficit rho^(b+1). Source: the furnace test,
///    scenes/stress/STIFF-CASES.md RAD-6; ARCHITECTURE.md "Calibration". Whitted ray tracing gives E (no GI).
/// 5. emitter-quads (camera-projection grid, ARCHITECTURE.md "Calibration"): any number of quads, all
///    lambert with albedo 0 (each may emit), no lights. Per ray: the nearest quad's emission on
///    its front face, 0 on its back, background on a miss; albedo 0 makes it exact for GI
///    methods too. With samples = 1 this is the point-sampled image, each pixel centre decided
///    inside or outside in double: a camera that is a pixel off, or a wrong fov, fails it.
/// 6. ao-quads (a scene with [ambient_occlusion], and only those: the other five are radiance):
///    rectangular quads, any materials and lights (ignored), each lying in the closed front
///    half-space of every other (so they bound one convex region). Per ray: the nearest
///    quad's unoccluded fraction A = 1 - sum of the other quads' cosine-weighted solid angles
///    (AoQuads below derives why they add; closed_forms.h derives each: Lambert's polygon form
///    factor without a limit, wall segment, ceiling cap and corner quadrant with one); 0 on a
///    miss, 1 on a back face. Pixels where a tilted plane, or a quad that does not reach past
///    the distance limit, lies within the limit are masked.

#include "oracles/analytic/analytic.h"

#include "core/base/timing.h"
#include "core/math/transform.h"
#include "oracles/analytic/closed_forms.h"
#include "oracles/analytic/texture.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <vector>

namespace cl {

namespace {

constexpr double series_cutoff = 1e-12;
constexpr int max_internal_paths = 128; // F^m < 1e-12 needs m = 9 at F = 0.04; F <= 0.8 fits
constexpr double inf = std::numeric_limits<double>::infinity();
// Area lights: |cos| between u and v, and |sin| between the light's and the plane's normals,
// allowed for "a rectangle parallel to the plane". Scene vectors are exact decimals (a tilt of
// 1e-12 rad changes the view factor by ~1e-12 relative, below the oracle's double rounding).
constexpr double rectangle_tolerance = 1e-12;

// 8-point Gauss-Legendre on [-1, 1] (Abramowitz and Stegun, table 25.4).
constexpr std::array<double, 4> gl_x = {0.1834346424956498, 0.5255324099163290, 0.7966664774136267,
                                        0.9602898564975363};
constexpr std::array<double, 4> gl_w = {0.3626837833783620, 0.3137066458778873, 0.2223810344533745,
                                        0.1012285362903763};

struct Ray {
    Vec3 o, d; ///< d unit
    double t_min = 0, t_max = inf;
};

/// Radiance along one ray, whether the closed form covers it, and which region it falls in
/// (pixels whose quadrature points fall in different regions are masked).
struct Eval {
    Rgb L;
    bool defined = true;
    int region = 0;
};

/// Camera of scenes/FORMAT.md, written again here on purpose (see CMakeLists.txt).
struct Cam {
    Vec3 eye, right, up, fwd;
    bool ortho = false;
    double half = 1, aspect = 1, near = 0, far = inf;
    int w = 1, h = 1;
    explicit Cam(const Scene& s) {
        eye = s.camera.position;
        fwd = normalize(s.camera.look_at - eye);
        right = normalize(cross(fwd, s.camera.up));
        up = cross(right, fwd);
        ortho = s.camera.type == CameraType::orthographic;
        half = ortho ? s.camera.height / 2 : std::tan(s.camera.fov * std::numbers::pi / 360.0);
        w = s.image.width;
        h = s.image.height;
        aspect = double(w) / h;
        near = s.camera.near;
        far = s.camera.far;
    }
    Ray ray(double px, double py) const {
        const double x = (2 * px / w - 1) * half * aspect, y = (1 - 2 * py / h) * half;
        if (ortho) return {eye + right * x + up * y, fwd, near, far};
        const Vec3 d = normalize(fwd + right * x + up * y);
        const double c = dot(d, fwd);
        return {eye, d, near / c, far / c};
    }
};

double det3(const Mat4& m) {
    return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
           m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
           m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

/// A world-space parallelogram with its unit front normal.
struct WQuad {
    Vec3 p0, u, v, n;
    static WQuad of(const Object& o) {
        const Quad& q = std::get<Quad>(o.shape);
        Vec3 c = q.position, u = q.u, v = q.v;
        if (!o.transform.is_identity()) {
            const Mat4 m = o.transform.matrix();
            c = m.point(c);
            u = m.vector(u);
            v = m.vector(v);
            if (det3(m) < 0) std::swap(u, v); // a mirroring transform keeps the front face
        }
        return {c - u * 0.5 - v * 0.5, u, v, normalize(cross(u, v))};
    }
    /// Plane hit with t in (t_min, t_max) inside the parallelogram (edges included).
    bool hit(const Ray& r, double& t) const {
        const double dn = dot(n, r.d);
        if (dn == 0.0) return false;
        const double th = dot(n, p0 - r.o) / dn;
        if (!(th > r.t_min && th < r.t_max)) return false;
        const Vec3 w = r.o + r.d * th - p0;
        // Coordinates in the (u, v) basis: w = a u + b v.
        const Vec3 uxv = cross(u, v);
        const double inv = 1.0 / dot(uxv, uxv);
        const double a = dot(cross(w, v), uxv) * inv, b = dot(cross(u, w), uxv) * inv;
        if (a < 0 || a > 1 || b < 0 || b > 1) return false;
        t = th;
        return true;
    }
};

/// The index of the quad r meets first (-1: none), its distance in `best` (inf on a miss).
int nearest_quad(const std::vector<WQuad>& quads, const Ray& r, double& best) {
    best = std::numeric_limits<double>::infinity();
    int hit = -1;
    for (size_t i = 0; i < quads.size(); ++i) {
        double t = 0;
        if (quads[i].hit(r, t) && t < best) {
            best = t;
            hit = int(i);
        }
    }
    return hit;
}

const Material* material_of(const Scene& s, const Object& o) {
    const int i = s.material_index_of(o);
    return i < 0 ? nullptr : &s.materials[size_t(i)];
}

bool is_zero(const Rgb& c) {
    return c.x == 0 && c.y == 0 && c.z == 0;
}

class Solver {
  public:
    virtual ~Solver() = default;
    virtual Eval eval(const Ray& r) const = 0;
    virtual std::string model() const = 0;
    virtual std::string formula() const = 0;
};

// ---- 1. Lambertian plane under point, spot and directional lights ------------------------

class LambertPlane final : public Solver {
  public:
    LambertPlane(const Scene& s, const WQuad& q, const Material& m,
                 std::shared_ptr<const analytic::PlaneTexture> tex = nullptr)
        : m_scene(s), m_q(q), m_emission(m.emission), m_tex(std::move(tex)) {
        if (const auto* l = std::get_if<Lambert>(&m.model)) {
            m_rho = l->albedo;
        } else if (const auto* p = std::get_if<Phong>(&m.model)) {
            m_rho = p->albedo, m_ks = p->specular, m_h = p->exponent, m_lobe = Lobe::phong;
        } else {
            const auto& b = std::get<BlinnPhong>(m.model);
            m_rho = b.albedo, m_ks = b.specular, m_h = b.exponent, m_lobe = Lobe::blinn;
        }
    }
    std::string model() const override { return "lambert-plane"; }
    std::string formula() const override {
        return "L = emission(front) [+ rho I_a + k_s E_perp/pi lobe^h for phong/blinn-phong] + "
               "sum_lights rho/pi * E_perp * max(0, n.l); E_perp = I/r^2 "
               "(point), I*smoothstep(t)/r^2 (spot), E (directional); area: rho L_e F, F the "
               "point-to-parallel-rectangle view factor (Howell B-3, four sub-rectangles)";
    }
    Eval eval(const Ray& r) const override {
        double t = 0;
        if (!m_q.hit(r, t)) return {m_scene.world.background, true, 0};
        const Vec3 p = r.o + r.d * t;
        const Rgb rho = m_tex ? m_rho * m_tex->at(p) : m_rho; // texture.h
        const bool front = dot(r.d, m_q.n) < 0;
        const Vec3 n = front ? m_q.n : -m_q.n;
        Rgb L = front ? m_emission : Rgb(0.0);
        if (m_lobe != Lobe::none) L += rho * m_scene.world.ambient; // once, not per light
        const Vec3 v = -normalize(r.d);
        for (const Light& light : m_scene.lights) {
            Vec3 l;
            Rgb e;
            if (const auto* pl = std::get_if<PointLight>(&light.shape)) {
                const Vec3 to = pl->position - p;
                const double r2 = dot(to, to);
                l = to / std::sqrt(r2);
                e = pl->intensity / r2;
            } else if (const auto* sl = std::get_if<SpotLight>(&light.shape)) {
                const Vec3 to = sl->position - p;
                const double r2 = dot(to, to);
                l = to / std::sqrt(r2);
                const double cos_a = dot(normalize(sl->direction), -l);
                e = sl->intensity * (analytic::spot_factor(cos_a, sl->cone, sl->blend) / r2);
            } else if (const auto* al = std::get_if<AreaLight>(&light.shape)) {
                L += rho * area_light_factor(*al, p, n);
                continue;
            } else {
                const auto& dl = std::get<DirectionalLight>(light.shape);
                l = -normalize(dl.direction);
                e = dl.irradiance;
            }
            const double c = dot(n, l);
            if (!(c > 0)) continue; // below the horizon: no term at all (brdf.h convention)
            L += rho * e * (c / std::numbers::pi);
            if (m_lobe == Lobe::none) continue;
            const double x =
                m_lobe == Lobe::phong ? dot(n * (2.0 * c) - l, v) : dot(n, normalize(l + v));
            if (x > 0) L += m_ks * e * (std::pow(x, m_h) / std::numbers::pi);
        }
        return {L, true, front ? 1 : 2};
    }

  private:
    /// L_e F for a rectangular area light parallel to the plane (the recogniser checked both):
    /// F the point-to-parallel-rectangle view factor (closed_forms.h), 0 when the point is
    /// behind the emitter or the viewer-facing side of the plane looks away from it.
    static Rgb area_light_factor(const AreaLight& a, const Vec3& p, const Vec3& n) {
        const Vec3 nl = normalize(cross(a.u, a.v));
        const Vec3 dp = p - a.position;
        const double h = dot(dp, nl);
        if (!(h > 0) || !(dot(n, nl) < 0)) return Rgb(0.0);
        const double lu = length(a.u), lv = length(a.v);
        const double x = dot(dp, a.u / lu), y = dot(dp, a.v / lv);
        const double f = analytic::parallel_rectangle_view_factor(-0.5 * lu - x, 0.5 * lu - x,
                                                                  -0.5 * lv - y, 0.5 * lv - y, h);
        return a.radiance * f;
    }

    enum class Lobe { none, phong, blinn };
    const Scene& m_scene;
    WQuad m_q;
    Rgb m_rho, m_emission;
    Rgb m_ks{0.0};
    double m_h = 1.0;
    Lobe m_lobe = Lobe::none;
    std::shared_ptr<const analytic::PlaneTexture> m_tex; ///< null: untextured
};

// ---- 2. Perfect mirror in front of an emitter ---------------------------------------------

class MirrorEmitter final : public Solver {
  public:
    MirrorEmitter(const Scene& s, const WQuad& mirror, const Material& mm, const WQuad& emitter,
                  const Material& em)
        : m_scene(s), m_m(mirror), m_e(emitter), m_rho(std::get<Mirror>(mm.model).reflectance),
          m_mirror_emission(mm.emission), m_le(em.emission) {}
    std::string model() const override { return "mirror-emitter"; }
    std::string formula() const override {
        return "mirror pixel = emission(front) + reflectance * L(reflected ray); L = L_e on the "
               "emitter's front face, 0 on its back, background on a miss";
    }
    Eval eval(const Ray& r) const override {
        double tm = inf, te = inf;
        const bool hm = m_m.hit(r, tm), he = m_e.hit(r, te);
        if (!hm && !he) return {m_scene.world.background, true, 0};
        if (he && (!hm || te < tm)) {
            const bool front = dot(r.d, m_e.n) < 0;
            return {front ? m_le : Rgb(0.0), true, front ? 1 : 2};
        }
        const Vec3 p = r.o + r.d * tm;
        const bool front = dot(r.d, m_m.n) < 0;
        Rgb L = front ? m_mirror_emission : Rgb(0.0);
        const Vec3 rd = r.d - m_m.n * (2 * dot(r.d, m_m.n));
        double t2 = 0;
        // t_min = 0 without an offset: the reflected ray is tested against the emitter only
        // (a plane mirror cannot see itself), so no self-intersection is possible.
        if (m_e.hit({p, rd, 0.0, inf}, t2)) {
            const bool efront = dot(rd, m_e.n) < 0;
            L += efront ? m_rho * m_le : Rgb(0.0);
            return {L, true, efront ? 3 : 4};
        }
        L += m_rho * m_scene.world.background;
        return {L, true, 5};
    }

  private:
    const Scene& m_scene;
    WQuad m_m, m_e;
    Rgb m_rho, m_mirror_emission, m_le;
};

// ---- 3. Glass slab in front of an emitter ---------------------------------------------------

class GlassSlab final : public Solver {
  public:
    GlassSlab(const Scene& s, const Vec3& lo, const Vec3& hi, const Glass& g, const WQuad& e,
              const Material& em)
        : m_scene(s), m_lo(lo), m_hi(hi), m_g(g), m_e(e), m_le(em.emission) {}
    std::string model() const override { return "glass-slab"; }
    std::string formula() const override {
        return "L = F*L(reflected) + tint^2 (1-F)/(1+F) * L(transmitted) + tint^2 F(1-F)/(1+F) * "
               "L(back-exiting); F exact unpolarised Fresnel at the entry angle";
    }

    /// Radiance of a ray outside the box (it cannot re-enter a convex box after leaving it),
    /// and which of {emitter front, emitter back, miss} it sees.
    Rgb outside(const Vec3& o, const Vec3& d, int& what) const {
        double t = 0;
        if (m_e.hit({o, d, 0.0, inf}, t)) {
            const bool front = dot(d, m_e.n) < 0;
            what = front ? 1 : 2;
            return front ? m_le : Rgb(0.0);
        }
        what = 3;
        return m_scene.world.background;
    }

    /// Box entry by slabs: t and the axis of the entry face.
    bool enter(const Ray& r, double& t, int& axis) const {
        double t0 = -inf, t1 = inf;
        axis = -1;
        for (int i = 0; i < 3; ++i) {
            if (r.d[i] == 0.0) {
                if (r.o[i] < m_lo[i] || r.o[i] > m_hi[i]) return false;
                continue;
            }
            double a = (m_lo[i] - r.o[i]) / r.d[i], b = (m_hi[i] - r.o[i]) / r.d[i];
            if (a > b) std::swap(a, b);
            if (a > t0) {
                t0 = a;
                axis = i;
            }
            t1 = std::min(t1, b);
        }
        if (axis < 0 || !(t0 <= t1) || !(t0 > r.t_min && t0 < r.t_max)) return false;
        t = t0;
        return true;
    }

    Eval eval(const Ray& r) const override {
        double tb = inf, te = inf;
        int k = -1;
        const bool hb = enter(r, tb, k), he = m_e.hit(r, te);
        if (!hb && !he) return {m_scene.world.background, true, 0};
        if (he && (!hb || te < tb)) {
            const bool front = dot(r.d, m_e.n) < 0;
            return {front ? m_le : Rgb(0.0), true, front ? 1 : 2};
        }
        const Vec3 p = r.o + r.d * tb;
        const double cos_i = std::fabs(r.d[k]);
        const double f = analytic::fresnel_unpolarised(cos_i, 1.0, m_g.ior);
        Vec3 refl = r.d;
        refl[k] = -refl[k];
        int w_refl = 0, w_far = 0, w_back = 0;
        const Rgb l_refl = outside(p, refl, w_refl);

        // Inside: Snell's law; the tangential components scale by 1/ior, the normal one keeps
        // its sign. Then the path bounces between the planes of axis k.
        const double sin2_t = (1.0 - cos_i) * (1.0 + cos_i) / (m_g.ior * m_g.ior);
        Vec3 t = r.d / m_g.ior;
        t[k] = std::copysign(std::sqrt(1.0 - sin2_t), r.d[k]);
        Vec3 q = p;
        Rgb l_far, l_back;
        bool first_far = true, first_back = true, ok = true;
        double weight = 1.0; // F^(number of internal reflections so far)
        for (int m = 0; m < max_internal_paths && ok && weight >= series_cutoff; ++m) {
            const double plane = t[k] > 0 ? m_hi[k] : m_lo[k];
            const double s = (plane - q[k]) / t[k];
            q = q + t * s;
            q[k] = plane;
            for (int i = 0; i < 3; ++i)
                if (i != k && (q[i] < m_lo[i] || q[i] > m_hi[i])) ok = false; // left by a side face
            if (!ok) break;
            // Exit direction: parallel faces give back the outside direction.
            const bool far_side = (t[k] > 0) == (r.d[k] > 0);
            const Vec3 out_d = far_side ? r.d : refl;
            int what = 0;
            const Rgb l = outside(q, out_d, what);
            if (far_side) {
                if (first_far) {
                    l_far = l;
                    w_far = what;
                    first_far = false;
                } else if (what != w_far)
                    ok = false;
            } else {
                if (first_back) {
                    l_back = l;
                    w_back = what;
                    first_back = false;
                } else if (what != w_back)
                    ok = false;
            }
            t[k] = -t[k];
            weight *= f;
        }
        if (!ok) return {Rgb(0.0), false, -1};
        const Rgb T = m_g.tint * m_g.tint * ((1.0 - f) / (1.0 + f));
        const Rgb B = m_g.tint * m_g.tint * (f * (1.0 - f) / (1.0 + f));
        const Rgb L = l_refl * f + T * l_far + B * l_back;
        return {L, true,
                10 + 2 * k + (r.d[k] > 0 ? 0 : 1) + 100 * (w_refl + 4 * w_far + 16 * w_back)};
    }

  private:
    const Scene& m_scene;
    Vec3 m_lo, m_hi;
    Glass m_g;
    WQuad m_e;
    Rgb m_le;
};

// ---- 4. Furnace: closed box, uniform albedo and emission --------------------------------------

class Furnace final : public Solver {
  public:
    Furnace(const Rgb& rho, const Rgb& e)
        : m_L(analytic::furnace_radiance(e.x, rho.x), analytic::furnace_radiance(e.y, rho.y),
              analytic::furnace_radiance(e.z, rho.z)) {}
    std::string model() const override { return "furnace"; }
    std::string formula() const override {
        return "L = E / (1 - rho) per channel on every pixel: closed box, uniform lambert albedo "
               "rho and emission E on every inner face, no lights";
    }
    // The recogniser has shown that every camera ray starts inside and meets a front face.
    Eval eval(const Ray&) const override { return {m_L, true, 0}; }

  private:
    Rgb m_L;
};

// ---- 5. Emitter quads: the camera-projection grid -------------------------------------------

class EmitterQuads final : public Solver {
  public:
    EmitterQuads(const Scene& s, std::vector<WQuad> quads, std::vector<Rgb> emission)
        : m_scene(s), m_q(std::move(quads)), m_e(std::move(emission)) {}
    std::string model() const override { return "emitter-quads"; }
    std::string formula() const override {
        return "L = emission of the nearest quad's front face (0 on a back face), background on "
               "a miss; every quad lambert with albedo 0, no lights";
    }
    Eval eval(const Ray& r) const override {
        double best = inf;
        const int hit = nearest_quad(m_q, r, best);
        if (hit < 0) return {m_scene.world.background, true, 0};
        const bool front = dot(r.d, m_q[size_t(hit)].n) < 0;
        return {front ? m_e[size_t(hit)] : Rgb(0.0), true, 1 + 2 * hit + (front ? 0 : 1)};
    }

  private:
    const Scene& m_scene;
    std::vector<WQuad> m_q;
    std::vector<Rgb> m_e;
};

// ---- 6. Ambient occlusion of quads that bound one convex region ------------------------------

/// Every quad lies in the closed front half-space of every other, so the quads are pieces of
/// the boundary of one convex region C (the intersection of those half-spaces). A ray from a
/// point of C leaves C through one plane and never comes back, so it meets at most one quad:
/// the quads' occluded direction sets never overlap, and the unoccluded fraction is one minus
/// their sum. Without a distance limit each quad's share is its polygon form factor
/// (ao_polygon, exact for any quad). With a limit d a quad's plane at distance x < d
/// occludes the directions that reach it within d: a disk segment (plane perpendicular to the
/// receiver, ao_segment), or a central cap (parallel, ao_cap); two perpendicular walls by
/// inclusion-exclusion (ao_quadrant), two opposite walls by their sum (disjoint). These
/// treat the plane as unbounded within the ball of radius d, so each active quad must cover
/// its plane's disk of radius sqrt(d^2 - x^2) about the foot point, except past an edge that
/// lies on another quad's plane (there the plane is outside C: the other quad is met first).
/// Any other arrangement within reach is masked, not approximated.
class AoQuads final : public Solver {
  public:
    AoQuads(std::vector<WQuad> quads, double max_distance, double tol)
        : m_q(std::move(quads)), m_d(max_distance), m_tol(tol) {
        for (size_t j = 0; j < m_q.size(); ++j)
            for (int side = 0; side < 4; ++side)
                m_closed[j][size_t(side)] = edge_on_other_plane(j, side);
    }
    std::string model() const override { return "ao-quads"; }
    std::string formula() const override {
        return "A = 1 - sum over the other quads of the cosine-weighted solid angle they cover "
               "(quads bounding one convex region: no overlap); no limit: Lambert's polygon form "
               "factor; limit d: wall segment (acos c - c sqrt(1-c^2))/pi, cap 1 - c^2, "
               "c = distance / d, two walls by inclusion-exclusion; camera miss 0, back face 1";
    }
    Eval eval(const Ray& r) const override {
        double best = inf;
        const int hit = nearest_quad(m_q, r, best);
        if (hit < 0) return {Rgb(0.0), true, 0};
        const size_t i = size_t(hit);
        // The back of a quad faces away from C, where no other quad is.
        if (dot(r.d, m_q[i].n) > 0) return {Rgb(1.0), true, 2 + 2 * hit};
        const Vec3 p = r.o + r.d * best;
        bool defined = true;
        const double occ = std::isfinite(m_d) ? limited(i, p, defined) : unlimited(i, p);
        return {Rgb(1.0 - occ), defined, 1 + 2 * hit};
    }

  private:
    static std::array<Vec3, 4> corners(const WQuad& q) {
        return {q.p0, q.p0 + q.u, q.p0 + q.u + q.v, q.p0 + q.v};
    }
    double unlimited(size_t i, const Vec3& p) const {
        double occ = 0;
        for (size_t j = 0; j < m_q.size(); ++j)
            if (j != i) occ += analytic::ao_polygon(p, m_q[i].n, corners(m_q[j]).data(), 4);
        return occ;
    }
    /// Edge `side` of quad j (0: a = 0, 1: a = 1, 2: b = 0, 3: b = 1 in p0 + a u + b v) lies
    /// in the plane of another quad.
    bool edge_on_other_plane(size_t j, int side) const {
        const WQuad& q = m_q[j];
        const Vec3 a = side == 1 ? q.p0 + q.u : q.p0, b = side == 3 ? q.p0 + q.v : q.p0;
        const Vec3 e0 = side < 2 ? a : b, e1 = side < 2 ? a + q.v : b + q.u;
        for (size_t k = 0; k < m_q.size(); ++k)
            if (k != j && std::abs(dot(m_q[k].n, e0 - m_q[k].p0)) <= m_tol &&
                std::abs(dot(m_q[k].n, e1 - m_q[k].p0)) <= m_tol)
                return true;
        return false;
    }
    /// Quad j covers its plane's disk of radius rho about f (edges on other planes excepted).
    bool covers(size_t j, const Vec3& f, double rho) const {
        const WQuad& q = m_q[j];
        const double lu = length(q.u), lv = length(q.v);
        const double a = dot(f - q.p0, q.u) / lu, b = dot(f - q.p0, q.v) / lv; // metres
        const double room[4] = {a, lu - a, b, lv - b};
        for (int side = 0; side < 4; ++side)
            if (room[side] < rho && !m_closed[j][size_t(side)]) return false;
        return true;
    }
    double limited(size_t i, const Vec3& p, bool& defined) const {
        const Vec3& n = m_q[i].n;
        std::vector<std::pair<Vec3, double>> walls; // (tangent toward the wall, x / d)
        std::vector<double> caps;
        for (size_t j = 0; j < m_q.size(); ++j) {
            if (j == i) continue;
            const double x = dot(m_q[j].n, p - m_q[j].p0); // >= 0: p lies in C
            if (!(x < m_d)) continue;
            const double cn = dot(m_q[j].n, n);
            if (std::abs(cn) <= m_tol_dir)
                walls.emplace_back(-m_q[j].n, x / m_d);
            else if (cn <= -1.0 + m_tol_dir)
                caps.push_back(x / m_d);
            else
                defined = false; // a tilted plane within reach: no closed form here
            if (!covers(j, p - m_q[j].n * x, std::sqrt((m_d - x) * (m_d + x)))) defined = false;
        }
        if (!caps.empty()) {
            if (caps.size() > 1 || !walls.empty()) defined = false;
            return analytic::ao_cap(caps[0]);
        }
        if (walls.empty()) return 0.0;
        double occ = 0;
        for (const auto& w : walls)
            occ += analytic::ao_segment(w.second);
        if (walls.size() == 1) return occ;
        const double e = dot(walls[0].first, walls[1].first);
        if (walls.size() > 2 || !(std::abs(e) <= m_tol_dir || e <= -1.0 + m_tol_dir))
            defined = false;
        else if (std::abs(e) <= m_tol_dir)
            occ -= analytic::ao_quadrant(walls[0].second, walls[1].second);
        return occ;
    }

    std::vector<WQuad> m_q;
    double m_d;
    double m_tol; ///< metres: a corner on a plane (the recogniser's tolerance times the extent)
    /// Unit-vector dot products treated as 0 or -1: the scene's directions are exact decimals.
    double m_tol_dir = rectangle_tolerance;
    std::vector<std::array<bool, 4>> m_closed = std::vector<std::array<bool, 4>>(m_q.size());
};

// ---- recognition ---------------------------------------------------------------------------

std::string textured(const Material& m) {
    return m.texture ? fmt::format("material '{}' is textured", m.name) : "";
}

/// An emitter quad: lambert with albedo 0 (so no method can make it reflect anything).
std::string emitter_reason(const Material& m) {
    const auto* l = std::get_if<Lambert>(&m.model);
    if (!l) return fmt::format("emitter material '{}' must be lambert with albedo 0", m.name);
    if (!is_zero(l->albedo))
        return fmt::format("emitter material '{}' has albedo > 0 (it would reflect light back)",
                           m.name);
    if (m.texture) return textured(m);
    return "";
}

Expected<std::unique_ptr<Solver>> lambert_plane(const Scene& s) {
    if (s.objects.size() != 1 || !std::holds_alternative<Quad>(s.objects[0].shape))
        return make_error({}, "needs exactly one object, a quad");
    const Material* m = material_of(s, s.objects[0]);
    if (!m ||
        !(std::holds_alternative<Lambert>(m->model) || std::holds_alternative<Phong>(m->model) ||
          std::holds_alternative<BlinnPhong>(m->model)))
        return make_error({}, "the quad's material is not lambert, phong or blinn-phong");
    const bool empirical = !std::holds_alternative<Lambert>(m->model);
    std::shared_ptr<const analytic::PlaneTexture> tex;
    if (m->texture) {
        auto t = analytic::PlaneTexture::load(s, s.objects[0], *m);
        if (!t) return t.error();
        tex = std::make_shared<const analytic::PlaneTexture>(std::move(*t));
    }
    if (s.lights.empty()) return make_error({}, "needs at least one light");
    const WQuad q = WQuad::of(s.objects[0]);
    for (const auto& l : s.lights)
        if (const auto* a = std::get_if<AreaLight>(&l.shape)) {
            const double lu = length(a->u), lv = length(a->v);
            if (std::fabs(dot(a->u, a->v)) > rectangle_tolerance * lu * lv)
                return make_error({},
                                  "an area light is not a rectangle (u not perpendicular to v)");
            if (empirical)
                return make_error(
                    {},
                    "a phong/blinn-phong highlight under an area light has no closed form here");
            if (length(cross(normalize(cross(a->u, a->v)), q.n)) > rectangle_tolerance)
                return make_error({}, "an area light is not parallel to the plane (only the "
                                      "parallel-rectangle view factor is solved here)");
        }
    return std::unique_ptr<Solver>(new LambertPlane(s, q, *m, std::move(tex)));
}

Expected<std::unique_ptr<Solver>> mirror_emitter(const Scene& s) {
    if (s.objects.size() != 2)
        return make_error({}, "needs exactly two objects (mirror and emitter quads)");
    for (const auto& o : s.objects)
        if (!std::holds_alternative<Quad>(o.shape))
            return make_error({}, "both objects must be quads");
    if (!s.lights.empty()) return make_error({}, "the closed form covers emission only: no lights");
    const Material* a = material_of(s, s.objects[0]);
    const Material* b = material_of(s, s.objects[1]);
    if (!a || !b) return make_error({}, "unknown material");
    size_t mi = std::holds_alternative<Mirror>(a->model) ? 0 : 1;
    const Material* mm = mi == 0 ? a : b;
    const Material* em = mi == 0 ? b : a;
    if (!std::holds_alternative<Mirror>(mm->model)) return make_error({}, "no mirror material");
    if (mm->texture) return make_error({}, textured(*mm));
    if (auto why = emitter_reason(*em); !why.empty()) return make_error({}, why);
    return std::unique_ptr<Solver>(
        new MirrorEmitter(s, WQuad::of(s.objects[mi]), *mm, WQuad::of(s.objects[1 - mi]), *em));
}

Expected<std::unique_ptr<Solver>> glass_slab(const Scene& s) {
    if (s.objects.size() != 2)
        return make_error({}, "needs exactly two objects (glass box and emitter quad)");
    int bi = std::holds_alternative<Box>(s.objects[0].shape) ? 0 : 1;
    const Object& bo = s.objects[size_t(bi)];
    const Object& eo = s.objects[size_t(1 - bi)];
    if (!std::holds_alternative<Box>(bo.shape) || !std::holds_alternative<Quad>(eo.shape))
        return make_error({}, "needs one box and one quad");
    if (!s.lights.empty()) return make_error({}, "the closed form covers emission only: no lights");
    const Material* gm = material_of(s, bo);
    const Material* em = material_of(s, eo);
    if (!gm || !em) return make_error({}, "unknown material");
    const auto* g = std::get_if<Glass>(&gm->model);
    if (!g) return make_error({}, "the box's material is not glass");
    if (gm->texture) return make_error({}, textured(*gm));
    if (!is_zero(gm->emission)) return make_error({}, "emissive glass has no closed form here");
    if (auto why = emitter_reason(*em); !why.empty()) return make_error({}, why);
    if (!(bo.transform.rotate == Vec3(0.0)))
        return make_error({}, "a rotated box is not axis-aligned: not solved here");
    const Box& b = std::get<Box>(bo.shape);
    const Mat4 m = bo.transform.matrix();
    const Vec3 c0 = m.point(b.min), c1 = m.point(b.max);
    const Vec3 lo = vmin(c0, c1), hi = vmax(c0, c1);
    const Vec3& eye = s.camera.position;
    if (eye.x >= lo.x && eye.x <= hi.x && eye.y >= lo.y && eye.y <= hi.y && eye.z >= lo.z &&
        eye.z <= hi.z)
        return make_error({}, "the camera is inside the glass box");
    // The emitter must lie entirely on one side of one of the box's face planes.
    const WQuad e = WQuad::of(eo);
    const Vec3 corners[4] = {e.p0, e.p0 + e.u, e.p0 + e.v, e.p0 + e.u + e.v};
    bool separated = false;
    for (int k = 0; k < 3 && !separated; ++k) {
        bool below = true, above = true;
        for (const auto& c : corners) {
            below = below && c[k] < lo[k];
            above = above && c[k] > hi[k];
        }
        separated = below || above;
    }
    if (!separated) return make_error({}, "the emitter quad cuts or touches the glass box");
    return std::unique_ptr<Solver>(new GlassSlab(s, lo, hi, *g, e, *em));
}

Expected<std::unique_ptr<Solver>> furnace(const Scene& s) {
    if (!s.lights.empty()) return make_error({}, "the furnace has no lights");
    if (s.objects.size() != 6) return make_error({}, "needs exactly six quads (the box's faces)");
    const Material* m0 = material_of(s, s.objects[0]);
    if (!m0) return make_error({}, "unknown material");
    const auto* lam = std::get_if<Lambert>(&m0->model);
    if (!lam) return make_error({}, fmt::format("material '{}' is not lambert", m0->name));
    const Rgb rho = lam->albedo, e = m0->emission;
    for (int c = 0; c < 3; ++c)
        if (!(rho[c] >= 0 && rho[c] < 1))
            return make_error({}, "albedo must be in [0, 1) per channel (E/(1-rho) is finite)");
    // Per axis k: the face at lo[k] (front normal +k) and at hi[k] (front normal -k).
    std::array<std::array<int, 2>, 3> face{{{-1, -1}, {-1, -1}, {-1, -1}}};
    std::array<WQuad, 6> q;
    Vec3 lo, hi;
    for (size_t i = 0; i < 6; ++i) {
        const Object& o = s.objects[i];
        if (!std::holds_alternative<Quad>(o.shape))
            return make_error({}, "every object must be a quad");
        const Material* m = material_of(s, o);
        if (!m) return make_error({}, "unknown material");
        const auto* l = std::get_if<Lambert>(&m->model);
        if (!l || !(l->albedo == rho) || !(m->emission == e))
            return make_error({}, "every face needs the same lambert albedo and emission");
        if (m->texture) return make_error({}, textured(*m));
        q[i] = WQuad::of(o);
        int k = -1;
        for (int a = 0; a < 3; ++a)
            if (q[i].u[a] == 0.0 && q[i].v[a] == 0.0) k = a;
        if (k < 0) return make_error({}, "a face is not axis-aligned");
        const int side = q[i].n[k] > 0 ? 0 : 1; // front face +k: the low face
        if (face[size_t(k)][size_t(side)] >= 0)
            return make_error({}, "two faces share one side of the box");
        face[size_t(k)][size_t(side)] = int(i);
        (side == 0 ? lo : hi)[k] = q[i].p0[k];
    }
    for (int k = 0; k < 3; ++k)
        if (!(lo[k] < hi[k]))
            return make_error({}, "the faces' front sides do not face into one box");
    // Each quad must cover its face of [lo, hi] (the face rectangle's corners lie inside it).
    for (int k = 0; k < 3; ++k)
        for (int side = 0; side < 2; ++side) {
            const WQuad& w = q[size_t(face[size_t(k)][size_t(side)])];
            const int i = (k + 1) % 3, j = (k + 2) % 3;
            const Vec3 uxv = cross(w.u, w.v);
            const double inv = 1.0 / dot(uxv, uxv);
            for (int c = 0; c < 4; ++c) {
                Vec3 p;
                p[k] = side == 0 ? lo[k] : hi[k];
                p[i] = (c & 1) ? hi[i] : lo[i];
                p[j] = (c & 2) ? hi[j] : lo[j];
                const Vec3 d = p - w.p0;
                const double a = dot(cross(d, w.v), uxv) * inv, b = dot(cross(w.u, d), uxv) * inv;
                if (a < 0 || a > 1 || b < 0 || b > 1)
                    return make_error({}, "a quad does not cover its face of the box (a gap)");
            }
        }
    const Vec3& eye = s.camera.position;
    double clearance = inf; // distance from the eye to the nearest face
    for (int k = 0; k < 3; ++k)
        clearance = std::min({clearance, eye[k] - lo[k], hi[k] - eye[k]});
    if (!(clearance > 0)) return make_error({}, "the camera is not inside the box");
    // The farthest a camera ray can start from the eye: the near plane's corner (perspective),
    // or the eye-plane rectangle's corner plus near (orthographic).
    const double aspect = double(s.image.width) / s.image.height;
    double reach = 0;
    if (s.camera.type == CameraType::orthographic) {
        const double h = s.camera.height / 2;
        reach = std::sqrt(h * h * (1 + aspect * aspect)) + s.camera.near;
    } else {
        const double t = std::tan(s.camera.fov * std::numbers::pi / 360.0);
        reach = s.camera.near * std::sqrt(1 + t * t * (1 + aspect * aspect));
    }
    if (!(reach < clearance))
        return make_error({}, "camera rays start outside the box (near plane)");
    if (!(s.camera.far > length(hi - lo)))
        return make_error({}, "the far plane cuts the box (far < its diagonal)");
    return std::unique_ptr<Solver>(new Furnace(rho, e));
}

Expected<std::unique_ptr<Solver>> emitter_quads(const Scene& s) {
    if (!s.lights.empty()) return make_error({}, "the closed form covers emission only: no lights");
    if (s.objects.empty()) return make_error({}, "needs at least one quad");
    std::vector<WQuad> quads;
    std::vector<Rgb> emission;
    for (const auto& o : s.objects) {
        if (!std::holds_alternative<Quad>(o.shape))
            return make_error({}, "every object must be a quad");
        const Material* m = material_of(s, o);
        if (!m) return make_error({}, "unknown material");
        if (auto why = emitter_reason(*m); !why.empty()) return make_error({}, why);
        quads.push_back(WQuad::of(o));
        emission.push_back(m->emission);
    }
    return std::unique_ptr<Solver>(new EmitterQuads(s, std::move(quads), std::move(emission)));
}

Expected<std::unique_ptr<Solver>> ao_quads(const Scene& s) {
    if (s.objects.empty()) return make_error({}, "needs at least one quad");
    std::vector<WQuad> quads;
    double extent = 0;
    for (const auto& o : s.objects) {
        if (!std::holds_alternative<Quad>(o.shape))
            return make_error({}, "every object must be a quad");
        const WQuad q = WQuad::of(o);
        if (std::abs(dot(q.u, q.v)) > rectangle_tolerance * length(q.u) * length(q.v))
            return make_error({}, "a quad is not a rectangle (u not perpendicular to v)");
        for (const Vec3& c : {q.p0, q.p0 + q.u + q.v})
            extent = std::max(extent, max_component(vabs(c)));
        quads.push_back(q);
    }
    // A corner on another quad's plane, to the rounding of exact decimal inputs: 1e-12 of
    // the scene's extent is ~1e4 double ulps there, far below any geometry a scene draws.
    const double tol = rectangle_tolerance * std::max(extent, 1.0);
    for (size_t j = 0; j < quads.size(); ++j)
        for (size_t k = 0; k < quads.size(); ++k)
            for (const Vec3& c : {quads[k].p0, quads[k].p0 + quads[k].u, quads[k].p0 + quads[k].v,
                                  quads[k].p0 + quads[k].u + quads[k].v})
                if (k != j && dot(quads[j].n, c - quads[j].p0) < -tol)
                    return make_error({}, fmt::format("quad {} reaches behind quad {}: the quads "
                                                      "do not bound one convex region",
                                                      k, j));
    return std::unique_ptr<Solver>(
        new AoQuads(std::move(quads), s.ambient_occlusion->max_distance, tol));
}

Expected<std::unique_ptr<Solver>> recognise(const Scene& s, std::vector<std::string>* reasons) {
    std::vector<std::string> why;
    if (s.image.width < 1 || s.image.height < 1) {
        if (reasons) reasons->push_back("empty image");
        return make_error({}, "empty image");
    }
    if (s.ambient_occlusion) {
        auto r = ao_quads(s);
        if (!r && reasons)
            reasons->push_back(
                "ambient occlusion: no closed form here (ao-quads: " + r.error().message + ")");
        return r;
    }
    for (auto* fn : {&lambert_plane, &mirror_emitter, &glass_slab, &furnace, &emitter_quads}) {
        auto r = fn(s);
        if (r) return r;
        why.push_back(r.error().message);
    }
    const std::string all = fmt::format(
        "not a calibration scene with a closed form here (lambert-plane: {}; mirror-emitter: {}; "
        "glass-slab: {}; furnace: {}; emitter-quads: {})",
        why[0], why[1], why[2], why[3], why[4]);
    if (reasons) reasons->push_back(all);
    return make_error({}, all);
}

} // namespace

std::string AnalyticOracle::covers() const {
    return "the whole image of the few scenes with a closed form: camera mapping, light "
           "falloff, BRDF normalisation, mirror and glass transport, the furnace sum";
}

std::string AnalyticOracle::shares() const {
    return "the scene's parameters only: the formulas are derived here from the scene format, "
           "no renderer code";
}

std::string AnalyticOracle::description() const {
    return "closed forms: Lambertian plane under point/spot/directional lights and parallel "
           "rectangular area lights, mirror in front "
           "of an emitter, glass slab (all internal reflections summed) in front of an emitter, "
           "furnace box (L = E / (1 - rho)), emissive quads seen point-sampled (camera grid), "
           "ambient occlusion of quads bounding one convex region (walls, corners, ceilings)";
}

std::vector<std::string> AnalyticOracle::unsupported(const Scene& scene) const {
    std::vector<std::string> why;
    (void)recognise(scene, &why);
    return why;
}

Expected<Reference> AnalyticOracle::render(const Scene& scene, Quality,
                                           const std::filesystem::path&) const {
    const Stopwatch clock;
    auto solver = recognise(scene, nullptr);
    if (!solver) return make_error(SourceLoc{scene.file.string(), 0, 0}, solver.error().message);
    const Cam cam(scene);
    const int W = scene.image.width, H = scene.image.height;
    const bool box_filter = scene.image.samples > 1;
    Reference ref;
    ref.image = Image(W, H, 3);
    ref.mask = Image(W, H, 1);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i) {
            Rgb L(0.0);
            bool defined = true;
            if (!box_filter) {
                const Eval e = (*solver)->eval(cam.ray(i + 0.5, j + 0.5));
                L = e.L;
                defined = e.defined;
            } else {
                // The pixel's four corners and 64 Gauss points must all fall in one region.
                int region = (*solver)->eval(cam.ray(i, j)).region;
                for (int c = 1; c < 4 && defined; ++c) {
                    const Eval e = (*solver)->eval(cam.ray(i + (c & 1), j + (c >> 1)));
                    defined = e.defined && e.region == region;
                }
                for (int a = 0; a < 8 && defined; ++a)
                    for (int b = 0; b < 8 && defined; ++b) {
                        const double xa =
                            0.5 + 0.5 * (a < 4 ? -gl_x[size_t(3 - a)] : gl_x[size_t(a - 4)]);
                        const double wa = 0.5 * (a < 4 ? gl_w[size_t(3 - a)] : gl_w[size_t(a - 4)]);
                        const double yb =
                            0.5 + 0.5 * (b < 4 ? -gl_x[size_t(3 - b)] : gl_x[size_t(b - 4)]);
                        const double wb = 0.5 * (b < 4 ? gl_w[size_t(3 - b)] : gl_w[size_t(b - 4)]);
                        const Eval e = (*solver)->eval(cam.ray(i + xa, j + yb));
                        defined = e.defined && e.region == region;
                        L += e.L * (wa * wb);
                    }
            }
            ref.image.set_rgb(i, j, defined ? Vec3f(L) : Vec3f(0.0f));
            ref.mask.at(i, j, 0) = defined ? 1.0f : 0.0f;
        }
    Provenance& p = ref.provenance;
    p.tool = "analytic";
    p.version = "1";
    p.settings["model"] = (*solver)->model();
    p.settings["pixel"] = box_filter ? "box filter, 8x8 Gauss-Legendre" : "pixel centre";
    p.samples = box_filter ? 64 : 1;
    p.log = (*solver)->formula();
    p.wall_seconds = clock.wall_seconds();
    return ref;
}

std::unique_ptr<Oracle> make_analytic_oracle() {
    return std::make_unique<AnalyticOracle>();
}

} // namespace cl
