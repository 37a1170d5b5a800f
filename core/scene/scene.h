#pragma once
/// The scene model: exactly what scenes/FORMAT.md (version 1) can say, in physical units.
/// Closed sets (shapes, lights, materials) are std::variant so a visitor that misses a case
/// does not compile. Every element keeps the SourceLoc of its table for later diagnostics.

#include "core/base/diagnostics.h"
#include "core/image/texture_modes.h"
#include "core/math/mat.h"
#include "core/math/vec.h"

#include <array>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

namespace cl {

struct ImageSpec {
    int width = 0;
    int height = 0;
    int samples = 1; ///< pixel samples; 1 = one ray/sample at the pixel centre
};

enum class CameraType { perspective, orthographic };

struct Camera {
    CameraType type = CameraType::perspective;
    Vec3 position{0, 0, 0};
    Vec3 look_at{0, 0, -1};
    Vec3 up{0, 1, 0};
    double fov = 45.0;   ///< perspective: full vertical field of view, degrees
    double height = 2.0; ///< orthographic: full vertical extent, metres
    double near = 0.01;
    double far = 100.0;
    SourceLoc loc;
};

struct World {
    Rgb background{0, 0, 0}; ///< radiance of rays that hit nothing
    Rgb ambient{0, 0, 0};    ///< Phong ambient term I_a (empirical models only)
};

/// `[ambient_occlusion]` (scenes/FORMAT.md): the scene's image is not radiance but the
/// cosine-weighted unoccluded fraction of the hemisphere above each visible point, grey.
struct AmbientOcclusion {
    /// Metres; a ray that meets nothing closer counts as unoccluded. Infinite when not given.
    double max_distance = std::numeric_limits<double>::infinity();
    SourceLoc loc;
};

// ---- lights -----------------------------------------------------------------------------

struct PointLight {
    Vec3 position;
    Rgb intensity; ///< W/sr
};
struct DirectionalLight {
    Vec3 direction; ///< unit, where the light travels
    Rgb irradiance; ///< W/m² on a surface facing it
};
struct SpotLight {
    Vec3 position;
    Vec3 direction;     ///< unit axis
    Rgb intensity;      ///< W/sr on the axis
    double cone = 30.0; ///< half-angle, degrees
    double blend = 0.1; ///< (0, 1]
};
struct AreaLight {
    Vec3 position; ///< centre of the parallelogram
    Vec3 u, v;     ///< full edge vectors; emits along normalize(u x v)
    Rgb radiance;  ///< W m^-2 sr^-1, one-sided Lambertian emitter
};
using LightShape = std::variant<PointLight, DirectionalLight, SpotLight, AreaLight>;

struct Light {
    std::string name; ///< optional; empty when not given
    bool shadows = true;
    LightShape shape;
    SourceLoc loc;
};

// ---- materials --------------------------------------------------------------------------

struct Lambert {
    Rgb albedo{0.5, 0.5, 0.5};
};
struct Phong {
    Rgb albedo{0.5, 0.5, 0.5};
    Rgb specular{0, 0, 0}; ///< k_s (a scalar in the file is broadcast)
    double exponent = 32.0;
};
struct BlinnPhong {
    Rgb albedo{0.5, 0.5, 0.5};
    Rgb specular{0, 0, 0};
    double exponent = 32.0;
};
struct CookTorrance {
    Rgb albedo{0.5, 0.5, 0.5};
    Rgb specular{1, 1, 1};  ///< scale of the GGX lobe
    double roughness = 0.5; ///< alpha = roughness^2
    double ior = 1.5;       ///< Schlick F0 from ior
};
struct OrenNayar {
    Rgb albedo{0.5, 0.5, 0.5};
    double roughness = 0.0; ///< sigma, radians
};
struct Mirror {
    Rgb reflectance{1, 1, 1}; ///< no Fresnel
};
struct Glass {
    double ior = 1.5;
    Rgb tint{1, 1, 1};
};
using MaterialModel =
    std::variant<Lambert, Phong, BlinnPhong, CookTorrance, OrenNayar, Mirror, Glass>;

class Texture;

struct TextureRef {
    std::string file;           ///< as written in the scene, relative to the scene's folder
    std::filesystem::path path; ///< resolved, checked to exist inside the scene's folder tree
    SourceLoc loc;
    /// Decoded by the scene loader, its size and texels checked (one copy per file, shared by
    /// the materials that name it); null in a TextureRef made by hand.
    std::shared_ptr<const Texture> data;
};

/// The decoded texture: the loader's copy, else the file read now (for a TextureRef made by
/// hand; an error then carries ref.loc when the reader gave no position).
Expected<std::shared_ptr<const Texture>> texture_of(const TextureRef& ref);

struct Material {
    std::string name;
    MaterialModel model;
    Rgb emission{0, 0, 0};             ///< emitted radiance, one-sided on the front face
    std::optional<TextureRef> texture; ///< multiplies the albedo
    TextureFilter filter = TextureFilter::bilinear;
    TextureWrap wrap = TextureWrap::repeat;
    SourceLoc loc;
};

// ---- geometry ---------------------------------------------------------------------------

/// Triangles with per-vertex attributes (one index per corner for all attributes).
/// Positions and normals in float: that is what Embree, the rasterizer and OpenGL consume.
struct TriangleMesh {
    std::vector<Vec3f> positions;
    std::vector<Vec3f> normals;    ///< empty or one per position
    std::vector<Vec2f> uvs;        ///< empty or one per position
    std::vector<uint32_t> indices; ///< 3 per triangle, counter-clockwise seen from the front

    size_t triangle_count() const { return indices.size() / 3; }
};

/// Object-space transform of scenes/FORMAT.md: scale, rotate X, Y, Z (degrees), translate.
struct Transform {
    Vec3 translate{0, 0, 0};
    Vec3 rotate{0, 0, 0};
    Vec3 scale{1, 1, 1};
    bool is_identity() const {
        return translate == Vec3(0) && rotate == Vec3(0) && scale == Vec3(1);
    }
    Mat4 matrix() const;
};

struct Sphere {
    Vec3 center;
    double radius = 1.0;
    int segments = 64; ///< tessellation for mesh-only renderers
};
struct Quad {
    Vec3 position; ///< centre
    Vec3 u, v;     ///< full edge vectors; front face along u x v; uv (0,0) at position-u/2-v/2
};
struct Box {
    Vec3 min, max; ///< axis-aligned before the transform
};
struct Mesh {
    std::string file;                         ///< as written
    std::filesystem::path path;               ///< resolved
    bool smooth = true;                       ///< false: face normals
    std::shared_ptr<const TriangleMesh> data; ///< loaded by the scene loader (object space)
};

enum class CsgOp { union_, intersection, difference };

struct CsgNode;
struct Csg {
    CsgOp op = CsgOp::union_;
    std::shared_ptr<const CsgNode> a, b;
};
/// An operand of a CSG: a sphere, a box or another CSG, with its own optional transform.
struct CsgNode {
    std::variant<Sphere, Box, Csg> shape;
    Transform transform;
    SourceLoc loc;
};

using Shape = std::variant<Sphere, Quad, Box, Mesh, Csg>;

struct Object {
    std::string name;     ///< optional
    std::string material; ///< name in Scene::materials
    int material_index = -1;
    Shape shape;
    Transform transform;
    SourceLoc loc;
};

// ---- what the scene is for --------------------------------------------------------------

struct Probe {
    int x = 0, y = 0; ///< pixel (i, j), j = 0 the top row
    Rgb value;
    double rel_tol = 1e-4;
    double abs_tol = 0.0; ///< extension: |a-b| <= abs_tol + rel_tol*|b|
    std::string why;
    SourceLoc loc;
};

struct Tolerance {
    std::string metric;      ///< a metric name known to reports/metrics
    double max = 0.0;        ///< the limit (a minimum when is_min)
    bool is_min = false;     ///< written as `min = ...`: for higher-is-better metrics (psnr, ssim)
    double threshold = 0.01; ///< fraction_over only: relative error a pixel may have
    std::string why;
    SourceLoc loc;
    SourceLoc key_loc; ///< of the "a:b" key, for unknown-name errors
};

/// A knob value as written; the method that owns the knob parses and checks it.
struct SettingValue {
    std::string text;
    SourceLoc loc;
};

/// One [[check.study]]: an error-vs-time sweep of one method that `crosslight validate` runs
/// and reports (informational: no verdict). Each entry keeps the location of its string.
struct StudySpec {
    /// Whose error is measured: one of our methods, or (with `is_oracle`) a reference renderer
    /// whose [check.settings.ORACLE] keys are the swept knobs, timed without its start-up.
    std::string method;
    SourceLoc method_loc;
    bool is_oracle = false;
    /// Studies of one scene with the same figure share one truth and one plot of error against
    /// time, its Pareto front and a time-to-error table (the first study's truth is the figure's).
    std::string figure;
    /// "ci" or "full": the study runs only at that --quality (a small version for nightly CI and
    /// the real one); empty: at every quality.
    std::string quality;
    std::vector<SettingValue> sweeps;     ///< "knob=v1,v2,..."; several form a product
    std::vector<SettingValue> sets;       ///< "knob=value", fixed on every point
    std::vector<SettingValue> truth_sets; ///< "knob=value": the truth is the method at these
    std::string why;
    SourceLoc loc;
    int repeat = 0; ///< timed runs per point and seed; 0 = the study's default
    int seeds = 0;  ///< seeds of a stochastic method per point; 0 = the study's default
    /// expect_order = [lo, hi]: the fitted order along `expect_axis` (default: the first swept
    /// knob) against `expect_against` ("knob" or "time") must lie in [lo, hi], else the study
    /// fails, so a convergence regression fails nightly CI.
    std::optional<std::array<double, 2>> expect_order;
    std::string expect_axis;
    std::string expect_against = "knob";
    SourceLoc expect_loc;
};

/// One [[check.metamorphic]]: a relation between a renderer's image of the scene and its
/// images of transformed copies, which every method that runs (and each oracle listed) must
/// obey whatever the scene's true image is. Judged with its own tolerance.
///   light-power:   every source (lights, emission, background, ambient) x factor: image x factor
///   superposition: the sum of the images with one light each (other sources off), plus the
///                  image with no light (other sources on), is the image with all lights
///                  (with one light: the light and the other sources add up)
///   translation:   the whole scene with its camera moved by offset: the same image
///   uniform-scale: every length x factor, radiometry compensated (point and spot intensities
///                  x factor^2): the same image
///   mirror:        the whole scene with its camera mirrored across the plane through the
///                  origin with normal along `axis`: the image flipped left to right
struct MetamorphicSpec {
    std::string relation;
    double factor = 2.0; ///< light-power, uniform-scale
    Vec3 offset;         ///< translation
    int axis = 0;        ///< mirror: the plane's normal, 0 = x, 1 = y, 2 = z
    /// A deliberately wrong relation, to show that it can fail: the weight the scene's own
    /// image is judged against (default the relation's: factor for light-power, else 1), and
    /// for mirror whether the mirrored image is flipped back (default true).
    std::optional<double> expect_weight;
    bool flip = true;
    /// Methods checked (those that run in the plan); unset: every one that runs. A relation may
    /// need its own tolerance for some renderer: then it is a second entry naming that one.
    std::optional<std::vector<std::string>> methods;
    std::vector<std::string> oracles; ///< oracles checked too (each costs one or more renders)
    Tolerance tolerance;
    SourceLoc loc;
};

/// One probe of a closed-form [[check.breakpoint]]: a pixel and its expected value at each of
/// the sweep's values, derived in the scene file.
struct BreakpointProbe {
    int x = 0, y = 0;        ///< pixel (i, j), j = 0 the top row
    std::vector<Rgb> values; ///< one per value of the sweep
    std::string why;
    SourceLoc loc;
};

/// One entry of a sweep's expect_break: where a method or oracle is declared to break.
struct ExpectedBreak {
    std::string subject;   ///< a method or oracle name
    bool holds = false;    ///< "holds": it must not break at any value
    double lo = 0, hi = 0; ///< otherwise the break point lies in [lo, hi]
    SourceLoc loc;
};

/// One [[check.breakpoint]]: a sweep of one stiffness parameter toward its limit, over the
/// listed values in file order, for every method that runs (or those listed) and each oracle
/// listed. The error at each value is judged against the tolerance; the break point is the
/// first value whose error exceeds it (reports/suite/breakpoint.h).
///   invariance (the variant must render the base image):
///     translation:    the scene and its camera moved by value x direction (metres)
///     uniform-scale:  every length x value, radiometry compensated
///     near-ratio:     the camera's near plane at far x value
///   closed form (each probe gives its expected value per value):
///     albedo:         the material's albedo (every channel) = value
///     light-distance: the light moved along the line from `toward` through it, value m from it
///     light-angle:    the light's direction turned by value degrees about `axis`
struct BreakpointSpec {
    std::string name; ///< unique in the scene
    std::string parameter;
    std::vector<double> values;          ///< strictly monotone: file order walks toward the limit
    Vec3 direction;                      ///< translation, unit
    std::string material;                ///< albedo
    std::string light;                   ///< light-distance, light-angle: the light's name
    Vec3 toward;                         ///< light-distance
    Vec3 axis;                           ///< light-angle, unit
    std::vector<BreakpointProbe> probes; ///< closed form only
    std::optional<std::vector<std::string>> methods; ///< unset: every one that runs
    std::vector<std::string> oracles;                ///< oracles swept too (a render per value)
    /// invariance: an image metric against the base image; closed form: metric "probe_rel",
    /// the worst relative error over the probes and channels.
    Tolerance tolerance;
    std::string quality; ///< "ci", "full" or empty (every quality), as a study's
    std::vector<ExpectedBreak> expect_break; ///< empty: the sweep is informational
    SourceLoc loc;

    /// Whether the truth is the unmodified scene's image (else the probes' closed form).
    bool invariance() const {
        return parameter == "translation" || parameter == "uniform-scale" ||
               parameter == "near-ratio";
    }
};

struct Check {
    std::optional<std::vector<std::string>> methods; ///< default: every method that supports it
    std::optional<std::vector<std::string>> oracles;
    std::optional<std::string> truth;
    std::vector<SourceLoc> method_locs; ///< one per entry of methods
    std::vector<SourceLoc> oracle_locs; ///< one per entry of oracles
    SourceLoc truth_loc;
    std::vector<Probe> probes;
    std::map<std::string, Tolerance> tolerances; ///< "method:oracle" or "method:golden"
    std::map<std::string, std::map<std::string, SettingValue>>
        settings;                             ///< method -> knob -> value
    std::vector<StudySpec> studies;           ///< [[check.study]], in file order
    std::vector<MetamorphicSpec> metamorphic; ///< [[check.metamorphic]], in file order
    std::vector<BreakpointSpec> breakpoints;  ///< [[check.breakpoint]], in file order
    SourceLoc loc;
};

struct Scene {
    int format = 1;
    std::string name;
    std::string description;
    ImageSpec image;
    Camera camera;
    World world;
    /// Set: the image is ambient occlusion, rendered only by the methods and oracles that say so.
    std::optional<AmbientOcclusion> ambient_occlusion;
    std::vector<Light> lights;
    std::vector<Material> materials; ///< in file order
    std::vector<Object> objects;
    Check check;

    std::filesystem::path file;   ///< the scene file as given
    std::filesystem::path folder; ///< its folder; every path stays inside it
    /// Non-fatal findings of the loader (e.g. OBJ statements it ignores), for the CLI to print.
    std::vector<Diagnostic> warnings;

    /// Index into materials, or -1.
    int find_material(const std::string& material_name) const;
    /// The material of o: its material_index where the loader set it, else the one its name
    /// names (scenes built in code), or -1.
    int material_index_of(const Object& o) const;
    const Material& material_of(const Object& o) const {
        return materials.at(size_t(o.material_index));
    }
};

/// The label of light i in AOV names ("shadow:LABEL") and messages: its name, or its index when
/// it has none. The same in every renderer and oracle, so their AOVs pair up.
std::string light_label(const Scene& scene, size_t i);

} // namespace cl
