#pragma once
/// What an oracle is (ARCHITECTURE.md "Oracles"): an independent reference renderer or a closed
/// form. supports() says why it cannot express a scene; render() returns an image plus the
/// provenance needed to trust and reproduce it. The table of oracles is reports/registry.cpp.

#include "core/base/diagnostics.h"
#include "core/image/image.h"
#include "core/scene/planner.h"
#include "core/scene/scene.h"

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace cl {

enum class Quality {
    ci,   ///< small and fast: a few seconds per reference
    full, ///< converged
};
const char* quality_name(Quality q);

struct Provenance {
    std::string tool;                            ///< "povray", "blender", "analytic", ...
    std::string version;                         ///< as the tool reports it
    std::map<std::string, std::string> settings; ///< every setting that affects the pixels
    uint64_t seed = 0;
    int samples = 0;           ///< per pixel; 0 when not sampled
    std::string input_hash;    ///< hash of the exported input
    double wall_seconds = 0.0; ///< the whole run, start-up included
    /// The tool's own render clock per image (the mean over its seeds), without start-up, parse
    /// and scene build; 0 when the tool does not report one. What a study plots as its time.
    double render_seconds = 0.0;
    std::string log; ///< the tool's output, or the formulas used
    bool cache_hit = false;
};

struct Reference {
    Image image; ///< linear radiance, RGB
    /// 1-channel: 1 where the reference defines the pixel, 0 where it does not (e.g. a closed
    /// form that covers only the receiver plane). Empty: every pixel is defined.
    Image mask;
    /// A second render with another seed (Monte Carlo references at ci quality): the
    /// difference of the two measures the reference's own noise floor.
    std::optional<Image> second_seed;
    /// Extra per-pixel outputs of the reference by name (e.g. the opengl oracle's "coverage",
    /// "depth"); empty when the oracle has none. Stored in the cache as aov_<name>.exr.
    std::map<std::string, Image> aovs;
    Provenance provenance;
};

/// How external oracles run, fixed when the table is built (the CLI sets it from its flags).
struct OracleConfig {
    std::filesystem::path cache_root; ///< empty: no cache
    bool refresh = false;             ///< re-render even when the cache has the key
    double timeout_seconds = 0.0;     ///< 0: the quality's default
    bool keep_inputs = false; ///< also keep the exported input (e.g. a .blend) in the cache entry
};

class Oracle {
  public:
    virtual ~Oracle() = default;
    virtual std::string name() const = 0;
    virtual std::string description() const = 0;
    /// Reasons this oracle cannot render the scene; empty when it can.
    virtual std::vector<std::string> unsupported(const Scene& scene) const = 0;
    /// Why this oracle cannot render a scene that asks for ambient occlusion
    /// ([ambient_occlusion], scenes/FORMAT.md); empty when it can. Default: it renders radiance
    /// only. Read through oracle_unsupported(), never on its own.
    virtual std::string ambient_occlusion_unsupported() const;
    /// The methods this oracle is a reference for; empty: every method. A twin of one
    /// algorithm (opengl draws what raster draws: the same tessellation) says so here, so the
    /// planner does not compare it with methods that render exact shapes.
    virtual std::vector<std::string> reference_for() const { return {}; }
    /// What a comparison against this oracle checks (issue 14), and what the two sides share
    /// (inputs, or code: a shared algorithm is not checked by the comparison). Shown with every
    /// comparison against it in the report and results.json; empty: not stated.
    virtual std::string covers() const { return {}; }
    virtual std::string shares() const { return {}; }
    /// Renders in `work_dir` (created by the caller, private to this call).
    virtual Expected<Reference> render(const Scene& scene, Quality quality,
                                       const std::filesystem::path& work_dir) const = 0;
    /// Checks the scene's [check.settings.NAME] table for this oracle: every key must be one
    /// the oracle reads, with a valid value (bad_input at the key's location otherwise).
    /// Default: the oracle takes no settings, so any key is an error.
    virtual Status check_settings(const std::map<std::string, SettingValue>& settings) const;
};

/// Every reason the oracle cannot render the scene: its unsupported(), after the reason it
/// cannot render ambient occlusion when the scene asks for it. Callers use this, not
/// unsupported() alone.
std::vector<std::string> oracle_unsupported(const Oracle& oracle, const Scene& scene);

/// The oracle as the planner sees it for this scene: name, oracle_unsupported() and
/// check_settings().
OracleCandidate oracle_candidate(const Oracle& oracle, const Scene& scene);

} // namespace cl
