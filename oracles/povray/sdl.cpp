#include "oracles/povray/sdl.h"
#include "core/base/overloaded.h"

#include "core/math/transform.h"
#include "core/scene/method.h"
#include "oracles/common/scene_scale.h"
#include "oracles/common/textures.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace cl {

namespace {

constexpr double k_pi = std::numbers::pi;

/// Doubles with 17 significant digits: the value POV parses is the one we hold.
std::string num(double v) {
    return fmt::format("{:.17g}", v);
}
std::string vec(const Vec3& v) {
    return fmt::format("<{}, {}, {}>", num(v.x), num(v.y), num(v.z));
}
std::string vecf(const Vec3f& v) {
    return fmt::format("<{:.9g}, {:.9g}, {:.9g}>", v.x, v.y, v.z);
}
std::string rgb(const Rgb& c) {
    return "rgb " + vec(c);
}

bool is_grey(const Rgb& c) {
    return c.x == c.y && c.y == c.z;
}

/// POV's `matrix` keyword: 12 numbers, rows of the transposed affine part (POV multiplies row
/// vectors: p' = p M), so entry (i, j) is our M(j, i) and the last row is the translation.
std::string matrix(const Mat4& m) {
    return fmt::format("matrix <{}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}>", num(m(0, 0)),
                       num(m(1, 0)), num(m(2, 0)), num(m(0, 1)), num(m(1, 1)), num(m(2, 1)),
                       num(m(0, 2)), num(m(1, 2)), num(m(2, 2)), num(m(0, 3)), num(m(1, 3)),
                       num(m(2, 3)));
}

class Writer {
  public:
    explicit Writer(const SdlOptions& o) : m_o(o) {}
    void line(const std::string& s) {
        m_sdl.text += s;
        m_sdl.text += '\n';
        m_line += 1 + int(std::count(s.begin(), s.end(), '\n'));
    }
    void mark(const SourceLoc& loc) { m_sdl.line_map.push_back({m_line + 1, loc}); }
    Sdl take() { return std::move(m_sdl); }
    const SdlOptions& o() const { return m_o; }

  private:
    SdlOptions m_o;
    Sdl m_sdl;
    int m_line = 0;
};

/// The pigment of a diffuse colour: rgb albedo, or for a textured material on a quad the
/// premultiplied image (oracles/common/textures.h) mapped as the quad's uv: POV's planar image_map
/// covers [0,1]^2 of pattern space with the file's bottom-left at (0,0), nearest without
/// `interpolate`, GL_LINEAR with `interpolate 2`, and repeats outside (both match GL's texel-centre
/// conventions: scenes/calibration/texture-*.toml); the translate puts (0,0) at the unit
/// square's corner and the quad's matrix carries it with the polygon.
std::string pigment_of(const Rgb& albedo, int mi, const Material& m, const Shape* shape) {
    const auto* quad = shape ? std::get_if<Quad>(shape) : nullptr;
    if (!m.texture || !quad) return rgb(albedo);
    const Vec3 n = normalize(cross(quad->u, quad->v));
    return fmt::format(
        "image_map {{ exr \"{}\" gamma 1.0 {}map_type 0 }} translate <-0.5, -0.5, 0> "
        "matrix <{}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}>",
        oracle_texture_file(mi), m.filter == TextureFilter::bilinear ? "interpolate 2 " : "",
        num(quad->u.x), num(quad->u.y), num(quad->u.z), num(quad->v.x), num(quad->v.y),
        num(quad->v.z), num(n.x), num(n.y), num(n.z), num(quad->position.x), num(quad->position.y),
        num(quad->position.z));
}

std::string texture(const Scene& scene, const Material& m, int mi, const Shape* shape) {
    const double ambient_scale = 1.0; // ambient_light is 1: the finish's ambient is I_a itself
    auto emission = [&](const Rgb& albedo) -> std::string {
        if (max_component(m.emission) <= 0.0) return "emission 0";
        return "emission " + rgb(m.emission / albedo);
    };
    return std::visit(
        Overloaded{
            [&](const Lambert& l) {
                if (max_component(m.emission) > 0 && max_component(l.albedo) == 0.0)
                    return fmt::format("texture {{ pigment {{ rgb 1 }} finish {{ ambient 0 diffuse "
                                       "0 emission {} }} }}",
                                       rgb(m.emission));
                return fmt::format(
                    "texture {{ pigment {{ {} }} finish {{ ambient 0 diffuse 1 {} }} }}",
                    pigment_of(l.albedo, mi, m, shape), emission(l.albedo));
            },
            [&](const Phong& p) {
                return fmt::format("texture {{ pigment {{ {} }} finish {{ ambient {} diffuse 1 "
                                   "phong {} phong_size {} {} }} }}",
                                   pigment_of(p.albedo, mi, m, shape),
                                   rgb(scene.world.ambient * ambient_scale), num(p.specular.x),
                                   num(p.exponent), emission(p.albedo));
            },
            [&](const BlinnPhong& p) {
                return fmt::format("texture {{ pigment {{ {} }} finish {{ ambient {} diffuse 1 "
                                   "specular {} roughness {} {} }} }}",
                                   pigment_of(p.albedo, mi, m, shape),
                                   rgb(scene.world.ambient * ambient_scale), num(p.specular.x),
                                   num(1.0 / p.exponent), emission(p.albedo));
            },
            [&](const Mirror& r) {
                return fmt::format("texture {{ pigment {{ rgb 0 }} finish {{ ambient 0 diffuse 0 "
                                   "reflection {{ {} }} }} }}",
                                   rgb(r.reflectance));
            },
            [&](const Glass& g) {
                return fmt::format(
                    "texture {{ pigment {{ rgbf <{}, {}, {}, 1> }} finish {{ ambient 0 diffuse 0 "
                    "reflection {{ 0, 1 fresnel on }} conserve_energy }} }} interior {{ ior {} }}",
                    num(g.tint.x), num(g.tint.y), num(g.tint.z), num(g.ior));
            },
            // povray_unsupported() rejects these before we get here.
            [&](const CookTorrance&) { return std::string("texture { pigment { rgb 0 } }"); },
            [&](const OrenNayar&) { return std::string("texture { pigment { rgb 0 } }"); },
        },
        m.model);
}

std::string csg_node(const CsgNode& n);

std::string shape_body(const Shape& shape) {
    return std::visit(
        Overloaded{
            [](const Sphere& s) {
                return fmt::format("sphere {{ {}, {}", vec(s.center), num(s.radius));
            },
            // The unit square mapped onto the quad by a matrix (x -> u, y -> v, z -> the unit
            // normal), not the quad's own corners: POV drops a polygon whose first edges have
            // |u x v|^2 <= EPSILON = 1e-10 as degenerate (polygon.cpp), i.e. any quad smaller
            // than 3.2 mm square vanished without a word; the unit square never does.
            [](const Quad& q) {
                const Vec3 n = normalize(cross(q.u, q.v));
                return fmt::format(
                    "polygon {{ 4, <-0.5, -0.5, 0>, <0.5, -0.5, 0>, <0.5, 0.5, 0>, <-0.5, 0.5, 0> "
                    "matrix <{}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}>",
                    num(q.u.x), num(q.u.y), num(q.u.z), num(q.v.x), num(q.v.y), num(q.v.z),
                    num(n.x), num(n.y), num(n.z), num(q.position.x), num(q.position.y),
                    num(q.position.z));
            },
            [](const Box& b) { return fmt::format("box {{ {}, {}", vec(b.min), vec(b.max)); },
            [](const Mesh& m) {
                std::string s =
                    "mesh2 {\n  vertex_vectors { " + std::to_string(m.data->positions.size());
                for (const auto& p : m.data->positions)
                    s += ", " + vecf(p);
                s += " }\n";
                const bool smooth = m.smooth && m.data->normals.size() == m.data->positions.size();
                if (smooth) {
                    s += "  normal_vectors { " + std::to_string(m.data->normals.size());
                    for (const auto& nn : m.data->normals)
                        s += ", " + vecf(nn);
                    s += " }\n";
                }
                s += "  face_indices { " + std::to_string(m.data->triangle_count());
                for (size_t t = 0; t < m.data->triangle_count(); ++t)
                    s += fmt::format(", <{}, {}, {}>", m.data->indices[3 * t],
                                     m.data->indices[3 * t + 1], m.data->indices[3 * t + 2]);
                s += " }";
                return s;
            },
            [](const Csg& c) {
                const char* op = c.op == CsgOp::union_         ? "union"
                                 : c.op == CsgOp::intersection ? "intersection"
                                                               : "difference";
                return fmt::format("{} {{ {} {}", op, csg_node(*c.a), csg_node(*c.b));
            },
        },
        shape);
}

std::string csg_node(const CsgNode& n) {
    const std::string body = std::visit(Overloaded{
                                            [](const Sphere& s) { return shape_body(Shape(s)); },
                                            [](const Box& b) { return shape_body(Shape(b)); },
                                            [](const Csg& c) { return shape_body(Shape(c)); },
                                        },
                                        n.shape);
    return fmt::format("{} {} }}", body, matrix(n.transform.matrix()));
}

/// A far point for parallel lights: POV's parallel-light shadow rays end at the plane through
/// the light's location, so it must lie beyond everything.
double far_distance(const Scene& scene) {
    double r = length(scene.camera.position) + scene.camera.far;
    for (const auto& l : scene.lights)
        if (const auto* p = std::get_if<PointLight>(&l.shape)) r = std::max(r, length(p->position));
    return 10.0 * r + 1000.0;
}

/// POV's `shadowless` lights are fill lights: they add no phong or specular highlight
/// (oracles/CONVENTIONS.md "POV-Ray finishes"; measured: a phong 0.5 sphere under a shadowless light has no
/// highlight at all). So when no light casts shadows, the lights stay normal and every object
/// gets `no_shadow` instead; `shadowless` is used only when some lights do cast shadows, and
/// povray_unsupported() refuses that mix where a material has a highlight.
bool no_light_casts_shadows(const Scene& scene) {
    return std::none_of(scene.lights.begin(), scene.lights.end(),
                        [](const Light& l) { return l.shadows; });
}

bool has_highlight(const MaterialModel& m) {
    return std::visit(Overloaded{
                          [](const Phong& p) { return max_component(p.specular) > 0.0; },
                          [](const BlinnPhong& p) { return max_component(p.specular) > 0.0; },
                          [](const auto&) { return false; },
                      },
                      m);
}

void light(Writer& w, const Scene& scene, const Light& l) {
    const double fd = w.o().fade_distance;
    const std::string fade = fmt::format("fade_distance {} fade_power 2", num(fd));
    const std::string shadows = l.shadows || no_light_casts_shadows(scene) ? "" : " shadowless";
    w.mark(l.loc);
    std::visit(
        Overloaded{
            [&](const PointLight& p) {
                w.line(fmt::format("light_source {{ {} color {} {}{} }}", vec(p.position),
                                   rgb(p.intensity / (2.0 * k_pi * fd * fd)), fade, shadows));
            },
            [&](const DirectionalLight& d) {
                const Vec3 from = -d.direction * far_distance(scene);
                w.line(fmt::format("light_source {{ {} color {} parallel point_at <0, 0, 0>{} }}",
                                   vec(from), rgb(d.irradiance / k_pi), shadows));
            },
            [&](const SpotLight& s) {
                const double cc = std::cos(s.cone * k_pi / 180.0);
                const double radius =
                    std::acos(std::min(1.0, cc + (1.0 - cc) * s.blend)) * 180.0 / k_pi;
                w.line(fmt::format(
                    "light_source {{ {} color {} {} spotlight point_at {} falloff {} radius {} "
                    "tightness 0{} }}",
                    vec(s.position), rgb(s.intensity / (2.0 * k_pi * fd * fd)), fade,
                    vec(s.position + s.direction), num(s.cone), num(radius), shadows));
            },
            // N x N point lights at the midpoints of an N x N grid of cells, each with its
            // own shadow ray. Not POV's area_light: with area_illumination it multiplies
            // the grid's AVERAGE visibility by the average of cos * atten (oracles/CONVENTIONS.md "POV-Ray lights"), so
            // where visibility and cos are correlated (a face that sees part of the light
            // past its own plane, a penumbra) it is biased; measured on the Cornell box's
            // tall block: -38% direct light. Separate lights make it the plain midpoint rule
            // of the visibility-weighted integrand, the same as area_illumination where
            // nothing is shadowed.
            [&](const AreaLight& a) {
                const int n = w.o().area_light_grid;
                const Vec3 nrm = normalize(cross(a.u, a.v));
                const double area = length(cross(a.u, a.v));
                const Rgb colour = a.radiance * (area / (double(n) * n * 2.0 * k_pi * fd * fd));
                for (int i = 0; i < n; ++i)
                    for (int j = 0; j < n; ++j) {
                        const Vec3 p =
                            a.position + a.u * ((i + 0.5) / n - 0.5) + a.v * ((j + 0.5) / n - 0.5);
                        w.line(fmt::format(
                            "light_source {{ {} color {} {} spotlight point_at {} radius 90 "
                            "falloff 90 tightness 1{} }}",
                            vec(p), rgb(colour), fade, vec(p + nrm), shadows));
                    }
            },
        },
        l.shape);
}

} // namespace

std::vector<std::string> povray_unsupported(const Scene& scene) {
    std::vector<std::string> why;
    for (const auto& m : scene.materials) {
        const std::string who = fmt::format("material '{}'", m.name);
        if (m.texture) {
            if (m.filter == TextureFilter::trilinear)
                why.push_back(who + ": trilinear filtering: POV-Ray's image_map has no mip-maps "
                                    "(nearest or bilinear on the full image only)");
            if (m.wrap == TextureWrap::clamp)
                why.push_back(who + ": clamp wrapping: POV-Ray's image_map repeats, or with "
                                    "`once` leaves the outside transparent; it has no "
                                    "clamp-to-edge");
            if (!std::holds_alternative<Lambert>(m.model) &&
                !std::holds_alternative<Phong>(m.model) &&
                !std::holds_alternative<BlinnPhong>(m.model))
                why.push_back(who + ": a texture on this material model is not translated");
            if (max_component(m.emission) > 0)
                why.push_back(who + ": POV emits pigment x emission: a textured emitter would "
                                    "be textured twice");
        }
        std::visit(Overloaded{
                       [&](const CookTorrance&) {
                           why.push_back(who + ": POV-Ray has no GGX Cook-Torrance finish");
                       },
                       [&](const OrenNayar&) {
                           why.push_back(who + ": POV-Ray has no Oren-Nayar finish");
                       },
                       [&](const Phong& p) {
                           if (!is_grey(p.specular))
                               why.push_back(who +
                                             ": POV's phong highlight is one number, not a colour");
                       },
                       [&](const BlinnPhong& p) {
                           if (!is_grey(p.specular))
                               why.push_back(
                                   who + ": POV's specular highlight is one number, not a colour");
                       },
                       [&](const auto&) {},
                   },
                   m.model);
        if (max_component(m.emission) > 0) {
            const bool ok = std::visit(
                Overloaded{
                    [&](const Lambert& l) {
                        return max_component(l.albedo) == 0.0 || min_component(l.albedo) > 0.0;
                    },
                    [&](const Phong& p) { return min_component(p.albedo) > 0.0; },
                    [&](const BlinnPhong& p) { return min_component(p.albedo) > 0.0; },
                    [&](const auto&) { return false; },
                },
                m.model);
            if (!ok)
                why.push_back(who + ": POV emits pigment x emission, which cannot express this "
                                    "emission with this albedo");
        }
    }
    for (const auto& obj : scene.objects)
        if (scene.material_of(obj).texture && !std::holds_alternative<Quad>(obj.shape))
            why.push_back(fmt::format(
                "object '{}': a texture on a shape other than a quad (POV's planar image_map "
                "gives a quad's uv; a sphere's, box's or mesh's uv are ours alone)",
                obj.name));
    for (const auto& l : scene.lights)
        if (const auto* s = std::get_if<SpotLight>(&l.shape); s && s->cone >= 90.0)
            why.push_back(
                "spot light with a 90-degree cone: POV's spotlight falloff must stay below 90");
    if (!no_light_casts_shadows(scene) && std::any_of(scene.lights.begin(), scene.lights.end(),
                                                      [](const Light& l) { return !l.shadows; }))
        for (const auto& m : scene.materials)
            if (has_highlight(m.model))
                why.push_back(fmt::format(
                    "material '{}' has a highlight and some lights cast no shadows: POV's "
                    "shadowless lights add no highlights",
                    m.name));
    if (scene.image.samples > 1)
        why.push_back(
            "pixel supersampling: POV's anti-aliasing (centre twice, recursive corners) is not our "
            "stratified jitter, so edges would differ by construction");
    return why;
}

Expected<SdlRadiosity> povray_radiosity_settings(const Scene& scene, bool ci) {
    SdlRadiosity r;
    if (!ci) {
        r.count = 1600;
        r.nearest_count = 20;
        r.error_bound = 0.05;
        r.low_error_factor = 1.0;
    }
    const auto it = scene.check.settings.find("povray");
    if (it == scene.check.settings.end()) return r;
    Options o;
    o.values = it->second;
    for (const auto& [k, v] : o.values)
        if (k != "bounces" && k != "count" && k != "error_bound" && k != "area_light_grid")
            return make_error(
                v.loc, fmt::format("[check.settings.povray]: unknown setting '{}' (settings: "
                                   "bounces, count, error_bound, area_light_grid)",
                                   k));
    // POV's own limits: recursion_limit 1..20 (0 here = off), count up to its 4096 pool.
    // "all" (unbounded, as pathtrace and radiosity read it) is POV's largest, 20: a documented
    // limit (sdl.h), the series truncated after 20 bounces.
    const bool all = o.values.count("bounces") && o.values.at("bounces").text == "all";
    auto bounces =
        all ? Expected<int64_t>(int64_t(pov_max_recursion)) : o.get_int("bounces", 0, 0, 20);
    if (!bounces) return bounces.error();
    auto count = o.get_int("count", r.count, 1, 4096);
    if (!count) return count.error();
    auto eb = o.get_double("error_bound", r.error_bound, 1e-6, 10.0);
    if (!eb) return eb.error();
    auto grid = o.get_int("area_light_grid", 0, 1, 64); // 64^2 lights is already slow
    if (!grid) return grid.error();
    r.area_light_grid = int(*grid);
    r.recursion_limit = int(*bounces);
    r.count = int(*count);
    r.error_bound = *eb;
    return r;
}

Sdl write_sdl(const Scene& original, const SdlOptions& o) {
    // POV's tolerances are fixed in scene units (scene_scale.h): a scene far from metre size
    // is written scaled by a power of two, its image unchanged.
    const double k = normalizing_scale(original);
    const Scene scene = scaled_scene(original, k);
    Writer w(o);
    w.line("// Generated by crosslight from a scene file; numbers only, no names or paths.");
    if (k != 1.0)
        w.line(fmt::format("// Every length x 2^{}, point and spot intensities x 2^{} (extent {} "
                           "m, outside [{}, {}] m).",
                           std::ilogb(k), 2 * std::ilogb(k), num(scene_extent(original)),
                           num(k_min_extent), num(k_max_extent)));
    w.line("#version 3.7;");
    const SdlRadiosity& r = o.radiosity;
    const std::string radiosity =
        r.recursion_limit <= 0
            ? std::string()
            : fmt::format(
                  " radiosity {{ count {} nearest_count {} error_bound {} recursion_limit {} "
                  "pretrace_start 0.08 pretrace_end {} low_error_factor {} adc_bailout {} "
                  "brightness 1 gray_threshold 0 always_sample off }}",
                  r.count, r.nearest_count, num(r.error_bound), r.recursion_limit,
                  num(r.pretrace_end), num(r.low_error_factor), num(r.adc_bailout));
    w.line(fmt::format("global_settings {{ assumed_gamma 1.0 ambient_light rgb 1 max_trace_level "
                       "{} adc_bailout {}{} }}",
                       o.max_trace_level, num(o.adc_bailout), radiosity));
    w.line(fmt::format("background {{ {} }}", rgb(scene.world.background)));
    const Camera& c = scene.camera;
    const double aspect = double(scene.image.width) / double(scene.image.height);
    w.mark(c.loc);
    if (c.type == CameraType::perspective) {
        const double angle =
            2.0 * std::atan(aspect * std::tan(c.fov * k_pi / 360.0)) * 180.0 / k_pi;
        w.line(fmt::format(
            "camera {{ perspective location {} up y right -x*{} angle {} sky {} look_at {} }}",
            vec(c.position), num(aspect), num(angle), vec(c.up), vec(c.look_at)));
    } else {
        w.line(fmt::format(
            "camera {{ orthographic location {} up y*{} right -x*{} sky {} look_at {} }}",
            vec(c.position), num(c.height), num(c.height * aspect), vec(c.up), vec(c.look_at)));
    }
    for (const auto& l : scene.lights)
        light(w, scene, l);
    for (const auto& obj : scene.objects) {
        const Material& m = scene.material_of(obj);
        const std::string tex = texture(scene, m, scene.material_index_of(obj), &obj.shape);
        const std::string body = shape_body(obj.shape);
        const std::string mat = matrix(obj.transform.matrix());
        w.mark(obj.loc);
        if (no_light_casts_shadows(scene)) {
            // No shadows anywhere: objects cast none, lights stay normal (see light()).
            w.line(fmt::format("{} {} no_shadow {} }}", body, tex, mat));
        } else if (std::holds_alternative<Glass>(m.model)) {
            // Our Whitted glass is opaque to shadow rays (delta lights cannot be seen through a
            // refracting surface); POV's shadow rays pass through it. The glass casts none, an
            // invisible opaque twin casts the shadow (oracles/CONVENTIONS.md "POV-Ray finishes").
            w.line(fmt::format("{} {} no_shadow {} }}", body, tex, mat));
            w.line(fmt::format(
                "{} texture {{ pigment {{ rgb 0 }} }} no_image no_reflection no_radiosity {} }}",
                body, mat));
        } else {
            w.line(fmt::format("{} {} {} }}", body, tex, mat));
        }
    }
    return w.take();
}

SourceLoc sdl_origin(const Sdl& sdl, int line) {
    SourceLoc loc;
    for (const auto& [first, l] : sdl.line_map)
        if (first <= line) loc = l;
    return loc;
}

} // namespace cl
