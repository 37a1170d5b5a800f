#pragma once
/// What a rendering method is: the small virtual interface of ARCHITECTURE.md "Method and oracle interfaces". Our
/// renderers (raytrace, pathtrace, raster, radiosity) implement it; the table of methods lives
/// in reports/suite/registry.cpp, one explicit list, no static self-registration.

#include "core/base/diagnostics.h"
#include "core/image/image.h"
#include "core/scene/knob.h"
#include "core/scene/scene.h"

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace cl {

/// One stage of a method's work on a scene, and whether the scene needs it, with the reason.
struct Pass {
    std::string name; ///< e.g. "shadow rays", "texture sampling", "recursion"
    bool needed = true;
    std::string reason; ///< why it runs, or why it is left out
};

/// Knob settings after merging defaults < [check.settings.METHOD] < --set.
class Options {
  public:
    std::map<std::string, SettingValue> values;

    bool has(const std::string& k) const { return values.count(k) != 0; }
    /// Legacy path, for methods whose knobs are still declared as `text` (radiosity, pathtrace)
    /// and the POV-Ray/Blender adapters: typed access with the range and default repeated here.
    /// A converted method reads knob_values() (core/scene/knob.h) instead. A malformed value is
    /// a bad_input Diagnostic at the value's location.
    Expected<int64_t> get_int(const std::string& k, int64_t fallback, int64_t min,
                              int64_t max) const;
    Expected<double> get_double(const std::string& k, double fallback, double min,
                                double max) const;
    /// One of `choices`.
    Expected<std::string> get_choice(const std::string& k, const std::string& fallback,
                                     const std::vector<std::string>& choices) const;
};

struct RenderResult {
    Image image;                       ///< linear radiance, RGB
    std::map<std::string, Image> aovs; ///< "depth", "normal", "variance", "shadow:NAME", ...
    double wall_seconds = 0.0;
    double cpu_seconds = 0.0;
    std::map<std::string, double> counters;      ///< rays by kind, nan_samples, triangles, ...
    std::map<std::string, std::string> settings; ///< every knob as it was used
    /// What the method predicts is wrong with its own answer (e.g. radiosity's energy
    /// balance), in words and numbers; shown in the report's render cell and results.json.
    std::vector<std::string> warnings;
};

class Method {
  public:
    virtual ~Method() = default;
    virtual std::string name() const = 0;
    virtual std::string description() const = 0;
    /// Every knob, declared once (core/scene/knob.h); parsing, defaults and echo derive from it.
    virtual std::vector<Knob> knobs() const = 0;
    /// Reasons this method cannot render the scene; empty when it can.
    virtual std::vector<std::string> unsupported(const Scene& scene) const = 0;
    /// The passes this method would run on this scene, needed or left out with reasons.
    virtual std::vector<Pass> passes(const Scene& scene) const = 0;
    virtual Expected<RenderResult> render(const Scene& scene, const Options& options) const = 0;
};

/// Checks that every key in options is a knob of `method` and that every typed knob's value
/// parses under its declaration (bad_input at the value's location if not). With `image`, also that no pixel_samples knob asks for more than k_max_pixel_samples pixel
/// samples of that image (bad_input at the value; "scene" and non-integers are left to the
/// method, which parses the value).
Status check_knobs(const Method& method, const Options& options, const ImageSpec* image = nullptr);

/// Walks the objects as every radiance method's unsupported() does (a scene that asks for
/// ambient occlusion is refused here, once for all of them): an object whose material does not
/// resolve adds that reason and is not checked further; otherwise `check(i, object, material
/// index, first_use)` adds the method's own reasons (`first_use`: the first object with that
/// material, for reasons given once per material), then an unloaded mesh adds its reason.
void object_reasons(const Scene& scene, std::vector<std::string>& why,
                    const std::function<void(size_t, const Object&, int, bool)>& check);

/// The guard every render() starts with: the knobs are the method's and within the work limit
/// of the scene's image, and the scene is one it supports (else bad_input "M cannot render
/// this scene: reason", further reasons as notes).
Status check_renderable(const Method& method, const Scene& scene, const Options& options);

} // namespace cl
