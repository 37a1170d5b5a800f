#include "oracles/povray/povray.h"

#include "core/base/hash.h"
#include "core/image/image_io.h"
#include "oracles/common/cache.h"
#include "oracles/common/process.h"
#include "oracles/common/textures.h"
#include "oracles/povray/sdl.h"

#include <fmt/format.h>

#include <fstream>
#include <mutex>
#include <regex>
#include <unistd.h>

namespace cl {

namespace fs = std::filesystem;

std::string povray_version() {
    return tool_version("povray", R"(POV-Ray\s+([0-9][^\s]*))");
}

std::vector<std::string> povray_command(const fs::path& work_dir,
                                        const std::vector<std::string>& args, bool& sandboxed) {
    const std::string wd = fs::absolute(work_dir).string();
    std::vector<std::string> argv;
    sandboxed = !find_executable("bwrap").empty();
    if (sandboxed) {
        // Only what POV-Ray needs to run, read-only; its work folder is the one place it may
        // read or write of ours; no network, no other processes.
        argv = {"bwrap",
                "--ro-bind",
                "/usr",
                "/usr",
                "--symlink",
                "usr/lib",
                "/lib",
                "--symlink",
                "usr/lib64",
                "/lib64",
                "--symlink",
                "usr/bin",
                "/bin",
                "--ro-bind",
                "/etc/povray",
                "/etc/povray",
                "--ro-bind",
                "/etc/ld.so.cache",
                "/etc/ld.so.cache",
                "--dev",
                "/dev",
                "--proc",
                "/proc",
                "--tmpfs",
                "/tmp",
                "--bind",
                wd,
                wd,
                "--chdir",
                wd,
                "--setenv",
                "HOME",
                wd,
                "--unshare-all",
                "--die-with-parent"};
    }
    argv.push_back("povray");
    argv.insert(argv.end(), args.begin(), args.end());
    return argv;
}

std::string PovrayOracle::covers() const {
    return "camera, exact shapes (no tessellation), lights, local shading, mirror and glass "
           "recursion, shadows by ray casting";
}

std::string PovrayOracle::shares() const {
    return "the scene's parameters only (written as SDL; its own parser, intersection and "
           "shading), and OBJ meshes as our loader triangulates them";
}

std::string PovrayOracle::description() const {
    return "POV-Ray 3.7 ray tracer: exact camera, fade-based inverse-square lights, "
           "Lambert/phong/specular "
           "finishes, mirror, Fresnel glass, area lights by the midpoint rule";
}

std::vector<std::string> PovrayOracle::unsupported(const Scene& scene) const {
    // A missing binary is not a property of the scene: render() reports it as an oracle error,
    // so a run that expected POV-Ray shows the failure instead of a quiet n.a.
    return povray_unsupported(scene);
}

namespace {

/// POV-Ray's own render clock: its "Photon Time", "Radiosity Time" and "Trace Time" lines,
/// each "... (X seconds)", summed; parse and bounding are scene set-up, as is start-up.
double povray_render_seconds(const std::string& log) {
    static const std::regex line(R"((Photon|Radiosity|Trace) Time:[^\n(]*\(([0-9.]+) seconds\))");
    double sum = 0;
    for (auto it = std::sregex_iterator(log.begin(), log.end(), line); it != std::sregex_iterator();
         ++it)
        sum += std::stod((*it)[2].str());
    return sum;
}

/// POV's own error position, "File 'scene.pov' line 12:", mapped back to our scene file.
Diagnostic parse_failure(const Scene& scene, const Sdl& sdl, const std::string& log) {
    std::smatch m;
    SourceLoc loc{scene.file.string(), 0, 0};
    std::string what = "POV-Ray rejected the generated SDL";
    if (std::regex_search(log, m, std::regex(R"(File '[^']*' line (\d+):\s*(.*))"))) {
        const SourceLoc origin = sdl_origin(sdl, std::stoi(m[1]));
        if (origin.known()) loc = origin;
        what += fmt::format(" (scene.pov line {}: {})", m[1].str(), m[2].str());
    }
    Diagnostic d = make_error(loc, what, ErrorKind::tool);
    d.notes.push_back("last lines of its log:\n" + log_tail(log));
    return d;
}

/// Everything that decides the pixels besides the SDL: the cache key's settings and the
/// provenance's.
std::map<std::string, std::string> key_settings(const Scene& scene, Quality quality,
                                                const SdlOptions& so, const std::string& threads,
                                                const std::vector<OracleTexture>& textures) {
    const bool radiosity = so.radiosity.recursion_limit > 0;
    const int w = scene.image.width, h = scene.image.height;
    std::map<std::string, std::string> settings{
        {"quality", quality_name(quality)},
        {"width", std::to_string(w)},
        {"height", std::to_string(h)},
        {"area_light_grid", std::to_string(so.area_light_grid)},
        {"max_trace_level", std::to_string(so.max_trace_level)},
        {"adc_bailout", fmt::format("{}", so.adc_bailout)},
        {"fade_distance", fmt::format("{}", so.fade_distance)},
        {"output", "+FE (half EXR)"},
        {"antialias", "-A"},
        {"threads", threads}};
    if (radiosity) {
        const SdlRadiosity& r = so.radiosity;
        settings["radiosity"] =
            fmt::format("recursion_limit {} count {} nearest_count {} error_bound {} "
                        "pretrace_end {} low_error_factor {} adc_bailout {}",
                        r.recursion_limit, r.count, r.nearest_count, r.error_bound, r.pretrace_end,
                        r.low_error_factor, r.adc_bailout);
    }
    // The premultiplied textures the SDL names: their texels go into the key.
    for (const OracleTexture& t : textures)
        settings["texture:" + t.file] = texels_hash(t.image);
    return settings;
}

/// The work folder's povray.conf (file I/O restricted to the folder, no shell-outs: POV's own
/// security model), scene.pov and the textures it names.
Status write_inputs(const fs::path& work_dir, const Sdl& sdl,
                    const std::vector<OracleTexture>& textures) {
    std::error_code ec;
    fs::create_directories(work_dir / ".povray" / "3.7", ec);
    {
        std::ofstream conf(work_dir / ".povray" / "3.7" / "povray.conf");
        conf << "[File I/O Security]\nrestricted\n[Shellout Security]\nforbidden\n[Permitted "
                "Paths]\nread+write = .\n";
    }
    std::ofstream f(work_dir / "scene.pov");
    f << sdl.text;
    if (!f) return io_error((work_dir / "scene.pov").string(), "cannot write the SDL");
    return write_oracle_textures(textures, work_dir);
}

} // namespace

Expected<Reference> PovrayOracle::render(const Scene& scene, Quality quality,
                                         const fs::path& work_dir) const {
    const std::string version = povray_version();
    if (version.empty())
        return make_error(SourceLoc{}, "povray is not installed (Debian package povray)",
                          ErrorKind::tool);
    auto sdl_options = povray_sdl_options(scene, quality);
    if (!sdl_options) return sdl_options.error();
    const SdlOptions so = *sdl_options;
    const bool radiosity = so.radiosity.recursion_limit > 0;
    // Radiosity with more than one thread is not reproducible (oracles/CONVENTIONS.md "Sampling and
    // determinism"); +WT1 is.
    const std::string threads = radiosity ? "+WT1" : "+WT2";
    const Sdl sdl = write_sdl(scene, so);
    const int w = scene.image.width, h = scene.image.height;
    const std::vector<OracleTexture> textures = premultiplied_textures(scene);
    const std::map<std::string, std::string> settings =
        key_settings(scene, quality, so, threads, textures);
    const std::string key = reference_key(sdl.text, version, settings);
    const std::optional<ReferenceCache> cache = oracle_cache(m_config);
    if (auto hit = cached_reference(cache, m_config, name(), key)) return std::move(*hit);

    if (Status s = write_inputs(work_dir, sdl, textures); !s) return s.error();
    const double timeout = m_config.timeout_seconds > 0 ? m_config.timeout_seconds
                                                        : (quality == Quality::ci ? 120.0 : 1800.0);
    ProcessSpec spec;
    bool sandboxed = false;
    spec.argv = povray_command(work_dir,
                               {"-D", "+Iscene.pov", "+Oout.exr", "+FE", fmt::format("+W{}", w),
                                fmt::format("+H{}", h), "-A", "-UA", threads, "-P"},
                               sandboxed);
    // POV-Ray parses SDL made from a scene file anyone may have written: it runs sandboxed or
    // not at all (a line in the provenance would not stop a nightly run).
    if (!sandboxed)
        return make_error(SourceLoc{},
                          "bwrap (bubblewrap) is not on PATH: POV-Ray runs only in its sandbox; "
                          "install the Debian "
                          "package bubblewrap",
                          ErrorKind::tool);
    spec.work_dir = work_dir;
    spec.timeout_seconds = timeout;
    spec.env = {"HOME=" + work_dir.string()};
    Expected<ProcessResult> run = run_process(spec);
    if (!run) return run.error();
    if (run->exit_code != 0 || run->signal != 0 || !fs::exists(work_dir / "out.exr")) {
        if (run->log.find("Parse Error") != std::string::npos)
            return parse_failure(scene, sdl, run->log);
        return process_failure("povray", *run);
    }
    Expected<Image> img = read_image((work_dir / "out.exr").string());
    if (!img) return img.error();
    Reference ref;
    ref.image = Image(img->width(), img->height(), 3);
    for (int y = 0; y < img->height(); ++y)
        for (int x = 0; x < img->width(); ++x)
            ref.image.set_rgb(x, y, img->rgb(x, y));
    Provenance& p = ref.provenance;
    p.tool = "povray";
    p.version = version;
    p.settings = settings;
    p.settings["sandbox"] = "bwrap: /usr read-only, work folder the only writable place";
    p.samples = 1;
    p.input_hash = sha256_hex(sdl.text);
    p.wall_seconds = run->wall_seconds;
    p.log = run->log;
    std::smatch m;
    if (std::regex_search(run->log, m, std::regex(R"(Trace Time:\s+(.*))")))
        p.settings["trace_time"] = m[1];
    p.render_seconds = povray_render_seconds(run->log);
    store_reference(cache, name(), key, ref);
    return ref;
}

Expected<SdlOptions> povray_sdl_options(const Scene& scene, Quality quality) {
    SdlOptions so;
    so.area_light_grid = quality == Quality::ci ? 8 : 16;
    auto gi = povray_radiosity_settings(scene, quality == Quality::ci);
    if (!gi) return gi.error();
    so.radiosity = *gi;
    if (gi->area_light_grid > 0) so.area_light_grid = gi->area_light_grid;
    return so;
}

Status PovrayOracle::check_settings(const std::map<std::string, SettingValue>& settings) const {
    Scene probe;
    probe.check.settings["povray"] = settings;
    if (auto r = povray_radiosity_settings(probe, true); !r) return r.error();
    return Ok{};
}

std::unique_ptr<Oracle> make_povray_oracle(const OracleConfig& config) {
    return std::make_unique<PovrayOracle>(config);
}

} // namespace cl
