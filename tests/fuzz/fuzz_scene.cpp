// libFuzzer target: a scene file as the CLI reads it. The input is written to scene.toml in a
// scratch folder that also holds a few real meshes and textures under the names the seed
// scenes use, so that inputs reach the OBJ reader and the path checks, not only the TOML
// parser. Each diagnostic is formatted (that reads the scene file back for the caret line),
// and each object of a scene that loads is tessellated, as `crosslight render` would (except
// finely divided spheres, see below).

#include "core/scene/loader.h"
#include "core/scene/tessellate.h"
#include "tests/fuzz/fuzz_util.h"

#include <cstddef>
#include <cstdint>
#include <variant>

namespace {

const std::filesystem::path& scene_file() {
    static const std::filesystem::path file = [] {
        const std::filesystem::path& dir = cl::fuzz::scratch_dir();
        cl::fuzz::copy_source_file("scenes/raster/meshes/bar0.obj", dir / "meshes/bar0.obj");
        cl::fuzz::copy_source_file("tests/malformed/meshes/broken.obj", dir / "meshes/broken.obj");
        cl::fuzz::copy_source_file("scenes/radiosity/cornell-box/red.obj",
                                   dir / "cornell-box/red.obj");
        cl::fuzz::copy_source_file("scenes/calibration/textures/texture-grid.png",
                                   dir / "textures/texture-grid.png");
        return dir / "scene.toml";
    }();
    return file;
}

/// A valid sphere may ask for up to 4096 segments (16.7M triangles): correct, but seconds per
/// input under ASan, which would turn the fuzzer's -timeout into reports of valid scenes. 128
/// segments (~16k triangles) still runs every branch of the tessellator.
constexpr int k_max_fuzz_segments = 128;

bool cheap_to_tessellate(const cl::Object& o) {
    const auto* sphere = std::get_if<cl::Sphere>(&o.shape);
    return sphere == nullptr || sphere->segments <= k_max_fuzz_segments;
}

} // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    cl::fuzz::write_file(scene_file(), data, size);
    const cl::Expected<cl::Scene> scene = cl::load_scene(scene_file());
    if (!scene) {
        (void)scene.error().format();
        return 0;
    }
    for (const cl::Diagnostic& w : scene->warnings)
        (void)w.format();
    for (const cl::Object& o : scene->objects)
        if (cheap_to_tessellate(o)) (void)cl::tessellate(o);
    return 0;
}
