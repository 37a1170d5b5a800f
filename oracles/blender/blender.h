#pragma once
/// The Blender 3.4 oracles: `cycles` (path tracer), `eevee` (rasterizer with shadow maps) and
/// `workbench` (unlit material colour). Each writes a JSON description of the scene (world-space
/// triangles in Blender's Z-up frame, camera and light matrices, materials, render settings)
/// and runs `blender -b --factory-startup --python loader.py -- description.json`.
///
/// Parameter block
/// | setting            | ci            | full          | meaning                                       |
/// |--------------------|---------------|---------------|-----------------------------------------------|
/// | cycles samples     | 64 (+ seed 1) | 1024          | per pixel; ci renders a second seed for the noise floor; [check.settings.cycles] samples = n overrides both |
/// | cycles bounces     | diffuse 0, glossy/transmission 16, caustics off | same | direct light plus specular chains: what Whitted ray tracing computes; [check.settings.cycles] bounces = k gives diffuse k (blender_cycles_bounces) |
/// | pixel filter       | Gaussian 0.01 | Gaussian 0.01 | samples within +-0.015 px of the pixel centre |
/// | eevee samples      | 1 (16 with area lights) | 1 (64) | TAA samples; 1 = the pixel centre; [check.settings.eevee] samples = n overrides both |
/// | eevee shadow maps  | 2048          | 4096          | cube and cascade size, high bit depth         |
/// | timeout (s)        | 300           | 3600          | then the process group is killed              |
/// | threads            | 2             | 2             | Blender render threads                        |
/// | textures           | premultiplied float EXR (oracles/common/textures.h) | same | Cycles only: Closest / Linear, REPEAT / EXTEND, on our uv |
///
/// Coordinates: ours are Y-up, Blender's Z-up, both right-handed: (x, y, z) -> (x, -z, y).
/// Scale: a scene whose extent is outside [0.5, 1024] m is described with every length x 2^n
/// and point/spot intensities x 2^2n, its extent brought to [2, 4) m (oracles/common/
/// scene_scale.h): EEVEE makes every point and spot light a sphere of radius >= 1 mm and every
/// area light >= 6 mm wide, which at 1e-3 scale darkened the calibration point light by 35%.

#include "oracles/common/oracle.h"

#include <memory>
#include <nlohmann/json_fwd.hpp>

namespace cl {

enum class BlenderEngine { cycles, eevee, workbench };

class BlenderOracle final : public Oracle {
  public:
    BlenderOracle(BlenderEngine engine, OracleConfig config)
        : m_engine(engine), m_config(std::move(config)) {}
    std::string name() const override;
    std::string description() const override;
    std::string covers() const override;
    std::string shares() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    /// Cycles and EEVEE render [ambient_occlusion] through the Ambient Occlusion shader node
    /// (blender.cpp, blender_description); Workbench does not.
    std::string ambient_occlusion_unsupported() const override;
    Expected<Reference> render(const Scene& scene, Quality quality,
                               const std::filesystem::path& work_dir) const override;
    /// cycles: [check.settings.cycles] bounces and samples (blender_cycles_bounces,
    /// blender_cycles_samples); eevee: samples (blender_eevee_samples); workbench: none.
    Status check_settings(const std::map<std::string, SettingValue>& settings) const override;

  private:
    BlenderEngine m_engine;
    OracleConfig m_config;
};

std::unique_ptr<Oracle> make_blender_oracle(BlenderEngine engine, const OracleConfig& config);

/// [check.settings.cycles] bounces = k (0..1000, default 0): Cycles diffuse_bounces = k and
/// max_bounces = k + 16 (room for the 16 glossy/transmission bounces), so that k means what
/// pathtrace `bounces` means: direct light plus k diffuse inter-reflections from light sources
/// (oracles/CONVENTIONS.md "Diffuse GI and bounce counting": Cycles max = diffuse = k equals POV
/// recursion_limit k). Cycles also samples emissive meshes as lights (NEE), which adds one more
/// reflection at a path's last vertex than pathtrace sees (oracles/CONVENTIONS.md "Diffuse GI and
/// bounce counting", the furnace: Cycles k-1 = POV k); with bounces given, the materials' "multiple
/// importance" (sample_as_light) is therefore switched off, so emissive surfaces are reached by
/// BSDF rays only, as in pathtrace, and k counts the same for both. bounces = "all" (the unbounded
/// setting of pathtrace and radiosity) gives k = 1024, Cycles' maximum; Cycles ends its paths by
/// Russian roulette, so that is the converged series. Unknown keys and bad values: bad_input at the
/// value's location.
Expected<int> blender_cycles_bounces(const Scene& scene);
/// [check.settings.cycles] samples: Cycles' samples per pixel (1..65536), else 64 at ci and
/// 1024 at full quality. Studies sweep it to put Cycles on the same error-against-time axes.
Expected<int> blender_cycles_samples(const Scene& scene, Quality quality);
/// [check.settings.eevee] samples: EEVEE's render (TAA) samples, 1..4096; else 16 at ci and 64 at
/// full with area lights (its soft shadows converge over them), 1 without. Studies sweep it.
Expected<int> blender_eevee_samples(const Scene& scene, Quality quality);

/// The JSON the loader reads (without output_dir and save_blend), for `crosslight export --to
/// blender`.
nlohmann::json blender_description(const Scene& scene, BlenderEngine engine, Quality quality);

/// Builds the scene in Blender and saves it as `blend_file` (no render), so a user can open
/// exactly what the oracle renders: `crosslight export SCENE --to blender -o scene.blend`.
Status save_blend_file(const Scene& scene, BlenderEngine engine, Quality quality,
                       const std::filesystem::path& blend_file, double timeout_seconds);

/// "3.4.1" as `blender --version` prints it, or empty when Blender is not installed.
std::string blender_version();

/// The loader script (oracles/blender/loader.py, compiled in).
const char* blender_loader_script();

} // namespace cl
