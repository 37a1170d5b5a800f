// The raster method with shadows (core/raster/shadow_pass.h): the whole method, knobs through
// Options as the CLI passes them, against the ray tracer's exact shadow rays. Both methods write
// the AOV "shadow:<light>" (1 lit, 0 shadowed; 0 where nothing is visible), so the mask of each
// technique is compared pixel by pixel on the scenes of scenes/shadows.

#include "core/base/parallel.h"
#include "core/raster/raster.h"
#include "core/raster/shadow_pass.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"
#include "core/scene/tessellate.h"
#include "core/shadows/shadow_volume.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <string>

using namespace cl;

namespace {

// A pixel's mask differs when the two visibilities are on different sides of 1/2 (one sample
// per pixel: they are 0 or 1, or a PCF fraction on the raster side).
constexpr double k_mask_threshold = 0.5;

Scene load(const std::string& file) {
    Expected<Scene> s = load_scene(std::filesystem::path(CL_SOURCE_DIR) / "scenes/shadows" / file);
    EXPECT_TRUE(s.has_value()) << (s ? "" : s.error().format());
    return s ? *s : Scene{};
}

Options knobs(const std::map<std::string, std::string>& kv) {
    Options o;
    for (const auto& [k, v] : kv)
        o.values[k] = SettingValue{v, SourceLoc{"--set", 1, 1}};
    return o;
}

/// The scene's own [check.settings.raster], overridden by `extra`.
Options scene_knobs(const Scene& s, const std::map<std::string, std::string>& extra = {}) {
    std::map<std::string, std::string> kv;
    if (auto m = s.check.settings.find("raster"); m != s.check.settings.end())
        for (const auto& [k, v] : m->second)
            kv[k] = v.text;
    for (const auto& [k, v] : extra)
        kv[k] = v;
    return knobs(kv);
}

const RenderResult& raytraced(const std::string& file) {
    static std::map<std::string, RenderResult> cache;
    auto it = cache.find(file);
    if (it != cache.end()) return it->second;
    Expected<RenderResult> r = make_raytrace_method()->render(load(file), Options{});
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return cache.emplace(file, r ? std::move(*r) : RenderResult{}).first->second;
}

const RenderResult& raytraced_with(const Scene& s, const std::string& file) {
    static std::map<std::string, RenderResult> cache;
    auto it = cache.find(file);
    if (it != cache.end()) return it->second;
    Options o;
    if (auto m = s.check.settings.find("raytrace"); m != s.check.settings.end())
        for (const auto& [k, v] : m->second)
            o.values[k] = v;
    Expected<RenderResult> r = make_raytrace_method()->render(s, o);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return cache.emplace(file, r ? std::move(*r) : RenderResult{}).first->second;
}

RenderResult rastered(const Scene& s, const Options& o) {
    Expected<RenderResult> r = make_raster_method()->render(s, o);
    EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().format());
    return r ? std::move(*r) : RenderResult{};
}

struct Mismatch {
    int pixels = 0, shadowed = 0, mismatches = 0;
};

/// Pixels covered in both images whose masks differ.
Mismatch compare(const RenderResult& raster, const RenderResult& rt, const std::string& light) {
    Mismatch m;
    const std::string key = "shadow:" + light;
    if (!raster.aovs.count(key) || !rt.aovs.count(key)) {
        ADD_FAILURE() << "missing AOV " << key;
        return m;
    }
    const Image& a = raster.aovs.at(key);
    const Image& b = rt.aovs.at(key);
    const Image& cov = raster.aovs.at("coverage");
    const Image& depth = rt.aovs.at("depth");
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            if (!(cov.at(x, y, 0) > 0) || !(depth.at(x, y, 0) > 0)) continue;
            ++m.pixels;
            const bool lit_b = b.at(x, y, 0) >= k_mask_threshold;
            m.shadowed += !lit_b;
            m.mismatches += (a.at(x, y, 0) >= k_mask_threshold) != lit_b;
        }
    return m;
}

/// Pixels of the exact mask (visible surface only) with a visible 4-neighbour of the other
/// state: the shadow's outline, where a pixel centre can be within a pixel of the boundary.
int outline_pixels(const RenderResult& rt, const std::string& light) {
    const Image& b = rt.aovs.at("shadow:" + light);
    const Image& depth = rt.aovs.at("depth");
    auto visible = [&](int x, int y) { return depth.at(x, y, 0) > 0; };
    int outline = 0;
    for (int y = 0; y < b.height(); ++y)
        for (int x = 0; x < b.width(); ++x) {
            if (!visible(x, y)) continue;
            const bool v = b.at(x, y, 0) >= k_mask_threshold;
            bool edge = false;
            for (auto [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
                const int xx = x + dx, yy = y + dy;
                if (xx >= 0 && yy >= 0 && xx < b.width() && yy < b.height() && visible(xx, yy))
                    edge = edge || ((b.at(xx, yy, 0) >= k_mask_threshold) != v);
            }
            outline += edge;
        }
    return outline;
}

std::string light_name(const Scene& s) {
    for (const Light& l : s.lights)
        if (l.shadows) return l.name;
    return "";
}

} // namespace

// ---- the depth-only entry point ------------------------------------------------------------

// render_depth of one triangle covering the raster's left half: no culling (both windings
// write), exact plane depth at sample centres. Derivation: an orthographic camera over [-1, 1]^2
// (view_proj = identity), the triangle at z_ndc = 0 has standard window depth (0 + 1) / 2 = 0.5
// and reversed (1 - 0) / 2 = 0.5 (w = 1); a sample is covered iff its centre x < W / 2 (the
// vertical edge at x = W/2 is a right edge: not top-left, so centres on it are not covered).
TEST(RasterShadowPass, RenderDepthKeepsBothWindingsAndThePlaneDepth) {
    TriangleMesh mesh;
    mesh.positions = {Vec3f(-1, -3, 0), Vec3f(0, 1, 0), Vec3f(0, -3, 0)};
    mesh.indices = {0, 1, 2};
    TriangleMesh flipped = mesh;
    flipped.indices = {0, 2, 1};
    for (const TriangleMesh& m : {mesh, flipped})
        for (raster::DepthMode mode : {raster::DepthMode::standard, raster::DepthMode::reversed}) {
            const std::vector<float> z = raster::render_depth({m}, Mat4::identity(), 8, 8, mode);
            int covered = 0;
            for (int y = 0; y < 8; ++y)
                for (int x = 0; x < 8; ++x) {
                    const float d = z[size_t(y * 8 + x)];
                    if (d == raster::depth_clear(mode)) continue;
                    ++covered;
                    EXPECT_EQ(d, 0.5f);
                }
            // Covered: the part of the left half left of the line x = -1 + (y + 3) / 4 in NDC.
            EXPECT_GT(covered, 0);
            EXPECT_LE(covered, 32);
        }
}

// ---- z-fail / z-pass with the camera inside the volume -------------------------------------

// camera-in-volume.toml: the eye is in the table top's shadow. z-fail must match the ray tracer
// to the outline bound of the scene's [check.tolerance] (one pixel per outline pixel: ~100 of
// 6912); z-pass loses the entry face behind the eye and inverts the mask (SV-1), which the
// test expects: mismatches over a quarter of the image.
TEST(RasterShadowVolumes, ZFailMatchesTheRayTracerWithTheEyeInsideAndZPassFails) {
    const Scene s = load("camera-in-volume.toml");
    const RenderResult& rt = raytraced("camera-in-volume.toml");
    const RenderResult zfail = rastered(s, scene_knobs(s, {{"volume_mode", "zfail"}}));
    const RenderResult zpass = rastered(s, scene_knobs(s, {{"volume_mode", "zpass"}}));
    const Mismatch a = compare(zfail, rt, "lamp"), b = compare(zpass, rt, "lamp");
    std::printf(
        "[volume] camera-in-volume: %d pixels, %d shadowed; zfail %d, zpass %d mismatches\n",
        a.pixels, a.shadowed, a.mismatches, b.mismatches);
    EXPECT_GT(a.shadowed, a.pixels / 10); // the eye really is in a visible shadow
    // Exact integer counts: only centres within rounding of a side face can differ; 5% of the
    // ~190 outline pixels (the scene's bound, see MismatchCountsPerTechniqueStayOnTheOutline).
    constexpr int k_outline_bound = 10;
    EXPECT_LE(a.mismatches, k_outline_bound);
    EXPECT_GT(b.mismatches, a.pixels / 4); // z-pass is wrong here: the failure is the point
    EXPECT_EQ(zfail.settings.at("shadows:lamp"), "volume");
    // The floor quad is open: its shadow volumes are per triangle (SV-5 fallback), counted.
    EXPECT_EQ(zfail.counters.at("shadow_volume_open_meshes"), 1.0);
}

// ---- every technique on every scene --------------------------------------------------------

/// A scene file, the raster knobs on top of its own, and the fraction of its shadow outline
/// that the technique's known error can flip.
struct OutlineCase {
    const char* file;
    std::map<std::string, std::string> knobs;
    double ratio;
};

/// Raster against the ray-traced mask for one case: the mismatches, and the bound (the outline
/// of the exact mask, pixels with a 4-neighbour of the other state, times the case's ratio).
struct OutlineCheck {
    Mismatch m;
    int outline = 0, bound = 0;
};

OutlineCheck check_outline(const OutlineCase& c) {
    const Scene s = load(c.file);
    const RenderResult& rt = raytraced(c.file);
    const RenderResult r = rastered(s, scene_knobs(s, c.knobs));
    const std::string light = light_name(s);
    OutlineCheck k{compare(r, rt, light), outline_pixels(rt, light), 0};
    k.bound = int(std::ceil(k.outline * c.ratio));
    return k;
}

// Mismatch counts per technique and scene, printed for the report. Bound per scene: the shadow
// outline in pixels (the pixels whose visible 4-neighbours differ in the exact mask) times the
// fraction of them that the technique's known error can flip (below).
TEST(RasterShadowScenes, MismatchCountsPerTechniqueStayOnTheOutline) {
    // ratio: the fraction of outline pixels that can flip. Shadow maps: the map texel's size on
    // the receiver over the pixel's, across the shadow edge (an edge moves by up to half a
    // texel, so a pixel centre within that distance can flip):
    //   box-on-plane, 1024: ~5.5 m window / 1024 = 5 mm texels, pixels ~4 cm: 0.13;
    //   peter-panning, 1024: 4.3 m / 1024 = 4 mm across, / sin 15 = 1.6 cm along the floor;
    //     pixels ~5 cm across, ~10 cm along: 0.16;
    //   grazing pole, 1024: 8 m / 1024 = 7.8 mm across the (lengthwise) shadow, pixels ~6 cm:
    //     0.13.
    // Volumes and planar shadows are exact geometry: a centre must lie within rounding of an
    // edge; 0.05 leaves room for the ray tracer's own shadow-ray offset at contact lines.
    constexpr double k_exact = 0.05;
    const std::vector<OutlineCase> cases = {
        {"box-on-plane-point.toml", {{"shadows", "map"}, {"map_size", "1024"}}, 0.13},
        {"box-on-plane-point.toml", {{"shadows", "volume"}}, k_exact},
        {"box-on-plane-point.toml", {{"shadows", "planar"}}, k_exact},
        {"box-on-plane-spot.toml", {{"shadows", "map"}, {"map_size", "1024"}}, 0.13},
        {"box-on-plane-spot.toml", {{"shadows", "volume"}}, k_exact},
        {"box-on-plane-spot.toml", {{"shadows", "planar"}}, k_exact},
        {"box-on-plane-directional.toml", {{"shadows", "map"}, {"map_size", "1024"}}, 0.13},
        {"box-on-plane-directional.toml", {{"shadows", "volume"}}, k_exact},
        {"box-on-plane-directional.toml", {{"shadows", "planar"}}, k_exact},
        {"acne-tilted-plane.toml", {}, 0.13},
        {"peter-panning-wall.toml", {}, 0.16},
        {"camera-in-volume.toml", {}, k_exact},
        {"grazing-thin-pole.toml", {}, 0.13},
    };
    for (const OutlineCase& c : cases) {
        const OutlineCheck k = check_outline(c);
        std::string label;
        for (const auto& [key, v] : scene_knobs(load(c.file), c.knobs).values)
            label += key + "=" + v.text + " ";
        std::printf("[mismatch] %-30s %-45s pixels %5d shadowed %5d outline %4d bound %3d "
                    "mismatches %4d\n",
                    c.file, label.c_str(), k.m.pixels, k.m.shadowed, k.outline, k.bound,
                    k.m.mismatches);
        EXPECT_LE(k.m.mismatches, k.bound) << c.file << " " << label;
    }
}

// ---- how visibility enters each shading mode -------------------------------------------------

// shadow_pass.h: V multiplies only the shadow-casting light's direct term, ambient and emission
// stay. With the floor made phong (ambient term albedo x ambient = 0.7 x 0.05 = 0.035, specular
// 0) a shadowed floor pixel must be exactly the ambient term in every shading mode, and a lit
// pixel exactly the unshadowed image (the same sum: ambient + 1 x direct). Tolerance: the float
// storage of the pixel and, for Gouraud, world-space barycentric weights that sum to 1 within a
// few double ulps: 1e-6 relative is far above both and far below the direct term (> 0.05).
TEST(RasterShadowShading, VisibilityScalesOnlyTheDirectTermInEveryShadingMode) {
    constexpr double k_rel = 1e-6;
    Scene s = load("box-on-plane-point.toml");
    const int floor_material = s.find_material("floor");
    ASSERT_GE(floor_material, 0);
    Phong floor;
    floor.albedo = Rgb(0.7);
    floor.specular = Rgb(0.0);
    s.materials[size_t(floor_material)].model = floor;
    const double ambient = 0.7 * 0.05;
    for (const char* shading : {"phong", "gouraud", "flat"})
        for (const char* tech : {"map", "volume", "planar"}) {
            const RenderResult none =
                rastered(s, knobs({{"shading", shading}, {"shadows", "none"}}));
            const RenderResult with =
                rastered(s, knobs({{"shading", shading}, {"shadows", tech}, {"map_size", "1024"}}));
            const Image& v = with.aovs.at("shadow:key");
            int shadowed = 0, lit = 0, bad = 0;
            for (int y = 0; y < v.height(); ++y)
                for (int x = 0; x < v.width(); ++x) {
                    if (!(with.aovs.at("coverage").at(x, y, 0) > 0)) continue;
                    const double a = with.image.at(x, y, 0), b = none.image.at(x, y, 0);
                    if (v.at(x, y, 0) == 1.0f) {
                        ++lit;
                        bad += std::abs(a - b) > k_rel * std::abs(b);
                    } else if (v.at(x, y, 0) == 0.0f && b > ambient * 1.5) {
                        // shadowed where the unshadowed image is lit: only ambient is left
                        // (the box's own dark faces have no direct light to lose).
                        ++shadowed;
                        bad += std::abs(a - ambient) > k_rel * ambient;
                    }
                }
            std::printf("[shading] %s %s: %d lit, %d shadowed, %d wrong\n", shading, tech, lit,
                        shadowed, bad);
            EXPECT_GT(shadowed, 200) << shading << " " << tech;
            EXPECT_GT(lit, 2000) << shading << " " << tech;
            EXPECT_EQ(bad, 0) << shading << " " << tech;
        }
}

// Supersampling: the AOV is the fraction of a pixel's samples that see the light, so the outline
// has fractional pixels (multiples of 1/4 with samples = 4) and no value off that grid.
TEST(RasterShadowShading, SupersampledAovIsTheLitFraction) {
    const Scene s = load("box-on-plane-directional.toml");
    const RenderResult r = rastered(s, knobs({{"shadows", "volume"}, {"samples", "4"}}));
    const Image& v = r.aovs.at("shadow:key");
    int fractional = 0, off_grid = 0;
    for (int y = 0; y < v.height(); ++y)
        for (int x = 0; x < v.width(); ++x) {
            const double q = v.at(x, y, 0) * 4.0;
            off_grid += std::abs(q - std::round(q)) > 1e-6; // float of k/4 is exact
            fractional += q > 0.5 && q < 3.5;
        }
    EXPECT_EQ(off_grid, 0);
    EXPECT_GT(fractional, 20);
}

// Same bits for one and two threads (every pass is per sample or in a fixed order).
TEST(RasterShadowShading, SameBitsForOneAndTwoThreads) {
    const Scene s = load("box-on-plane-point.toml");
    for (const char* tech : {"map", "volume", "planar"}) {
        set_thread_count(1);
        const RenderResult a =
            rastered(s, knobs({{"shadows", tech}, {"map_size", "512"}, {"pcf", "3"}}));
        set_thread_count(2);
        const RenderResult b =
            rastered(s, knobs({{"shadows", tech}, {"map_size", "512"}, {"pcf", "3"}}));
        set_thread_count(0);
        EXPECT_EQ(a.image.data(), b.image.data()) << tech;
        EXPECT_EQ(a.aovs.at("shadow:key").data(), b.aovs.at("shadow:key").data()) << tech;
    }
}

// Knobs: bad values are located diagnostics; passes() names the technique.
TEST(RasterShadowShading, KnobsAndPasses) {
    const Scene s = load("camera-in-volume.toml");
    auto m = make_raster_method();
    for (const auto& [k, v] : std::vector<std::pair<std::string, std::string>>{
             {"shadows", "soft"}, {"volume_mode", "zmiddle"}, {"map_size", "0"}, {"pcf", "0"}}) {
        const auto r = m->render(s, knobs({{k, v}}));
        ASSERT_FALSE(r.has_value()) << k;
        EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
        EXPECT_EQ(r.error().loc.file, "--set");
    }
    bool found = false;
    for (const Pass& p : m->passes(s))
        if (p.name == "shadows") {
            found = true;
            EXPECT_TRUE(p.needed);
            EXPECT_NE(p.reason.find("shadows = volume"), std::string::npos) << p.reason;
        }
    EXPECT_TRUE(found);
    EXPECT_TRUE(m->unsupported(s).empty());
    // An area light has no single centre of projection: volume is a located error, not a crash.
    const Scene area = load("area-penumbra.toml");
    const auto r = m->render(area, scene_knobs(area, {{"shadows", "volume"}}));
    ASSERT_FALSE(r.has_value());
    EXPECT_EQ(r.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(r.error().loc.line, area.lights[0].loc.line);
    // Without [check.settings.raster] soft = "pcss" an area-light scene stays unsupported.
    Scene plain = area;
    plain.check.settings.clear();
    EXPECT_FALSE(m->unsupported(plain).empty());
}

// ---- soft shadows (PCSS) under an area light ------------------------------------------------

// area-penumbra.toml: raster (PCSS, visibility x unshadowed integral) against the ray tracer's
// integral of the visible light. Printed: mean |dV| over the visible pixels and the mean
// absolute radiance error; bounds in the scene's [check.tolerance].
TEST(RasterShadowSoft, PcssPenumbraAgainstTheRayTracedAreaLight) {
    const Scene s = load("area-penumbra.toml");
    EXPECT_TRUE(make_raster_method()->unsupported(s).empty());
    const RenderResult& rt = raytraced_with(s, "area-penumbra.toml");
    const RenderResult r = rastered(s, scene_knobs(s));
    const RenderResult hard = rastered(s, scene_knobs(s, {{"soft", "off"}}));
    const Image& a = r.aovs.at("shadow:panel");
    const Image& h = hard.aovs.at("shadow:panel");
    const Image& b = rt.aovs.at("shadow:panel");
    double dv = 0, dv_hard = 0, dl = 0, dl_hard = 0, mean_l = 0;
    int n = 0, partial = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            if (!(r.aovs.at("coverage").at(x, y, 0) > 0) || !(rt.aovs.at("depth").at(x, y, 0) > 0))
                continue;
            ++n;
            dv += std::abs(double(a.at(x, y, 0)) - b.at(x, y, 0));
            dv_hard += std::abs(double(h.at(x, y, 0)) - b.at(x, y, 0));
            partial += b.at(x, y, 0) > 0.05f && b.at(x, y, 0) < 0.95f;
            for (int c = 0; c < 3; ++c) {
                dl += std::abs(double(r.image.at(x, y, c)) - rt.image.at(x, y, c)) / 3.0;
                dl_hard += std::abs(double(hard.image.at(x, y, c)) - rt.image.at(x, y, c)) / 3.0;
                mean_l += rt.image.at(x, y, c) / 3.0;
            }
        }
    std::printf("[pcss] area-penumbra: %d pixels, %d in the ray-traced penumbra; mean |dV| pcss "
                "%.5f, hard %.5f; mean |dL| pcss %.6f, hard %.6f (mean L %.5f)\n",
                n, partial, dv / n, dv_hard / n, dl / n, dl_hard / n, mean_l / n);
    EXPECT_GT(partial, 100);        // there is a penumbra to get right
    EXPECT_LT(dv / n, dv_hard / n); // PCSS is closer to the integral than a hard map
    // The scene's tolerance (mean_abs 1.2e-3, 3x the measured PCSS error): PCSS passes, the
    // hard shadow of the same map fails it.
    constexpr double k_scene_bound = 1.2e-3;
    EXPECT_LT(dl / n, k_scene_bound);
    EXPECT_GT(dl_hard / n, k_scene_bound);
}

// The outline bounds above can fail: settings that break each technique in a known way exceed
// them (acne: no slope bias; a 32-64 texel map: blocky edges, the thin pole's shadow breaks up
// and the contact line opens; z-pass with the eye in the volume).
TEST(RasterShadowScenes, BrokenSettingsExceedTheOutlineBound) {
    // ratio as in MismatchCountsPerTechniqueStayOnTheOutline for the scene's own settings.
    const std::vector<OutlineCase> cases = {
        {"acne-tilted-plane.toml", {{"bias", "constant"}}, 0.13},
        {"box-on-plane-spot.toml", {{"bias", "constant"}}, 0.13},
        {"peter-panning-wall.toml", {{"map_size", "32"}}, 0.16},
        {"grazing-thin-pole.toml", {{"map_size", "64"}}, 0.13},
        {"camera-in-volume.toml", {{"volume_mode", "zpass"}}, 0.05},
    };
    for (const OutlineCase& c : cases) {
        const OutlineCheck k = check_outline(c);
        std::printf("[can-fail] %-28s %-18s outline %4d bound %3d mismatches %4d\n", c.file,
                    (c.knobs.begin()->first + "=" + c.knobs.begin()->second).c_str(), k.outline,
                    k.bound, k.m.mismatches);
        EXPECT_GT(k.m.mismatches, k.bound) << c.file;
    }
}
