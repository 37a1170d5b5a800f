// Error of the raster method's shadow maps against the ray tracer's exact shadow mask, as a
// function of map_size x pcf x bias on one scene (not a ctest: 60 renders up to 4096^2 maps).
//   shadow_map_table [scene.toml]   (default scenes/shadows/box-on-plane-directional.toml)
// Columns: mismatching pixels (mask on the other side of 1/2 from the ray tracer's, over the
// pixels visible in both) and the mean |V_raster - V_raytrace| over those pixels.

#include "core/raster/raster.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"

#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

using namespace cl;

int main(int argc, char** argv) {
    const std::filesystem::path file =
        argc > 1
            ? std::filesystem::path(argv[1])
            : std::filesystem::path(CL_SOURCE_DIR) / "scenes/shadows/box-on-plane-directional.toml";
    Expected<Scene> scene = load_scene(file);
    if (!scene) {
        std::fprintf(stderr, "%s\n", scene.error().format().c_str());
        return 1;
    }
    std::string light;
    for (const Light& l : scene->lights)
        if (l.shadows) {
            light = l.name;
            break;
        }
    Expected<RenderResult> rt = make_raytrace_method()->render(*scene, Options{});
    if (!rt) return 1;
    const Image& ref = rt->aovs.at("shadow:" + light);
    const Image& depth = rt->aovs.at("depth");
    std::printf("%s, light %s: mismatching pixels / mean |dV| over visible pixels\n",
                file.filename().string().c_str(), light.c_str());
    std::printf("%-9s %-4s", "bias", "pcf");
    for (int size = 256; size <= 4096; size *= 2)
        std::printf(" %16d", size);
    std::printf("\n");
    for (const char* bias : {"constant", "slope", "normal", "receiver"})
        for (int pcf : {1, 3, 5}) {
            std::printf("%-9s %-4d", bias, pcf);
            for (int size = 256; size <= 4096; size *= 2) {
                Options o;
                auto set = [&](const char* k, std::string v) { o.values[k] = SettingValue{v, {}}; };
                set("shadows", "map");
                set("bias", bias);
                set("pcf", fmt::format("{}", pcf));
                set("map_size", fmt::format("{}", size));
                Expected<RenderResult> r = make_raster_method()->render(*scene, o);
                if (!r) {
                    std::printf(" %16s", "error");
                    continue;
                }
                const Image& v = r->aovs.at("shadow:" + light);
                const Image& cov = r->aovs.at("coverage");
                int n = 0, mism = 0;
                double sum = 0;
                for (int y = 0; y < v.height(); ++y)
                    for (int x = 0; x < v.width(); ++x) {
                        if (!(cov.at(x, y, 0) > 0) || !(depth.at(x, y, 0) > 0)) continue;
                        ++n;
                        mism += (v.at(x, y, 0) >= 0.5f) != (ref.at(x, y, 0) >= 0.5f);
                        sum += std::abs(double(v.at(x, y, 0)) - double(ref.at(x, y, 0)));
                    }
                std::printf(" %6d / %-7.5f", mism, n ? sum / n : 0.0);
                std::fflush(stdout);
            }
            std::printf("\n");
        }
    return 0;
}
