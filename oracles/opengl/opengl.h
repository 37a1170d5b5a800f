#pragma once
/// The `opengl` oracle: the scene drawn with OpenGL 4.5 core on Mesa's llvmpipe through OSMesa
/// (headless), the pixel-exact reference for coverage, depth and interpolation of the
/// rasterizer (ARCHITECTURE.md "Oracles") and its speed peer ("Performance").
///
/// The drawing runs in its own executable, crosslight-gl (gl_main.cpp; protocol in
/// gl_protocol.h), through run_process with a timeout, so a crashing or hanging driver becomes
/// a tool Diagnostic (exit code 3), never a crash of the caller. The executable is found, in
/// this order: $CROSSLIGHT_GL (exactly that file; an error if it is not there), next to the
/// running program (/proc/self/exe's folder: the build puts crosslight-gl beside crosslight),
/// then the path the build configured (the build tree's crosslight-gl, for the tests).
///
/// Parameter block
/// | setting        | ci / full         | meaning |
/// |----------------|-------------------|-----------------------------------------------------------|
/// | shading        | scene's raster knob (phong) | flat, gouraud, phong (gl_shaders.h) | | depth
/// | scene's raster knob (reversed) | standard (GL_LESS, clear 1), reversed (glClipControl
/// ZERO_TO_ONE, GL_GREATER, clear 0) | | filter         | scene's raster knob (scene) | scene =
/// each material's filter; nearest, bilinear, trilinear | | samples        | scene's raster knob,
/// else image.samples | N: nx x ny = strata_grid(N) (16 -> 4x4, 8 -> 2x4); drawn at nx W x ny H,
/// blocks box-averaged (ordered grid, not MSAA) | | LP_NUM_THREADS | 2                 | llvmpipe's
/// rasterizer threads (the machine has 2 cores)   | | timeout (s)    | 60 / 600          | wall
/// time before the process group is killed              | Settings come from
/// [check.settings.raster] (scene.check.settings["raster"]): the oracle draws what the raster
/// method is asked to draw. Other raster knobs (visibility, wireframe) are ignored.
///
/// Shadows (issue 6), core/raster/shadow_pass.h FIXED DEFINITIONS, from the raster knobs
/// shadows (map), map_size (2048), bias (slope), pcf (1), soft (off), volume_mode (zfail):
///   map     depth-only pass per light face into a GL depth texture (reversed float depth,
///           no culling; a cube-map array of 6 faces per light when a point light is present,
///           else a 2D array), light frusta and bias computed by crosslight-gl itself
///           (gl_geometry.h, from the definitions; it links no cl_shadows); lookup in
///           double in the fragment shader (the lookup definition in GLSL: nearest or box PCF,
///           cube-face continuation, four bias models). [check.settings.opengl] shadow_lookup =
///           hardware instead uses sampler2DArrayShadow / samplerCubeArrayShadow with
///           GL_COMPARE_REF_TO_TEXTURE + GL_LINEAR (GL's 2x2 bilinear PCF; receiver bias falls
///           back to the receiver's own depth there).
///   volume  P_inf scene depth, closed volumes (gl_geometry.h's own silhouette extrusion to
///           w = 0, or one per triangle for open meshes), glStencilOpSeparate with INCR_WRAP / DECR_WRAP, z-fail
///           (depth-fail ops) or z-pass (depth-pass ops), 8-bit stencil; an orthographic camera
///           falls back to map as raster does.
///   planar  receiver ids in the stencil, Blinn polygons (guarded) drawn with stencil EQUAL.
/// soft = pcss applies to area lights only, and the oracle refuses area lights; at most 8
/// shadow-casting lights per scene (two RGBA32F shadow targets).
///
/// Reference: image = radiance; mask empty (every pixel defined); aovs: coverage (fraction of
/// samples with a fragment), depth (the depth buffer value, clear value where none: the raster
/// method's depth AOV), distance (metres from the eye, 0 where none: raytrace's depth AOV),
/// fragments (rasterized fragments per sample before the depth test: 1 = each pixel once),
/// shadow:<light name, or index when unnamed> per shadow-casting light (V, 1 lit, 0 shadowed,
/// box-averaged over samples, 0 where nothing is drawn: the raster and raytrace AOVs).
/// The definitions the drawing follows are core/raster/shading.h's FIXED DEFINITIONS.
/// Cache key: scene_to_json + settings (with the sha256 of the tessellation: a mesh's triangles are
/// not in the export) + "GL_VERSION | GL_RENDERER" of crosslight-gl --version.

#include "oracles/common/oracle.h"

#include <filesystem>
#include <memory>
#include <string>

namespace cl {

namespace gl {
struct Settings; // gl_protocol.h
}

class OpenglOracle final : public Oracle {
  public:
    explicit OpenglOracle(OracleConfig config) : m_config(std::move(config)) {}
    std::string name() const override { return "opengl"; }
    std::string description() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    /// The rasterizer's twin: the same tessellation, so it is a reference for raster only.
    std::vector<std::string> reference_for() const override { return {"raster"}; }
    std::string covers() const override;
    std::string shares() const override;
    Expected<Reference> render(const Scene& scene, Quality quality,
                               const std::filesystem::path& work_dir) const override;
    /// [check.settings.opengl]: shadow_lookup = twin (default) | hardware.
    Status check_settings(const std::map<std::string, SettingValue>& settings) const override;

  private:
    OracleConfig m_config;
};

std::unique_ptr<Oracle> make_opengl_oracle(const OracleConfig& config);

/// Where crosslight-gl is (see above), or a tool Diagnostic saying where it looked.
Expected<std::filesystem::path> opengl_helper();

/// The drawing settings the oracle uses for `scene`: raster's knobs ([check.settings.raster]
/// overlaid by [check.settings.opengl]) resolved with raster's declarations; bad_input at the
/// knob's place.
Expected<gl::Settings> opengl_settings(const Scene& scene);

/// Writes crosslight-gl's inputs for `scene` into `dir` (gl_protocol.h): scene.json (the
/// parameters), geometry.bin (the tessellation), settings.json and texture_<k>.exr; then
/// `crosslight-gl render DIR/scene.json DIR/geometry.bin DIR/settings.json DIR` draws it (the
/// scene needs no file: one changed in memory draws as well).
Status write_opengl_inputs(const Scene& scene, const gl::Settings& settings,
                           const std::filesystem::path& dir);

/// "GL_VERSION | GL_RENDERER" of the helper (asked once per helper path and remembered), or a
/// tool Diagnostic when it cannot create a context.
Expected<std::string> opengl_version(const std::filesystem::path& helper, double timeout_seconds);

} // namespace cl
