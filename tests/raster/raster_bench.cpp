// Timing of the raster method on a scene file (not a ctest):
//   raster_bench SCENE.toml [threads] [repeats] [--set k=v ...]
// prints wall time per frame, triangles/s (triangles_in) and fragments/s (fragments_shaded),
// best of `repeats` frames.

#include "core/base/parallel.h"
#include "core/raster/raster.h"
#include "core/scene/loader.h"

#include <cstdio>
#include <cstdlib>
#include <string>

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: raster_bench SCENE.toml [threads] [repeats] [k=v ...]\n");
        return 2;
    }
    auto scene = cl::load_scene(argv[1]);
    if (!scene) {
        std::fprintf(stderr, "%s\n", scene.error().format().c_str());
        return 2;
    }
    const int threads = argc > 2 ? std::atoi(argv[2]) : 0;
    const int repeats = argc > 3 ? std::atoi(argv[3]) : 3;
    cl::Options options;
    for (int i = 4; i < argc; ++i) {
        const std::string kv = argv[i];
        const size_t eq = kv.find('=');
        if (eq != std::string::npos) options.values[kv.substr(0, eq)] = {kv.substr(eq + 1), {}};
    }
    cl::set_thread_count(threads);
    auto method = cl::make_raster_method();
    double best = 1e300;
    cl::RenderResult last;
    for (int r = 0; r < repeats; ++r) {
        auto res = method->render(*scene, options);
        if (!res) {
            std::fprintf(stderr, "%s\n", res.error().format().c_str());
            return 1;
        }
        if (res->wall_seconds < best) best = res->wall_seconds;
        last = std::move(*res);
    }
    const double tris = last.counters["triangles_in"], frags = last.counters["fragments_shaded"];
    std::printf("threads %d  best of %d: %.3f s/frame (%.2f fps)\n", cl::thread_count(), repeats,
                best, 1.0 / best);
    std::printf("triangles_in %.0f -> %.2f Mtri/s; fragments_shaded %.0f -> %.1f Mfrag/s\n", tris,
                tris / best * 1e-6, frags, frags / best * 1e-6);
    for (const auto& [k, v] : last.counters)
        std::printf("  %s = %.0f\n", k.c_str(), v);
    return 0;
}
