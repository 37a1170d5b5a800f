#pragma once
/// The `povray` oracle: POV-Ray 3.7 renders our scene from the SDL of sdl.h.
///
/// Parameter block
/// | setting          | ci     | full   | meaning                                              |
/// |------------------|--------|--------|------------------------------------------------------|
/// | area_light_grid  | 8      | 16     | N x N midpoint point lights per area light (own shadow rays) |
/// | timeout (s)      | 120    | 1800   | wall time before the process group is killed         |
/// | output           | +FE    | +FE    | OpenEXR half: relative precision 2^-11 = 4.9e-4      |
/// | anti-aliasing    | -A     | -A     | one ray through each pixel centre (scenes with samples > 1 are n.a.) |
/// | threads          | +WT2   | +WT2   | POV is deterministic without radiosity or jitter     |
/// | radiosity        | off    | off    | on with [check.settings.povray] bounces = N (recursion_limit N); then +WT1, the only reproducible radiosity (oracles/CONVENTIONS.md "Sampling and determinism") |
/// | radiosity preset | count 400, error_bound 0.2, nearest_count 20, pretrace_end 0.005 | count 1600, error_bound 0.05, low_error_factor 1 | oracles/CONVENTIONS.md "Diffuse GI and bounce counting" measured presets; count and error_bound may be overridden per scene |
///
/// File I/O: POV-Ray runs inside a bubblewrap sandbox (Debian package bubblewrap) that sees
/// /usr and /etc/povray read-only, an empty /tmp, and its work folder as the only writable and
/// the only readable place of ours. POV-Ray's own povray.conf restrictions are written too, but
/// measured, Debian's POV-Ray 3.7.0.10 wrote through #fopen outside its permitted paths (as
/// root and as nobody), so they are not what protects us. Without bwrap it runs unsandboxed and
/// the provenance says so. The SDL itself carries no directive but #version and no text from
/// the scene (tests/oracles). It is killed with its process group on timeout. Parse errors in
/// the generated SDL are reported at the scene-file location of the object that made the line.

#include "oracles/common/oracle.h"

#include <memory>

namespace cl {

class PovrayOracle final : public Oracle {
  public:
    explicit PovrayOracle(OracleConfig config) : m_config(std::move(config)) {}
    std::string name() const override { return "povray"; }
    std::string description() const override;
    std::string covers() const override;
    std::string shares() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    /// POV-Ray has no ambient-occlusion output (the reason is its text).
    std::string ambient_occlusion_unsupported() const override {
        return "POV-Ray 3.7 has no ambient-occlusion primitive or output: its only hemisphere "
               "gather is radiosity, an irradiance cache interpolated between samples within "
               "error_bound (not a per-pixel estimate) with no ray-length limit, so it can "
               "express neither [ambient_occlusion] max_distance nor an unbiased per-pixel "
               "fraction to compare with";
    }
    Expected<Reference> render(const Scene& scene, Quality quality,
                               const std::filesystem::path& work_dir) const override;
    /// [check.settings.povray]: bounces, count, error_bound (sdl.h povray_radiosity_settings).
    Status check_settings(const std::map<std::string, SettingValue>& settings) const override;

  private:
    OracleConfig m_config;
};

std::unique_ptr<Oracle> make_povray_oracle(const OracleConfig& config);

/// The SDL options the oracle renders this scene with at this quality: the area-light grid
/// and the scene's radiosity settings (a bad [check.settings.povray] value is bad_input).
/// `crosslight export --to povray` writes the same SDL.
struct SdlOptions;
Expected<SdlOptions> povray_sdl_options(const Scene& scene, Quality quality);

/// The command that runs POV-Ray with `args` in `work_dir`: inside bwrap when it is installed.
/// `sandboxed` says which.
std::vector<std::string> povray_command(const std::filesystem::path& work_dir,
                                        const std::vector<std::string>& args, bool& sandboxed);

/// "POV-Ray 3.7.0.10..." as `povray --version` prints it, or empty when it is not installed.
std::string povray_version();

} // namespace cl
