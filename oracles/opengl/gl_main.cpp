/// crosslight-gl: draws one crosslight scene with OpenGL 4.5 core on Mesa's llvmpipe through
/// OSMesa (headless), for the `opengl` oracle (opengl.h). It runs as its own process so a
/// crashing or hanging driver takes down only this process (the oracle kills it on timeout).
/// Protocol (arguments, files, exit codes): gl_protocol.h.
///
/// Parameter block (settings JSON, gl_protocol.h Settings)
/// | setting         | values (default)                    | meaning |
/// |-----------------|-------------------------------------|-------------------------------------------|
/// | shading         | flat, gouraud, phong (phong)        | gl_shaders.h: where the model is
/// evaluated | | depth           | standard, reversed (reversed)       | standard: GL default depth
/// range [-1,1] -> [0,1], GL_LESS, clear 1. reversed: glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE),
/// projection R P with z' = (w - z)/2 (near -> 1, far -> 0), GL_GREATER, clear 0 | | filter |
/// scene, nearest, bilinear, trilinear | GL_NEAREST, GL_LINEAR (level 0), GL_LINEAR_MIPMAP_LINEAR +
/// GL_LINEAR mag; level 0 uploaded, the mip chain GL's own (glGenerateMipmap) | | grid_x,
/// grid_y  | nx, ny (1, 1)                       | supersampling: the frame is drawn at nx W x ny H
/// with the same projection and nx x ny blocks are box-averaged (in double): sample (a, b) of pixel
/// (i, j) sits at (i + (a + 1/2)/nx, j + (b + 1/2)/ny), an ordered grid (core/raster/shading.h).
/// Not MSAA (MSAA shades once per pixel). | | count_fragments | bool (true) | fragments AOV; an
/// image store in the fragment shader turns off early depth testing, so it costs speed | | frames
/// | N (1)                               | draws of the same frame, each timed (the first includes
/// llvmpipe's shader JIT) | | shadow_knobs | raster's shadows, map_size, bias, pcf, soft,
/// volume_mode as text | every one resolved by the parent; read by read_shadow_knobs below | |
/// shadow_lookup | twin, hardware (twin) | texelFetch + shadow_visibility in double, or GL's
/// compare sampler with GL_LINEAR |
///
/// Geometry: the parent's tessellation of every object in world space (model matrix = I; the
/// one input shared with the raster method); view = gl_geometry.h look_at, projection =
/// perspective / orthographic of the scene camera (GL's definitions, computed here), both
/// converted to float once and multiplied in the vertex shader as P (V p).
/// Culling: back faces (CCW front) are culled for closed shapes (sphere, box) wholly beyond the
/// near plane (shading.h "Culling", decided here: gl_geometry.h culls_back_faces);
/// every other object is drawn two-sided. Pixel (i, j), j = 0 the top row: GL's window row 0 is the
/// bottom, so rows are flipped when read back; fragment centres are at (i + 1/2, j + 1/2) in both.
/// Outputs (per pixel, averaged over the nx x ny samples): color = radiance (background where
/// no fragment survives), coverage = fraction of samples with a written fragment, depth = the
/// depth buffer value (the clear value where none; core/raster/shading.h's depth AOV),
/// distance = metres from the eye (perspective) or the eye plane (orthographic) to the visible
/// surface, 0 where none (the raytrace method's depth AOV), fragments = rasterized fragments per
/// sample before the depth test (1 inside a watertight mesh seen once: the fill-rule check),
/// shadow_<slot> = V of each shadow-casting light (core/raster/shadow_pass.h; the passes are
/// render_maps, render_volumes and render_planar below, run once before the frames).

#include "core/base/overloaded.h"
#include "core/base/timing.h"
#include "core/image/image_io.h"
#include "oracles/common/scene_json.h"
#include "oracles/opengl/gl_geometry.h"
#include "oracles/opengl/gl_protocol.h"
#include "oracles/opengl/gl_shaders.h"

// Prototypes only for decltype: every entry point is called through a pointer from
// OSMesaGetProcAddress (GlApi below), never linked by name.
#define GL_GLEXT_PROTOTYPES 1
#include <GL/osmesa.h>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace {

using namespace cl;
namespace fs = std::filesystem;

// The GL 4.5 entry points used here, resolved through OSMesaGetProcAddress (libOSMesa exports
// only part of them as symbols).
#define CL_GL_FUNCTIONS(X)                                                                         \
    X(GetString)                                                                                   \
    X(GetError)                                                                                    \
    X(GetIntegerv)                                                                                 \
    X(Enable)                                                                                      \
    X(Disable)                                                                                     \
    X(Viewport)                                                                                    \
    X(ClearBufferfv)                                                                               \
    X(ClipControl)                                                                                 \
    X(DepthFunc)                                                                                   \
    X(CullFace)                                                                                    \
    X(FrontFace)                                                                                   \
    X(Finish)                                                                                      \
    X(ReadBuffer)                                                                                  \
    X(ReadPixels)                                                                                  \
    X(PixelStorei)                                                                                 \
    X(GenFramebuffers)                                                                             \
    X(BindFramebuffer)                                                                             \
    X(FramebufferTexture2D)                                                                        \
    X(CheckFramebufferStatus)                                                                      \
    X(DrawBuffers)                                                                                 \
    X(GenTextures)                                                                                 \
    X(BindTexture)                                                                                 \
    X(ActiveTexture)                                                                               \
    X(TexImage2D)                                                                                  \
    X(TexStorage2D)                                                                                \
    X(TexParameteri)                                                                               \
    X(BindImageTexture)                                                                            \
    X(ClearTexImage)                                                                               \
    X(GetTexImage)                                                                                 \
    X(MemoryBarrier)                                                                               \
    X(GenVertexArrays)                                                                             \
    X(BindVertexArray)                                                                             \
    X(GenBuffers)                                                                                  \
    X(BindBuffer)                                                                                  \
    X(BufferData)                                                                                  \
    X(VertexAttribPointer)                                                                         \
    X(EnableVertexAttribArray)                                                                     \
    X(DrawElements)                                                                                \
    X(CreateShader)                                                                                \
    X(ShaderSource)                                                                                \
    X(CompileShader)                                                                               \
    X(GetShaderiv)                                                                                 \
    X(GetShaderInfoLog)                                                                            \
    X(CreateProgram)                                                                               \
    X(AttachShader)                                                                                \
    X(LinkProgram)                                                                                 \
    X(GetProgramiv)                                                                                \
    X(GetProgramInfoLog)                                                                           \
    X(UseProgram)                                                                                  \
    X(GetUniformLocation)                                                                          \
    X(Uniform1i)                                                                                   \
    X(Uniform1f)                                                                                   \
    X(Uniform3f)                                                                                   \
    X(Uniform1d)                                                                                   \
    X(Uniform3d)                                                                                   \
    X(UniformMatrix4fv)                                                                            \
    X(StencilOpSeparate)                                                                           \
    X(StencilFunc)                                                                                 \
    X(StencilMask)                                                                                 \
    X(DepthMask)                                                                                   \
    X(FramebufferTextureLayer)                                                                     \
    X(TextureView)                                                                                 \
    X(TexStorage3D)                                                                                \
    X(TexParameterfv)                                                                              \
    X(DrawArrays)                                                                                  \
    X(ClearBufferuiv)                                                                              \
    X(ClearBufferfi)                                                                               \
    X(ClearBufferiv)                                                                               \
    X(DeleteBuffers)                                                                               \
    X(DeleteVertexArrays)                                                                          \
    X(DeleteFramebuffers)                                                                          \
    X(GenerateMipmap)

struct GlApi {
#define CL_GL_MEMBER(name) decltype(&::gl##name) name = nullptr;
    CL_GL_FUNCTIONS(CL_GL_MEMBER)
#undef CL_GL_MEMBER
};
GlApi gl;

/// A failure that ends the process with its exit code (gl_protocol.h).
struct Failure {
    int code;
    std::string message;
};

[[noreturn]] void fail(int code, const std::string& message) {
    throw Failure{code, message};
}

void load_gl() {
#define CL_GL_LOAD(name)                                                                           \
    gl.name = reinterpret_cast<decltype(gl.name)>(OSMesaGetProcAddress("gl" #name));               \
    if (!gl.name) fail(gl::exit_gl_failure, "OSMesa has no gl" #name);
    CL_GL_FUNCTIONS(CL_GL_LOAD)
#undef CL_GL_LOAD
}

const char* gl_error_name(GLenum e) {
    switch (e) {
    case GL_INVALID_ENUM:
        return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE:
        return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION:
        return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION:
        return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY:
        return "GL_OUT_OF_MEMORY";
    default:
        return "unknown GL error";
    }
}

/// glGetError after a stage: any error ends the draw (exit 3) naming the stage.
void check_gl(const char* stage) {
    const GLenum e = gl.GetError();
    if (e != GL_NO_ERROR)
        fail(gl::exit_gl_failure, fmt::format("{} after {}", gl_error_name(e), stage));
}

struct Context {
    OSMesaContext ctx = nullptr;
    std::vector<unsigned char> dummy = std::vector<unsigned char>(4); // 1x1 default framebuffer
    int major = 0, minor = 0;
    ~Context() {
        if (ctx) OSMesaDestroyContext(ctx);
    }
};

/// The highest core profile OSMesa gives, from 4.5 down (the result is in the GL strings).
void create_context(Context& c) {
    static const int versions[][2] = {{4, 5}, {4, 3}, {4, 2}, {4, 1}, {4, 0}, {3, 3}};
    for (const auto& v : versions) {
        const int attribs[] = {OSMESA_FORMAT,
                               OSMESA_RGBA,
                               OSMESA_DEPTH_BITS,
                               0,
                               OSMESA_STENCIL_BITS,
                               0,
                               OSMESA_ACCUM_BITS,
                               0,
                               OSMESA_PROFILE,
                               OSMESA_CORE_PROFILE,
                               OSMESA_CONTEXT_MAJOR_VERSION,
                               v[0],
                               OSMESA_CONTEXT_MINOR_VERSION,
                               v[1],
                               0};
        c.ctx = OSMesaCreateContextAttribs(attribs, nullptr);
        if (c.ctx) {
            c.major = v[0];
            c.minor = v[1];
            break;
        }
    }
    if (!c.ctx)
        fail(gl::exit_gl_failure,
             "OSMesaCreateContextAttribs gave no core profile context (3.3 to 4.5)");
    if (!OSMesaMakeCurrent(c.ctx, c.dummy.data(), GL_UNSIGNED_BYTE, 1, 1))
        fail(gl::exit_gl_failure, "OSMesaMakeCurrent failed");
    load_gl();
    // The shaders use 4.5 features (image atomics 4.2, glClipControl 4.5, glClearTexImage 4.4).
    if (c.major < 4 || (c.major == 4 && c.minor < 5))
        fail(gl::exit_gl_failure,
             fmt::format("only a {}.{} core context: crosslight-gl needs 4.5", c.major, c.minor));
}

std::string gl_string(GLenum name) {
    const GLubyte* s = gl.GetString(name);
    return s ? reinterpret_cast<const char*>(s) : "";
}

/// Fails with the info log of a shader or program whose `status` (compile, link) is false.
template <class GetIv, class GetLog>
void check_status(GLuint object, GLenum status, GetIv get_iv, GetLog get_log,
                  const std::string& what) {
    GLint ok = 0;
    get_iv(object, status, &ok);
    if (ok) return;
    char log[8192] = {}; // the driver's log, truncated beyond 8 KiB (the first errors matter)
    get_log(object, GLsizei(sizeof log), nullptr, log);
    fail(gl::exit_gl_failure, fmt::format("{}:\n{}", what, log));
}

GLuint compile(GLenum stage, const std::string& source, const char* what) {
    const GLuint s = gl.CreateShader(stage);
    const char* text = source.c_str();
    gl.ShaderSource(s, 1, &text, nullptr);
    gl.CompileShader(s);
    check_status(s, GL_COMPILE_STATUS, gl.GetShaderiv, gl.GetShaderInfoLog,
                 fmt::format("the {} shader does not compile", what));
    return s;
}

GLuint link(GLuint p);

/// The main program; slots = lights drawn with a shadow slot (gl_shaders.h SHADOW_SLOTS).
GLuint build_program(const gl::Settings& st, int slots) {
    const std::string shading = st.shading == "flat"      ? "SHADING_FLAT"
                                : st.shading == "gouraud" ? "SHADING_GOURAUD"
                                                          : "SHADING_PHONG";
    const std::string head =
        fmt::format("#version 450 core\n#define {}\n#define CL_MAX_LIGHTS "
                    "{}\n#define COUNT_FRAGMENTS {}\n#define SHADOW_SLOTS {}\n",
                    shading, gl::max_lights, st.count_fragments ? 1 : 0, slots);
    const std::string common = head + gl::glsl_common + gl::glsl_geometric_normal;
    const GLuint p = gl.CreateProgram();
    gl.AttachShader(p, compile(GL_VERTEX_SHADER, common + gl::glsl_vertex, "vertex"));
    if (st.shading == "flat")
        gl.AttachShader(p,
                        compile(GL_GEOMETRY_SHADER, common + gl::glsl_geometry_flat, "geometry"));
    else if (slots > 0)
        gl.AttachShader(p,
                        compile(GL_GEOMETRY_SHADER, common + gl::glsl_geometry_shadow, "geometry"));
    gl.AttachShader(p,
                    compile(GL_FRAGMENT_SHADER,
                            common + (slots > 0 ? gl::glsl_shadow_lookup : "") + gl::glsl_fragment,
                            "fragment"));
    return link(p);
}

/// A two-stage program of the shadow passes.
GLuint build_simple_program(const char* vertex, const char* fragment, const char* what) {
    const std::string head = "#version 450 core\n";
    const GLuint p = gl.CreateProgram();
    gl.AttachShader(p, compile(GL_VERTEX_SHADER, head + vertex, what));
    gl.AttachShader(p, compile(GL_FRAGMENT_SHADER, head + fragment, what));
    return link(p);
}

GLuint link(GLuint p) {
    gl.LinkProgram(p);
    check_status(p, GL_LINK_STATUS, gl.GetProgramiv, gl.GetProgramInfoLog,
                 "the shader program does not link");
    check_gl("building the shader program");
    return p;
}

/// Mat4 (row-major, double) as the column-major float array GL wants.
std::vector<float> to_gl(const Mat4& m) {
    std::vector<float> f(16);
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r)
            f[size_t(4 * c + r)] = float(m(r, c));
    return f;
}

struct Uniforms {
    GLuint program;
    GLint loc(const std::string& name) const {
        return gl.GetUniformLocation(program, name.c_str());
    }
    void i(const std::string& n, int v) const { gl.Uniform1i(loc(n), v); }
    void f(const std::string& n, double v) const { gl.Uniform1f(loc(n), float(v)); }
    void v3(const std::string& n, const Vec3& v) const {
        gl.Uniform3f(loc(n), float(v.x), float(v.y), float(v.z));
    }
    void m4(const std::string& n, const Mat4& m) const {
        gl.UniformMatrix4fv(loc(n), 1, GL_FALSE, to_gl(m).data());
    }
    void d(const std::string& n, double v) const { gl.Uniform1d(loc(n), v); }
    void dv3(const std::string& n, const Vec3& v) const { gl.Uniform3d(loc(n), v.x, v.y, v.z); }
};

/// Material parameters; derived constants (alpha, F0, Oren-Nayar A and B) in double first.
void set_material(const Uniforms& u, const Material& m) {
    u.v3("u_emission", m.emission);
    u.v3("u_specular", Vec3(0.0));
    u.f("u_exponent", 1.0);
    u.f("u_alpha", 0.0);
    u.f("u_f0", 0.0);
    u.f("u_on_a", 1.0);
    u.f("u_on_b", 0.0);
    std::visit(
        Overloaded{
            [&](const Lambert& l) {
                u.i("u_model", 0);
                u.v3("u_albedo", l.albedo);
            },
            [&](const Phong& p) {
                u.i("u_model", 1);
                u.v3("u_albedo", p.albedo);
                u.v3("u_specular", p.specular);
                u.f("u_exponent", p.exponent);
            },
            [&](const BlinnPhong& p) {
                u.i("u_model", 2);
                u.v3("u_albedo", p.albedo);
                u.v3("u_specular", p.specular);
                u.f("u_exponent", p.exponent);
            },
            [&](const CookTorrance& c) {
                u.i("u_model", 3);
                u.v3("u_albedo", c.albedo);
                u.v3("u_specular", c.specular);
                u.f("u_alpha", c.roughness * c.roughness);
                // Schlick's F0 = ((n - 1) / (n + 1))^2 at normal incidence from air.
                const double r = (c.ior - 1.0) / (c.ior + 1.0);
                u.f("u_f0", r * r);
            },
            [&](const OrenNayar& o) {
                // Oren-Nayar 1994 eq. 30, the constants of core/shading/brdf.cpp.
                const double s2 = o.roughness * o.roughness;
                u.i("u_model", 4);
                u.v3("u_albedo", o.albedo);
                u.f("u_on_a", 1.0 - 0.5 * s2 / (s2 + 0.33));
                u.f("u_on_b", 0.45 * s2 / (s2 + 0.09));
            },
            // The oracle reports mirror and glass as unsupported; never drawn.
            [&](const Mirror&) { fail(gl::exit_bad_input, "mirror material: not drawable"); },
            [&](const Glass&) { fail(gl::exit_bad_input, "glass material: not drawable"); },
        },
        m.model);
}

void set_lights(const Uniforms& u, const Scene& scene, const std::vector<int>& slot_of_light,
                bool with_slots) {
    int n = 0;
    for (const Light& light : scene.lights) {
        if (n == gl::max_lights)
            fail(gl::exit_bad_input, fmt::format("more than {} lights", gl::max_lights));
        const std::string k = fmt::format("[{}]", n);
        std::visit(
            Overloaded{
                [&](const PointLight& p) {
                    u.i("u_light_type" + k, 0);
                    u.v3("u_light_pos" + k, p.position);
                    u.v3("u_light_power" + k, p.intensity);
                },
                [&](const DirectionalLight& d) {
                    u.i("u_light_type" + k, 1);
                    u.v3("u_light_dir" + k, -normalize(d.direction));
                    u.v3("u_light_power" + k, d.irradiance);
                },
                [&](const SpotLight& s) {
                    // cos cone and the blend width in double (core/shading/lights.cpp).
                    const double cos_cone = std::cos(s.cone * (std::numbers::pi / 180.0));
                    u.i("u_light_type" + k, 2);
                    u.v3("u_light_pos" + k, s.position);
                    u.v3("u_light_dir" + k, normalize(s.direction));
                    u.v3("u_light_power" + k, s.intensity);
                    u.f("u_light_cos_cone" + k, cos_cone);
                    u.f("u_light_width" + k, (1.0 - cos_cone) * s.blend);
                },
                [&](const AreaLight&) { fail(gl::exit_bad_input, "area light: not drawable"); },
            },
            light.shape);
        if (with_slots) u.i("u_light_slot" + k, slot_of_light[size_t(n)]);
        ++n;
    }
    u.i("u_light_count", n);
    u.v3("u_ambient", scene.world.ambient);
}

// ---- shadows (core/raster/shadow_pass.h FIXED DEFINITIONS) -----------------------------------

enum class Technique { none, map, volume, planar };
enum class BiasModel { constant, slope, normal, receiver };

/// One shadow-casting light: its technique after the raster method's fallbacks, and for maps
/// the light frustum, bias constant and filter width, computed here (gl_geometry.h).
struct ShadowSlot {
    int light = -1;
    Technique technique = Technique::map;
    std::string fallback;
    Vec4 light_h; ///< the light as a homogeneous point (gl_geometry.h homogeneous_light)
    std::optional<glo::MapFrustum> view;
    double bias_constant = 0; ///< 2^-20 of the frustum's far depth (every bias model)
};

/// The shadow knobs (already resolved by the parent, gl_protocol.h Settings::shadow_knobs).
struct ShadowPlan {
    Technique technique = Technique::none;
    int map_size = 2048;
    BiasModel bias = BiasModel::slope;
    int pcf = 1; ///< box width in texels; 1 = the nearest texel
    bool zpass = false;
    std::vector<ShadowSlot> slots;
    std::vector<int> slot_of_light; ///< per scene light, -1 without a slot
};

/// The resolved knob `name`, or a bad-input failure naming what is missing.
const std::string& shadow_knob(const gl::Settings& st, const std::string& name) {
    const auto k = st.shadow_knobs.find(name);
    if (k == st.shadow_knobs.end())
        fail(gl::exit_bad_input, "bad settings: no shadow knob " + name);
    return k->second;
}

/// A positive integer knob; map_size and pcf are bounded by raster's declarations (8192, 64).
int positive_knob(const gl::Settings& st, const std::string& name, int max) {
    const std::string& text = shadow_knob(st, name);
    char* end = nullptr;
    const long v = std::strtol(text.c_str(), &end, 10);
    if (end == text.c_str() || *end != '\0' || v < 1 || v > max)
        fail(gl::exit_bad_input, fmt::format("bad settings: {} = '{}'", name, text));
    return int(v);
}

ShadowPlan read_shadow_knobs(const gl::Settings& st) {
    ShadowPlan plan;
    const std::string& tech = shadow_knob(st, "shadows");
    const std::string& bias = shadow_knob(st, "bias");
    plan.technique = tech == "map"      ? Technique::map
                     : tech == "volume" ? Technique::volume
                     : tech == "planar" ? Technique::planar
                                        : Technique::none;
    plan.bias = bias == "constant"   ? BiasModel::constant
                : bias == "normal"   ? BiasModel::normal
                : bias == "receiver" ? BiasModel::receiver
                                     : BiasModel::slope;
    if ((plan.technique == Technique::none && tech != "none") ||
        (plan.bias == BiasModel::slope && bias != "slope"))
        fail(gl::exit_bad_input, "bad settings: shadows = '" + tech + "', bias = '" + bias + "'");
    plan.map_size = positive_knob(st, "map_size", 8192); // raster's limits (core/shadows)
    plan.pcf = positive_knob(st, "pcf", 64);
    plan.zpass = shadow_knob(st, "volume_mode") == "zpass";
    return plan;
}

/// Decides each shadow-casting light's technique as raster does (shadow_pass.h): volume with
/// an orthographic camera falls back to map; spot lights are point lights at their position.
ShadowPlan plan_shadows(const Scene& scene, const gl::Settings& st) {
    ShadowPlan plan = read_shadow_knobs(st);
    plan.slot_of_light.assign(scene.lights.size(), -1);
    if (plan.technique == Technique::none) return plan;
    for (size_t i = 0; i < scene.lights.size(); ++i) {
        const Light& light = scene.lights[i];
        if (!light.shadows) continue;
        if (std::holds_alternative<AreaLight>(light.shape))
            fail(gl::exit_bad_input, "area light: not drawable");
        ShadowSlot slot;
        slot.light = int(i);
        slot.technique = plan.technique;
        if (slot.technique == Technique::volume && scene.camera.type == CameraType::orthographic) {
            slot.technique = Technique::map;
            slot.fallback = "volume: an orthographic camera has no infinite far plane";
        }
        slot.light_h = glo::homogeneous_light(light);
        plan.slot_of_light[i] = int(plan.slots.size());
        plan.slots.push_back(std::move(slot));
    }
    if (plan.slots.size() > size_t(gl::max_shadow_lights))
        fail(gl::exit_bad_input,
             fmt::format("more than {} shadow-casting lights", gl::max_shadow_lights));
    return plan;
}

struct DrawItem {
    GLuint vao = 0;
    GLsizei index_count = 0;
    bool cull = false; ///< back faces culled (gl_geometry.h culls_back_faces)
    int material = -1;
    GLuint texture = 0;
};

/// GL objects and counters of the shadow passes.
struct ShadowTargets {
    GLuint maps = 0;        ///< depth storage: cube-map array (a point light) or 2D array
    GLuint maps_fetch = 0;  ///< 2D-array view for texelFetch (the twin)
    GLuint maps_hw2d = 0;   ///< 2D-array view with GL_COMPARE_REF_TO_TEXTURE + GL_LINEAR
    GLuint maps_hwcube = 0; ///< cube-array view with the same compare state
    GLuint mask = 0;        ///< R8UI 2D array, one layer per slot (volume, planar)
    std::vector<int> base;  ///< per slot, its first map layer
    int64_t volume_triangles = 0, planar_triangles = 0, open_meshes = 0, map_faces = 0;
};

GLuint program_depth = 0, program_volume = 0, program_mask = 0, program_polygon_depth = 0,
       program_polygon_mask = 0;
GLuint empty_vao = 0;

void draw_items(const std::vector<DrawItem>& items, bool cull) {
    for (const DrawItem& item : items) {
        if (cull && item.cull)
            gl.Enable(GL_CULL_FACE);
        else
            gl.Disable(GL_CULL_FACE);
        gl.BindVertexArray(item.vao);
        gl.DrawElements(GL_TRIANGLES, item.index_count, GL_UNSIGNED_INT, nullptr);
    }
}

/// A vertex array of `comps`-component float positions (attribute 0), for DrawArrays.
struct FloatBuffer {
    GLuint vao = 0, vbo = 0;
    GLsizei count = 0;
    FloatBuffer(const std::vector<float>& data, int comps) {
        gl.GenVertexArrays(1, &vao);
        gl.BindVertexArray(vao);
        gl.GenBuffers(1, &vbo);
        gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
        gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(std::max<size_t>(data.size(), 1) * sizeof(float)),
                      data.empty() ? nullptr : data.data(), GL_STATIC_DRAW);
        gl.VertexAttribPointer(0, comps, GL_FLOAT, GL_FALSE, 0, nullptr);
        gl.EnableVertexAttribArray(0);
        count = GLsizei(data.size() / size_t(comps));
    }
    void draw() const {
        if (count == 0) return;
        gl.BindVertexArray(vao);
        gl.DrawArrays(GL_TRIANGLES, 0, count);
    }
    ~FloatBuffer() {
        gl.DeleteBuffers(1, &vbo);
        gl.DeleteVertexArrays(1, &vao);
    }
};

void check_framebuffer(const char* what) {
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        fail(gl::exit_gl_failure, fmt::format("the {} framebuffer is incomplete", what));
}

/// Every map slot's light frustum (fitted to the bounds of all meshes) and bias constant;
/// whether any slot is a map and whether any needs a cube.
void set_up_map_slots(const Scene& scene, ShadowPlan& plan, const std::vector<TriangleMesh>& meshes,
                      bool& any_map, bool& any_cube) {
    const glo::Box3 bounds = glo::bounds_of(meshes);
    for (ShadowSlot& slot : plan.slots) {
        if (slot.technique != Technique::map) continue;
        slot.view = glo::map_frustum(scene.lights[size_t(slot.light)], bounds);
        if (!slot.view)
            fail(gl::exit_bad_input, fmt::format("shadow map of light '{}': the scene has no "
                                                 "geometry to cover",
                                                 light_label(scene, size_t(slot.light))));
        slot.bias_constant = glo::constant_bias(*slot.view);
        any_map = true;
        any_cube = any_cube || slot.view->cube;
    }
}

/// A view of the map storage: texelFetch (no compare, nearest) or a hardware compare sampler
/// (GL_LINEAR: GL's 2x2 PCF).
GLuint map_view(GLuint maps, int layers, GLenum view_target, bool compare) {
    GLuint v = 0;
    gl.GenTextures(1, &v);
    gl.TextureView(v, view_target, maps, GL_DEPTH_COMPONENT32F, 0, 1, 0, GLuint(layers));
    gl.BindTexture(view_target, v);
    const GLint filter = compare ? GL_LINEAR : GL_NEAREST;
    gl.TexParameteri(view_target, GL_TEXTURE_MIN_FILTER, filter);
    gl.TexParameteri(view_target, GL_TEXTURE_MAG_FILTER, filter);
    gl.TexParameteri(view_target, GL_TEXTURE_COMPARE_MODE,
                     compare ? GL_COMPARE_REF_TO_TEXTURE : GL_NONE);
    // Reversed depth: lit <=> ref >= stored; border 0 = an empty texel (SM-7: lit).
    gl.TexParameteri(view_target, GL_TEXTURE_COMPARE_FUNC, GL_GEQUAL);
    gl.TexParameteri(view_target, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_BORDER);
    gl.TexParameteri(view_target, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_BORDER);
    const float border[4] = {0, 0, 0, 0};
    gl.TexParameterfv(view_target, GL_TEXTURE_BORDER_COLOR, border);
    return v;
}

/// shadows = map: every face of every map slot, REVERSED float depth (GREATER, clear 0), no
/// culling, map_size^2 texel centres (shadow_pass.h), into one layered depth texture: a cube-map
/// array (6 layers per slot) when a point light needs a cube, else a 2D array (1 per slot).
void render_maps(const Scene& scene, ShadowPlan& plan, const std::vector<DrawItem>& items,
                 const std::vector<TriangleMesh>& meshes, ShadowTargets& t) {
    const int n = plan.map_size;
    bool any_map = false, any_cube = false;
    set_up_map_slots(scene, plan, meshes, any_map, any_cube);
    t.base.assign(plan.slots.size(), 0);
    if (!any_map) return;
    const int per_slot = any_cube ? 6 : 1;
    const int layers = per_slot * int(plan.slots.size());
    for (size_t s = 0; s < plan.slots.size(); ++s)
        t.base[s] = per_slot * int(s);
    const GLenum target = any_cube ? GL_TEXTURE_CUBE_MAP_ARRAY : GL_TEXTURE_2D_ARRAY;
    gl.GenTextures(1, &t.maps);
    gl.BindTexture(target, t.maps);
    gl.TexStorage3D(target, 1, GL_DEPTH_COMPONENT32F, n, n, layers);
    gl.TexParameteri(target, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(target, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    check_gl("allocating the shadow maps");

    GLuint fbo = 0;
    gl.GenFramebuffers(1, &fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
    const GLenum none = GL_NONE;
    gl.DrawBuffers(1, &none);
    gl.Viewport(0, 0, n, n);
    gl.ClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_GREATER);
    gl.DepthMask(GL_TRUE);
    gl.UseProgram(program_depth);
    const Uniforms u{program_depth};
    const float clear_reversed = 0.0f;
    for (size_t s = 0; s < plan.slots.size(); ++s) {
        const ShadowSlot& slot = plan.slots[s];
        if (!slot.view) continue;
        for (size_t f = 0; f < slot.view->faces.size(); ++f) {
            gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, t.maps, 0,
                                       t.base[s] + int(f));
            check_framebuffer("shadow-map");
            gl.ClearBufferfv(GL_DEPTH, 0, &clear_reversed);
            u.m4("u_view_proj", glo::reversal() * slot.view->faces[f].view_proj);
            draw_items(items, false);
            ++t.map_faces;
        }
    }
    gl.Finish();
    check_gl("drawing the shadow maps");

    // Views: texelFetch (no compare) and the two hardware compare samplers.
    t.maps_fetch = map_view(t.maps, layers, GL_TEXTURE_2D_ARRAY, false);
    t.maps_hw2d = map_view(t.maps, layers, GL_TEXTURE_2D_ARRAY, true);
    if (any_cube) t.maps_hwcube = map_view(t.maps, layers, GL_TEXTURE_CUBE_MAP_ARRAY, true);
    gl.DeleteFramebuffers(1, &fbo);
    check_gl("making the shadow-map views");
}

GLuint make_target(GLenum internal, int w, int h);

/// The FW x FH depth-stencil target of the volume and planar passes, and the mask layers.
struct StencilTarget {
    GLuint fbo = 0, depth_stencil = 0;
    void make(int w, int h, ShadowTargets& t, int slots) {
        depth_stencil = make_target(GL_DEPTH32F_STENCIL8, w, h);
        gl.GenTextures(1, &t.mask);
        gl.BindTexture(GL_TEXTURE_2D_ARRAY, t.mask);
        gl.TexStorage3D(GL_TEXTURE_2D_ARRAY, 1, GL_R8UI, w, h, slots);
        gl.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        gl.TexParameteri(GL_TEXTURE_2D_ARRAY, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        const GLuint zero = 0;
        gl.ClearTexImage(t.mask, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
        gl.GenFramebuffers(1, &fbo);
        gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
        gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_STENCIL_ATTACHMENT, GL_TEXTURE_2D,
                                depth_stencil, 0);
        const GLenum none = GL_NONE;
        gl.DrawBuffers(1, &none);
        gl.Viewport(0, 0, w, h);
        check_framebuffer("stencil");
        check_gl("creating the stencil target");
    }
    /// Turns the samples where `func(stencil, ref)` holds into 1 in mask layer `slot`.
    void begin_mask(const ShadowTargets& t, int slot) const {
        gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, t.mask, 0, slot);
        const GLenum c0 = GL_COLOR_ATTACHMENT0;
        gl.DrawBuffers(1, &c0);
        check_framebuffer("mask");
    }
    void end_mask() const {
        const GLenum none = GL_NONE;
        gl.DrawBuffers(1, &none);
        gl.FramebufferTextureLayer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, 0, 0, 0);
    }
};

/// shadows = volume: P_inf scene depth (STANDARD, LESS, clear 1, no culling), then per slot the
/// closed volumes of every object (gl_geometry.h shadow_volume: silhouettes of a closed mesh,
/// else per-triangle volumes), depth test LESS on d_v + 2^-20, no depth writes, two-sided stencil with
/// INCR_WRAP / DECR_WRAP (z-fail: depth-fail ops; z-pass: depth-pass ops), then the samples
/// with stencil != 0 become 1 in the slot's mask layer (shadow_pass.h).
void render_volumes(const Scene& scene, const ShadowPlan& plan, const std::vector<DrawItem>& items,
                    const std::vector<TriangleMesh>& meshes, const Mat4& view, int fw, int fh,
                    ShadowTargets& t, StencilTarget& st) {
    const Camera& cam = scene.camera;
    const Mat4 view_proj_inf =
        glo::infinite_perspective(cam.fov, double(scene.image.width) / scene.image.height,
                                  cam.near) *
        view;
    gl.BindFramebuffer(GL_FRAMEBUFFER, st.fbo);
    gl.Viewport(0, 0, fw, fh);
    gl.ClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LESS);
    gl.DepthMask(GL_TRUE);
    gl.Disable(GL_STENCIL_TEST);
    gl.ClearBufferfi(GL_DEPTH_STENCIL, 0, 1.0f, 0);
    gl.UseProgram(program_depth);
    Uniforms{program_depth}.m4("u_view_proj", view_proj_inf);
    draw_items(items, false);
    check_gl("drawing the P_inf scene depth");

    for (size_t s = 0; s < plan.slots.size(); ++s) {
        const ShadowSlot& slot = plan.slots[s];
        if (slot.technique != Technique::volume) continue;
        std::vector<float> hv;
        for (const TriangleMesh& mesh : meshes) {
            const glo::Volume vol = glo::shadow_volume(mesh, slot.light_h);
            t.open_meshes += vol.closed ? 0 : 1;
            for (const Vec4& v : vol.vertices) {
                const float c[4] = {float(v.x), float(v.y), float(v.z), float(v.w)};
                hv.insert(hv.end(), c, c + 4);
            }
        }
        const FloatBuffer volume(hv, 4);
        t.volume_triangles += volume.count / 3;
        const GLint zero = 0;
        gl.ClearBufferiv(GL_STENCIL, 0, &zero);
        gl.DepthMask(GL_FALSE);
        gl.Enable(GL_DEPTH_TEST);
        gl.DepthFunc(GL_LESS);
        gl.Disable(GL_CULL_FACE);
        gl.Enable(GL_STENCIL_TEST);
        gl.StencilFunc(GL_ALWAYS, 0, 0xff);
        gl.StencilMask(0xff);
        if (plan.zpass) {
            gl.StencilOpSeparate(GL_FRONT, GL_KEEP, GL_KEEP, GL_INCR_WRAP);
            gl.StencilOpSeparate(GL_BACK, GL_KEEP, GL_KEEP, GL_DECR_WRAP);
        } else {
            gl.StencilOpSeparate(GL_BACK, GL_KEEP, GL_INCR_WRAP, GL_KEEP);
            gl.StencilOpSeparate(GL_FRONT, GL_KEEP, GL_DECR_WRAP, GL_KEEP);
        }
        gl.UseProgram(program_volume);
        Uniforms{program_volume}.m4("u_view_proj", view_proj_inf);
        volume.draw();
        check_gl("drawing a shadow volume");

        st.begin_mask(t, int(s));
        gl.Disable(GL_DEPTH_TEST);
        gl.StencilFunc(GL_NOTEQUAL, 0, 0xff);
        gl.StencilOpSeparate(GL_FRONT_AND_BACK, GL_KEEP, GL_KEEP, GL_KEEP);
        gl.UseProgram(program_mask);
        gl.BindVertexArray(empty_vao);
        gl.DrawArrays(GL_TRIANGLES, 0, 3);
        st.end_mask();
        gl.Enable(GL_DEPTH_TEST);
        check_gl("writing a volume mask");
    }
    gl.Disable(GL_STENCIL_TEST);
    gl.DepthMask(GL_TRUE);
}

/// shadows = planar: the scene drawn as the main pass draws it (same camera, depth mode and
/// culling) writing stencil = receiver id (quad objects 1..255, others 0) of the visible
/// triangle; then per slot and receiver the guarded Blinn polygons of every other object's
/// triangles, stencil EQUAL id, no depth test, no culling, into the slot's mask layer.
void render_planar(const Scene& scene, const ShadowPlan& plan, const std::vector<DrawItem>& items,
                   const std::vector<TriangleMesh>& meshes, const Mat4& view, const Mat4& proj,
                   bool reversed, int fw, int fh, ShadowTargets& t, StencilTarget& st) {
    std::vector<int> receivers; // object index per receiver id - 1
    for (size_t i = 0; i < scene.objects.size(); ++i)
        if (std::holds_alternative<Quad>(scene.objects[i].shape)) receivers.push_back(int(i));
    if (receivers.size() > 255)
        fail(gl::exit_bad_input, "planar shadows: more than 255 quads (8-bit stencil ids)");
    gl.BindFramebuffer(GL_FRAMEBUFFER, st.fbo);
    gl.Viewport(0, 0, fw, fh);
    gl.ClipControl(GL_LOWER_LEFT, reversed ? GL_ZERO_TO_ONE : GL_NEGATIVE_ONE_TO_ONE);
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(reversed ? GL_GREATER : GL_LESS);
    gl.DepthMask(GL_TRUE);
    gl.ClearBufferfi(GL_DEPTH_STENCIL, 0, reversed ? 0.0f : 1.0f, 0);
    gl.Enable(GL_STENCIL_TEST);
    gl.StencilMask(0xff);
    gl.StencilOpSeparate(GL_FRONT_AND_BACK, GL_KEEP, GL_KEEP, GL_REPLACE);
    gl.UseProgram(program_polygon_depth);
    const Uniforms ud{program_polygon_depth};
    ud.m4("u_view", view);
    ud.m4("u_proj", proj);
    for (size_t i = 0; i < items.size(); ++i) {
        int id = 0;
        for (size_t r = 0; r < receivers.size(); ++r)
            if (receivers[r] == int(i)) id = int(r) + 1;
        gl.StencilFunc(GL_ALWAYS, id, 0xff);
        draw_items({items[i]}, true);
    }
    check_gl("drawing the receiver ids");

    gl.Disable(GL_DEPTH_TEST);
    gl.Disable(GL_CULL_FACE);
    gl.StencilOpSeparate(GL_FRONT_AND_BACK, GL_KEEP, GL_KEEP, GL_KEEP);
    gl.UseProgram(program_polygon_mask);
    const Uniforms um{program_polygon_mask};
    um.m4("u_view", view);
    um.m4("u_proj", proj);
    for (size_t s = 0; s < plan.slots.size(); ++s) {
        const ShadowSlot& slot = plan.slots[s];
        if (slot.technique != Technique::planar) continue;
        st.begin_mask(t, int(s));
        for (size_t r = 0; r < receivers.size(); ++r) {
            // The receiver's plane from its first tessellated triangle, turned to the light.
            const TriangleMesh& rm = meshes[size_t(receivers[r])];
            const Vec3 r0(rm.positions[rm.indices[0]]), r1(rm.positions[rm.indices[1]]),
                r2(rm.positions[rm.indices[2]]);
            const Vec3 n = normalize(cross(r1 - r0, r2 - r0));
            glo::Plane lit{n, -dot(n, r0)};
            if (lit.at(slot.light_h) < 0) lit = {-lit.n, -lit.d};
            std::vector<float> tv;
            for (size_t o = 0; o < meshes.size(); ++o) {
                if (int(o) == receivers[r]) continue;
                const TriangleMesh& m = meshes[o];
                for (size_t k = 0; k < m.triangle_count(); ++k) {
                    std::array<Vec3, 3> tri;
                    for (int c = 0; c < 3; ++c)
                        tri[size_t(c)] = Vec3(m.positions[m.indices[3 * k + size_t(c)]]);
                    const std::vector<Vec3> poly = glo::planar_shadow(tri, lit, slot.light_h);
                    for (size_t c = 1; c + 1 < poly.size(); ++c)
                        for (const Vec3& q : {poly[0], poly[c], poly[c + 1]}) {
                            const float f3[3] = {float(q.x), float(q.y), float(q.z)};
                            tv.insert(tv.end(), f3, f3 + 3);
                        }
                }
            }
            const FloatBuffer polygons(tv, 3);
            t.planar_triangles += polygons.count / 3;
            gl.StencilFunc(GL_EQUAL, int(r) + 1, 0xff);
            polygons.draw();
        }
        st.end_mask();
        check_gl("drawing planar shadows");
    }
    gl.Disable(GL_STENCIL_TEST);
    gl.Enable(GL_DEPTH_TEST);
}

/// The main program's shadow uniforms (gl_shaders.h glsl_shadow_lookup).
void set_shadow_uniforms(const Uniforms& u, const Scene& scene, const ShadowPlan& plan,
                         const ShadowTargets& t, bool hardware) {
    u.i("u_sm_bias_model", int(plan.bias)); // constant 0, slope 1, normal 2, receiver 3
    u.i("u_sm_size", plan.map_size);
    u.i("u_sm_hardware", hardware ? 1 : 0);
    u.i("u_sm_depth", 1);
    u.i("u_sm_hw2d", 2);
    u.i("u_sm_hwcube", 3);
    u.i("u_mask", 4);
    for (size_t s = 0; s < plan.slots.size(); ++s) {
        const ShadowSlot& slot = plan.slots[s];
        const std::string k = fmt::format("[{}]", s);
        const bool map = slot.technique == Technique::map;
        u.i("u_slot_technique" + k, map ? 0 : 1);
        const Light& light = scene.lights[size_t(slot.light)];
        if (const auto* d = std::get_if<DirectionalLight>(&light.shape)) {
            u.i("u_slot_directional" + k, 1);
            u.dv3("u_slot_light" + k, -d->direction); // toward_light(): -direction
        } else {
            u.i("u_slot_directional" + k, 0);
            u.dv3("u_slot_light" + k, slot.light_h.xyz());
        }
        if (!map) continue;
        // Every slot shares the knobs; the constant is per light (2^-20 of its far depth).
        u.d("u_sm_slope_scale", glo::slope_scale(plan.pcf));
        u.d("u_sm_slope_clamp", 1e300); // no clamp (shadow_pass.h: b = C + k max slope)
        u.d("u_sm_normal_texels", 1.0); // normal offset: 1 texel world size (Holbert 2011)
        u.d("u_sm_bias" + k, slot.bias_constant);
        u.i("u_sm_pcf" + k, plan.pcf > 1 ? 1 : 0);
        u.d("u_sm_width" + k, double(plan.pcf));
        u.i("u_sm_cube" + k, slot.view->cube ? 1 : 0);
        u.i("u_sm_base" + k, t.base[s]);
        u.dv3("u_sm_pos" + k, slot.view->position);
        for (size_t f = 0; f < slot.view->faces.size(); ++f) {
            const glo::MapFace& face = slot.view->faces[f];
            const std::string kf = fmt::format("[{}]", 6 * s + f);
            u.dv3("u_sm_eye" + kf, face.eye);
            u.dv3("u_sm_right" + kf, face.right);
            u.dv3("u_sm_up" + kf, face.up);
            u.dv3("u_sm_fwd" + kf, face.forward);
            u.d("u_sm_half" + kf, face.half_width);
            u.d("u_sm_near" + kf, face.near);
            u.d("u_sm_far" + kf, face.far);
            u.i("u_sm_persp" + kf, face.perspective ? 1 : 0);
        }
    }
}

/// Uploads level 0 (RGB float, rows bottom-up: GL's first row is t = 0) and lets GL build the
/// mip chain (glGenerateMipmap: Mesa's box filter, not core/image/texture.h's chain).
GLuint upload_texture(const Image& level0, TextureFilter filter, TextureWrap wrap) {
    GLuint id = 0;
    gl.GenTextures(1, &id);
    gl.BindTexture(GL_TEXTURE_2D, id);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGB32F, level0.width(), level0.height(), 0, GL_RGB, GL_FLOAT,
                  level0.data().data());
    gl.GenerateMipmap(GL_TEXTURE_2D);
    const GLint min = filter == TextureFilter::nearest    ? GL_NEAREST
                      : filter == TextureFilter::bilinear ? GL_LINEAR
                                                          : GL_LINEAR_MIPMAP_LINEAR;
    const GLint mag = filter == TextureFilter::nearest ? GL_NEAREST : GL_LINEAR;
    const GLint w = wrap == TextureWrap::repeat ? GL_REPEAT : GL_CLAMP_TO_EDGE;
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, min);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, mag);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, w);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, w);
    check_gl("uploading a texture");
    return id;
}

TextureFilter filter_for(const gl::Settings& st, const Material& m) {
    if (st.filter == "nearest") return TextureFilter::nearest;
    if (st.filter == "bilinear") return TextureFilter::bilinear;
    if (st.filter == "trilinear") return TextureFilter::trilinear;
    return m.filter;
}

GLuint make_target(GLenum internal, int w, int h) {
    GLuint t = 0;
    gl.GenTextures(1, &t);
    gl.BindTexture(GL_TEXTURE_2D, t);
    gl.TexStorage2D(GL_TEXTURE_2D, 1, internal, w, h);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    return t;
}

std::string read_file(const fs::path& p) {
    std::ifstream f(p, std::ios::binary);
    if (!f) fail(gl::exit_bad_input, "cannot read " + p.string());
    return std::string(std::istreambuf_iterator<char>(f), {});
}

void write(const fs::path& p, const Image& img) {
    if (Status s = write_image(p.string(), img); !s) fail(gl::exit_bad_input, s.error().format());
}

int print_version() {
    Context c;
    create_context(c);
    std::printf("GL_VERSION=%s\nGL_RENDERER=%s\nGLSL=%s\nPROFILE=%d.%d core\n",
                gl_string(GL_VERSION).c_str(), gl_string(GL_RENDERER).c_str(),
                gl_string(GL_SHADING_LANGUAGE_VERSION).c_str(), c.major, c.minor);
    return 0;
}

/// What the parent gave (gl_protocol.h): the scene's parameters, its tessellation (one mesh per
/// object, world space) and the drawing settings, each checked before anything reaches GL.
struct Inputs {
    Scene scene;
    std::vector<TriangleMesh> meshes;
    gl::Settings st;
};

Inputs load_inputs(const fs::path& scene_json_file, const fs::path& geometry_file,
                   const fs::path& settings_file) {
    Inputs in;
    try {
        Expected<Scene> scene = scene_from_json(nlohmann::json::parse(read_file(scene_json_file)));
        if (!scene) fail(gl::exit_bad_input, scene.error().format());
        in.scene = std::move(*scene);
        in.st = gl::settings_from_json(nlohmann::json::parse(read_file(settings_file)));
    } catch (const nlohmann::json::exception& e) {
        fail(gl::exit_bad_input, std::string("bad scene or settings JSON: ") + e.what());
    }
    std::string why;
    auto meshes = gl::read_geometry(geometry_file, why);
    if (!meshes) fail(gl::exit_bad_input, why);
    in.meshes = std::move(*meshes);
    if (in.meshes.size() != in.scene.objects.size())
        fail(gl::exit_bad_input,
             fmt::format("{} meshes for {} objects", in.meshes.size(), in.scene.objects.size()));
    if (in.scene.image.width < 1 || in.scene.image.height < 1)
        fail(gl::exit_bad_input, "the scene's image has no pixels");
    const gl::Settings& st = in.st;
    if (st.grid_x < 1 || st.grid_y < 1 || st.grid_x * st.grid_y != st.samples || st.frames < 1)
        fail(gl::exit_bad_input,
             "bad settings: samples must be grid_x * grid_y, grids >= 1, frames >= 1");
    return in;
}

/// The main pass's framebuffer: radiance + coverage alpha, distance, 32-bit float depth, the
/// shadow AOVs (V of slots 0-3 and 4-7, gl_shaders.h o_shadow0, o_shadow1) and the fragment
/// counter, all at the supersampled size FW x FH.
struct MainTarget {
    int FW = 0, FH = 0;
    GLuint color = 0, aux = 0, depth = 0, fbo = 0, counter = 0;
    GLuint shadow[2] = {0, 0};
    GLenum bufs[4] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1, GL_COLOR_ATTACHMENT2,
                      GL_COLOR_ATTACHMENT3};
    int draw_buffers = 2;

    /// Binds it for drawing, every colour attachment in use.
    void bind() const {
        gl.BindFramebuffer(GL_FRAMEBUFFER, fbo);
        gl.DrawBuffers(draw_buffers, bufs);
    }
};

/// Fails when the supersampled frame is larger than the GL allows a texture.
void check_frame_size(int FW, int FH) {
    GLint max_size = 0;
    gl.GetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    if (FW > max_size || FH > max_size)
        fail(gl::exit_bad_input,
             fmt::format("{} x {} supersampled frame exceeds GL_MAX_TEXTURE_SIZE {}", FW, FH,
                         max_size));
}

MainTarget make_main_target(int FW, int FH, int slots, bool count_fragments) {
    MainTarget t;
    t.FW = FW;
    t.FH = FH;
    t.color = make_target(GL_RGBA32F, FW, FH);
    t.aux = make_target(GL_RGBA32F, FW, FH);
    t.depth = make_target(GL_DEPTH_COMPONENT32F, FW, FH);
    gl.GenFramebuffers(1, &t.fbo);
    gl.BindFramebuffer(GL_FRAMEBUFFER, t.fbo);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, t.color, 0);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_TEXTURE_2D, t.aux, 0);
    gl.FramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, t.depth, 0);
    if (slots > 0)
        for (int k = 0; k < 2; ++k) {
            t.shadow[k] = make_target(GL_RGBA32F, FW, FH);
            gl.FramebufferTexture2D(GL_FRAMEBUFFER, GLenum(GL_COLOR_ATTACHMENT2 + k), GL_TEXTURE_2D,
                                    t.shadow[k], 0);
        }
    t.draw_buffers = slots > 0 ? 4 : 2;
    gl.DrawBuffers(t.draw_buffers, t.bufs);
    if (gl.CheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE)
        fail(gl::exit_gl_failure, "the RGBA32F + DEPTH32F framebuffer is incomplete");
    if (count_fragments) {
        t.counter = make_target(GL_R32UI, FW, FH);
        gl.BindImageTexture(0, t.counter, 0, GL_FALSE, 0, GL_READ_WRITE, GL_R32UI);
    }
    check_gl("creating the framebuffer");
    return t;
}

/// The main program, and with shadow slots the shadow passes' programs.
GLuint build_programs(const gl::Settings& st, int slots) {
    const GLuint program = build_program(st, slots);
    if (slots > 0) {
        program_depth =
            build_simple_program(gl::glsl_depth_vertex, gl::glsl_empty_fragment, "depth pass");
        program_volume =
            build_simple_program(gl::glsl_volume_vertex, gl::glsl_volume_fragment, "shadow volume");
        program_mask = build_simple_program(gl::glsl_fullscreen_vertex, gl::glsl_mask_fragment,
                                            "stencil mask");
        program_polygon_depth = build_simple_program(
            gl::glsl_polygon_vertex, gl::glsl_empty_fragment, "planar receiver ids");
        program_polygon_mask =
            build_simple_program(gl::glsl_polygon_vertex, gl::glsl_mask_fragment, "planar shadow");
        gl.GenVertexArrays(1, &empty_vao);
    }
    return program;
}

/// The camera's matrices (gl_geometry.h, GL's definitions), in float.
struct ViewSetup {
    Mat4 view, proj;
    bool reversed = false; ///< depth = reversed: proj carries reversal(), GL_ZERO_TO_ONE
};

/// The camera and the depth test set up, the uniforms of the camera and the lights set.
ViewSetup set_camera(const Uniforms& u, const Scene& scene, const gl::Settings& st,
                     const ShadowPlan& plan) {
    const Camera& cam = scene.camera;
    const double aspect = double(scene.image.width) / double(scene.image.height);
    ViewSetup v;
    v.view = glo::look_at(cam.position, cam.look_at, cam.up);
    v.proj = cam.type == CameraType::orthographic
                 ? glo::orthographic(cam.height, aspect, cam.near, cam.far)
                 : glo::perspective(cam.fov, aspect, cam.near, cam.far);
    v.reversed = st.depth == "reversed";
    if (v.reversed) {
        // NDC depth -1 (near) -> 1, +1 (far) -> 0, for GL_ZERO_TO_ONE; the clip volume
        // 0 <= z' <= w is the same as -w <= z <= w.
        v.proj = glo::reversal() * v.proj;
        gl.ClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
        gl.DepthFunc(GL_GREATER);
    } else {
        gl.DepthFunc(GL_LESS);
    }
    gl.Enable(GL_DEPTH_TEST);
    gl.FrontFace(GL_CCW);
    gl.CullFace(GL_BACK);
    u.m4("u_view", v.view);
    u.m4("u_proj", v.proj);
    u.v3("u_eye", cam.position);
    u.v3("u_forward", glo::view_forward(cam.position, cam.look_at));
    u.i("u_ortho", cam.type == CameraType::orthographic ? 1 : 0);
    u.i("u_texture", 0);
    set_lights(u, scene, plan.slot_of_light, !plan.slots.empty());
    check_gl("setting the uniforms");
    return v;
}

/// One object's vertices (position, normal, uv: 8 floats) and indices into a vertex array.
DrawItem upload_mesh(const TriangleMesh& mesh) {
    const size_t nv = mesh.positions.size();
    std::vector<float> v(nv * 8, 0.0f);
    for (size_t k = 0; k < nv; ++k) {
        const Vec3f p = mesh.positions[k];
        const Vec3f nn = mesh.normals.empty() ? Vec3f(0, 0, 0) : mesh.normals[k];
        const Vec2f t = mesh.uvs.empty() ? Vec2f(0, 0) : mesh.uvs[k];
        const float vals[8] = {p.x, p.y, p.z, nn.x, nn.y, nn.z, t.x, t.y};
        std::copy(vals, vals + 8, v.begin() + std::ptrdiff_t(8 * k));
    }
    DrawItem item;
    gl.GenVertexArrays(1, &item.vao);
    gl.BindVertexArray(item.vao);
    GLuint vbo = 0, ebo = 0;
    gl.GenBuffers(1, &vbo);
    gl.BindBuffer(GL_ARRAY_BUFFER, vbo);
    gl.BufferData(GL_ARRAY_BUFFER, GLsizeiptr(v.size() * sizeof(float)), v.data(), GL_STATIC_DRAW);
    gl.GenBuffers(1, &ebo);
    gl.BindBuffer(GL_ELEMENT_ARRAY_BUFFER, ebo);
    gl.BufferData(GL_ELEMENT_ARRAY_BUFFER, GLsizeiptr(mesh.indices.size() * sizeof(uint32_t)),
                  mesh.indices.data(), GL_STATIC_DRAW);
    const GLsizei stride = 8 * sizeof(float);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, stride, reinterpret_cast<void*>(0));
    gl.VertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<void*>(3 * sizeof(float)));
    gl.VertexAttribPointer(2, 2, GL_FLOAT, GL_FALSE, stride,
                           reinterpret_cast<void*>(6 * sizeof(float)));
    for (GLuint a = 0; a < 3; ++a)
        gl.EnableVertexAttribArray(a);
    item.index_count = GLsizei(mesh.indices.size());
    return item;
}

/// The geometry, uploaded once: one draw item per object (its material and texture), and the
/// world-space meshes (the shadow passes' input).
struct Geometry {
    std::vector<DrawItem> items;
    const std::vector<TriangleMesh>* meshes = nullptr; ///< the parent's, one per object
    int64_t triangles = 0;
};

/// Material k's texture level 0, written by the parent as texture_<k>.exr in the output folder.
Image read_texture(const fs::path& out, int material) {
    const fs::path file = out / fmt::format("texture_{}.exr", material);
    Expected<Image> img = read_image(file.string());
    if (!img) fail(gl::exit_bad_input, img.error().format());
    if (img->channels() != 3 || img->width() < 1 || img->height() < 1)
        fail(gl::exit_bad_input, file.string() + " is not an RGB texture");
    return std::move(*img);
}

Geometry upload_geometry(const Inputs& in, const fs::path& out) {
    const Scene& scene = in.scene;
    Geometry g;
    g.meshes = &in.meshes;
    std::map<int, GLuint> textures;
    for (size_t i = 0; i < scene.objects.size(); ++i) {
        const Object& o = scene.objects[i];
        const TriangleMesh& mesh = in.meshes[i];
        DrawItem item = upload_mesh(mesh);
        item.cull = glo::culls_back_faces(scene.camera, o.shape, mesh);
        item.material = o.material_index;
        if (item.material < 0) fail(gl::exit_bad_input, "unknown material '" + o.material + "'");
        const Material& m = scene.materials[size_t(item.material)];
        if (m.texture) {
            auto it = textures.find(item.material);
            if (it == textures.end())
                it = textures
                         .emplace(item.material, upload_texture(read_texture(out, item.material),
                                                                filter_for(in.st, m), m.wrap))
                         .first;
            item.texture = it->second;
        }
        g.triangles += int64_t(mesh.triangle_count());
        g.items.push_back(item);
        check_gl("uploading geometry");
    }
    gl.Finish();
    return g;
}

/// The shadow passes (shadow_pass.h), before the frames: maps, volume and planar masks; then
/// the main pass's state back and the shadow textures bound for the main program.
ShadowTargets shadow_passes(const Scene& scene, ShadowPlan& plan, const Geometry& g,
                            const ViewSetup& v, const MainTarget& target, GLuint program,
                            const Uniforms& u, const gl::Settings& st) {
    ShadowTargets shadow;
    const int slots = int(plan.slots.size());
    render_maps(scene, plan, g.items, *g.meshes, shadow);
    StencilTarget stencil;
    bool masks = false;
    for (const ShadowSlot& slot : plan.slots)
        masks = masks || slot.technique != Technique::map;
    if (masks) {
        stencil.make(target.FW, target.FH, shadow, slots);
        if (plan.technique == Technique::volume)
            render_volumes(scene, plan, g.items, *g.meshes, v.view, target.FW, target.FH, shadow,
                           stencil);
        else
            render_planar(scene, plan, g.items, *g.meshes, v.view, v.proj, v.reversed, target.FW,
                          target.FH, shadow, stencil);
    }
    gl.Finish();
    check_gl("the shadow passes");
    target.bind();
    gl.ClipControl(GL_LOWER_LEFT, v.reversed ? GL_ZERO_TO_ONE : GL_NEGATIVE_ONE_TO_ONE);
    gl.DepthFunc(v.reversed ? GL_GREATER : GL_LESS);
    gl.DepthMask(GL_TRUE);
    gl.Enable(GL_DEPTH_TEST);
    gl.Disable(GL_STENCIL_TEST);
    gl.Enable(GL_TEXTURE_CUBE_MAP_SEAMLESS);
    gl.UseProgram(program);
    set_shadow_uniforms(u, scene, plan, shadow, st.shadow_lookup == "hardware");
    const std::pair<GLenum, GLuint> units[4] = {{GL_TEXTURE_2D_ARRAY, shadow.maps_fetch},
                                                {GL_TEXTURE_2D_ARRAY, shadow.maps_hw2d},
                                                {GL_TEXTURE_CUBE_MAP_ARRAY, shadow.maps_hwcube},
                                                {GL_TEXTURE_2D_ARRAY, shadow.mask}};
    for (int k = 0; k < 4; ++k) {
        gl.ActiveTexture(GLenum(GL_TEXTURE1 + k));
        gl.BindTexture(units[k].first, units[k].second);
    }
    gl.ActiveTexture(GL_TEXTURE0);
    check_gl("binding the shadow textures");
    return shadow;
}

/// Each frame's wall and process CPU time (all threads, llvmpipe's included: robust to a
/// loaded machine).
struct FrameTimes {
    std::vector<double> wall, cpu;
};

/// The frames: clear, draw every object, finish; each one timed.
FrameTimes draw_frames(const Scene& scene, const Geometry& g, const MainTarget& target,
                       const Uniforms& u, const ViewSetup& v, int slots, int frames) {
    const float clear_color[4] = {float(scene.world.background.x), float(scene.world.background.y),
                                  float(scene.world.background.z), 0.0f};
    const float clear_aux[4] = {0, 0, 0, 0};
    const float clear_depth = v.reversed ? 0.0f : 1.0f;
    const GLuint zero = 0;
    FrameTimes times;
    gl.Viewport(0, 0, target.FW, target.FH);
    for (int f = 0; f < frames; ++f) {
        Stopwatch frame;
        gl.ClearBufferfv(GL_COLOR, 0, clear_color);
        gl.ClearBufferfv(GL_COLOR, 1, clear_aux);
        if (slots > 0) {
            gl.ClearBufferfv(GL_COLOR, 2, clear_aux);
            gl.ClearBufferfv(GL_COLOR, 3, clear_aux);
        }
        gl.ClearBufferfv(GL_DEPTH, 0, &clear_depth);
        if (target.counter)
            gl.ClearTexImage(target.counter, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, &zero);
        int bound_material = -2;
        for (const DrawItem& item : g.items) {
            if (item.cull)
                gl.Enable(GL_CULL_FACE);
            else
                gl.Disable(GL_CULL_FACE);
            if (item.material != bound_material) {
                set_material(u, scene.materials[size_t(item.material)]);
                bound_material = item.material;
            }
            u.i("u_textured", item.texture ? 1 : 0);
            gl.ActiveTexture(GL_TEXTURE0);
            gl.BindTexture(GL_TEXTURE_2D, item.texture);
            gl.BindVertexArray(item.vao);
            gl.DrawElements(GL_TRIANGLES, item.index_count, GL_UNSIGNED_INT, nullptr);
        }
        gl.Finish();
        times.wall.push_back(frame.wall_seconds());
        times.cpu.push_back(frame.cpu_seconds());
        check_gl("drawing");
    }
    return times;
}

/// The n x n sample block of output pixel (i, j) resolved in double: the mean of channel
/// `ch` of a GL read-back with `stride` values per texel (GL rows bottom-up; our row j from
/// the top is GL's row FH - 1 - (j ny + b), sub-row b from the top too).
template <class T>
float box_average(const std::vector<T>& v, size_t stride, size_t ch, int i, int j,
                  const MainTarget& t, int nx, int ny) {
    double acc = 0;
    for (int b = 0; b < ny; ++b)
        for (int a = 0; a < nx; ++a) {
            const size_t gl_row = size_t(t.FH - 1 - (j * ny + b));
            const size_t k = gl_row * size_t(t.FW) + size_t(i * nx + a);
            acc += v[stride * k + ch];
        }
    return float(acc * (1.0 / (double(nx) * ny)));
}

/// One channel of a read-back, resolved to the W x H output.
template <class T>
Image resolve(const std::vector<T>& v, size_t stride, size_t ch, const MainTarget& t, int W, int H,
              int nx, int ny) {
    Image img(W, H, 1);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i)
            img.at(i, j, 0) = box_average(v, stride, ch, i, j, t, nx, ny);
    return img;
}

/// Reads the main pass back and writes color.exr and its AOVs (coverage, distance, depth,
/// fragments).
void write_main_outputs(const MainTarget& t, int W, int H, int nx, int ny, const fs::path& out) {
    const size_t fcount = size_t(t.FW) * size_t(t.FH);
    std::vector<float> rgba(fcount * 4), auxv(fcount * 4), zbuf(fcount);
    std::vector<uint32_t> frags(fcount, 0);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadBuffer(GL_COLOR_ATTACHMENT0);
    gl.ReadPixels(0, 0, t.FW, t.FH, GL_RGBA, GL_FLOAT, rgba.data());
    gl.ReadBuffer(GL_COLOR_ATTACHMENT1);
    gl.ReadPixels(0, 0, t.FW, t.FH, GL_RGBA, GL_FLOAT, auxv.data());
    gl.ReadPixels(0, 0, t.FW, t.FH, GL_DEPTH_COMPONENT, GL_FLOAT, zbuf.data());
    if (t.counter) {
        gl.MemoryBarrier(GL_TEXTURE_UPDATE_BARRIER_BIT | GL_SHADER_IMAGE_ACCESS_BARRIER_BIT);
        gl.BindTexture(GL_TEXTURE_2D, t.counter);
        gl.GetTexImage(GL_TEXTURE_2D, 0, GL_RED_INTEGER, GL_UNSIGNED_INT, frags.data());
    }
    check_gl("reading back");
    Image img(W, H, 3);
    for (int j = 0; j < H; ++j)
        for (int i = 0; i < W; ++i)
            img.set_rgb(i, j,
                        Vec3f(box_average(rgba, 4, 0, i, j, t, nx, ny),
                              box_average(rgba, 4, 1, i, j, t, nx, ny),
                              box_average(rgba, 4, 2, i, j, t, nx, ny)));
    write(out / "color.exr", img);
    write(out / "aov_coverage.exr", resolve(rgba, 4, 3, t, W, H, nx, ny));
    write(out / "aov_distance.exr", resolve(auxv, 4, 0, t, W, H, nx, ny));
    write(out / "aov_depth.exr", resolve(zbuf, 1, 0, t, W, H, nx, ny));
    if (t.counter) write(out / "aov_fragments.exr", resolve(frags, 1, 0, t, W, H, nx, ny));
}

/// Shadow AOVs: V per slot, box-averaged over the samples (0 where nothing is drawn), written
/// as aov_shadow_K.exr; returns what info.json lists of them.
nlohmann::json write_shadow_outputs(const Scene& scene, const ShadowPlan& plan, const MainTarget& t,
                                    int nx, int ny, const fs::path& out) {
    nlohmann::json shadow_info = nlohmann::json::array();
    const int slots = int(plan.slots.size());
    if (slots == 0) return shadow_info;
    const size_t fcount = size_t(t.FW) * size_t(t.FH);
    std::vector<float> vis[2] = {std::vector<float>(fcount * 4), std::vector<float>(fcount * 4)};
    for (int k = 0; k < 2; ++k) {
        gl.ReadBuffer(GLenum(GL_COLOR_ATTACHMENT2 + k));
        gl.ReadPixels(0, 0, t.FW, t.FH, GL_RGBA, GL_FLOAT, vis[k].data());
    }
    check_gl("reading back the shadow AOVs");
    for (int s = 0; s < slots; ++s) {
        const Image aov =
            resolve(vis[s / 4], 4, size_t(s % 4), t, scene.image.width, scene.image.height, nx, ny);
        const ShadowSlot& slot = plan.slots[size_t(s)];
        const std::string file = fmt::format("aov_shadow_{}.exr", s);
        write(out / file, aov);
        const Technique tq = slot.technique;
        shadow_info.push_back({{"aov", "shadow:" + light_label(scene, size_t(slot.light))},
                               {"file", file},
                               {"technique", tq == Technique::map      ? "map"
                                             : tq == Technique::volume ? "volume"
                                                                       : "planar"},
                               {"fallback", slot.fallback}});
    }
    return shadow_info;
}

int render(const fs::path& scene_json_file, const fs::path& geometry_file,
           const fs::path& settings_file, const fs::path& out) {
    Stopwatch total;
    const Inputs in = load_inputs(scene_json_file, geometry_file, settings_file);
    const Scene& scene = in.scene;
    const gl::Settings& st = in.st;
    Context c;
    create_context(c);
    const int W = scene.image.width, H = scene.image.height;
    const int nx = st.grid_x, ny = st.grid_y;
    check_frame_size(W * nx, H * ny);
    ShadowPlan plan = plan_shadows(scene, st);
    const int slots = int(plan.slots.size());
    if (st.shadow_lookup != "twin" && st.shadow_lookup != "hardware")
        fail(gl::exit_bad_input, "bad settings: shadow_lookup must be twin or hardware");
    const MainTarget target = make_main_target(W * nx, H * ny, slots, st.count_fragments);
    const GLuint program = build_programs(st, slots);
    gl.UseProgram(program);
    const Uniforms u{program};
    const ViewSetup view = set_camera(u, scene, st, plan);

    Stopwatch upload; // the upload is timed apart from the frames
    const Geometry geometry = upload_geometry(in, out);
    const double upload_seconds = upload.wall_seconds();
    Stopwatch shadow_clock;
    const ShadowTargets shadow =
        slots > 0 ? shadow_passes(scene, plan, geometry, view, target, program, u, st)
                  : ShadowTargets{};
    const double shadow_seconds = shadow_clock.wall_seconds();
    const FrameTimes frames = draw_frames(scene, geometry, target, u, view, slots, st.frames);

    write_main_outputs(target, W, H, nx, ny, out);
    const nlohmann::json shadow_info = write_shadow_outputs(scene, plan, target, nx, ny, out);
    const char* threads = std::getenv("LP_NUM_THREADS");
    const nlohmann::json info{{"gl_version", gl_string(GL_VERSION)},
                              {"gl_renderer", gl_string(GL_RENDERER)},
                              {"glsl_version", gl_string(GL_SHADING_LANGUAGE_VERSION)},
                              {"profile", fmt::format("{}.{} core", c.major, c.minor)},
                              {"lp_num_threads", threads ? threads : "(unset: llvmpipe default)"},
                              {"triangles", geometry.triangles},
                              {"frame_width", target.FW},
                              {"frame_height", target.FH},
                              {"upload_seconds", upload_seconds},
                              {"frame_seconds", frames.wall},
                              {"frame_cpu_seconds", frames.cpu},
                              {"shadow_seconds", shadow_seconds},
                              {"shadow_slots", shadow_info},
                              {"shadow_map_faces", shadow.map_faces},
                              {"volume_triangles", shadow.volume_triangles},
                              {"volume_open_meshes", shadow.open_meshes},
                              {"planar_triangles", shadow.planar_triangles},
                              {"total_seconds", total.wall_seconds()}};
    std::ofstream f(out / "info.json");
    f << info.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    if (!f) fail(gl::exit_bad_input, "cannot write info.json");
    return 0;
}

} // namespace

int main(int argc, char** argv) {
    try {
        const std::vector<std::string> args(argv + 1, argv + argc);
        if (args.size() == 1 && args[0] == "--version") return print_version();
        if (args.size() == 5 && args[0] == "render")
            return render(args[1], args[2], args[3], args[4]);
        std::fprintf(stderr, "usage: crosslight-gl --version | render SCENE.json GEOMETRY "
                             "SETTINGS.json OUT_DIR\n");
        return gl::exit_bad_input;
    } catch (const Failure& f) {
        std::fprintf(stderr, "crosslight-gl: error: %s\n", f.message.c_str());
        return f.code;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "crosslight-gl: error: %s\n", e.what());
        return gl::exit_gl_failure;
    }
}
