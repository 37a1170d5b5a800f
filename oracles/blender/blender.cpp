#include "blender.h"
#include "core/base/overloaded.h"

#include "core/base/hash.h"
#include "core/image/image_io.h"
#include "core/math/transform.h"
#include "core/scene/method.h"
#include "core/scene/tessellate.h"
#include "oracles/common/cache.h"
#include "oracles/common/process.h"
#include "oracles/common/scene_scale.h"
#include "oracles/common/textures.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <mutex>
#include <numbers>
#include <optional>
#include <regex>
#include <unistd.h>

namespace cl {

extern const char* const k_blender_loader;
const char* blender_loader_script() {
    return k_blender_loader;
}

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

/// Whether the scene has an area light: EEVEE then needs soft shadows, which converge over its
/// TAA samples (point, spot and sun lights are exact at one).
bool has_area_light(const Scene& scene) {
    return std::any_of(scene.lights.begin(), scene.lights.end(),
                       [](const Light& l) { return std::holds_alternative<AreaLight>(l.shape); });
}

constexpr double k_pi = std::numbers::pi;

/// Our Y-up frame to Blender's Z-up frame: a rotation of +90 degrees about X.
Vec3 to_blender(const Vec3& v) {
    return {v.x, -v.z, v.y};
}

json jvec(const Vec3& v) {
    return json::array({v.x, v.y, v.z});
}

/// Row-major 4x4 world matrix with the given columns (all in Blender's frame).
json world_matrix(const Vec3& x, const Vec3& y, const Vec3& z, const Vec3& t) {
    return json::array(
        {x.x, y.x, z.x, t.x, x.y, y.y, z.y, t.y, x.z, y.z, z.z, t.z, 0.0, 0.0, 0.0, 1.0});
}

/// A frame whose local -Z is `down` (unit): what Blender's sun, spot and area lights emit along.
json frame_with_minus_z(const Vec3& down, const Vec3& t) {
    const Vec3 z = -down;
    const Vec3 helper = std::abs(z.z) < 0.9 ? Vec3(0, 0, 1) : Vec3(1, 0, 0);
    const Vec3 x = normalize(cross(helper, z));
    return world_matrix(x, cross(z, x), z, t);
}

double max_channel(const Rgb& c) {
    return std::max({c.x, c.y, c.z});
}

/// Blender lights take colour x energy: energy carries the magnitude, colour the ratios.
void colour_energy(json& j, const Rgb& c, double scale) {
    const double m = max_channel(c);
    j["color"] = m > 0 ? jvec(c / m) : jvec(Rgb(0));
    j["energy"] = m * scale;
}

/// EEVEE makes every point and spot light a sphere of radius >= 1 mm (Blender units), which
/// darkens a surface r away by about (1 mm / r)^2: measured on lambert-point scaled into an
/// ordinary scene, gain 1.547 at r = 1.25 mm, +6.4e-3 at 12.5 mm, +7e-4 at 37.6 mm. Beyond
/// 31.6 mm that stays below 1e-3, which with EEVEE's own 5e-4 fit (measured on scenes/calibration) keeps a pixel
/// within its 2e-3 calibration bound.
constexpr double k_eevee_min_light_distance = 0.0316;

/// Distance from p to triangle abc: the closest point by Voronoi regions (Ericson, Real-Time
/// Collision Detection, 5.1.5).
double point_triangle_distance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
    const Vec3 ab = b - a, ac = c - a, ap = p - a;
    const double d1 = dot(ab, ap), d2 = dot(ac, ap);
    if (d1 <= 0 && d2 <= 0) return length(ap);
    const Vec3 bp = p - b;
    const double d3 = dot(ab, bp), d4 = dot(ac, bp);
    if (d3 >= 0 && d4 <= d3) return length(bp);
    const double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) return length(p - (a + ab * (d1 / (d1 - d3))));
    const Vec3 cp = p - c;
    const double d5 = dot(ab, cp), d6 = dot(ac, cp);
    if (d6 >= 0 && d5 <= d6) return length(cp);
    const double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) return length(p - (a + ac * (d2 / (d2 - d6))));
    const double va = d3 * d6 - d5 * d4;
    if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
        return length(p - (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)))));
    const double denom = 1.0 / (va + vb + vc);
    return length(p - (a + ab * (vb * denom) + ac * (vc * denom)));
}

/// Distance from p to the nearest of the triangles Blender is given (infinite without any).
double distance_to_surfaces(const Scene& scene, const Vec3& p) {
    double best = INFINITY;
    for (const auto& o : scene.objects) {
        Expected<TriangleMesh> mesh = tessellate(o);
        if (!mesh) continue; // CSG: unsupported() says so on its own
        const auto& v = mesh->positions;
        for (size_t t = 0; t < mesh->triangle_count(); ++t)
            best = std::min(best, point_triangle_distance(p, Vec3(v[mesh->indices[3 * t]]),
                                                          Vec3(v[mesh->indices[3 * t + 1]]),
                                                          Vec3(v[mesh->indices[3 * t + 2]])));
    }
    return best;
}

/// EEVEE's n.a. reason for a point or spot light nearer a surface than its sphere allows.
std::optional<std::string> eevee_light_too_near(const Scene& scene, const Light& l, size_t index) {
    const Vec3* pos =
        std::holds_alternative<PointLight>(l.shape)  ? &std::get<PointLight>(l.shape).position
        : std::holds_alternative<SpotLight>(l.shape) ? &std::get<SpotLight>(l.shape).position
                                                     : nullptr;
    if (!pos) return std::nullopt;
    const double k = normalizing_scale(scene);
    const double d = distance_to_surfaces(scene, *pos);
    if (!(d * k < k_eevee_min_light_distance)) return std::nullopt;
    const std::string who =
        l.name.empty() ? fmt::format("light {}", index + 1) : fmt::format("light '{}'", l.name);
    return fmt::format(
        "{} is {:.3g} m from a surface ({:.3g} in the units Blender is given): EEVEE makes every "
        "point "
        "and spot light a sphere of radius at least 1 mm, which darkens a surface r away by about "
        "(1 mm / r)^2, more than 1e-3 below 32 mm (measured: gain 1.547 at 1.25 mm, 1.006 at 12.5 "
        "mm)",
        who, d, d * k);
}

/// Why Cycles or EEVEE cannot render an [ambient_occlusion] scene: materials and lights do not
/// enter its image (every surface gets the AO node), the geometry and the pixel model do.
std::vector<std::string> ambient_occlusion_reasons(const Scene& scene) {
    std::vector<std::string> why;
    for (const auto& o : scene.objects)
        if (std::holds_alternative<Csg>(o.shape))
            why.push_back("CSG objects: Blender would need boolean modifiers");
    if (scene.image.samples > 1)
        why.push_back("pixel supersampling: Blender's pixel filter is not our stratified box");
    return why;
}

const char* engine_name(BlenderEngine e) {
    return e == BlenderEngine::cycles  ? "cycles"
           : e == BlenderEngine::eevee ? "eevee"
                                       : "workbench";
}

} // namespace

std::string blender_version() {
    return tool_version("blender", R"(Blender\s+([0-9]+\.[0-9]+\.[0-9]+))");
}

std::string BlenderOracle::name() const {
    return engine_name(m_engine);
}

std::string BlenderOracle::covers() const {
    switch (m_engine) {
    case BlenderEngine::cycles:
        return "global illumination, area lights, mirror and glass, shadows: the light "
               "transport of the path tracer and radiosity";
    case BlenderEngine::eevee:
        return "direct lighting and shadow maps of an independent rasterizer";
    case BlenderEngine::workbench:
        return "coverage and material assignment (flat colour, no lighting)";
    }
    return {};
}

std::string BlenderOracle::shares() const {
    return "our tessellated triangles (and their uv) and the scene's parameters (the "
           "description JSON); not covered: tessellation. Its own BVH, sampling and shading";
}

std::string BlenderOracle::description() const {
    switch (m_engine) {
    case BlenderEngine::cycles:
        return "Blender 3.4 Cycles path tracer (CPU), Gaussian 0.01 pixel filter, no denoising";
    case BlenderEngine::eevee:
        return "Blender 3.4 EEVEE rasterizer with shadow maps, software GL";
    case BlenderEngine::workbench:
        return "Blender 3.4 Workbench: flat material colour, no lighting";
    }
    return "";
}

std::string BlenderOracle::ambient_occlusion_unsupported() const {
    if (m_engine != BlenderEngine::workbench) return "";
    return "Workbench's cavity and ambient-occlusion options are viewport shading effects "
           "(screen-space, on the unlit colour) with no output of the unoccluded fraction; "
           "EEVEE's GTAO is the screen-space reference";
}

std::vector<std::string> BlenderOracle::unsupported(const Scene& scene) const {
    std::vector<std::string> why;
    if (scene.ambient_occlusion && m_engine != BlenderEngine::workbench)
        return ambient_occlusion_reasons(scene);
    if (m_engine == BlenderEngine::workbench) {
        why.push_back("Workbench draws the unlit material colour (FLAT lighting), not the scene's "
                      "light: no method of "
                      "ours renders unlit colour, so there is nothing to compare it with");
        return why;
    }
    for (const auto& m : scene.materials) {
        const std::string who = fmt::format("material '{}'", m.name);
        if (m.texture) {
            if (m_engine != BlenderEngine::cycles)
                why.push_back(who + ": textures are translated for Cycles only (EEVEE samples "
                                    "image textures on the GPU with mip-maps and anisotropic "
                                    "filtering, not GL_NEAREST / GL_LINEAR on the full image)");
            else if (m.filter == TextureFilter::trilinear)
                why.push_back(who + ": trilinear filtering: Cycles' image node has no mip-maps "
                                    "(Closest, Linear, Cubic or Smart on the full image)");
            if (!std::holds_alternative<Lambert>(m.model))
                why.push_back(who + ": a texture on this material model is not translated");
        }
        std::visit(
            Overloaded{
                [&](const Lambert&) {},
                [&](const Mirror&) {
                    if (m_engine == BlenderEngine::eevee)
                        why.push_back(
                            who +
                            ": EEVEE has no ray-traced reflections (it reflects only the world)");
                },
                [&](const Glass& g) {
                    if (m_engine == BlenderEngine::eevee)
                        why.push_back(who + ": EEVEE refraction is screen-space only");
                    if (g.tint != Rgb(1, 1, 1))
                        why.push_back(
                            who + ": Blender's glass colour tints reflection and refraction alike; "
                                  "our tint is on the refracted branch only");
                },
                [&](const auto&) {
                    why.push_back(who +
                                  ": only Lambert, mirror and glass have exact Blender equivalents "
                                  "(oracles/CONVENTIONS.md 'Blender materials': Phong-like and "
                                  "microfacet lobes differ)");
                },
            },
            m.model);
    }
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& l = scene.lights[i];
        if (m_engine == BlenderEngine::eevee)
            if (auto near = eevee_light_too_near(scene, l, i)) why.push_back(*near);
        if (std::holds_alternative<SpotLight>(l.shape) && m_engine == BlenderEngine::cycles)
            why.push_back("spot light: Cycles 3.4 multiplies spot intensity by cos(angle to the "
                          "axis), our spot has "
                          "no such factor (oracles/CONVENTIONS.md 'Cycles lights')");
        if (const auto* a = std::get_if<AreaLight>(&l.shape)) {
            const double c = std::abs(dot(normalize(a->u), normalize(a->v)));
            if (c > 1e-9) // a rectangle: u and v perpendicular to float-parse accuracy
                why.push_back(
                    "area light with non-perpendicular edges: Blender area lights are rectangles");
        }
    }
    for (const auto& o : scene.objects) {
        if (std::holds_alternative<Csg>(o.shape))
            why.push_back("CSG objects: Blender would need boolean modifiers");
        // A textured mesh needs uv from its file: Blender gets our tessellation's uv.
        if (std::holds_alternative<Mesh>(o.shape) &&
            scene.materials.at(size_t(o.material_index)).texture)
            if (Expected<TriangleMesh> t = tessellate(o); t && t->uvs.empty())
                why.push_back(fmt::format("object '{}': a textured mesh without uv", o.name));
    }
    if (scene.image.samples > 1)
        why.push_back("pixel supersampling: Blender's pixel filter is not our stratified box");
    return why;
}

/// An [ambient_occlusion] scene (scenes/FORMAT.md): every surface becomes white emission of
/// strength = the Ambient Occlusion node's AO output (Only Local and Inside off, node_samples
/// rays per shading point), the world black, no lights, so the camera sees the unoccluded
/// fraction as radiance, 0 where it meets nothing (the ao method's miss). The node's Distance
/// is max_distance; an infinite one becomes 2 x scene_extent, farther than any two points of
/// the scene are apart (the bounds' diagonal is sqrt(3) x extent), so no occluder is cut.
/// Cycles' node traces cosine-weighted rays (measured: ao-wall.toml's image mean 0.893910
/// against the closed form's 0.893909); EEVEE's node reads its GTAO, a screen-space estimate
/// (use_gtao on, gtao_distance the same distance), whose bias oracles/CONVENTIONS.md measures.
namespace {
void ambient_occlusion_block(const Scene& scene, json& d) {
    const double limit = scene.ambient_occlusion->max_distance;
    const double distance = std::isfinite(limit) ? limit : 2.0 * scene_extent(scene);
    // 16 rays per shading point is the node's default; times Cycles' samples per pixel.
    d["ambient_occlusion"] = {{"distance", distance}, {"node_samples", 16}};
    d["lights"] = json::array();
    d["world"] = jvec(Rgb(0.0));
}
} // namespace

// Long on purpose: it is the description's format, the one place that says what the fixed
// loader (loader.py) receives, block by block (image and world, camera, lights, materials,
// meshes, sampling); the lights' and materials' visitors are its tables.
json blender_description(const Scene& original, BlenderEngine engine, Quality quality) {
    // EEVEE's light sizes have fixed minimums in scene units (scene_scale.h): a scene far from
    // metre size goes to Blender scaled by a power of two, its image unchanged. The loader
    // ignores length_scale; it is there for whoever reads the description.
    const double k = normalizing_scale(original);
    const Scene scene = scaled_scene(original, k);
    json d;
    d["format"] = 1;
    d["length_scale"] = k;
    d["engine"] = engine == BlenderEngine::cycles  ? "CYCLES"
                  : engine == BlenderEngine::eevee ? "BLENDER_EEVEE"
                                                   : "BLENDER_WORKBENCH";
    d["width"] = scene.image.width;
    d["height"] = scene.image.height;
    d["threads"] = 2;
    d["world"] = jvec(scene.world.background);
    const Camera& c = scene.camera;
    const CameraFrame f = camera_frame(c.position, c.look_at, c.up);
    json cam;
    cam["type"] = c.type == CameraType::perspective ? "PERSP" : "ORTHO";
    cam["fov"] = c.fov * k_pi / 180.0; // vertical, with sensor_fit VERTICAL
    cam["ortho_scale"] = c.height;
    cam["clip_start"] = c.near;
    cam["clip_end"] = c.far;
    cam["matrix"] = world_matrix(to_blender(f.right), to_blender(f.up), to_blender(-f.forward),
                                 to_blender(c.position));
    d["camera"] = cam;
    const bool area_lights = has_area_light(scene);
    d["lights"] = json::array();
    for (const auto& l : scene.lights) {
        json jl;
        jl["shadows"] = l.shadows;
        std::visit(
            Overloaded{
                // Point: Cycles I = P / (4 pi) W/sr, so P = 4 pi I (oracles/CONVENTIONS.md "Cycles lights").
                [&](const PointLight& p) {
                    jl["type"] = "POINT";
                    colour_energy(jl, p.intensity, 4.0 * k_pi);
                    jl["matrix"] =
                        world_matrix({1, 0, 0}, {0, 1, 0}, {0, 0, 1}, to_blender(p.position));
                },
                // Sun: strength is the irradiance normal to the sun, W/m^2.
                [&](const DirectionalLight& s) {
                    jl["type"] = "SUN";
                    colour_energy(jl, s.irradiance, 1.0);
                    jl["matrix"] = frame_with_minus_z(to_blender(s.direction), {0, 0, 0});
                },
                // Spot: same units as a point light; size is the full cone angle.
                [&](const SpotLight& s) {
                    jl["type"] = "SPOT";
                    colour_energy(jl, s.intensity, 4.0 * k_pi);
                    jl["spot_size"] = 2.0 * s.cone * k_pi / 180.0;
                    jl["spot_blend"] = s.blend;
                    jl["matrix"] =
                        frame_with_minus_z(to_blender(s.direction), to_blender(s.position));
                },
                // Area: Cycles radiance L = P / (4 A), so P = 4 A L; it emits along local -Z,
                // so local X = u, local Y = -v, local Z = -(u x v).
                [&](const AreaLight& a) {
                    jl["type"] = "AREA";
                    const double area = length(cross(a.u, a.v));
                    colour_energy(jl, a.radiance, 4.0 * area);
                    jl["size_x"] = length(a.u);
                    jl["size_y"] = length(a.v);
                    const Vec3 x = to_blender(normalize(a.u)), y = to_blender(-normalize(a.v));
                    jl["matrix"] = world_matrix(x, y, cross(x, y), to_blender(a.position));
                },
            },
            l.shape);
        d["lights"].push_back(jl);
    }
    d["materials"] = json::array();
    for (const auto& m : scene.materials) {
        json jm;
        jm["emission"] = jvec(m.emission);
        std::visit(Overloaded{
                       [&](const Lambert& l) {
                           jm["kind"] = "diffuse";
                           jm["color"] = jvec(l.albedo);
                       },
                       [&](const Mirror& r) {
                           jm["kind"] = "mirror";
                           jm["color"] = jvec(r.reflectance);
                       },
                       [&](const Glass& g) {
                           jm["kind"] = "glass";
                           jm["color"] = jvec(g.tint);
                           jm["ior"] = g.ior;
                       },
                       [&](const auto&) {
                           jm["kind"] = "diffuse";
                           jm["color"] = jvec(Rgb(0.5));
                       },
                   },
                   m.model);
        jm["viewport_color"] = jm["color"];
        if (m.texture) {
            // The premultiplied file (oracles/common/textures.h) replaces the colour: Closest is
            // GL_NEAREST, Linear GL_LINEAR on the full image, REPEAT and EXTEND the two wraps
            // (measured: scenes/calibration/texture-*.toml against their closed forms).
            const int mi = int(&m - scene.materials.data());
            jm["color"] = jvec(Rgb(1.0));
            jm["texture"] = {
                {"file", oracle_texture_file(mi)},
                {"interpolation", m.filter == TextureFilter::nearest ? "Closest" : "Linear"},
                {"extension", m.wrap == TextureWrap::clamp ? "EXTEND" : "REPEAT"}};
        }
        d["materials"].push_back(jm);
    }
    d["meshes"] = json::array();
    for (const auto& o : scene.objects) {
        Expected<TriangleMesh> mesh = tessellate(o);
        if (!mesh) continue; // unsupported() has ruled these out
        json jm;
        jm["material"] = o.material_index;
        jm["smooth"] = std::holds_alternative<Sphere>(o.shape) ||
                       (std::holds_alternative<Mesh>(o.shape) && std::get<Mesh>(o.shape).smooth);
        std::vector<double> pos;
        for (const auto& p : mesh->positions) {
            const Vec3 b = to_blender(Vec3(p));
            pos.insert(pos.end(), {b.x, b.y, b.z});
        }
        jm["positions"] = pos;
        jm["indices"] = mesh->indices;
        // Our tessellation's uv (one per position), for a textured material's image node.
        if (scene.materials.at(size_t(o.material_index)).texture && !mesh->uvs.empty()) {
            std::vector<double> uv;
            for (const auto& t : mesh->uvs)
                uv.insert(uv.end(), {double(t.x), double(t.y)});
            jm["uvs"] = uv;
        }
        d["meshes"].push_back(jm);
    }
    const bool ci = quality == Quality::ci;
    // check_settings() has validated the value before any render; a bad one here means 0.
    const auto gi = blender_cycles_bounces(scene);
    const int diffuse = gi ? *gi : 0;
    const bool gi_given =
        scene.check.settings.count("cycles") && scene.check.settings.at("cycles").count("bounces");
    const auto samples = blender_cycles_samples(scene, quality);
    d["cycles"] = {{"samples", samples ? *samples : (ci ? 64 : 1024)},
                   {"max_bounces", 16 + diffuse},
                   {"diffuse_bounces", diffuse},
                   {"glossy_bounces", 16},
                   {"transmission_bounces", 16},
                   {"caustics", false}};
    if (gi_given) d["cycles"]["emitters_as_lights"] = false;
    const auto eevee_samples = blender_eevee_samples(scene, quality);
    d["eevee"] = {{"samples", eevee_samples ? *eevee_samples : 1},
                  {"soft_shadows", area_lights},
                  {"shadow_map", ci ? 2048 : 4096},
                  {"filter_size", area_lights ? 0.01 : 1.5}};
    d["seeds"] = engine == BlenderEngine::cycles && ci ? json::array({0, 1}) : json::array({0});
    if (scene.ambient_occlusion) ambient_occlusion_block(scene, d);
    return d;
}

namespace {
/// The mean of the loader's "rendered seed S in T s" lines (0 when there are none).
double loader_render_seconds(const std::string& log) {
    static const std::regex line(R"(crosslight-loader: rendered seed -?\d+ in ([0-9.eE+-]+) s)");
    double sum = 0;
    int n = 0;
    for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
         ++it, ++n)
        sum += std::stod((*it)[1].str());
    return n > 0 ? sum / n : 0.0;
}
constexpr int cycles_all_bounces = 1024; // the UI's and the Python API's hard maximum
} // namespace

Expected<int> blender_cycles_bounces(const Scene& scene) {
    const auto it = scene.check.settings.find("cycles");
    if (it == scene.check.settings.end()) return 0;
    Options o;
    o.values = it->second;
    for (const auto& [k, v] : o.values)
        if (k != "bounces" && k != "samples")
            return make_error(
                v.loc,
                fmt::format(
                    "[check.settings.cycles]: unknown setting '{}' (settings: bounces, samples)",
                    k));
    // "all" (pathtrace's and radiosity's unbounded setting): Cycles' largest bounce count,
    // 1024; its own Russian roulette ends paths long before in any scene with albedo < 1.
    if (o.values.count("bounces") && o.values.at("bounces").text == "all")
        return cycles_all_bounces;
    auto b = o.get_int("bounces", 0, 0, 1000); // pathtrace's own range
    if (!b) return b.error();
    return int(*b);
}

Expected<int> blender_cycles_samples(const Scene& scene, Quality quality) {
    const int by_quality = quality == Quality::ci ? 64 : 1024;
    const auto it = scene.check.settings.find("cycles");
    if (it == scene.check.settings.end()) return by_quality;
    Options o;
    o.values = it->second;
    // The image format's own per-pixel range (scene.h [image] samples).
    auto n = o.get_int("samples", by_quality, 1, 65536);
    if (!n) return n.error();
    return int(*n);
}

Expected<int> blender_eevee_samples(const Scene& scene, Quality quality) {
    const int by_quality = has_area_light(scene) ? (quality == Quality::ci ? 16 : 64) : 1;
    const auto it = scene.check.settings.find("eevee");
    if (it == scene.check.settings.end()) return by_quality;
    Options o;
    o.values = it->second;
    for (const auto& [k, v] : o.values)
        if (k != "samples")
            return make_error(
                v.loc,
                fmt::format("[check.settings.eevee]: unknown setting '{}' (settings: samples)", k));
    // EEVEE's render samples (scene.eevee.taa_render_samples); 4096 bounds a study's run time.
    auto n = o.get_int("samples", by_quality, 1, 4096);
    if (!n) return n.error();
    return int(*n);
}

Status BlenderOracle::check_settings(const std::map<std::string, SettingValue>& settings) const {
    if (m_engine == BlenderEngine::eevee) {
        Scene probe;
        probe.check.settings["eevee"] = settings;
        if (auto n = blender_eevee_samples(probe, Quality::full); !n) return n.error();
        return Ok{};
    }
    if (m_engine != BlenderEngine::cycles) return Oracle::check_settings(settings);
    Scene probe;
    probe.check.settings["cycles"] = settings;
    if (auto b = blender_cycles_bounces(probe); !b) return b.error();
    if (auto n = blender_cycles_samples(probe, Quality::full); !n) return n.error();
    return Ok{};
}

Expected<Reference> BlenderOracle::render(const Scene& scene, Quality quality,
                                          const fs::path& work_dir) const {
    const std::string version = blender_version();
    if (version.empty())
        return make_error(SourceLoc{}, "blender is not installed (Debian package blender)",
                          ErrorKind::tool);
    json d = blender_description(scene, m_engine, quality);
    const std::string input = d.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    std::map<std::string, std::string> settings{
        {"quality", quality_name(quality)},
        {"engine", d["engine"]},
        {"cycles", d["cycles"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)},
        {"eevee", d["eevee"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)},
        {"seeds", d["seeds"].dump(-1, ' ', false, nlohmann::json::error_handler_t::replace)}};
    const std::vector<OracleTexture> textures = premultiplied_textures(scene);
    for (const OracleTexture& t : textures)
        settings["texture:" + t.file] = texels_hash(t.image);
    const std::string key = reference_key(input + blender_loader_script(), version, settings);
    const std::optional<ReferenceCache> cache = oracle_cache(m_config);
    if (auto hit = cached_reference(cache, m_config, name(), key)) return std::move(*hit);

    const fs::path abs_work = fs::absolute(work_dir);
    d["output_dir"] = abs_work.string();
    if (m_config.keep_inputs) d["save_blend"] = (abs_work / "scene.blend").string();
    {
        std::ofstream f(abs_work / "description.json");
        f << d.dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
        std::ofstream l(abs_work / "loader.py");
        l << blender_loader_script();
        if (!f || !l) return io_error(abs_work.string(), "cannot write the Blender inputs");
    }
    if (Status st = write_oracle_textures(textures, abs_work); !st) return st.error();
    ProcessSpec spec;
    spec.argv = {"blender",
                 "-b",
                 "--factory-startup",
                 "-noaudio",
                 "--python-exit-code",
                 "3",
                 "--python",
                 (abs_work / "loader.py").string(),
                 "--",
                 (abs_work / "description.json").string()};
    spec.work_dir = abs_work;
    spec.timeout_seconds = m_config.timeout_seconds > 0 ? m_config.timeout_seconds
                                                        : (quality == Quality::ci ? 300.0 : 3600.0);
    Expected<ProcessResult> run = run_process(spec);
    if (!run) return run.error();
    const std::vector<int> seeds = d["seeds"].get<std::vector<int>>();
    if (run->exit_code != 0 || run->signal != 0 ||
        !fs::exists(abs_work / fmt::format("render_{}.exr", seeds[0])))
        return process_failure("blender", *run);
    Reference ref;
    for (size_t i = 0; i < seeds.size(); ++i) {
        Expected<Image> img =
            read_image((abs_work / fmt::format("render_{}.exr", seeds[i])).string());
        if (!img) return img.error();
        Image rgb(img->width(), img->height(), 3);
        for (int y = 0; y < img->height(); ++y)
            for (int x = 0; x < img->width(); ++x)
                rgb.set_rgb(x, y, img->rgb(x, y));
        if (i == 0)
            ref.image = std::move(rgb);
        else
            ref.second_seed = std::move(rgb);
    }
    ref.provenance.render_seconds = loader_render_seconds(run->log);
    Provenance& p = ref.provenance;
    p.tool = "blender-" + name();
    p.version = version;
    p.settings = settings;
    p.seed = uint64_t(seeds[0]);
    p.samples = m_engine == BlenderEngine::cycles ? d["cycles"]["samples"].get<int>()
                                                  : d["eevee"]["samples"].get<int>();
    p.input_hash = sha256_hex(input);
    p.wall_seconds = run->wall_seconds;
    p.log = run->log;
    store_reference(cache, name(), key, ref);
    return ref;
}

Status save_blend_file(const Scene& scene, BlenderEngine engine, Quality quality,
                       const fs::path& blend_file, double timeout_seconds) {
    if (blender_version().empty())
        return make_error(SourceLoc{}, "blender is not installed (Debian package blender)",
                          ErrorKind::tool);
    const fs::path target = fs::absolute(blend_file);
    const TempPath work_guard(target.parent_path() /
                              fmt::format(".crosslight-blend-{}", ::getpid()));
    const fs::path& work = work_guard.path(); // removed when done, or by an interrupt
    std::error_code ec;
    fs::create_directories(work, ec);
    if (ec) return io_error(work.string(), "cannot create a work folder: " + ec.message());
    json d = blender_description(scene, engine, quality);
    d["output_dir"] = work.string();
    d["save_blend"] = (work / "scene.blend").string();
    d["render"] = false;
    {
        std::ofstream f(work / "description.json");
        f << d.dump(1, ' ', false, nlohmann::json::error_handler_t::replace);
        std::ofstream l(work / "loader.py");
        l << blender_loader_script();
    }
    // The loader packs the images into the .blend (the work folder is removed afterwards).
    if (Status st = write_oracle_textures(premultiplied_textures(scene), work); !st)
        return st.error();
    ProcessSpec spec{{"blender", "-b", "--factory-startup", "-noaudio", "--python-exit-code", "3",
                      "--python", (work / "loader.py").string(), "--",
                      (work / "description.json").string()},
                     work,
                     timeout_seconds > 0 ? timeout_seconds : 300.0,
                     work / "blender.log",
                     {}};
    Expected<ProcessResult> run = run_process(spec);
    Status result = Ok{};
    if (!run)
        result = run.error();
    else if (run->exit_code != 0 || run->signal != 0 || !fs::exists(work / "scene.blend"))
        result = process_failure("blender", *run);
    else {
        fs::rename(work / "scene.blend", target, ec); // same folder: atomic
        if (ec)
            result =
                io_error(target.string(), "cannot move the .blend into place: " + ec.message());
    }
    return result;
}

std::unique_ptr<Oracle> make_blender_oracle(BlenderEngine engine, const OracleConfig& config) {
    return std::make_unique<BlenderOracle>(engine, config);
}

} // namespace cl
