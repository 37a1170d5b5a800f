/// cl_bench's rasterizer cases: our raster method (core/raster/raster.h) against the opengl
/// oracle's drawing program crosslight-gl (OpenGL 4.5 on Mesa llvmpipe, oracles/opengl) on the
/// same scene text, in the same run (ARCHITECTURE.md "Performance": "rasterizer against llvmpipe on the
/// same frames").
///
/// Scenes (the repo's files, the [image] width/height rewritten in memory; every other line as
/// written, so samples, shading and lights are the scene's):
/// - million: scenes/raster/million-triangles.toml, a 1,002,000-triangle sphere, Phong, 1 spp.
/// - fill:    scenes/raster/sphere-highlight.toml (128^2 in the repo), a 16-segment sphere with
///            a tight Phong highlight, 4 spp: few triangles, so the frame is fragment-bound.
/// Each at 1024 x 1024; the fill scene also at 64 x 64, the tiny variant the smoke test runs.
///
/// What is timed
/// - ours: RasterMethod::render() with Options{} (the scene's knobs: phong, reversed depth),
///   one warm-up render, then the median over the iterations of the wall time and of the
///   process CPU time (all threads) around render(). render() tessellates every object itself;
///   crosslight-gl is given the tessellation (write_opengl_inputs), outside its timed frames. So tessellation is
///   EXCLUDED from both: its cost for the same scene (core/scene/tessellate.h tessellate() of
///   every object, the fastest of 3 runs, wall and CPU) is subtracted from our render time. The
///   summary also prints the ratio with tessellation INCLUDED in both: our whole render() against
///   llvmpipe's frame + that same tessellation cost (the oracle sends the same tessellate();
///   its upload_seconds also holds vertex packing and the buffer copy, so it is printed apart).
/// - llvmpipe: one `crosslight-gl render scene.json geometry.bin settings.json outdir` process with
///   LP_NUM_THREADS=2 and settings frames = N (the same frame drawn N times, each one timed from
///   clear to glFinish in info.json frame_seconds / frame_cpu_seconds); frame 1 carries
///   llvmpipe's shader JIT and is dropped, the median of the others is the steady frame time.
///   Process start, context creation, upload and read-back are outside those timings.
///   count_fragments = false: the fragment-counting image store turns off early depth tests
///   (gl_main.cpp), which would slow llvmpipe down for a figure it does not need.
/// - fragments: ours = the raster counter fragments_shaded (samples shaded after the depth
///   test); llvmpipe = samples covered (aov_coverage summed over pixels x samples per pixel).
///   With back faces culled on a convex sphere both are the covered samples.
/// Threads: ours cl::set_thread_count(2) (bench_main.cpp), llvmpipe LP_NUM_THREADS=2.

#include "raster_bench.h"

#include "core/base/parallel.h"
#include "core/image/image_io.h"
#include "core/raster/raster.h"
#include "core/scene/loader.h"
#include "core/scene/tessellate.h"
#include "core/shading/lights.h"
#include "oracles/common/process.h"
#include "oracles/opengl/gl_protocol.h"
#include "oracles/opengl/opengl.h"

#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <time.h>
#include <unistd.h>

#ifndef CL_BENCH_SCENE_DIR
#define CL_BENCH_SCENE_DIR ""
#endif

namespace cl::bench {
namespace {

namespace fs = std::filesystem;

constexpr int gl_threads = 2; ///< LP_NUM_THREADS: the same 2 cores our renderer uses

enum class Case { million, fill };

const char* case_name(Case c) {
    return c == Case::million ? "million" : "fill";
}
const char* case_file(Case c) {
    return c == Case::million ? "million-triangles.toml" : "sphere-highlight.toml";
}

/// Per-frame figures of one side, one scene/size.
struct Figures {
    double wall = 0, cpu = 0;           ///< seconds per frame (median), tessellation excluded
    double whole_wall = 0;              ///< ours: median render() wall, tessellation included
    double upload = 0;                  ///< GL: upload_seconds (tessellation, packing, copy)
    double tess_wall = 0, tess_cpu = 0; ///< ours: the subtracted tessellation
    double fragments = 0;               ///< per frame
    int64_t triangles = 0;
    int frames = 0; ///< timed frames behind the median
    int width = 0, height = 0, samples = 0;
    std::string note;
};

std::map<std::string, Figures> g_ours, g_gl;
std::mutex g_mutex;

double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

double median(std::vector<double> v) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    const size_t n = v.size();
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

fs::path scene_path(Case c) {
    return fs::path(CL_BENCH_SCENE_DIR) / case_file(c);
}

/// The scene file's text with [image] width and height set to `size`.
Expected<std::string> scene_text(Case c, int size) {
    std::ifstream in(scene_path(c));
    if (!in) return make_error(SourceLoc{scene_path(c).string(), 0, 0}, "cannot read the scene");
    std::ostringstream out;
    std::string line, section;
    int replaced = 0;
    while (std::getline(in, line)) {
        if (!line.empty() && line[0] == '[') section = line;
        if (section == "[image]" && (line.rfind("width", 0) == 0 || line.rfind("height", 0) == 0)) {
            line = fmt::format("{} = {}", line.rfind("width", 0) == 0 ? "width" : "height", size);
            ++replaced;
        }
        out << line << '\n';
    }
    if (replaced != 2)
        return make_error(SourceLoc{scene_path(c).string(), 0, 0},
                          "the scene's [image] has no width and height lines to rewrite");
    return out.str();
}

std::string key(Case c, int size) {
    return fmt::format("{}/{}", case_name(c), size);
}

void BM_Raster(benchmark::State& state, Case c) {
    const int size = int(state.range(0));
    const auto text = scene_text(c, size);
    if (!text) {
        state.SkipWithError(text.error().message.c_str());
        return;
    }
    const auto scene = load_scene_from_string(*text, scene_path(c));
    if (!scene) {
        state.SkipWithError(("scene: " + scene.error().format()).c_str());
        return;
    }
    // Tessellation of the same objects, the cost render() pays and crosslight-gl's frames do not.
    Figures fig;
    fig.tess_wall = 1e300;
    for (int run = 0; run < 3; ++run) {
        const double c0 = process_cpu_seconds();
        const auto t0 = std::chrono::steady_clock::now();
        int64_t tris = 0;
        for (const Object& o : scene->objects) {
            auto m = tessellate(o);
            if (m) tris += int64_t(m->triangle_count());
        }
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double cpu = process_cpu_seconds() - c0;
        fig.triangles = tris;
        if (wall < fig.tess_wall) fig.tess_wall = wall, fig.tess_cpu = cpu;
    }
    const auto method = make_raster_method();
    Options options;
    auto warm = method->render(*scene, options); // first touch of the buffers, not timed
    if (!warm) {
        state.SkipWithError(("raster failed: " + warm.error().format()).c_str());
        return;
    }
    fig.fragments = warm->counters["fragments_shaded"];
    std::vector<double> walls, cpus;
    for (auto _ : state) {
        const double c0 = process_cpu_seconds();
        const auto t0 = std::chrono::steady_clock::now();
        auto r = method->render(*scene, options);
        const double wall =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const double cpu = process_cpu_seconds() - c0;
        if (!r) {
            state.SkipWithError(("raster failed: " + r.error().format()).c_str());
            return;
        }
        benchmark::DoNotOptimize(r->image.at(0, 0, 0));
        walls.push_back(wall);
        cpus.push_back(cpu);
    }
    fig.whole_wall = median(walls);
    fig.wall = fig.whole_wall - fig.tess_wall;
    fig.cpu = median(cpus) - fig.tess_cpu;
    fig.frames = int(walls.size());
    fig.width = scene->image.width;
    fig.height = scene->image.height;
    fig.samples = scene->image.samples;
    state.counters["fps"] = 1.0 / fig.wall;
    state.counters["Mfrag/s"] = fig.fragments / fig.wall * 1e-6;
    state.counters["tess_ms"] = fig.tess_wall * 1e3;
    std::lock_guard lock(g_mutex);
    g_ours[key(c, size)] = fig;
}

void BM_GL(benchmark::State& state, Case c) {
    const int size = int(state.range(0));
    const int frames = int(state.range(1));
    const auto helper = opengl_helper();
    if (!helper) {
        state.SkipWithError(("skipped: no crosslight-gl: " + helper.error().message).c_str());
        return;
    }
    const auto text = scene_text(c, size);
    if (!text) {
        state.SkipWithError(text.error().message.c_str());
        return;
    }
    const auto scene = load_scene_from_string(*text, scene_path(c));
    if (!scene) {
        state.SkipWithError(("scene: " + scene.error().format()).c_str());
        return;
    }
    const fs::path work = fs::temp_directory_path() /
                          fmt::format("cl_bench_gl_{}_{}_{}", ::getpid(), case_name(c), size);
    fs::remove_all(work);
    fs::create_directories(work / "out");
    {
        Expected<gl::Settings> st = opengl_settings(*scene);
        if (!st) {
            state.SkipWithError(("settings: " + st.error().format()).c_str());
            return;
        }
        st->count_fragments = false;
        st->frames = frames;
        if (Status w = write_opengl_inputs(*scene, *st, work / "out"); !w) {
            state.SkipWithError(("inputs: " + w.error().format()).c_str());
            return;
        }
    }
    ProcessSpec spec;
    spec.argv = {helper->string(),
                 "render",
                 (work / "out" / "scene.json").string(),
                 (work / "out" / "geometry.bin").string(),
                 (work / "out" / "settings.json").string(),
                 (work / "out").string()};
    spec.work_dir = work;
    spec.timeout_seconds = 600;
    spec.env = {fmt::format("LP_NUM_THREADS={}", gl_threads), "GALLIUM_DRIVER=llvmpipe"};
    Figures fig;
    for (auto _ : state) {
        auto run = run_process(spec);
        if (!run) {
            state.SkipWithError(("crosslight-gl: " + run.error().message).c_str());
            fs::remove_all(work);
            return;
        }
        if (run->exit_code != 0) {
            state.SkipWithError(("crosslight-gl failed: " + log_tail(run->log, 5)).c_str());
            fs::remove_all(work);
            return;
        }
    }
    nlohmann::json info;
    try {
        std::ifstream in(work / "out" / "info.json");
        info = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
        state.SkipWithError(fmt::format("info.json: {}", e.what()).c_str());
        fs::remove_all(work);
        return;
    }
    auto walls = info.at("frame_seconds").get<std::vector<double>>();
    auto cpus = info.at("frame_cpu_seconds").get<std::vector<double>>();
    if (walls.size() > 1) { // frame 1 includes llvmpipe's shader JIT
        walls.erase(walls.begin());
        cpus.erase(cpus.begin());
    }
    fig.wall = median(walls);
    fig.cpu = median(cpus);
    fig.upload = info.value("upload_seconds", 0.0);
    fig.frames = int(walls.size());
    fig.triangles = info.value("triangles", int64_t(0));
    fig.width = scene->image.width;
    fig.height = scene->image.height;
    fig.samples = scene->image.samples;
    fig.note = fmt::format("{}, LP_NUM_THREADS={}", info.value("gl_renderer", std::string("?")),
                           info.value("lp_num_threads", std::string("?")));
    const auto cov = read_image((work / "out" / "aov_coverage.exr").string());
    fs::remove_all(work);
    if (!cov) {
        state.SkipWithError(("aov_coverage.exr: " + cov.error().message).c_str());
        return;
    }
    double covered = 0; // fraction of samples per pixel, summed in double
    for (int j = 0; j < cov->height(); ++j)
        for (int i = 0; i < cov->width(); ++i)
            covered += cov->at(i, j, 0);
    fig.fragments = covered * fig.samples;
    state.counters["fps"] = fig.wall > 0 ? 1.0 / fig.wall : 0;
    state.counters["Mfrag/s"] = fig.wall > 0 ? fig.fragments / fig.wall * 1e-6 : 0;
    std::lock_guard lock(g_mutex);
    g_gl[key(c, size)] = fig;
}

// Ours: 10 timed renders at 1024^2 (after one warm-up), 3 on the tiny variant. llvmpipe: one
// process drawing 11 frames (10 timed after the JIT frame), 3 on the tiny variant.
BENCHMARK_CAPTURE(BM_Raster, million, Case::million)
    ->Arg(1024)
    ->Iterations(10)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GL, million, Case::million)
    ->Args({1024, 11})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Raster, fill, Case::fill)
    ->Arg(1024)
    ->Iterations(10)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GL, fill, Case::fill)
    ->Args({1024, 11})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Raster, fill, Case::fill)
    ->Arg(64)
    ->Iterations(3)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_GL, fill, Case::fill)
    ->Args({64, 3})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

} // namespace

std::optional<double> raster_fps_ratio(const char* case_name, int size) {
    const std::string k = fmt::format("{}/{}", case_name, size);
    const auto o = g_ours.find(k), g = g_gl.find(k);
    if (o == g_ours.end() || g == g_gl.end() || !(o->second.wall > 0)) return std::nullopt;
    return g->second.wall / o->second.wall;
}

void print_raster_summary() {
    std::printf("raster vs llvmpipe (ours: %d threads, cl::set_thread_count; llvmpipe: "
                "LP_NUM_THREADS=%d; tessellation excluded from both unless stated):\n",
                thread_count(), gl_threads);
    std::set<std::string> keys;
    for (const auto& [k, v] : g_ours)
        keys.insert(k);
    for (const auto& [k, v] : g_gl)
        keys.insert(k);
    if (keys.empty()) std::printf("  n/a (no raster case run)\n");
    for (const std::string& k : keys) {
        const auto o = g_ours.find(k), g = g_gl.find(k);
        const Figures* any = o != g_ours.end() ? &o->second : &g->second;
        std::printf("  %s: %lld triangles, %d x %d x %d sample(s)\n", k.c_str(),
                    static_cast<long long>(any->triangles), any->width, any->height, any->samples);
        if (o != g_ours.end()) {
            const Figures& f = o->second;
            std::printf(
                "    ours    : %.2f fps wall, %.2f fps CPU | %.1f Mfrag/s wall, %.1f Mfrag/s "
                "CPU | %.0f fragments_shaded; median of %d renders %.4f s wall %.4f CPU-s "
                "minus tessellation %.4f s / %.4f CPU-s\n",
                1 / f.wall, 1 / f.cpu, f.fragments / f.wall * 1e-6, f.fragments / f.cpu * 1e-6,
                f.fragments, f.frames, f.whole_wall, f.cpu + f.tess_cpu, f.tess_wall, f.tess_cpu);
        } else {
            std::printf("    ours    : n/a (case not run or failed)\n");
        }
        if (g != g_gl.end()) {
            const Figures& f = g->second;
            std::printf(
                "    llvmpipe: %.2f fps wall, %.2f fps CPU | %.1f Mfrag/s wall, %.1f Mfrag/s "
                "CPU | %.0f samples covered; median of %d frames %.4f s wall %.4f CPU-s; "
                "upload (untimed in frames) %.4f s (%s)\n",
                1 / f.wall, 1 / f.cpu, f.fragments / f.wall * 1e-6, f.fragments / f.cpu * 1e-6,
                f.fragments, f.frames, f.wall, f.cpu, f.upload, f.note.c_str());
        } else {
            std::printf("    llvmpipe: n/a (case not run, or crosslight-gl missing / failed)\n");
        }
        if (o != g_ours.end() && g != g_gl.end()) {
            const Figures &a = o->second, &b = g->second;
            // Tessellation included in both: the same tessellate() cost added to the GL frame.
            const double gl_wall_tess = b.wall + a.tess_wall, gl_cpu_tess = b.cpu + a.tess_cpu;
            std::printf("    ratio ours/llvmpipe: fps wall %.3f, fps CPU %.3f | frag/s wall %.3f, "
                        "frag/s CPU %.3f | tessellation included in both: fps wall %.3f, fps CPU "
                        "%.3f   [ARCHITECTURE.md target >= 1.0]\n",
                        b.wall / a.wall, b.cpu / a.cpu,
                        (a.fragments / a.wall) / (b.fragments / b.wall),
                        (a.fragments / a.cpu) / (b.fragments / b.cpu), gl_wall_tess / a.whole_wall,
                        gl_cpu_tess / (a.cpu + a.tess_cpu));
        }
    }
}

} // namespace cl::bench
