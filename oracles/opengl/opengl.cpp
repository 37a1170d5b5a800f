#include "oracles/opengl/opengl.h"
#include "core/base/overloaded.h"

#include "core/base/hash.h"
#include "core/image/image_io.h"
#include "core/image/texture.h"
#include "core/raster/raster.h"
#include "core/scene/tessellate.h"
#include "core/shading/lights.h"
#include "core/shadows/shadows.h"
#include "oracles/common/cache.h"
#include "oracles/common/process.h"
#include "oracles/common/scene_json.h"
#include "oracles/opengl/gl_protocol.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <optional>
#include <regex>
#include <unistd.h>

#ifndef CL_GL_HELPER_BUILD_PATH
#define CL_GL_HELPER_BUILD_PATH ""
#endif

namespace cl {

namespace fs = std::filesystem;

namespace {

constexpr const char* helper_name = "crosslight-gl";
constexpr const char* raster_method = "raster"; // whose knobs the oracle draws with
constexpr int lp_num_threads = 2;               // llvmpipe threads: the 2-core target machine
constexpr double ci_timeout_seconds = 60.0;     // a ci scene draws in well under a second
constexpr double full_timeout_seconds = 600.0;

constexpr const char* oracle_name = "opengl";
constexpr const char* shadow_lookup_key = "shadow_lookup"; // the one setting of the oracle's own

/// The raster knobs the oracle draws with: [check.settings.raster], overlaid by raster knobs
/// given in [check.settings.opengl] (so a study can sweep the oracle's map_size or samples on
/// its own, and a scene can draw the twin at other settings than the method).
std::map<std::string, SettingValue> drawn_raster_settings(const Scene& scene) {
    std::map<std::string, SettingValue> out;
    if (const auto m = scene.check.settings.find(raster_method); m != scene.check.settings.end())
        out = m->second;
    if (const auto o = scene.check.settings.find(oracle_name); o != scene.check.settings.end())
        for (const auto& [k, v] : o->second)
            if (k != shadow_lookup_key) out[k] = v;
    return out;
}

/// Raster knob values parsed with raster's own declarations (raster.h raster_knobs()): the
/// twins agree on names, ranges and defaults, and a bad value is bad_input at its location
/// exactly as the raster method reports it.
Expected<KnobValues> parse_raster_settings(const std::map<std::string, SettingValue>& given) {
    Options options;
    options.values = given;
    return parse_knobs(raster_method, raster_knobs(), options);
}

std::optional<SettingValue> raster_knob(const Scene& scene, const std::string& knob) {
    const std::map<std::string, SettingValue> drawn = drawn_raster_settings(scene);
    const auto k = drawn.find(knob);
    if (k == drawn.end()) return std::nullopt;
    return k->second;
}

/// The raster knobs that choose and tune the shadow technique: raster's shadow declarations
/// (core/shadows/shadows.h shadow_knobs()) and its volume_mode (core/raster/shadow_pass.h).
bool is_shadow_knob(const std::string& name) {
    return name == "volume_mode" || find_knob(shadows::shadow_knobs(), name) != nullptr;
}

Expected<gl::Settings> resolve_settings(const Scene& scene) {
    gl::Settings s;
    const std::map<std::string, SettingValue> drawn = drawn_raster_settings(scene);
    const Expected<KnobValues> knobs = parse_raster_settings(drawn);
    if (!knobs) return knobs.error();
    s.shading = knobs->choice("shading");
    s.depth = knobs->choice("depth");
    s.filter = knobs->choice("filter");
    // Raster's range (1..256) also keeps a frame within GL_MAX_TEXTURE_SIZE.
    const int64_t n = knobs->is_word("samples") ? scene.image.samples : knobs->integer("samples");
    // Shadow knobs: parsed above with raster's declarations, every one passed on resolved
    // (defaults filled in), so the child reads values and parses no knob of raster's.
    for (const auto& [knob, v] : knobs->all())
        if (is_shadow_knob(knob)) s.shadow_knobs[knob] = knobs->text(knob);
    if (auto m = scene.check.settings.find(oracle_name); m != scene.check.settings.end())
        if (auto k = m->second.find(shadow_lookup_key); k != m->second.end())
            s.shadow_lookup = k->second.text;
    if (s.shadow_lookup != "twin" && s.shadow_lookup != "hardware")
        return make_error(scene.check.settings.at(oracle_name).at(shadow_lookup_key).loc,
                          fmt::format("[check.settings.opengl] shadow_lookup = '{}': expected "
                                      "twin or hardware",
                                      s.shadow_lookup));
    // The raster method's ordered grid (core/raster/shading.h): 16 -> 4x4, 8 -> 2x4.
    const StrataGrid g = strata_grid(int(n));
    s.samples = int(n);
    s.grid_x = g.nx;
    s.grid_y = g.ny;
    return s;
}

/// The technique text of the raster knob (raster's default: map).
std::string shadow_technique(const Scene& scene) {
    const std::optional<SettingValue> v = raster_knob(scene, "shadows");
    return v ? v->text : "map";
}

std::mutex version_mutex;
std::map<std::string, std::string> known_versions;

} // namespace

Expected<fs::path> opengl_helper() {
    if (const char* env = std::getenv("CROSSLIGHT_GL"); env && *env) {
        if (::access(env, X_OK) == 0) return fs::path(env);
        return make_error(
            SourceLoc{},
            fmt::format(
                "CROSSLIGHT_GL = '{}' is not an executable file ({} draws the opengl oracle)", env,
                helper_name),
            ErrorKind::tool);
    }
    std::vector<fs::path> tried;
    std::error_code ec;
    const fs::path self = fs::read_symlink("/proc/self/exe", ec);
    if (!ec) tried.push_back(self.parent_path() / helper_name);
    if (*CL_GL_HELPER_BUILD_PATH) tried.push_back(CL_GL_HELPER_BUILD_PATH);
    for (const fs::path& p : tried)
        if (::access(p.c_str(), X_OK) == 0) return p;
    std::string where;
    for (const fs::path& p : tried)
        where += "\n  " + p.string();
    Diagnostic d = make_error(
        SourceLoc{},
        fmt::format("{} (the opengl oracle's drawing program) was not found", helper_name),
        ErrorKind::tool);
    d.notes.push_back("looked in:" + where +
                      "\nbuild the target crosslight-gl, or set CROSSLIGHT_GL to its path");
    return d;
}

Expected<std::string> opengl_version(const fs::path& helper, double timeout_seconds) {
    std::lock_guard lock(version_mutex);
    if (auto it = known_versions.find(helper.string()); it != known_versions.end())
        return it->second;
    const TempPath probe(fs::temp_directory_path() /
                         fmt::format("crosslight-gl-version-{}", ::getpid()));
    const fs::path& dir = probe.path(); // removed when done, or by an interrupt
    std::error_code ec;
    fs::create_directories(dir, ec);
    ProcessSpec spec;
    spec.argv = {helper.string(), "--version"};
    spec.work_dir = dir;
    spec.timeout_seconds = timeout_seconds;
    spec.log_file = dir / "version.log";
    spec.env = {fmt::format("LP_NUM_THREADS={}", lp_num_threads), "GALLIUM_DRIVER=llvmpipe"};
    Expected<ProcessResult> r = run_process(spec);
    if (!r) return r.error();
    if (r->exit_code != 0 || r->signal != 0) return process_failure(helper_name, *r);
    std::smatch v, g;
    if (!std::regex_search(r->log, v, std::regex(R"(GL_VERSION=([^\n]*))")) ||
        !std::regex_search(r->log, g, std::regex(R"(GL_RENDERER=([^\n]*))"))) {
        Diagnostic d =
            make_error(SourceLoc{}, fmt::format("{} --version printed no GL strings", helper_name),
                       ErrorKind::tool);
        d.notes.push_back("its output:\n" + log_tail(r->log));
        return d;
    }
    const std::string version = v[1].str() + " | " + g[1].str();
    known_versions[helper.string()] = version;
    return version;
}

std::string OpenglOracle::description() const {
    return "OpenGL 4.5 core on Mesa llvmpipe (OSMesa, headless) in a separate process: GL "
           "rasterization rules, "
           "float depth buffer, GLSL transcriptions of every local lighting model, GL texture "
           "filtering, RGBA32F; shadows: depth-texture maps (2D, cube, hardware compare), "
           "stencil volumes (z-pass, z-fail, wrap ops), planar projection";
}

std::string OpenglOracle::covers() const {
    return "raster's camera matrices, clipping, rasterization rules (coverage exactly), depth "
           "test, back-face culling, every local lighting model in float GLSL, texture filtering "
           "and GL's own mipmaps (glGenerateMipmap), and the shadow techniques: light frusta, "
           "bias, map lookups, stencil-volume silhouettes and caps, planar projection";
}

std::string OpenglOracle::shares() const {
    return "inputs only: the tessellated triangles (cl_scene tessellate), the scene's "
           "parameters (scene_to_json), texture level 0 and the written definitions "
           "(core/raster/shading.h, shadow_pass.h); crosslight-gl links none of cl_raster, "
           "cl_shadows, cl_shading (its matrices, culling, frusta, bias, volumes and planar "
           "projection are oracles/opengl/gl_geometry.cpp), so it does not share their bugs. "
           "Not covered: tessellation (both draw the same triangles)";
}

std::vector<std::string> OpenglOracle::unsupported(const Scene& scene) const {
    std::vector<std::string> why;
    std::vector<bool> reported(scene.materials.size(), false);
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        if (std::holds_alternative<Csg>(o.shape))
            why.push_back(fmt::format("object {}: CSG has no triangle mesh to draw", i));
        if (const auto* mesh = std::get_if<Mesh>(&o.shape); mesh && !mesh->data)
            why.push_back(fmt::format("object {}: mesh '{}' was not loaded", i, mesh->file));
        const int mi = scene.material_index_of(o);
        if (mi < 0) {
            why.push_back(fmt::format("object {} uses unknown material '{}'", i, o.material));
            continue;
        }
        if (reported[size_t(mi)]) continue;
        reported[size_t(mi)] = true;
        const Material& m = scene.materials[size_t(mi)];
        if (std::holds_alternative<Mirror>(m.model))
            why.push_back(fmt::format(
                "material '{}' is a mirror: needs recursive rays, not a local GL shader", m.name));
        if (std::holds_alternative<Glass>(m.model))
            why.push_back(fmt::format(
                "material '{}' is glass: needs recursive rays, not a local GL shader", m.name));
    }
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        if (std::holds_alternative<AreaLight>(scene.lights[i].shape))
            why.push_back(
                fmt::format("light '{}' is an area light: the GL shaders know only delta lights",
                            light_label(scene, i)));
    }
    // Shadows: map (2D and cube depth textures), volume (stencil, z-pass / z-fail) and planar
    // are drawn for point, spot and directional lights; area lights are refused above, so
    // soft = pcss (area lights only) never applies here.
    const std::string technique = shadow_technique(scene);
    size_t casters = 0;
    for (const Light& l : scene.lights)
        casters += l.shadows ? 1 : 0;
    const std::optional<SettingValue> soft = raster_knob(scene, "soft");
    for (size_t i = 0; i < scene.lights.size(); ++i)
        if (technique != "none" && soft && soft->text == "pcss" && scene.lights[i].shadows &&
            std::holds_alternative<AreaLight>(scene.lights[i].shape))
            why.push_back(
                fmt::format("light '{}': soft = pcss (percentage-closer soft shadows of an "
                            "area light) has no GL transcription",
                            light_label(scene, i)));
    if (technique != "none" && casters > size_t(gl::max_shadow_lights))
        why.push_back(fmt::format("{} lights cast shadows: one GL draw holds at most {} shadow "
                                  "slots (two RGBA32F shadow targets)",
                                  casters, gl::max_shadow_lights));
    if (scene.lights.size() > size_t(gl::max_lights))
        why.push_back(fmt::format("{} lights: the shaders hold at most {}", scene.lights.size(),
                                  gl::max_lights));
    return why;
}

namespace {

/// Everything that decides the pixels besides the exported scene: the cache key's settings
/// and the provenance's. Texture files are referenced by path in the export: their content
/// goes in here.
std::map<std::string, std::string> key_settings(const Scene& scene, const gl::Settings& st) {
    std::map<std::string, std::string> settings{
        {"shading", st.shading},
        {"depth", st.depth},
        {"filter", st.filter},
        {"samples", fmt::format("{} ({} x {} ordered grid, box resolve; not MSAA)", st.samples,
                                st.grid_x, st.grid_y)},
        {"width", std::to_string(scene.image.width)},
        {"height", std::to_string(scene.image.height)},
        {"LP_NUM_THREADS", std::to_string(lp_num_threads)},
        {"framebuffer", "RGBA32F + DEPTH_COMPONENT32F"},
        {"count_fragments", st.count_fragments ? "true" : "false"},
        {"shadow_lookup", st.shadow_lookup},
        {"mipmaps", "glGenerateMipmap (of the level 0 the parent sends)"}};
    for (const auto& [k, v] : st.shadow_knobs)
        settings["raster." + k] = v;
    for (const Material& m : scene.materials)
        if (m.texture) {
            std::ifstream f(m.texture->path, std::ios::binary);
            const std::string bytes((std::istreambuf_iterator<char>(f)), {});
            settings["texture:" + m.texture->file] = sha256_hex(bytes);
        }
    return settings;
}

/// The tessellation of every object in world space, in object order: the one input the
/// drawing shares with the raster method (gl_protocol.h GEOMETRY).
Expected<std::string> tessellated_geometry(const Scene& scene) {
    std::vector<TriangleMesh> meshes;
    for (const Object& o : scene.objects) {
        Expected<TriangleMesh> mesh = tessellate(o);
        if (!mesh) return mesh.error();
        meshes.push_back(std::move(*mesh));
    }
    return gl::geometry_bytes(meshes);
}

/// Writes the helper's inputs into `work_dir` (gl_protocol.h): the exported scene, its
/// geometry, the settings and each textured material's level 0 (the loader's decoded copy).
Status write_inputs(const Scene& scene, const gl::Settings& st, const std::string& exported,
                    const std::string& geometry, const fs::path& work_dir) {
    std::error_code ec;
    fs::create_directories(work_dir, ec);
    {
        std::ofstream f(work_dir / "settings.json");
        f << gl::to_json(st).dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
        std::ofstream g(work_dir / "scene.json");
        g << exported << "\n";
        std::ofstream h(work_dir / "geometry.bin", std::ios::binary);
        h << geometry;
        if (!f || !g || !h) return io_error(work_dir.string(), "cannot write the oracle's inputs");
    }
    for (size_t k = 0; k < scene.materials.size(); ++k) {
        const Material& m = scene.materials[k];
        if (!m.texture) continue;
        Expected<std::shared_ptr<const Texture>> t = texture_of(*m.texture);
        if (!t) return t.error();
        const fs::path file = work_dir / fmt::format("texture_{}.exr", k);
        if (Status w = write_image(file.string(), (*t)->level(0)); !w) return w.error();
    }
    return Ok{};
}

/// Runs crosslight-gl on the inputs write_inputs put in `work_dir`. A refused scene is bad
/// input, any other failure the tool's.
Expected<ProcessResult> run_helper(const fs::path& helper, const Scene& scene,
                                   const fs::path& work_dir, double timeout) {
    ProcessSpec spec;
    spec.argv = {helper.string(), "render", "scene.json", "geometry.bin", "settings.json", "."};
    spec.work_dir = work_dir;
    spec.timeout_seconds = timeout;
    spec.env = {fmt::format("LP_NUM_THREADS={}", lp_num_threads), "GALLIUM_DRIVER=llvmpipe"};
    Expected<ProcessResult> run = run_process(spec);
    if (!run) return run.error();
    if (run->exit_code == gl::exit_bad_input && run->signal == 0) {
        Diagnostic d =
            make_error(SourceLoc{scene.file.string(), 0, 0}, "crosslight-gl refused the scene");
        d.notes.push_back("its log:\n" + log_tail(run->log));
        return d;
    }
    if (run->exit_code != 0 || run->signal != 0 || !fs::exists(work_dir / "color.exr"))
        return process_failure(helper_name, *run);
    return run;
}

/// The helper's outputs: color.exr and its AOVs into `ref`, and info.json, whose shadow slots
/// name the shadow:<light> AOVs (V per light, 1 lit, 0 shadowed); `shadow_techniques` lists
/// them for the provenance.
Expected<nlohmann::json> read_outputs(const fs::path& work_dir, const ProcessResult& run,
                                      Reference& ref, std::string& shadow_techniques) {
    Expected<Image> img = read_image((work_dir / "color.exr").string());
    if (!img) return img.error();
    ref.image = std::move(*img);
    for (const char* aov : {"coverage", "depth", "distance", "fragments"}) {
        const fs::path p = work_dir / fmt::format("aov_{}.exr", aov);
        if (!fs::exists(p)) continue;
        Expected<Image> a = read_image(p.string());
        if (!a) return a.error();
        ref.aovs[aov] = std::move(*a);
    }
    nlohmann::json info;
    try {
        std::ifstream f(work_dir / "info.json");
        f >> info;
    } catch (const nlohmann::json::exception& e) {
        Diagnostic d = make_error(
            SourceLoc{}, std::string("crosslight-gl wrote no readable info.json: ") + e.what(),
            ErrorKind::tool);
        d.notes.push_back("its log:\n" + log_tail(run.log));
        return d;
    }
    for (const nlohmann::json& slot : info.value("shadow_slots", nlohmann::json::array())) {
        const std::string aov = slot.value("aov", ""), file = slot.value("file", "");
        Expected<Image> a = read_image((work_dir / file).string());
        if (!a) return a.error();
        ref.aovs[aov] = std::move(*a);
        shadow_techniques += fmt::format(
            "{}{} = {}{}", shadow_techniques.empty() ? "" : ", ", aov, slot.value("technique", ""),
            slot.value("fallback", "").empty() ? "" : " (" + slot.value("fallback", "") + ")");
    }
    return info;
}

/// The GL context the helper reported (info.json) and its timings, into the provenance.
void describe_run(Provenance& p, const nlohmann::json& info, const ProcessResult& run,
                  const std::string& shadow_techniques) {
    p.settings["GL_VERSION"] = info.value("gl_version", "");
    p.settings["GL_RENDERER"] = info.value("gl_renderer", "");
    p.settings["GLSL"] = info.value("glsl_version", "");
    p.settings["profile"] = info.value("profile", "");
    p.settings["triangles"] = std::to_string(info.value("triangles", int64_t(0)));
    p.settings["LP_NUM_THREADS (child)"] = info.value("lp_num_threads", "");
    if (!shadow_techniques.empty()) p.settings["shadow techniques"] = shadow_techniques;
    p.wall_seconds = run.wall_seconds;
    // The child's own clock: upload, shadow passes and frames, without process start-up and
    // the GL context (what a study times an oracle by).
    p.render_seconds = info.value("total_seconds", 0.0);
    // Timings do not change the pixels: they go to the log, not into the settings.
    p.log =
        run.log + fmt::format("\n[crosslight-gl] upload {:.4f} s, shadow passes {:.4f} s, frames "
                              "{} s, total {:.4f} s "
                              "(process {:.4f} s)\n",
                              info.value("upload_seconds", 0.0), info.value("shadow_seconds", 0.0),
                              info.value("frame_seconds", nlohmann::json::array())
                                  .dump(-1, ' ', false, nlohmann::json::error_handler_t::replace),
                              info.value("total_seconds", 0.0), run.wall_seconds);
}

} // namespace

Expected<Reference> OpenglOracle::render(const Scene& scene, Quality quality,
                                         const fs::path& work_dir) const {
    if (const auto why = unsupported(scene); !why.empty())
        return make_error(scene.check.loc.known() ? scene.check.loc
                                                  : SourceLoc{scene.file.string(), 0, 0},
                          "the opengl oracle cannot draw this scene: " + why.front());
    Expected<gl::Settings> st = resolve_settings(scene);
    if (!st) return st.error();
    const double timeout =
        m_config.timeout_seconds > 0
            ? m_config.timeout_seconds
            : (quality == Quality::ci ? ci_timeout_seconds : full_timeout_seconds);
    Expected<fs::path> helper = opengl_helper();
    if (!helper) return helper.error();
    Expected<std::string> version = opengl_version(*helper, timeout);
    if (!version) return version.error();

    const std::string exported =
        scene_to_json(scene).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    // The scene is given as data (a scene changed in memory draws as well as a file): its
    // export and its tessellation, whose hash joins the key (a mesh's triangles are not in
    // the export, only its file name).
    Expected<std::string> geometry = tessellated_geometry(scene);
    if (!geometry) return geometry.error();
    std::map<std::string, std::string> settings = key_settings(scene, *st);
    settings["geometry"] = sha256_hex(*geometry);
    const std::string key = reference_key(exported, *version, settings);
    const std::optional<ReferenceCache> cache = oracle_cache(m_config);
    if (auto hit = cached_reference(cache, m_config, name(), key)) return std::move(*hit);

    if (Status w = write_inputs(scene, *st, exported, *geometry, work_dir); !w) return w.error();
    Expected<ProcessResult> run = run_helper(*helper, scene, work_dir, timeout);
    if (!run) return run.error();
    Reference ref;
    std::string shadow_techniques;
    Expected<nlohmann::json> info = read_outputs(work_dir, *run, ref, shadow_techniques);
    if (!info) return info.error();
    Provenance& p = ref.provenance;
    p.tool = "opengl";
    p.version = *version;
    p.settings = settings;
    p.samples = st->samples;
    p.input_hash = sha256_hex(exported);
    describe_run(p, *info, *run, shadow_techniques);
    store_reference(cache, name(), key, ref);
    return ref;
}

Status OpenglOracle::check_settings(const std::map<std::string, SettingValue>& settings) const {
    std::map<std::string, SettingValue> raster_overrides;
    for (const auto& [key, value] : settings) {
        if (key != shadow_lookup_key) {
            if (!find_knob(raster_knobs(), key))
                return make_error(value.loc,
                                  fmt::format("[check.settings.opengl]: unknown setting '{}' (the "
                                              "oracle takes shadow_lookup and the raster knobs)",
                                              key));
            // GLSL computes in its own float32 (highp) arithmetic: raster's precision knob
            // would be accepted and never used.
            if (key == "precision")
                return make_error(value.loc, "[check.settings.opengl]: 'precision' is raster's own "
                                             "arithmetic; the GL oracle draws in GLSL's float32");
            raster_overrides[key] = value;
            continue;
        }
        if (value.text != "twin" && value.text != "hardware")
            return make_error(value.loc,
                              fmt::format("[check.settings.opengl] shadow_lookup = '{}': expected "
                                          "twin or hardware",
                                          value.text));
    }
    // A raster knob given here is checked with raster's declarations (range, type), at its place.
    if (Expected<KnobValues> k = parse_raster_settings(raster_overrides); !k) return k.error();
    return Ok{};
}

Expected<gl::Settings> opengl_settings(const Scene& scene) {
    return resolve_settings(scene);
}

Status write_opengl_inputs(const Scene& scene, const gl::Settings& settings, const fs::path& dir) {
    Expected<std::string> geometry = tessellated_geometry(scene);
    if (!geometry) return geometry.error();
    const std::string exported =
        scene_to_json(scene).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    return write_inputs(scene, settings, exported, *geometry, dir);
}

std::unique_ptr<Oracle> make_opengl_oracle(const OracleConfig& config) {
    return std::make_unique<OpenglOracle>(config);
}

} // namespace cl
