#pragma once
/// The planner (ARCHITECTURE.md principle 4): from a scene's content, what must run. Which methods
/// and oracles apply, which passes each method needs, which comparisons follow, and for
/// everything left out, the reason. `crosslight plan SCENE` prints this; the report shows it.

#include "core/base/diagnostics.h"
#include "core/scene/method.h"
#include "core/scene/scene.h"

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace cl {

/// What the scene contains, as the planner sees it (also shown in the plan).
struct SceneFeatures {
    int lights = 0;
    int shadow_casting_lights = 0;
    int area_lights = 0;
    int textured_materials = 0;
    int mirror_or_glass_materials = 0;
    int emissive_materials = 0;
    int non_lambert_materials = 0;
    int csg_objects = 0;
    int meshes = 0;
    bool background_lights = false; ///< a non-black background lights GI methods
    int probes = 0;
};
SceneFeatures scene_features(const Scene& scene);

/// An oracle as the planner sees it: its name and why it cannot render this scene.
struct OracleCandidate {
    std::string name;
    std::vector<std::string> unsupported;
    std::vector<std::string> reference_for; ///< methods it is compared with; empty: all
    /// Validates the scene's [check.settings.NAME] for this oracle (unknown key or bad value:
    /// bad_input at its location). Empty: the oracle takes no settings (any key is an error).
    std::function<Status(const std::map<std::string, SettingValue>&)> check_settings;
};

struct PlannedMethod {
    std::string name;
    bool runs = false;
    std::vector<std::string> reasons; ///< why it does not run (empty when it runs)
    std::vector<Pass> passes;         ///< when it runs
};

struct PlannedOracle {
    std::string name;
    bool runs = false;
    std::vector<std::string> reasons;
};

struct PlannedComparison {
    std::string method;
    std::string against; ///< an oracle name, a method name (cross), or "golden" (regression)
    std::string kind;    ///< "oracle" | "cross" | "regression"
};

struct Plan {
    std::string scene;
    SceneFeatures features;
    std::vector<PlannedMethod> methods;
    std::vector<PlannedOracle> oracles;
    std::vector<PlannedComparison> comparisons;
    bool probes = false; ///< the scene's probes are checked on every method that runs
    std::string truth;   ///< ground truth for error-vs-time ("" when none runs)
};

/// Builds the plan. Names in [check].methods/oracles/truth and in [check.tolerance] keys that
/// are not in the tables are bad_input errors at their location. Method-against-method
/// ("cross") comparisons run only where the scene names the pair in [check.tolerance]: two
/// algorithms agree only as far as their discretisations do, so the bound is the scene's.
Expected<Plan> make_plan(const Scene& scene, const std::vector<const Method*>& methods,
                         const std::vector<OracleCandidate>& oracles);

/// Human-readable plan, for `crosslight plan`.
std::string format_plan(const Plan& plan);

} // namespace cl
