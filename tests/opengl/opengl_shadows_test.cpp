// Shadows of the opengl oracle (issue 6) with the real crosslight-gl on Mesa llvmpipe: depth-
// texture shadow maps (directional, spot, point light on a cube map, GL's hardware compare as a
// variant), stencil shadow volumes (z-fail with the camera inside a volume, z-pass failing
// there, the 8-bit wrap limit) and planar projection shadows, each against a ray-cast shadow
// mask computed here in double, and against the raster method (the twin, core/raster).
//
// The ray-cast expectation: the camera ray of each pixel centre (scenes/FORMAT.md's camera) hits
// the tessellated scene (Moller-Trumbore in double); the point is shadowed iff the segment to
// the light hits a triangle. A pixel counts as a mismatch when the GL shadow AOV says otherwise,
// except in a band where the expected value is itself ambiguous at the technique's resolution:
//   maps:           the ray-cast answer changes within 2 map texels of the point (one texel of
//                   nearest-texel quantisation, ~0.7 texel from the texel centre's ray, plus the
//                   slope bias of one texel of depth slope, which moves an edge by <= 1 texel);
//   volumes/planar: the answer changes within the pixel (its corners): the volume's or polygon's
//                   edge crosses the pixel and GL's fixed-point rasterisation decides it;
//   and every pixel whose centre lies within 0.05 pixel of an object's silhouette (GL snaps
//   vertices to 1/256 pixel and interpolates in float; the ray uses the exact double geometry).
// Outside the band the count must be 0; the failure tests show the same measure catching a
// moved light, z-pass inside a volume and 256 overlapping volumes.

#include "core/raster/raster.h"
#include "core/scene/loader.h"
#include "core/scene/tessellate.h"
#include "core/shadows/light_space.h"
#include "oracles/opengl/opengl.h"
#include "tests/opengl/gl_test_support.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <optional>
#include <string>
#include <unistd.h>

namespace fs = std::filesystem;
using namespace cl;

namespace {

using gltest::Scratch;
using gltest::with;

// ---- the ray-cast reference ------------------------------------------------------------------

struct Ray {
    Vec3 o, d;
};

/// The camera ray through image point (px, py) (pixel units, row 0 at the top), from the
/// format's words: look-at frame, full vertical fov.
Ray camera_ray(const Scene& s, double px, double py) {
    const Camera& c = s.camera;
    const Vec3 fwd = normalize(c.look_at - c.position);
    const Vec3 right = normalize(cross(fwd, c.up));
    const Vec3 up = cross(right, fwd);
    const double W = s.image.width, H = s.image.height;
    const double sx = 2.0 * px / W - 1.0, sy = 1.0 - 2.0 * py / H;
    const double t = std::tan(0.5 * c.fov * std::numbers::pi / 180.0);
    return {c.position, normalize(fwd + right * (sx * t * W / H) + up * (sy * t))};
}

struct Tri {
    Vec3 a, b, c;
    int object;
};

// A shadow ray starts this far along its unit direction: the hit point is exact to ~1e-15 m in
// these metre-sized scenes, so 1e-9 m leaves its own triangle without skipping any occluder
// (the nearest occluder is centimetres away).
constexpr double k_shadow_ray_start = 1e-9;

struct RayScene {
    std::vector<Tri> tris;
    explicit RayScene(const Scene& s) {
        for (size_t o = 0; o < s.objects.size(); ++o) {
            Expected<TriangleMesh> m = tessellate(s.objects[o]);
            EXPECT_TRUE(m.has_value());
            if (!m) continue;
            for (size_t t = 0; t < m->triangle_count(); ++t)
                tris.push_back({Vec3(m->positions[m->indices[3 * t]]),
                                Vec3(m->positions[m->indices[3 * t + 1]]),
                                Vec3(m->positions[m->indices[3 * t + 2]]), int(o)});
        }
    }
    /// Moller & Trumbore 1997, both sides: the ray parameter of the hit, or nothing.
    static std::optional<double> hit(const Tri& t, const Ray& r) {
        const Vec3 e1 = t.b - t.a, e2 = t.c - t.a, pv = cross(r.d, e2);
        const double det = dot(e1, pv);
        if (det == 0.0) return std::nullopt;
        const Vec3 tv = r.o - t.a;
        const double u = dot(tv, pv) / det;
        if (u < 0 || u > 1) return std::nullopt;
        const Vec3 qv = cross(tv, e1);
        const double v = dot(r.d, qv) / det;
        if (v < 0 || u + v > 1) return std::nullopt;
        return dot(e2, qv) / det;
    }
    struct Hit {
        double t = 0;
        int object = -1;
        Vec3 ng; ///< unit geometric normal of the hit triangle, turned toward the ray's origin
    };
    Hit closest(const Ray& r) const {
        Hit best{1e300, -1, {}};
        const Tri* nearest = nullptr;
        for (const Tri& t : tris)
            if (auto s = hit(t, r); s && *s > 0 && *s < best.t) {
                best = {*s, t.object, {}};
                nearest = &t;
            }
        if (nearest) {
            best.ng = normalize(cross(nearest->b - nearest->a, nearest->c - nearest->a));
            if (dot(best.ng, r.d) > 0) best.ng = -best.ng;
        }
        return best;
    }
    /// A shadow ray's way from p: the unit direction toward the light and the distance to it
    /// (directional: toward -direction, unbounded).
    static std::pair<Vec3, double> toward(const Vec3& p, const Light& light) {
        if (const auto* d = std::get_if<DirectionalLight>(&light.shape))
            return {-normalize(d->direction), 1e300};
        const Vec3 pos = std::holds_alternative<PointLight>(light.shape)
                             ? std::get<PointLight>(light.shape).position
                             : std::get<SpotLight>(light.shape).position;
        const double reach = length(pos - p);
        return {(pos - p) / reach, reach};
    }
    /// shadow_pass.h "Facing": a surface turned away from the light (geometric normal ng
    /// toward the viewer, dot(ng, wi) <= 0) is its own occluder, V = 0 for every technique.
    static bool turned_away(const Vec3& p, const Vec3& ng, const Light& light) {
        return !(dot(ng, toward(p, light).first) > 0);
    }
    /// Is the segment p -> light blocked (directional: toward -direction, unbounded)? With
    /// `ignore` >= 0, that object's triangles do not count.
    bool shadowed(const Vec3& p, const Light& light, int ignore = -1) const {
        return blockers(p, light, ignore, true) > 0;
    }
    /// How many triangles block the segment (all of them, or stop at the first).
    int blockers(const Vec3& p, const Light& light, int ignore = -1, bool first = false) const {
        const auto [to, reach] = toward(p, light);
        const Ray r{p + to * k_shadow_ray_start, to};
        int n = 0;
        for (const Tri& t : tris)
            if (t.object != ignore)
                if (auto s = hit(t, r); s && *s > 0 && *s < reach - k_shadow_ray_start) {
                    ++n;
                    if (first) return n;
                }
        return n;
    }
};

double aov(const Reference& r, const std::string& name, int i, int j) {
    return r.aovs.at(name).at(i, j, 0);
}

struct MaskCheck {
    int pixels = 0;     ///< covered pixels compared
    int band = 0;       ///< pixels in the ambiguity band (not compared)
    int mismatches = 0; ///< outside the band, GL != ray cast
    int shadowed = 0;   ///< expected shadowed pixels outside the band
    std::string where;  ///< the first few mismatches
};

enum class Band { map_texels, pixel };

/// The GL shadow AOV of light 0 (named "key") against the ray cast (see the file comment).
/// With stencil_modulo > 0 the expectation is an 8-bit stencil's: shadowed iff the number of
/// blocking triangles (= overlapping per-triangle volumes) is not 0 modulo it.
MaskCheck check_mask(const Scene& s, const Reference& ref, Band band, bool receivers_quads = false,
                     int stencil_modulo = 0) {
    const RayScene rs(s);
    const Light& light = s.lights[0];
    std::optional<shadows::LightView> view;
    if (band == Band::map_texels) {
        std::vector<TriangleMesh> meshes;
        for (const Object& o : s.objects)
            meshes.push_back(*tessellate(o));
        view = *shadows::light_view_for(light, shadows::bounds_of(meshes));
    }
    int map_size = 2048;
    if (auto m = s.check.settings.find("raster"); m != s.check.settings.end())
        if (auto k = m->second.find("map_size"); k != m->second.end())
            map_size = std::stoi(k->second.text);
    // The map band: 2 texels (file comment), in world units at the point's light depth.
    constexpr double k_band_texels = 2.0;
    // The silhouette band: 0.05 pixel (file comment).
    constexpr double k_silhouette_pixels = 0.05;
    MaskCheck out;
    for (int j = 0; j < s.image.height; ++j)
        for (int i = 0; i < s.image.width; ++i) {
            const Ray r = camera_ray(s, i + 0.5, j + 0.5);
            const RayScene::Hit h = rs.closest(r);
            if (h.object < 0) continue;
            ++out.pixels;
            const Vec3 p = r.o + r.d * h.t;
            // Planar shadows fall only on quads (shadow_pass.h): elsewhere V = 1, except where
            // the surface is turned away from the light (its own occluder, V = 0).
            auto expected_at = [&](const Ray& ray, const RayScene::Hit& hit) {
                const Vec3 q = ray.o + ray.d * hit.t;
                if (stencil_modulo > 0) return rs.blockers(q, light) % stencil_modulo != 0;
                if (receivers_quads &&
                    !std::holds_alternative<Quad>(s.objects[size_t(hit.object)].shape))
                    return RayScene::turned_away(q, hit.ng, light);
                return rs.shadowed(q, light);
            };
            const bool expected = expected_at(r, h);
            bool ambiguous = false;
            for (int k = 0; k < 4 && !ambiguous; ++k) {
                const double dx = (k & 1 ? 1 : -1) * k_silhouette_pixels,
                             dy = (k & 2 ? 1 : -1) * k_silhouette_pixels;
                ambiguous =
                    rs.closest(camera_ray(s, i + 0.5 + dx, j + 0.5 + dy)).object != h.object;
            }
            if (!ambiguous && band == Band::pixel)
                for (int k = 0; k < 4 && !ambiguous; ++k) {
                    const Ray c = camera_ray(s, i + (k & 1), j + (k >> 1));
                    const RayScene::Hit hc = rs.closest(c);
                    ambiguous = hc.object < 0 || expected_at(c, hc) != expected;
                }
            if (!ambiguous && band == Band::map_texels) {
                // Moved across the light's view by up to 2 texels, the point leaves its own
                // surface, so its own object is left out there: the box shadows itself only on
                // faces turned away from the light (convex), never by a texel's shift.
                const shadows::ShadowCoord c = shadows::light_space_coord(*view, p, map_size);
                const shadows::LightFace& f = view->faces[size_t(c.face)];
                const double w =
                    k_band_texels * shadows::texel_world_size(f, std::max(c.depth, 0.0), map_size);
                const bool by_others = rs.shadowed(p, light, h.object);
                for (int k = 0; k < 8 && !ambiguous; ++k) {
                    const double a = std::cos(k * std::numbers::pi / 4),
                                 b = std::sin(k * std::numbers::pi / 4);
                    ambiguous = rs.shadowed(p + f.right * (w * a) + f.up * (w * b), light,
                                            h.object) != by_others;
                }
            }
            if (ambiguous) {
                ++out.band;
                continue;
            }
            out.shadowed += expected ? 1 : 0;
            const bool gl_shadowed = aov(ref, "shadow:key", i, j) < 0.5;
            if (gl_shadowed != expected) {
                ++out.mismatches;
                if (out.mismatches <= 5)
                    out.where +=
                        fmt::format(" ({}, {}) expected {}", i, j, expected ? "shadow" : "lit");
            }
        }
    return out;
}

/// The raster method's render of the same scene with the scene's raster knobs.
Expected<RenderResult> raster_render(const Scene& s) {
    Options o;
    if (auto m = s.check.settings.find("raster"); m != s.check.settings.end()) o.values = m->second;
    return make_raster_method()->render(s, o);
}

/// Pixels where GL's and raster's shadow AOVs differ by more than half (the masks are 0/1 for
/// nearest lookups, stencils and planar masks).
int twin_mismatches(const Scene& scene, const Reference& gl, const RenderResult& rs) {
    const RayScene ray_scene(scene);
    const Image& a = gl.aovs.at("shadow:key");
    const Image& b = rs.aovs.at("shadow:key");
    int n = 0;
    for (int j = 0; j < a.height(); ++j)
        for (int i = 0; i < a.width(); ++i)
            if (std::abs(a.at(i, j, 0) - b.at(i, j, 0)) > 0.5) {
                if (++n <= 8)
                    std::printf(
                        "  twin differs at (%d, %d) on object %d: gl V %g (red %g), raster V %g "
                        "(red %g)\n",
                        i, j, ray_scene.closest(camera_ray(scene, i + 0.5, j + 0.5)).object,
                        a.at(i, j, 0), gl.image.rgb(i, j).x, b.at(i, j, 0), rs.image.rgb(i, j).x);
            }
    return n;
}

// ---- scenes --------------------------------------------------------------------------------

// A unit box on an 8 m floor, camera above and in front. @LIGHT@ is the one light ("key"),
// @KNOBS@ the [check.settings.raster] table.
const char* k_box_scene = R"(format = 1
name = "gl-box-shadow"
[image]
width = 40
height = 30
[camera]
type = "perspective"
position = [0.0, 3.5, 4.5]
look_at = [0.0, 0.3, 0.0]
up = [0.0, 1.0, 0.0]
fov = 50.0
near = 0.1
far = 30.0
[material.m]
type = "lambert"
albedo = [0.6, 0.6, 0.6]
[[light]]
name = "key"
@LIGHT@
[[object]]
type = "quad"
material = "m"
position = [0.0, 0.0, 0.0]
u = [8.0, 0.0, 0.0]
v = [0.0, 0.0, -8.0]
[[object]]
type = "box"
material = "m"
min = [-0.5, 0.0, -0.5]
max = [0.5, 1.0, 0.5]
[check.settings.raster]
@KNOBS@
)";

// From behind-left, so the shadows fall toward the camera and the box's front face is unlit.
const char* k_directional = "type = \"directional\"\ndirection = [0.3, -1.0, 0.5]\n"
                            "irradiance = [3.0, 3.0, 3.0]";
const char* k_spot = "type = \"spot\"\nposition = [-1.0, 3.0, -1.5]\n"
                     "direction = [0.4, -1.0, 0.7]\ncone = 50.0\nblend = 0.2\n"
                     "intensity = [20.0, 20.0, 20.0]";
const char* k_point = "type = \"point\"\nposition = [-0.8, 2.2, -1.0]\n"
                      "intensity = [10.0, 10.0, 10.0]";
const char* k_point_moved = "type = \"point\"\nposition = [-0.2, 2.2, -1.0]\n"
                            "intensity = [10.0, 10.0, 10.0]";

std::string box_scene(const char* light, const std::string& knobs) {
    return with(with(k_box_scene, "@LIGHT@", light), "@KNOBS@", knobs);
}

void expect_mask_matches(const Scratch& s, const char* light, const std::string& knobs,
                         const char* what, Band band = Band::map_texels, bool quads = false) {
    const Scene scene = s.scene(box_scene(light, knobs), what);
    Expected<Reference> r = s.draw(scene, what);
    ASSERT_TRUE(r.has_value()) << r.error().format();
    ASSERT_TRUE(r->aovs.count("shadow:key")) << "the shadow AOV is named after the light";
    const MaskCheck c = check_mask(scene, *r, band, quads);
    std::printf("[%s] %d pixels, %d in the band, %d shadowed, %d mismatches vs ray cast\n", what,
                c.pixels, c.band, c.shadowed, c.mismatches);
    EXPECT_GT(c.shadowed, 20) << what << ": the scene must actually show a shadow";
    EXPECT_EQ(c.mismatches, 0) << what << ":" << c.where;
    // The twin must draw every scene GL draws: a refusal is a failure, not a skipped check.
    Expected<RenderResult> rr = raster_render(scene);
    ASSERT_TRUE(rr.has_value()) << what << ": raster could not render: " << rr.error().format();
    const int n = twin_mismatches(scene, *r, *rr);
    std::printf("[%s] %d pixels differ from raster's shadow AOV\n", what, n);
    // The twin: raster interpolates p in double, GL in float (~1e-7 relative), so a pixel
    // whose lookup sits within that of a texel edge or of the biased compare can flip;
    // measured 0 on these scenes, and 1% of the pixels bounds the edge pixels it could be.
    EXPECT_LE(n, scene.image.width * scene.image.height / 100) << what;
}

// ---- shadow maps -------------------------------------------------------------------------

TEST(OpenglShadowMap, DirectionalLightMatchesRayCast) {
    Scratch s;
    expect_mask_matches(s, k_directional, "map_size = 256", "directional");
}

TEST(OpenglShadowMap, SpotLightMatchesRayCast) {
    Scratch s;
    expect_mask_matches(s, k_spot, "map_size = 256", "spot");
}

TEST(OpenglShadowMap, PointLightCubeMapMatchesRayCast) {
    Scratch s;
    expect_mask_matches(s, k_point, "map_size = 128\npcf = 3", "point-cube-pcf3");
}

TEST(OpenglShadowMap, MovedLightFailsTheMask) {
    // The same checks against the light at its place, drawn with the light 0.6 m off: the
    // shadow moves by ~30 cm on the floor, many texels and pixels, so both the ray-cast mask
    // (band of 2 texels) and the twin bound (1% of the pixels) must fail.
    Scratch s;
    const Scene truth = s.scene(box_scene(k_point, "map_size = 128"), "truth");
    const Scene moved = s.scene(box_scene(k_point_moved, "map_size = 128"), "moved");
    Expected<Reference> r = s.draw(moved);
    ASSERT_TRUE(r.has_value()) << r.error().format();
    const MaskCheck c = check_mask(truth, *r, Band::map_texels);
    std::printf("[moved light] %d mismatches vs the true light's ray cast\n", c.mismatches);
    EXPECT_GT(c.mismatches, 5);
    Expected<RenderResult> rr = raster_render(truth);
    ASSERT_TRUE(rr.has_value()) << "raster could not render: " << rr.error().format();
    const int n = twin_mismatches(truth, *r, *rr);
    std::printf("[moved light] %d pixels differ from raster's true-light AOV\n", n);
    EXPECT_GT(n, truth.image.width * truth.image.height / 100);
}

TEST(OpenglShadowMap, HardwareCompareIsBilinearPcf) {
    // GL_COMPARE_REF_TO_TEXTURE + GL_LINEAR: 2x2 bilinear PCF, fractional V only along the
    // shadow's edges, and the 0/1 mask (V < 0.5) as the ray cast elsewhere.
    Scratch s;
    const std::string text = box_scene(k_spot, "map_size = 256") +
                             "[check.settings.opengl]\nshadow_lookup = \"hardware\"\n";
    const Scene scene = s.scene(text);
    Expected<Reference> r = s.draw(scene);
    ASSERT_TRUE(r.has_value()) << r.error().format();
    const MaskCheck c = check_mask(scene, *r, Band::map_texels);
    int fractional = 0;
    const Image& v = r->aovs.at("shadow:key");
    for (int j = 0; j < v.height(); ++j)
        for (int i = 0; i < v.width(); ++i)
            fractional += v.at(i, j, 0) > 0 && v.at(i, j, 0) < 1 ? 1 : 0;
    std::printf("[hardware] %d mismatches vs ray cast, %d fractional pixels, %d in the band\n",
                c.mismatches, fractional, c.band);
    EXPECT_EQ(c.mismatches, 0) << c.where;
    EXPECT_GT(fractional, 0) << "GL_LINEAR compare filters the edge";
    EXPECT_LE(fractional, c.band) << "fractional V only where the edge is";
}

// ---- stencil shadow volumes ----------------------------------------------------------------

// SV-1: cube [-1, 1]^3, point light (0, 10, 0), floor y = -3, the eye at (0, -2, 0) below the
// cube, inside its shadow volume, looking down (fov 120: the shadow, |x|, |z| < 13/11, and the
// lit floor around it).
const char* k_inside_scene = R"(format = 1
name = "gl-volume-inside"
[image]
width = 32
height = 32
[camera]
type = "perspective"
position = [0.0, -2.0, 0.0]
look_at = [0.0, -3.0, 0.0]
up = [0.0, 0.0, -1.0]
fov = 120.0
near = 0.1
far = 50.0
[material.m]
type = "lambert"
albedo = [0.6, 0.6, 0.6]
[[light]]
name = "key"
type = "point"
position = [0.0, 10.0, 0.0]
intensity = [100.0, 100.0, 100.0]
[[object]]
type = "quad"
material = "m"
position = [0.0, -3.0, 0.0]
u = [20.0, 0.0, 0.0]
v = [0.0, 0.0, -20.0]
[[object]]
type = "box"
material = "m"
min = [-1.0, -1.0, -1.0]
max = [1.0, 1.0, 1.0]
[check.settings.raster]
shadows = "volume"
volume_mode = "@MODE@"
)";

TEST(OpenglShadowVolume, ZFailWithTheEyeInsideMatchesRayCast) {
    Scratch s;
    const Scene scene = s.scene(with(k_inside_scene, "@MODE@", "zfail"));
    Expected<Reference> r = s.draw(scene);
    ASSERT_TRUE(r.has_value()) << r.error().format();
    const MaskCheck c = check_mask(scene, *r, Band::pixel);
    std::printf("[zfail inside] %d pixels, %d band, %d shadowed, %d mismatches\n", c.pixels, c.band,
                c.shadowed, c.mismatches);
    EXPECT_GT(c.shadowed, 50);
    EXPECT_GT(c.pixels - c.band - c.shadowed, 50) << "lit floor in view too";
    EXPECT_EQ(c.mismatches, 0) << c.where;
    Expected<RenderResult> rr = raster_render(scene);
    ASSERT_TRUE(rr.has_value()) << "raster could not render: " << rr.error().format();
    const int n = twin_mismatches(scene, *r, *rr);
    std::printf("[zfail inside] %d pixels differ from raster\n", n);
    // Stencil edges: GL and raster rasterise the same volume triangles with the same
    // fixed-point rule, from float (GL) and double (raster) clip coordinates: edge pixels
    // can flip, at most 1% of the image.
    EXPECT_LE(n, scene.image.width * scene.image.height / 100);
}

TEST(OpenglShadowVolume, ZPassWithTheEyeInsideFailsAsDocumented) {
    // SV-1's naive failure: z-pass misses the faces behind the eye, so the image is inverted.
    Scratch s;
    const Scene scene = s.scene(with(k_inside_scene, "@MODE@", "zpass"));
    Expected<Reference> r = s.draw(scene);
    ASSERT_TRUE(r.has_value()) << r.error().format();
    const MaskCheck c = check_mask(scene, *r, Band::pixel);
    std::printf("[zpass inside] %d mismatches of %d compared\n", c.mismatches, c.pixels - c.band);
    EXPECT_GT(c.mismatches, (c.pixels - c.band) / 2) << "inverted: most pixels wrong";
}

TEST(OpenglShadowVolume, ZPassAndZFailAgreeWithTheEyeOutside) {
    Scratch s;
    for (const char* mode : {"zfail", "zpass"}) {
        const Scene scene = s.scene(
            box_scene(k_point, std::string("shadows = \"volume\"\nvolume_mode = \"") + mode + "\""),
            mode);
        Expected<Reference> r = s.draw(scene, mode);
        ASSERT_TRUE(r.has_value()) << r.error().format();
        const MaskCheck c = check_mask(scene, *r, Band::pixel);
        std::printf("[%s outside] %d pixels, %d band, %d shadowed, %d mismatches\n", mode, c.pixels,
                    c.band, c.shadowed, c.mismatches);
        EXPECT_GT(c.shadowed, 20);
        EXPECT_EQ(c.mismatches, 0) << mode << c.where;
    }
}

// ---- planar --------------------------------------------------------------------------------

TEST(OpenglPlanarShadow, BoxOnTheFloorMatchesRayCast) {
    Scratch s;
    // The box is no receiver, but its faces turned away from the light are their own occluders
    // (shadow_pass.h "Facing": V = 0 for every technique). GL used to skip that rule for the
    // stencil masks and gave V = 1 on the box's front face, where raster gives 0: 30 pixels of
    // twin mismatch, and the ray cast expected V = 1 there too; both now follow the rule.
    expect_mask_matches(s, k_spot, "shadows = \"planar\"", "planar", Band::pixel, true);
}

// ---- support -------------------------------------------------------------------------------

TEST(OpenglShadowSupport, BadShadowKnobsAreBadInput) {
    Scratch s;
    const Scene scene = s.scene(box_scene(k_spot, "volume_mode = \"zmaybe\""));
    Expected<Reference> r = s.draw(scene);
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
    EXPECT_NE(r.error().message.find("zmaybe"), std::string::npos) << r.error().message;
    const auto oracle = make_opengl_oracle({});
    std::map<std::string, SettingValue> bad{{"shadow_lookup", {"magic", {}}}};
    EXPECT_FALSE(static_cast<bool>(oracle->check_settings(bad)));
    std::map<std::string, SettingValue> good{{"shadow_lookup", {"hardware", {}}}};
    EXPECT_TRUE(static_cast<bool>(oracle->check_settings(good)));
    // Nine shadow-casting lights: more than the two RGBA32F shadow targets hold.
    std::string nine = box_scene(k_spot, "");
    for (int i = 0; i < 8; ++i)
        nine += fmt::format("[[light]]\ntype = \"point\"\nposition = [{}.0, 3.0, 0.0]\n"
                            "intensity = [1.0, 1.0, 1.0]\n",
                            i);
    const auto why = oracle->unsupported(s.scene(nine, "nine"));
    ASSERT_EQ(why.size(), 1u);
    EXPECT_NE(why[0].find("shadow slots"), std::string::npos) << why[0];
    // PCSS needs an area light; GL refuses both, and names PCSS.
    const std::string area =
        box_scene(k_spot, "soft = \"pcss\"") +
        "[[light]]\ntype = \"area\"\nposition = [0.0, 3.0, 0.0]\n"
        "u = [0.5, 0.0, 0.0]\nv = [0.0, 0.0, 0.5]\nradiance = [1.0, 1.0, 1.0]\n";
    std::string reasons;
    for (const std::string& w : oracle->unsupported(s.scene(area, "area")))
        reasons += w + "\n";
    EXPECT_NE(reasons.find("pcss"), std::string::npos) << reasons;
    EXPECT_NE(reasons.find("area light"), std::string::npos) << reasons;
    // shadows = none: nothing is shadowed, so neither are there shadow AOVs (as raster).
    EXPECT_TRUE(
        oracle->unsupported(s.scene(box_scene(k_spot, "shadows = \"none\""), "none")).empty());
}

} // namespace

namespace {

TEST(OpenglShadowTwin, EveryShadingModeAndBiasModelShadowsLikeRaster) {
    // Phong with the default slope bias is covered above; here flat and gouraud (per triangle /
    // vertex colours, V per fragment: shadow_pass.h) and the other bias models, box PCF of 2,
    // and 2x2 supersampling (V per sample, the AOV their box average).
    Scratch s;
    const char* cases[][2] = {{"flat", "bias = \"normal\"\npcf = 4"},
                              {"gouraud", "bias = \"receiver\"\npcf = 2"},
                              {"phong", "bias = \"constant\"\nsamples = 4"}};
    for (const auto& [mode, knobs] : cases) {
        const Scene scene = s.scene(
            box_scene(k_spot, std::string("map_size = 256\nshading = \"") + mode + "\"\n" + knobs),
            mode);
        Expected<Reference> r = s.draw(scene, mode);
        ASSERT_TRUE(r.has_value()) << r.error().format();
        Expected<RenderResult> rr = raster_render(scene);
        if (!rr) { // the twin must draw it: a failure, not a skipped check
            ADD_FAILURE() << mode << ": raster could not render: " << rr.error().format();
            continue;
        }
        const int n = twin_mismatches(scene, *r, *rr);
        double worst = 0, worst_v = 0;
        const Image &va = r->aovs.at("shadow:key"), &vb = rr->aovs.at("shadow:key");
        for (int j = 0; j < scene.image.height; ++j)
            for (int i = 0; i < scene.image.width; ++i) {
                const Vec3f a = r->image.rgb(i, j), b = rr->image.rgb(i, j);
                if (b.x > 0) worst = std::max(worst, std::abs(double(a.x) - b.x) / b.x);
                worst_v = std::max(worst_v, std::abs(double(va.at(i, j, 0)) - vb.at(i, j, 0)));
            }
        std::printf("[%s, %s] %d shadow pixels differ from raster (worst |dV| %.3g); colour "
                    "worst relative difference %.3g\n",
                    mode, knobs, n, worst_v, worst);
        // As in expect_mask_matches: float vs double p can flip an edge pixel, at most 1%.
        EXPECT_LE(n, scene.image.width * scene.image.height / 100) << mode;
    }
}

} // namespace

namespace {

// SV-4: n stacked copies of one triangle (an open mesh: one closed volume per triangle) under a
// point light; the floor beneath all of them is inside n volumes. 8-bit INCR_WRAP counts n mod
// 256: 255 shadows, 256 wraps to 0 and is drawn lit (the documented limit).
std::string stack_scene(const Scratch& s, int n) {
    const fs::path obj = s.dir() / fmt::format("stack{}.obj", n);
    std::ofstream f(obj);
    for (int i = 0; i < n; ++i) {
        // 2 mm apart: every copy distinct, all within 0.52 m of height.
        const double y = 1.0 + 0.002 * i;
        f << fmt::format("v -0.6 {0} 0.6\nv 0.6 {0} 0.6\nv 0.0 {0} -0.6\n", y);
    }
    for (int i = 0; i < n; ++i)
        f << fmt::format("f {} {} {}\n", 3 * i + 1, 3 * i + 2, 3 * i + 3);
    return with(with(k_box_scene, "@LIGHT@",
                     "type = \"point\"\nposition = [0.0, 5.0, 0.0]\nintensity = [20.0, 20.0, "
                     "20.0]"),
                "@KNOBS@", "shadows = \"volume\"") +
           fmt::format("[[object]]\ntype = \"mesh\"\nmaterial = \"m\"\nfile = \"{}\"\n",
                       obj.filename().string());
}

TEST(OpenglShadowVolume, EightBitWrapShadows255VolumesAndLosesThe256th) {
    Scratch s;
    for (const int n : {255, 256}) {
        std::string text = stack_scene(s, n);
        // Only the floor and the stack: the box is moved far out of the way.
        text = with(text, "min = [-0.5, 0.0, -0.5]", "min = [20.0, 0.0, 20.0]");
        text = with(text, "max = [0.5, 1.0, 0.5]", "max = [20.5, 1.0, 20.5]");
        const Scene scene = s.scene(text, fmt::format("stack{}", n));
        Expected<Reference> r = s.draw(scene, fmt::format("w{}", n));
        ASSERT_TRUE(r.has_value()) << r.error().format();
        const MaskCheck c = check_mask(scene, *r, Band::pixel);
        // The 8-bit model: count mod 256 != 0 (shadow_volume.h stencil_after, SV-4).
        const MaskCheck wrap = check_mask(scene, *r, Band::pixel, false, 256);
        std::printf("[%d volumes] %d pixels, %d band, %d shadowed, %d mismatches vs ray cast, %d "
                    "vs the mod-256 count\n",
                    n, c.pixels, c.band, c.shadowed, c.mismatches, wrap.mismatches);
        EXPECT_GT(c.shadowed, 20);
        EXPECT_EQ(wrap.mismatches, 0) << wrap.where;
        if (n == 255)
            EXPECT_EQ(c.mismatches, 0) << c.where;
        else
            EXPECT_GT(c.mismatches, 5) << "256 volumes wrap to 0: lit where the ray cast shadows";
    }
}

} // namespace
