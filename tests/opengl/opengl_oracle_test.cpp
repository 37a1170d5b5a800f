// The opengl oracle (oracles/opengl) with the real crosslight-gl on Mesa llvmpipe: closed forms
// (a lit lambert plane, a spot profile, the camera mapping), the fill rule (two triangles that
// share an edge, a closed sphere), every lighting model against core/shading in double, the
// supersampling resolve, the cache, and the ways the drawing process can fail (timeout, missing,
// crashing). Expected values are derived here in double; every tolerance says where it comes
// from, and for each one a test feeds a known-wrong input that must fail it.

#include "core/image/image.h"
#include "core/image/image_io.h"
#include "core/image/texture.h"
#include "core/raster/raster.h"
#include "core/scene/loader.h"
#include "core/shading/brdf.h"
#include "core/shading/lights.h"
#include "oracles/opengl/opengl.h"
#include "tests/opengl/gl_test_support.h"

#include <algorithm>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <optional>
#include <string>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace cl;

namespace {

// float32 unit roundoff: the GL side shades in float (GLSL 4.50 highp = IEEE binary32).
constexpr double k_float_eps = 0x1p-24;

using gltest::Scratch;
using gltest::with;

/// Scoped environment variable (restored on exit).
struct EnvVar {
    std::string name;
    std::optional<std::string> old;
    EnvVar(std::string n, const std::string& value) : name(std::move(n)) {
        if (const char* o = std::getenv(name.c_str())) old = o;
        ::setenv(name.c_str(), value.c_str(), 1);
    }
    ~EnvVar() {
        if (old)
            ::setenv(name.c_str(), old->c_str(), 1);
        else
            ::unsetenv(name.c_str());
    }
};

/// The camera ray of scenes/FORMAT.md through image point (px, py) in pixel units (pixel (i, j)
/// spans [i, i+1) x [j, j+1), j = 0 the top row), derived here from the format's words: a
/// look-at frame, full vertical fov (perspective) or full vertical extent (orthographic).
struct CameraRay {
    Vec3 o, d;
};
CameraRay camera_ray(const Scene& s, double px, double py) {
    const Camera& c = s.camera;
    const Vec3 fwd = normalize(c.look_at - c.position);
    const Vec3 right = normalize(cross(fwd, c.up));
    const Vec3 up = cross(right, fwd);
    const double W = s.image.width, H = s.image.height;
    const double sx = 2.0 * px / W - 1.0, sy = 1.0 - 2.0 * py / H;
    if (c.type == CameraType::orthographic) {
        const double hh = 0.5 * c.height;
        return {c.position + right * (sx * hh * W / H) + up * (sy * hh), fwd};
    }
    const double t = std::tan(0.5 * c.fov * std::numbers::pi / 180.0);
    return {c.position, normalize(fwd + right * (sx * t * W / H) + up * (sy * t))};
}

/// Where the ray meets the plane dot(n, p) = dot(n, p0), or nothing (parallel or behind).
std::optional<Vec3> hit_plane(const CameraRay& r, const Vec3& p0, const Vec3& n) {
    const double dn = dot(r.d, n);
    if (dn == 0.0) return std::nullopt;
    const double t = dot(p0 - r.o, n) / dn;
    if (!(t > 0.0)) return std::nullopt;
    return r.o + r.d * t;
}

double max_component(const Vec3& v) {
    return std::max({v.x, v.y, v.z});
}

// ---- the lambert plane and the spot: closed forms over a plane --------------------------

// Plane y = 0, a 6 m x 6 m quad facing +Y, lambert albedo rho, camera above looking down at it.
const char* k_plane_scene = R"(format = 1
name = "gl-plane"
[image]
width = 24
height = 16
[camera]
type = "perspective"
position = [0.0, 2.0, 2.2]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
fov = 60.0
near = 0.1
far = 20.0
[material.m]
type = "lambert"
albedo = [0.5, 0.4, 0.3]
[[light]]
type = "point"
position = [0.4, 1.0, 0.3]
intensity = [@I@, @I@, @I@]
[[object]]
type = "quad"
material = "m"
position = [0.0, 0.0, 0.0]
u = [6.0, 0.0, 0.0]
v = [0.0, 0.0, -6.0]
@EXTRA@
)";

const Vec3 k_rho{0.5, 0.4, 0.3};
const Vec3 k_point_light{0.4, 1.0, 0.3};
constexpr double k_plane_half = 3.0;

/// Closed form on the plane y = 0 (normal +Y) under a point light of intensity I:
/// E = I cos(theta) / r^2 with cos(theta) = h / r (h = the light's height), and a lambert
/// surface sends L = (rho / pi) E toward every direction.
Vec3 lambert_point(const Vec3& p, double intensity) {
    const Vec3 d = k_point_light - p;
    const double r2 = dot(d, d), r = std::sqrt(r2);
    const double cos_theta = d.y / r;
    return k_rho * (intensity * cos_theta / r2 / std::numbers::pi);
}

// Where GL samples the surface: attributes come from the unsnapped window positions (GL and
// core/raster alike), so the world position at a pixel centre is the exact one up to float
// rounding of the perspective-correct interpolation p = sum w_i p_i: each weight has ~10
// operations behind it (edge functions, 1/w, the normalisation), so |dw_i| <= 10 eps, and
// |dp| <= 3 * 10 eps * R with R = the largest vertex coordinate, here the quad's corner
// radius 3 sqrt(2) m (clipped vertices lie inside the quad). 32 eps R rounds that up. The
// closed form's change over that displacement (either way along x and z) is the geometric part
// of the tolerance.
constexpr double k_interp_ulps = 32.0;
const double k_corner_radius = 3.0 * std::sqrt(2.0);
// The shading itself is ~25 float operations deep (the light vector, its length, the inverse
// square, the cosine, rho/pi, the spot profile); each rounds by at most eps: 64 eps.
constexpr double k_plane_float_ulps = 64.0;

struct PlaneCheck {
    int compared = 0;
    double worst_ratio = 0.0; ///< max over pixels of |gl - expected| / tolerance
    double worst_ulps = 0.0; ///< max of |gl - expected| / (eps |expected|): the error in float ulps
};

/// Compares every pixel whose centre ray meets the quad (plane y = 0, |x|, |z| < half) at least
/// one pixel footprint inside its edges with `expected(p)`.
/// `extra(p)` adds an absolute tolerance for a closed form with its own float sensitivity.
PlaneCheck compare_plane(const Scene& s, const Image& img,
                         const std::function<Vec3(const Vec3&)>& expected,
                         const std::function<double(const Vec3&)>& extra = {}) {
    PlaneCheck out;
    for (int j = 0; j < img.height(); ++j)
        for (int i = 0; i < img.width(); ++i) {
            const auto p = hit_plane(camera_ray(s, i + 0.5, j + 0.5), Vec3(0.0), Vec3(0, 1, 0));
            if (!p) continue;
            const auto q = hit_plane(camera_ray(s, i + 1.5, j + 1.5), Vec3(0.0), Vec3(0, 1, 0));
            const double footprint = q ? length(*q - *p) : k_plane_half;
            if (std::abs(p->x) > k_plane_half - footprint ||
                std::abs(p->z) > k_plane_half - footprint)
                continue;
            const Vec3 e = expected(*p);
            const double dp = k_interp_ulps * k_float_eps * k_corner_radius;
            double geometric = extra ? extra(*p) : 0.0;
            for (const Vec3 step :
                 {Vec3(dp, 0, 0), Vec3(-dp, 0, 0), Vec3(0, 0, dp), Vec3(0, 0, -dp)}) {
                const Vec3 ek = expected(*p + step);
                geometric = std::max(geometric,
                                     max_component(Vec3(std::abs(ek.x - e.x), std::abs(ek.y - e.y),
                                                        std::abs(ek.z - e.z))));
            }
            const Vec3f g = img.rgb(i, j);
            for (int c = 0; c < 3; ++c) {
                const double tol = k_plane_float_ulps * k_float_eps * e[c] + geometric;
                out.worst_ratio = std::max(out.worst_ratio, std::abs(double(g[c]) - e[c]) / tol);
                out.worst_ulps =
                    std::max(out.worst_ulps, std::abs(double(g[c]) - e[c]) / (k_float_eps * e[c]));
            }
            ++out.compared;
        }
    return out;
}

} // namespace

TEST(OpenglPlane, LambertUnderPointLightMatchesClosedForm) {
    Scratch s;
    const Scene scene = s.scene(with(with(k_plane_scene, "@I@", "2.0"), "@EXTRA@", ""));
    Expected<Reference> ref = s.draw(scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    const PlaneCheck c =
        compare_plane(scene, ref->image, [](const Vec3& p) { return lambert_point(p, 2.0); });
    EXPECT_GT(c.compared, 100);
    EXPECT_LE(c.worst_ratio, 1.0) << "worst |gl - closed form| / tolerance";
    std::printf(
        "[ measured ] lambert plane: worst error / tolerance = %.3g (%.3g ulps) over %d pixels\n",
        c.worst_ratio, c.worst_ulps, c.compared);
    EXPECT_EQ(ref->provenance.tool, "opengl");
    EXPECT_NE(ref->provenance.settings.at("GL_RENDERER").find("llvmpipe"), std::string::npos);
    EXPECT_EQ(ref->provenance.settings.at("LP_NUM_THREADS"), "2");
    ASSERT_TRUE(ref->aovs.count("coverage"));
    EXPECT_TRUE(ref->mask.empty()) << "every pixel is defined: coverage is an AOV, not the mask";
}

TEST(OpenglPlane, OnePercentBrighterLightFailsTheTolerance) {
    Scratch s;
    const Scene scene = s.scene(with(with(k_plane_scene, "@I@", "2.02"), "@EXTRA@", ""));
    Expected<Reference> ref = s.draw(scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    const PlaneCheck c =
        compare_plane(scene, ref->image, [](const Vec3& p) { return lambert_point(p, 2.0); });
    EXPECT_GT(c.worst_ratio, 1.0) << "a 1% brighter light must not pass";
}

TEST(OpenglPlane, StandardAndReversedDepthAgreeWithTheirClosedForms) {
    // Window depth for eye distance z (core/raster/shading.h, GL's depth transform):
    //   standard d = (z_ndc + 1)/2 with z_ndc = (f + n)/(f - n) - 2 f n / ((f - n) z)
    //   reversed d = n (f - z) / ((f - n) z)
    // z = distance along the view axis: dot(p - eye, forward).
    Scratch s;
    const Scene scene = s.scene(with(with(k_plane_scene, "@I@", "2.0"), "@EXTRA@", ""));
    const double n = scene.camera.near, f = scene.camera.far;
    const Vec3 fwd = normalize(scene.camera.look_at - scene.camera.position);
    for (const char* mode : {"standard", "reversed"}) {
        const Scene sm =
            s.scene(with(with(k_plane_scene, "@I@", "2.0"), "@EXTRA@",
                         std::string("[check.settings.raster]\ndepth = \"") + mode + "\"\n"),
                    mode);
        Expected<Reference> ref = s.draw(sm, {}, mode);
        ASSERT_TRUE(ref.has_value()) << ref.error().format();
        const bool reversed = std::string(mode) == "reversed";
        auto depth_of = [&](const Vec3& p) {
            const double z = dot(p - scene.camera.position, fwd);
            const double d = reversed ? n * (f - z) / ((f - n) * z)
                                      : 0.5 * ((f + n) / (f - n) - 2 * f * n / ((f - n) * z) + 1);
            return Vec3(d);
        };
        // Radiance does not depend on the depth format.
        EXPECT_LE(compare_plane(sm, ref->image, [](const Vec3& p) { return lambert_point(p, 2.0); })
                      .worst_ratio,
                  1.0)
            << mode;
        // Depth: the same geometric term (sub-pixel offset) plus float rounding of the depth
        // plane (64 eps relative as for radiance: the same interpolation).
        Image depth3(ref->image.width(), ref->image.height(), 3);
        const Image& d = ref->aovs.at("depth");
        for (int j = 0; j < d.height(); ++j)
            for (int i = 0; i < d.width(); ++i)
                depth3.set_rgb(i, j, Vec3f(d.at(i, j, 0)));
        const PlaneCheck c = compare_plane(sm, depth3, depth_of);
        EXPECT_GT(c.compared, 100);
        EXPECT_LE(c.worst_ratio, 1.0) << mode << " depth";
        std::printf("[ measured ] %s depth: worst error / tolerance = %.3g (%.3g ulps)\n", mode,
                    c.worst_ratio, c.worst_ulps);
        // Clear value where nothing is drawn: the top rows look above the plane's far edge? Not
        // here (the plane fills the view); the clear value is checked in the camera tests.
    }
}

TEST(OpenglPlane, SpotProfileMatchesClosedForm) {
    // Spot straight down from height 1.2, cone 35 degrees, blend 0.5: on the plane,
    // E = I smoothstep(t) cos(theta) / r^2, t = (cos a - cos cone) / ((1 - cos cone) blend),
    // cos a = cos theta = h / r (the axis is the plane normal), smoothstep = t^2 (3 - 2t).
    Scratch s;
    const std::string spot = R"([[light]]
type = "spot"
position = [0.0, 1.2, 0.0]
direction = [0.0, -1.0, 0.0]
intensity = [3.0, 3.0, 3.0]
cone = 35.0
blend = 0.5
)";
    std::string text = with(with(k_plane_scene, "@I@", "0.0"), "@EXTRA@", spot);
    const Scene scene = s.scene(text);
    Expected<Reference> ref = s.draw(scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    const double cos_cone = std::cos(35.0 * std::numbers::pi / 180.0);
    auto expected_with = [&](const Vec3& p, double cos_shift) {
        const Vec3 d = Vec3(0, 1.2, 0) - p;
        const double r2 = dot(d, d), r = std::sqrt(r2), c = d.y / r + cos_shift;
        double profile = 0.0;
        if (c >= cos_cone) {
            const double t = std::clamp((c - cos_cone) / ((1 - cos_cone) * 0.5), 0.0, 1.0);
            profile = t * t * (3 - 2 * t);
        }
        return k_rho * (3.0 * profile * (d.y / r) / r2 / std::numbers::pi);
    };
    auto expected = [&](const Vec3& p) { return expected_with(p, 0.0); };
    // In the blend band t = (cos a - cos cone) / ((1 - cos cone) blend) divides a difference of
    // two cosines near 0.82 by 0.09: the float rounding of cos a (a dot product of unit float
    // vectors, <= 4 eps) and of the uniform cos cone (eps) move t by ~(5 eps)/0.09. The closed
    // form's change for cos a shifted by +-5 eps is that part of the tolerance.
    constexpr double k_cos_ulps = 5.0;
    auto sensitivity = [&](const Vec3& p) {
        const Vec3 e = expected(p);
        double worst = 0.0;
        for (double sign : {-1.0, 1.0}) {
            const Vec3 es = expected_with(p, sign * k_cos_ulps * k_float_eps);
            worst = std::max(worst, max_component(Vec3(std::abs(es.x - e.x), std::abs(es.y - e.y),
                                                       std::abs(es.z - e.z))));
        }
        return worst;
    };
    const PlaneCheck c = compare_plane(scene, ref->image, expected, sensitivity);
    EXPECT_GT(c.compared, 100);
    EXPECT_LE(c.worst_ratio, 1.0);
    std::printf("[ measured ] spot plane: worst error / tolerance = %.3g (%.3g ulps)\n",
                c.worst_ratio, c.worst_ulps);
}

// ---- camera mapping, coverage, supersampling ------------------------------------------

namespace {

/// A small emissive square (lambert albedo 0: only emission) facing the camera; placed by
/// marker() below.
std::string marker_scene(const std::string& camera) {
    return std::string(R"(format = 1
name = "gl-marker"
[image]
width = 16
height = 12
)") + camera +
           R"(
[world]
background = [0.25, 0.0, 0.0]
[material.glow]
type = "lambert"
albedo = [0.0, 0.0, 0.0]
emission = [1.0, 2.0, 3.0]
[[object]]
type = "quad"
material = "glow"
position = [@PX@, @PY@, @PZ@]
u = [@UX@, @UY@, @UZ@]
v = [@VX@, @VY@, @VZ@]
)";
}

std::string fmt3(const std::string& text, const std::string& prefix, const Vec3& v) {
    auto num = [](double x) {
        char b[64];
        std::snprintf(b, sizeof b, "%.17g", x);
        return std::string(b);
    };
    return with(with(with(text, "@" + prefix + "X@", num(v.x)), "@" + prefix + "Y@", num(v.y)),
                "@" + prefix + "Z@", num(v.z));
}

/// The marker scene for pixel (pi, pj): the square is centred on that pixel's centre ray at
/// distance `dist`, `size_px` pixel footprints wide. The camera is parsed first for its rays.
Scene marker(const Scratch& s, const std::string& camera, int pi, int pj, double size_px,
             double dist, const std::string& name) {
    std::string text = marker_scene(camera);
    // Parse with a dummy quad to know the camera, then place the marker.
    std::string probe =
        fmt3(fmt3(fmt3(text, "P", Vec3(0, 0, -5)), "U", Vec3(1, 0, 0)), "V", Vec3(0, 1, 0));
    const Scene cam = s.scene(probe, name + "-probe");
    const CameraRay c = camera_ray(cam, pi + 0.5, pj + 0.5);
    const CameraRay cx = camera_ray(cam, pi + 1.5, pj + 0.5);
    const Vec3 centre = c.o + c.d * dist;
    const Vec3 fwd = normalize(cam.camera.look_at - cam.camera.position);
    const Vec3 right = normalize(cross(fwd, cam.camera.up)), up = cross(right, fwd);
    // One pixel footprint at this distance along the view axis.
    const double along = dot(centre - c.o, fwd);
    const double footprint =
        length((cx.o + cx.d * (along / dot(cx.d, fwd))) - (c.o + c.d * (along / dot(c.d, fwd))));
    // u x v = right x up = -forward: the front face looks back at the camera.
    text = fmt3(fmt3(fmt3(text, "P", centre), "U", right * (size_px * footprint)), "V",
                up * (size_px * footprint));
    return s.scene(text, name);
}

const char* k_persp_camera = R"([camera]
type = "perspective"
position = [0.3, 0.5, 4.0]
look_at = [-0.2, 0.1, 0.0]
up = [0.0, 1.0, 0.0]
fov = 40.0
near = 0.5
far = 50.0
)";
const char* k_ortho_camera = R"([camera]
type = "orthographic"
position = [1.0, 0.5, 4.0]
look_at = [0.5, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
height = 3.0
near = 0.5
far = 50.0
)";

/// The one pixel the marker covers, or (-1, -1) if it covers none or several.
std::pair<int, int> covered_pixel(const Reference& ref, int& count) {
    const Image& cov = ref.aovs.at("coverage");
    std::pair<int, int> at{-1, -1};
    count = 0;
    for (int j = 0; j < cov.height(); ++j)
        for (int i = 0; i < cov.width(); ++i)
            if (cov.at(i, j, 0) > 0.0f) {
                ++count;
                at = {i, j};
            }
    return count == 1 ? at : std::pair<int, int>{-1, -1};
}

} // namespace

TEST(OpenglCamera, KnownPointProjectsToItsPixel) {
    // The marker (0.6 pixel wide) is centred on the centre ray of pixel (pi, pj), derived from
    // the scene format's camera definition: exactly that pixel's centre is covered, and a
    // one-pixel shift of the mapping (or a flipped row order) would cover another pixel.
    Scratch s;
    const struct {
        const char* camera;
        int pi, pj;
        double dist;
    } cases[] = {{k_persp_camera, 3, 9, 3.0},
                 {k_persp_camera, 12, 2, 5.0},
                 {k_ortho_camera, 13, 1, 2.0},
                 {k_ortho_camera, 2, 10, 3.5}};
    int k = 0;
    for (const auto& c : cases) {
        const std::string name = "m" + std::to_string(k++);
        const Scene scene = marker(s, c.camera, c.pi, c.pj, 0.6, c.dist, name);
        Expected<Reference> ref = s.draw(scene, {}, name);
        ASSERT_TRUE(ref.has_value()) << ref.error().format();
        int count = 0;
        const auto at = covered_pixel(*ref, count);
        EXPECT_EQ(count, 1) << name;
        EXPECT_EQ(at, std::make_pair(c.pi, c.pj)) << name;
        if (at.first < 0) continue;
        // Emission only (albedo 0), front face: exactly the emitted radiance, bit for bit
        // (1, 2, 3 are exact in float and nothing is added); the rest is the background.
        EXPECT_EQ(ref->image.rgb(c.pi, c.pj), Vec3f(1, 2, 3)) << name;
        EXPECT_EQ(ref->image.rgb((c.pi + 5) % 16, c.pj), Vec3f(0.25f, 0, 0)) << name;
        // Depth clear value (reversed default: 0) where nothing is drawn.
        EXPECT_EQ(ref->aovs.at("depth").at((c.pi + 5) % 16, c.pj, 0), 0.0f) << name;
    }
}

TEST(OpenglCoverage, SharedEdgeCoversEachPixelOnce) {
    // Orthographic camera, 1 m per pixel: pixel (i, j) centre at x = i + 0.5 - 8, y = 3.5 - j
    // (16 x 8 image, height 8). The quad [-3, 3]^2 is drawn as triangles (0,1,2), (0,2,3) that
    // share the diagonal y = x, which passes exactly through the pixel centres with i + j = 11.
    // Every centre strictly inside is rasterized exactly once (top-left rule), none outside.
    Scratch s;
    const std::string base = R"(format = 1
name = "gl-edge"
[image]
width = 16
height = 8
[camera]
type = "orthographic"
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
height = 8.0
near = 1.0
far = 10.0
[material.glow]
type = "lambert"
albedo = [0.0, 0.0, 0.0]
emission = [1.0, 1.0, 1.0]
[[object]]
type = "quad"
material = "glow"
position = [0.0, 0.0, 0.0]
u = [6.0, 0.0, 0.0]
v = [0.0, 6.0, 0.0]
)";
    const Scene scene = s.scene(base);
    Expected<Reference> ref = s.draw(scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    const Image& frags = ref->aovs.at("fragments");
    int inside = 0, diagonal = 0;
    for (int j = 0; j < 8; ++j)
        for (int i = 0; i < 16; ++i) {
            const double x = i + 0.5 - 8, y = 3.5 - j;
            const bool in = std::abs(x) < 3 && std::abs(y) < 3;
            EXPECT_EQ(frags.at(i, j, 0), in ? 1.0f : 0.0f) << "pixel " << i << "," << j;
            EXPECT_EQ(ref->aovs.at("coverage").at(i, j, 0), in ? 1.0f : 0.0f);
            inside += in;
            diagonal += in && i + j == 11;
        }
    EXPECT_EQ(inside, 36);
    EXPECT_EQ(diagonal, 6);

    // The same check fails where a pixel is drawn twice: a second, overlapping quad.
    const Scene twice = s.scene(base + R"([[object]]
type = "quad"
material = "glow"
position = [0.0, 0.0, -1.0]
u = [2.0, 0.0, 0.0]
v = [0.0, 2.0, 0.0]
)",
                                "twice");
    Expected<Reference> ref2 = s.draw(twice, {}, "twice");
    ASSERT_TRUE(ref2.has_value()) << ref2.error().format();
    EXPECT_EQ(ref2->aovs.at("fragments").at(8, 4, 0), 2.0f) << "overdraw is counted";
}

TEST(OpenglCoverage, ClosedSphereHasNoHolesAndNoDoubleHits) {
    // A closed tessellated sphere with back faces culled: every pixel centre inside its outline
    // gets exactly one front-face fragment (the shared edges are watertight), wherever the
    // edges fall. Pixels near the outline are skipped (the polygon is inside the circle).
    Scratch s;
    const Scene scene = s.scene(R"(format = 1
name = "gl-sphere"
[image]
width = 40
height = 40
[camera]
type = "orthographic"
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
height = 4.0
near = 1.0
far = 10.0
[material.glow]
type = "lambert"
albedo = [0.0, 0.0, 0.0]
emission = [1.0, 1.0, 1.0]
[[object]]
type = "sphere"
material = "glow"
center = [0.0, 0.0, 0.0]
radius = 1.7
segments = 48
)");
    Expected<Reference> ref = s.draw(scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    const Image& frags = ref->aovs.at("fragments");
    int checked = 0;
    // Inscribed radius of the UV sphere's outline: cos(pi/48) of the radius, minus one pixel
    // (0.1 m) for the polar rows, is surely inside.
    const double inner = 1.7 * std::cos(std::numbers::pi / 24) - 0.1;
    for (int j = 0; j < 40; ++j)
        for (int i = 0; i < 40; ++i) {
            const double x = (i + 0.5) * 0.1 - 2, y = 2 - (j + 0.5) * 0.1;
            const double r = std::hypot(x, y);
            if (r < inner) {
                EXPECT_EQ(frags.at(i, j, 0), 1.0f) << i << "," << j;
                ++checked;
            } else if (r > 1.7) {
                EXPECT_EQ(frags.at(i, j, 0), 0.0f) << i << "," << j;
            }
        }
    EXPECT_GT(checked, 600);
}

TEST(OpenglCoverage, CameraInsideASphereSeesItsInnerSideLikeRaster) {
    // scenes/raster/camera-inside-sphere.toml: the eye inside a closed sphere, every sphere
    // triangle facing away from it. Culled (the old rule for every sphere and box) the sphere
    // vanished in both twins and the floor outside it showed (1153 of 3072 pixels uncovered,
    // the same in both, so the twin check alone did not see it); now neither culls it
    // (core/raster shading.h "Culling"): every pixel is covered, the coverage of GL and raster
    // is identical, and the colours agree within the opengl default (float GLSL against
    // double: 1e-3, reports/suite/evaluate.cpp).
    Scratch s;
    Expected<Scene> scene =
        load_scene(fs::path(CL_SOURCE_DIR) / "scenes" / "raster" / "camera-inside-sphere.toml");
    ASSERT_TRUE(scene.has_value()) << scene.error().format();
    Expected<Reference> ref = s.draw(*scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    Options o;
    Expected<RenderResult> rr = make_raster_method()->render(*scene, o);
    ASSERT_TRUE(rr.has_value()) << rr.error().format();
    const Image &gl_cov = ref->aovs.at("coverage"), &cov = rr->aovs.at("coverage");
    int uncovered = 0, mismatches = 0;
    double worst = 0.0;
    for (int j = 0; j < scene->image.height; ++j)
        for (int i = 0; i < scene->image.width; ++i) {
            uncovered += gl_cov.at(i, j, 0) == 1.0f ? 0 : 1;
            mismatches += gl_cov.at(i, j, 0) == cov.at(i, j, 0) ? 0 : 1;
            for (int c = 0; c < 3; ++c) {
                const double a = ref->image.rgb(i, j)[c], b = rr->image.rgb(i, j)[c];
                if (b > 0) worst = std::max(worst, std::abs(a / b - 1.0));
            }
        }
    std::printf("camera inside the sphere: GL %d uncovered pixels, %d coverage mismatches with "
                "raster, colour max_rel %.3g\n",
                uncovered, mismatches, worst);
    EXPECT_EQ(uncovered, 0);
    EXPECT_EQ(mismatches, 0);
    EXPECT_LT(worst, 1e-3);
}

TEST(OpenglSupersampling, OrderedGridBoxResolve) {
    // Orthographic, 1 m per pixel (16 x 8, height 8): pixel (i, j) spans x in [i - 8, i - 7].
    // A quad covering x <= -2.4 (its right edge 0.6 px into column 5) and all rows. samples = 4
    // is a 2 x 2 ordered grid: column 5's sub-samples at x = 5.25, 5.75 px -> one of two
    // columns covered: coverage 1/2 and colour (L + background)/2. samples = 1: the centre 5.5
    // is covered. samples = 8: 2 x 4 (strata_grid), the same 1/2.
    Scratch s;
    const std::string base = R"(format = 1
name = "gl-ss"
[image]
width = 16
height = 8
[camera]
type = "orthographic"
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
height = 8.0
near = 1.0
far = 10.0
[world]
background = [0.0, 0.0, 1.0]
[material.glow]
type = "lambert"
albedo = [0.0, 0.0, 0.0]
emission = [2.0, 0.0, 0.0]
[[object]]
type = "quad"
material = "glow"
position = [-6.2, 0.0, 0.0]
u = [7.6, 0.0, 0.0]
v = [0.0, 10.0, 0.0]
)";
    for (int samples : {1, 4, 8}) {
        const std::string name = "s" + std::to_string(samples);
        const Scene scene = s.scene(base + "[check.settings.raster]\nsamples = \"" +
                                        std::to_string(samples) + "\"\n",
                                    name);
        Expected<Reference> ref = s.draw(scene, {}, name);
        ASSERT_TRUE(ref.has_value()) << ref.error().format();
        const float expect_cov = samples == 1 ? 1.0f : 0.5f;
        EXPECT_EQ(ref->aovs.at("coverage").at(5, 3, 0), expect_cov) << samples;
        EXPECT_EQ(ref->aovs.at("coverage").at(4, 3, 0), 1.0f) << samples;
        EXPECT_EQ(ref->aovs.at("coverage").at(6, 3, 0), 0.0f) << samples;
        // Box average of exact values (2, 0, 0) and (0, 0, 1): exact in float.
        EXPECT_EQ(ref->image.rgb(5, 3), samples == 1 ? Vec3f(2, 0, 0) : Vec3f(1, 0, 0.5f))
            << samples;
        EXPECT_EQ(ref->provenance.samples, samples);
    }
}

// ---- every lighting model against core/shading --------------------------------------------

namespace {

// Five quads in the plane z = 0 (normal +Z), one per model, seen by an orthographic camera
// from direction wo and lit by one directional light from wi: n, wo, wi and E are the same at
// every point, so the radiance is constant on each quad and the float rounding of the shader
// is the only difference from the double evaluation, whatever the shading mode.
const Vec3 k_wo = normalize(Vec3(0.2, 0.3, 1.0));
const Vec3 k_wi = normalize(Vec3(-0.4, 0.1, 1.0));
constexpr double k_exponent = 20.0;

// x centre of quad k (1.6 m squares, 2 m apart).
double quad_x(int k) {
    return -4.0 + 2.0 * k;
}

std::string models_scene(double irradiance, const std::string& shading) {
    char head[2048];
    const Vec3 eye = k_wo * 6.0;
    std::snprintf(head, sizeof head, R"(format = 1
name = "gl-models"
[image]
width = 50
height = 12
[camera]
type = "orthographic"
position = [%.17g, %.17g, %.17g]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
height = 2.4
near = 1.0
far = 20.0
[world]
ambient = [0.05, 0.04, 0.03]
[[light]]
type = "directional"
shadows = false
direction = [%.17g, %.17g, %.17g]
irradiance = [%.17g, %.17g, %.17g]
[check.settings.raster]
shading = "%s"
)",
                  eye.x, eye.y, eye.z, -k_wi.x, -k_wi.y, -k_wi.z, irradiance, irradiance * 0.9,
                  irradiance * 0.8, shading.c_str());
    std::string text = head;
    text += R"(
[material.lambert]
type = "lambert"
albedo = [0.6, 0.5, 0.4]
[material.phong]
type = "phong"
albedo = [0.5, 0.4, 0.3]
specular = [0.4, 0.5, 0.6]
exponent = 20.0
[material.blinn]
type = "blinn-phong"
albedo = [0.3, 0.5, 0.4]
specular = [0.6, 0.4, 0.5]
exponent = 20.0
[material.cook]
type = "cook-torrance"
albedo = [0.4, 0.3, 0.5]
specular = [1.0, 0.8, 0.6]
roughness = 0.4
ior = 1.5
[material.oren]
type = "oren-nayar"
albedo = [0.5, 0.6, 0.4]
roughness = 0.5
)";
    const char* names[] = {"lambert", "phong", "blinn", "cook", "oren"};
    for (int k = 0; k < 5; ++k) {
        char obj[512];
        std::snprintf(obj, sizeof obj,
                      "[[object]]\ntype = \"quad\"\nmaterial = \"%s\"\nposition = [%g, 0.0, 0.0]\n"
                      "u = [1.6, 0.0, 0.0]\nv = [0.0, 1.6, 0.0]\n",
                      names[k], quad_x(k));
        text += obj;
    }
    return text;
}

// Float tolerance of one shader evaluation against the double one, relative:
// - each float operation rounds by at most eps (IEEE binary32; llvmpipe's sqrt and division are
//   IEEE); the longest chain is cook-torrance's, ~45 operations (normalize, three dot products,
//   D, two G1, Schlick, the quotient, E and cos products), with the cancellation 1 - c^2 done as
//   (1 - c)(1 + c) so no step amplifies an error by more than ~1/(1 - c) ~ 10 here: 64 eps
//   covers the chain, 2x margin -> 128 eps;
// - pow(x, h) = exp2(h log2 x) in llvmpipe: the input x (a dot product, 4 eps) is amplified by h,
//   and the exp2/log2 polynomials add up to 2^-20 (16 eps, an assumed bound for Mesa's
//   lp_build_exp2/log2 approximations): (4 h + 16) eps for phong and blinn-phong.
constexpr double k_model_chain_ulps = 128.0;
constexpr double k_pow_input_ulps = 4.0;
constexpr double k_pow_poly_ulps = 16.0;

double model_tolerance(int k) {
    const bool has_pow = k == 1 || k == 2;
    return (k_model_chain_ulps +
            (has_pow ? k_pow_input_ulps * k_exponent + k_pow_poly_ulps : 0.0)) *
           k_float_eps;
}

/// Worst |gl - double| / (tolerance |double|) over the interior pixels of each quad; compared
/// against the scene with irradiance `reference_e`.
double worst_model_ratio(const Scene& scene, const Image& img, double reference_e, int& compared) {
    double worst = 0.0;
    compared = 0;
    const Vec3 n(0, 0, 1);
    const Rgb e(reference_e, reference_e * 0.9, reference_e * 0.8);
    for (int j = 0; j < img.height(); ++j)
        for (int i = 0; i < img.width(); ++i) {
            const auto p = hit_plane(camera_ray(scene, i + 0.5, j + 0.5), Vec3(0.0), n);
            if (!p) continue;
            for (int k = 0; k < 5; ++k) {
                // One pixel (0.2 m) inside the quad's edges.
                if (std::abs(p->x - quad_x(k)) > 0.8 - 0.2 || std::abs(p->y) > 0.8 - 0.2) continue;
                const MaterialModel& m =
                    scene
                        .materials[size_t(scene.find_material(std::string(k == 0   ? "lambert"
                                                                          : k == 1 ? "phong"
                                                                          : k == 2 ? "blinn"
                                                                          : k == 3 ? "cook"
                                                                                   : "oren")))]
                        .model;
                const Rgb expected = reflected_radiance(m, n, k_wo, k_wi, e) +
                                     ambient_radiance(m, scene.world.ambient);
                const Vec3f g = img.rgb(i, j);
                for (int c = 0; c < 3; ++c)
                    worst = std::max(worst, std::abs(double(g[c]) - expected[c]) /
                                                (model_tolerance(k) * expected[c]));
                ++compared;
            }
        }
    return worst;
}

} // namespace

TEST(OpenglModels, EveryModelMatchesCoreShadingInEveryShadingMode) {
    Scratch s;
    for (const char* shading : {"phong", "gouraud", "flat"}) {
        const Scene scene = s.scene(models_scene(1.5, shading), shading);
        Expected<Reference> ref = s.draw(scene, {}, shading);
        ASSERT_TRUE(ref.has_value()) << ref.error().format();
        int compared = 0;
        const double worst = worst_model_ratio(scene, ref->image, 1.5, compared);
        EXPECT_GE(compared, 5 * 20) << shading;
        EXPECT_LE(worst, 1.0) << shading;
        std::printf(
            "[ measured ] models, %s shading: worst error / tolerance = %.3g over %d pixels\n",
            shading, worst, compared);
    }
}

TEST(OpenglModels, OnePercentBrighterLightFailsTheModelTolerance) {
    Scratch s;
    const Scene scene = s.scene(models_scene(1.5 * 1.01, "phong"));
    Expected<Reference> ref = s.draw(scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    int compared = 0;
    EXPECT_GT(worst_model_ratio(scene, ref->image, 1.5, compared), 1.0);
}

// ---- settings, support, cache -------------------------------------------------------------

TEST(OpenglSupport, ReasonsForWhatGlCannotDraw) {
    Scratch s;
    const auto oracle = make_opengl_oracle({});
    EXPECT_EQ(oracle->reference_for(), std::vector<std::string>{"raster"})
        << "the rasterizer's twin";
    const Scene plane = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@", ""));
    EXPECT_TRUE(oracle->unsupported(plane).empty())
        << "one quad cannot shadow itself: shadows = true is harmless";
    const Scene two = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@",
                                   "[[object]]\ntype = \"sphere\"\nmaterial = \"m\"\ncenter = "
                                   "[0.0, 0.5, 0.0]\nradius = 0.2\n"),
                              "two");
    EXPECT_TRUE(oracle->unsupported(two).empty())
        << "objects that shadow each other: the GL shadow techniques (opengl_shadows_test.cpp)";
    const Scene mirror =
        s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@",
                     "[material.mir]\ntype = \"mirror\"\nreflectance = [1.0, 1.0, "
                     "1.0]\n[[light]]\ntype = \"area\"\nposition = [0.0, 2.0, 0.0]\n"
                     "u = [1.0, 0.0, 0.0]\nv = [0.0, 0.0, 1.0]\nradiance = [1.0, 1.0, 1.0]\n"
                     "[[object]]\ntype = \"quad\"\nmaterial = \"mir\"\nposition = [0.0, 0.1, 0.0]\n"
                     "u = [1.0, 0.0, 0.0]\nv = [0.0, 0.0, -1.0]\n"),
                "mirror");
    std::string all;
    for (const auto& w : oracle->unsupported(mirror))
        all += w + "\n";
    EXPECT_NE(all.find("mirror"), std::string::npos) << all;
    EXPECT_NE(all.find("area light"), std::string::npos) << all;
    // render() refuses what unsupported() names, with the reason.
    Expected<Reference> r = s.draw(mirror);
    ASSERT_FALSE(r.has_value());
    EXPECT_NE(r.error().message.find("cannot draw"), std::string::npos);
}

TEST(OpenglSupport, BadKnobIsBadInputAtItsLine) {
    Scratch s;
    const Scene scene = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@",
                                     "[check.settings.raster]\nshading = \"toon\"\n"));
    Expected<Reference> r = s.draw(scene);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
    EXPECT_GT(r.error().loc.line, 0);
    EXPECT_NE(r.error().message.find("toon"), std::string::npos);
}

// The oracle reads [check.settings.raster] with raster's own declarations (raster_knobs()):
// the same message as the method for a bad value, and raster's word "scene" for samples, which
// the oracle's own copy of the range refused while the method took it.
TEST(OpenglSupport, RasterKnobsAreReadWithRastersDeclarations) {
    Scratch s;
    const Scene bad = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@",
                                   "[check.settings.raster]\nsamples = \"x\"\n"),
                              "bad");
    Expected<Reference> r = s.draw(bad, {}, "bad");
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
    EXPECT_GT(r.error().loc.line, 0);
    EXPECT_EQ(r.error().message,
              "raster knob samples = 'x': expected an integer in 1..256 or 'scene'");
    const Scene word = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@",
                                    "[check.settings.raster]\nsamples = \"scene\"\n"),
                               "word");
    Expected<Reference> w = s.draw(word, {}, "word");
    ASSERT_TRUE(w.has_value()) << w.error().format();
    EXPECT_EQ(w->provenance.samples, word.image.samples);
}

TEST(OpenglCache, SecondDrawIsAHitWithItsAovs) {
    Scratch s;
    // The light casts shadows, so the reference carries a shadow:<light> AOV: its ':' must
    // survive the cache's file names (stored as '@', oracles/common/cache.cpp).
    const Scene scene = s.scene(
        with(with(k_plane_scene, "intensity = [@I@, @I@, @I@]", "intensity = [1.0, 1.0, 1.0]"),
             "@EXTRA@", ""));
    OracleConfig config;
    config.cache_root = s.dir() / "cache";
    Expected<Reference> a = s.draw(scene, config, "a");
    ASSERT_TRUE(a.has_value()) << a.error().format();
    EXPECT_FALSE(a->provenance.cache_hit);
    Expected<Reference> b = s.draw(scene, config, "b");
    ASSERT_TRUE(b.has_value()) << b.error().format();
    EXPECT_TRUE(b->provenance.cache_hit);
    EXPECT_EQ(a->image.data(), b->image.data());
    ASSERT_EQ(b->aovs.size(), a->aovs.size());
    EXPECT_TRUE(std::any_of(b->aovs.begin(), b->aovs.end(),
                            [](const auto& kv) { return kv.first.rfind("shadow:", 0) == 0; }));
    for (const auto& [name, img] : a->aovs)
        EXPECT_EQ(b->aovs.at(name).data(), img.data()) << name;
    EXPECT_EQ(b->provenance.settings.at("GL_VERSION"), a->provenance.settings.at("GL_VERSION"));
}

// ---- the drawing process failing ----------------------------------------------------------

TEST(OpenglFailure, TimeoutIsAToolDiagnostic) {
    // 1 ms is far less than starting a process that loads Mesa and OpenImageIO: the runner
    // kills it, and the oracle reports a tool error (exit code 3), it does not wait or crash.
    Scratch s;
    const Scene scene = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@", ""));
    OracleConfig config;
    config.timeout_seconds = 1e-3;
    Expected<Reference> r = s.draw(scene, config);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::tool);
    EXPECT_EQ(exit_code(r.error().kind), 3);
    EXPECT_NE(r.error().message.find("timed out"), std::string::npos) << r.error().format();
}

TEST(OpenglFailure, MissingHelperIsAClearToolDiagnostic) {
    Scratch s;
    const Scene scene = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@", ""));
    EnvVar env("CROSSLIGHT_GL", (s.dir() / "no-such-crosslight-gl").string());
    Expected<Reference> r = s.draw(scene);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::tool);
    EXPECT_NE(r.error().message.find("CROSSLIGHT_GL"), std::string::npos) << r.error().format();
    EXPECT_NE(r.error().message.find("no-such-crosslight-gl"), std::string::npos);
}

TEST(OpenglFailure, CrashingDriverIsAToolDiagnostic) {
    // A stand-in for a driver that segfaults: a helper that kills itself with SIGSEGV (a real
    // process dying by a real signal; nothing of the oracle is replaced).
    Scratch s;
    const Scene scene = s.scene(with(with(k_plane_scene, "@I@", "1.0"), "@EXTRA@", ""));
    const fs::path crash = s.dir() / "crashing-gl";
    std::ofstream(crash) << "#!/bin/sh\nkill -SEGV $$\n";
    fs::permissions(crash, fs::perms::owner_all);
    EnvVar env("CROSSLIGHT_GL", crash.string());
    Expected<Reference> r = s.draw(scene);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::tool);
    EXPECT_NE(r.error().message.find("signal"), std::string::npos) << r.error().format();
}

// ---- texture filtering -------------------------------------------------------------------

namespace {

constexpr int k_tex_size = 32;

/// A 32 x 32 linear EXR with a smooth colour ramp plus a checker, so that both nearest and
/// linear filtering differ visibly from their neighbours; values in [0.1, 0.9].
Image test_texture() {
    Image t(k_tex_size, k_tex_size, 3);
    for (int y = 0; y < k_tex_size; ++y)
        for (int x = 0; x < k_tex_size; ++x) {
            const float checker = ((x + y) % 2) ? 0.2f : 0.0f;
            t.set_rgb(x, y,
                      Vec3f(0.1f + 0.6f * float(x) / k_tex_size + checker,
                            0.1f + 0.6f * float(y) / k_tex_size, 0.9f - checker));
        }
    return t;
}

/// Orthographic camera, `px` pixels over the quad's side S = 2 m; lambert albedo 1 under a
/// directional light of irradiance pi straight on: L = T (1/pi) pi cos 0 = T (up to float
/// rounding of INV_PI * pi, <= 2 eps, and the product with T, 1 eps).
std::string texture_scene(int px, const std::string& filter) {
    char b[1400];
    std::snprintf(b, sizeof b, R"(format = 1
name = "gl-texture"
[image]
width = %d
height = %d
[camera]
type = "orthographic"
position = [0.0, 0.0, 5.0]
look_at = [0.0, 0.0, 0.0]
up = [0.0, 1.0, 0.0]
height = 2.0
near = 1.0
far = 10.0
[material.tex]
type = "lambert"
albedo = [1.0, 1.0, 1.0]
texture = "tex.exr"
filter = "%s"
[[light]]
type = "directional"
direction = [0.0, 0.0, -1.0]
irradiance = [3.14159265358979324, 3.14159265358979324, 3.14159265358979324]
[[object]]
type = "quad"
material = "tex"
position = [0.0, 0.0, 0.0]
u = [2.0, 0.0, 0.0]
v = [0.0, 2.0, 0.0]
)",
                  px, px, filter.c_str());
    return b;
}

// L = T up to 3 eps (see texture_scene); 8 eps leaves margin for the filter's own weights.
constexpr double k_texture_float_ulps = 8.0;

/// uv of pixel (i, j)'s centre: the quad fills the image exactly, u along +x, v along +y (up).
Vec2 texture_uv(int i, int j, int px) {
    return Vec2((i + 0.5) / px, 1.0 - (j + 0.5) / px);
}

} // namespace

TEST(OpenglTexture, NearestMagnificationPicksTheFileTexel) {
    // 64 pixels over 32 texels: pixel centres sit at 1/4 and 3/4 of a texel, never on a texel
    // boundary. GL_NEAREST returns texel (floor(32 u), floor(32 v)); v = 0 is the file's LAST
    // row (core/image/texture.h), so the file pixel is (floor(32 u), 31 - floor(32 v)).
    Scratch s;
    const Image file = test_texture();
    ASSERT_TRUE(write_image((s.dir() / "tex.exr").string(), file).has_value());
    const Scene scene = s.scene(texture_scene(64, "nearest"));
    Expected<Reference> ref = s.draw(scene);
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    double worst = 0.0;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const Vec2 uv = texture_uv(i, j, 64);
            const Vec3f t = file.rgb(int(std::floor(uv.x * k_tex_size)),
                                     k_tex_size - 1 - int(std::floor(uv.y * k_tex_size)));
            for (int c = 0; c < 3; ++c)
                worst = std::max(worst, std::abs(double(ref->image.rgb(i, j)[c]) - t[c]) /
                                            (k_texture_float_ulps * k_float_eps * t[c]));
        }
    EXPECT_LE(worst, 1.0);
    std::printf("[ measured ] nearest texture: worst error / tolerance = %.3g\n", worst);
    // The same tolerance against a texture lookup shifted by one texel (a flipped or offset uv)
    // must fail.
    double shifted = 0.0;
    for (int j = 0; j < 64; ++j)
        for (int i = 0; i < 64; ++i) {
            const Vec2 uv = texture_uv(i, j, 64);
            const int x = (int(std::floor(uv.x * k_tex_size)) + 1) % k_tex_size;
            const Vec3f t = file.rgb(x, k_tex_size - 1 - int(std::floor(uv.y * k_tex_size)));
            for (int c = 0; c < 3; ++c)
                shifted = std::max(shifted, std::abs(double(ref->image.rgb(i, j)[c]) - t[c]) /
                                                (k_texture_float_ulps * k_float_eps * t[c]));
        }
    EXPECT_GT(shifted, 1.0);
}

TEST(OpenglTexture, BilinearAndTrilinearMatchCoreTexture) {
    // Bilinear, magnified 2x: Texture::sample_bilinear at the pixel centre's uv. Trilinear,
    // minified 4x (8 pixels over 32 texels, orthographic: lambda = log2(4) = 2 exactly): level 2
    // is 8 x 8 and the pixel centres are its texel centres, so the result is the level-2 texel
    // of core/image/texture.h's mip chain (GL builds its own with glGenerateMipmap: on a
    // power-of-two texture both are the 2 x 2 box, so the level is the same).
    // Tolerance: float rounding (8 eps relative) plus the texture's change for a uv error of
    // 32 eps (interpolation, as k_interp_ulps for positions) and, for trilinear, a LOD off by
    // at most 2^-8 (llvmpipe may keep the mip weight in 8 bits): 2^-8 |T(level 2) - T(level 3)|.
    Scratch s;
    ASSERT_TRUE(write_image((s.dir() / "tex.exr").string(), test_texture()).has_value());
    Expected<Texture> tex = Texture::load(s.dir() / "tex.exr");
    ASSERT_TRUE(tex.has_value());
    constexpr double k_mip_weight_resolution = 1.0 / 256.0;
    for (const auto& [px, filter] : {std::pair{64, "bilinear"}, std::pair{8, "trilinear"}}) {
        const Scene scene = s.scene(texture_scene(px, filter), filter);
        Expected<Reference> ref = s.draw(scene, {}, filter);
        ASSERT_TRUE(ref.has_value()) << ref.error().format();
        const bool tri = std::string(filter) == "trilinear";
        double worst = 0.0;
        for (int j = 0; j < px; ++j)
            for (int i = 0; i < px; ++i) {
                const Vec2 uv = texture_uv(i, j, px);
                // level(l) rows are bottom-up (row 0 = v near 0); image row j = 0 is the top.
                const Vec3f t = tri ? tex->level(2).rgb(i, px - 1 - j)
                                    : tex->sample_bilinear(uv, 0, TextureWrap::repeat);
                const double du = k_interp_ulps * k_float_eps;
                double slack = 0.0;
                if (tri) {
                    const Vec3f t3 = tex->sample_bilinear(uv, 3, TextureWrap::repeat);
                    slack = k_mip_weight_resolution *
                            max_component(Vec3(std::abs(t3.x - t.x), std::abs(t3.y - t.y),
                                               std::abs(t3.z - t.z)));
                } else {
                    for (const Vec2 d : {Vec2(du, 0), Vec2(-du, 0), Vec2(0, du), Vec2(0, -du)}) {
                        const Vec3f td = tex->sample_bilinear(uv + d, 0, TextureWrap::repeat);
                        slack = std::max(
                            slack, max_component(Vec3(std::abs(td.x - t.x), std::abs(td.y - t.y),
                                                      std::abs(td.z - t.z))));
                    }
                }
                for (int c = 0; c < 3; ++c)
                    worst =
                        std::max(worst, std::abs(double(ref->image.rgb(i, j)[c]) - t[c]) /
                                            (k_texture_float_ulps * k_float_eps * t[c] + slack));
            }
        EXPECT_LE(worst, 1.0) << filter;
        std::printf("[ measured ] %s texture: worst error / tolerance = %.3g\n", filter, worst);
    }
}

// Issue 14: GL builds its own mipmaps (glGenerateMipmap from level 0), no longer ours. On a
// power-of-two texture both are the 2 x 2 box (the test above: level 2 exact); on a 30 x 30
// texture level 2 (7 x 7 from 15 x 15) is where the definitions can part: ours weights each
// finer texel by its exact overlap (core/image/texture.h), Mesa filters its own way. Measured
// here and printed, the figure oracles/CONVENTIONS.md cites; 7 pixels over 30 texels
// (orthographic, lambda = log2(30 / 7) = 2.1: levels 2 and 3). 7 x 7 pixels: one cheap draw.
TEST(OpenglTexture, NonPowerOfTwoMipmapsAreGlsOwn) {
    Scratch s;
    constexpr int k_side = 30, k_px = 7;
    Image t(k_side, k_side, 3);
    for (int y = 0; y < k_side; ++y)
        for (int x = 0; x < k_side; ++x)
            t.set_rgb(x, y,
                      Vec3f(((x + y) % 2) ? 0.9f : 0.1f, float(x) / k_side, float(y) / k_side));
    ASSERT_TRUE(write_image((s.dir() / "tex.exr").string(), t).has_value());
    Expected<Texture> tex = Texture::load(s.dir() / "tex.exr");
    ASSERT_TRUE(tex.has_value());
    const Scene scene = s.scene(texture_scene(k_px, "trilinear"), "npot");
    Expected<Reference> ref = s.draw(scene, {}, "npot");
    ASSERT_TRUE(ref.has_value()) << ref.error().format();
    double worst = 0.0, sum = 0.0;
    for (int j = 0; j < k_px; ++j)
        for (int i = 0; i < k_px; ++i) {
            const Vec3f ours =
                tex->sample(texture_uv(i, j, k_px), Vec2(1.0 / k_px, 0), Vec2(0, 1.0 / k_px),
                            TextureFilter::trilinear, TextureWrap::repeat);
            for (int c = 0; c < 3; ++c) {
                const double d = std::abs(double(ref->image.rgb(i, j)[c]) - ours[c]);
                worst = std::max(worst, d);
                sum += d;
            }
        }
    std::printf("[ measured ] 30 x 30 trilinear at lambda 2.1: GL's mipmaps vs ours: worst |d| "
                "%.3g, mean %.3g\n",
                worst, sum / (3.0 * k_px * k_px));
    // Both average the same texels (a checker of 0.1 / 0.9 around 0.5): far from a wrong level
    // (0.4 off) or a flipped texture, whatever the weights.
    EXPECT_LT(worst, 0.1);
}
