#include "oracles/common/scene_json.h"
#include "core/base/overloaded.h"

#include <nlohmann/json.hpp>

namespace cl {

using nlohmann::json;

namespace {

json vec(const Vec3& v) {
    return json::array({v.x, v.y, v.z});
}

json transform_json(const Transform& t) {
    return {{"translate", vec(t.translate)}, {"rotate", vec(t.rotate)}, {"scale", vec(t.scale)}};
}

json csg_node_json(const CsgNode& n);

json shape_json(const Shape& shape) {
    return std::visit(Overloaded{
                          [](const Sphere& s) -> json {
                              return {{"type", "sphere"},
                                      {"center", vec(s.center)},
                                      {"radius", s.radius},
                                      {"segments", s.segments}};
                          },
                          [](const Quad& q) -> json {
                              return {{"type", "quad"},
                                      {"position", vec(q.position)},
                                      {"u", vec(q.u)},
                                      {"v", vec(q.v)}};
                          },
                          [](const Box& b) -> json {
                              return {{"type", "box"}, {"min", vec(b.min)}, {"max", vec(b.max)}};
                          },
                          [](const Mesh& m) -> json {
                              return {{"type", "mesh"}, {"file", m.file}, {"smooth", m.smooth}};
                          },
                          [](const Csg& c) -> json {
                              const char* op = c.op == CsgOp::union_         ? "union"
                                               : c.op == CsgOp::intersection ? "intersection"
                                                                             : "difference";
                              return {{"type", "csg"},
                                      {"op", op},
                                      {"a", csg_node_json(*c.a)},
                                      {"b", csg_node_json(*c.b)}};
                          },
                      },
                      shape);
}

json csg_node_json(const CsgNode& n) {
    json j = std::visit(Overloaded{
                            [](const Sphere& s) -> json { return shape_json(Shape(s)); },
                            [](const Box& b) -> json { return shape_json(Shape(b)); },
                            [](const Csg& c) -> json { return shape_json(Shape(c)); },
                        },
                        n.shape);
    j["transform"] = transform_json(n.transform);
    return j;
}

json material_json(const Material& m) {
    json j = std::visit(Overloaded{
                            [](const Lambert& x) -> json {
                                return {{"type", "lambert"}, {"albedo", vec(x.albedo)}};
                            },
                            [](const Phong& x) -> json {
                                return {{"type", "phong"},
                                        {"albedo", vec(x.albedo)},
                                        {"specular", vec(x.specular)},
                                        {"exponent", x.exponent}};
                            },
                            [](const BlinnPhong& x) -> json {
                                return {{"type", "blinn-phong"},
                                        {"albedo", vec(x.albedo)},
                                        {"specular", vec(x.specular)},
                                        {"exponent", x.exponent}};
                            },
                            [](const CookTorrance& x) -> json {
                                return {{"type", "cook-torrance"},
                                        {"albedo", vec(x.albedo)},
                                        {"specular", vec(x.specular)},
                                        {"roughness", x.roughness},
                                        {"ior", x.ior}};
                            },
                            [](const OrenNayar& x) -> json {
                                return {{"type", "oren-nayar"},
                                        {"albedo", vec(x.albedo)},
                                        {"roughness", x.roughness}};
                            },
                            [](const Mirror& x) -> json {
                                return {{"type", "mirror"}, {"reflectance", vec(x.reflectance)}};
                            },
                            [](const Glass& x) -> json {
                                return {{"type", "glass"}, {"ior", x.ior}, {"tint", vec(x.tint)}};
                            },
                        },
                        m.model);
    j["name"] = m.name;
    j["emission"] = vec(m.emission);
    if (m.texture) j["texture"] = m.texture->file;
    j["filter"] = m.filter == TextureFilter::nearest    ? "nearest"
                  : m.filter == TextureFilter::bilinear ? "bilinear"
                                                        : "trilinear";
    j["wrap"] = m.wrap == TextureWrap::repeat ? "repeat" : "clamp";
    return j;
}

json light_json(const Light& l) {
    json j = std::visit(Overloaded{
                            [](const PointLight& p) -> json {
                                return {{"type", "point"},
                                        {"position", vec(p.position)},
                                        {"intensity", vec(p.intensity)}};
                            },
                            [](const DirectionalLight& d) -> json {
                                return {{"type", "directional"},
                                        {"direction", vec(d.direction)},
                                        {"irradiance", vec(d.irradiance)}};
                            },
                            [](const SpotLight& s) -> json {
                                return {{"type", "spot"},
                                        {"position", vec(s.position)},
                                        {"direction", vec(s.direction)},
                                        {"intensity", vec(s.intensity)},
                                        {"cone", s.cone},
                                        {"blend", s.blend}};
                            },
                            [](const AreaLight& a) -> json {
                                return {{"type", "area"},
                                        {"position", vec(a.position)},
                                        {"u", vec(a.u)},
                                        {"v", vec(a.v)},
                                        {"radiance", vec(a.radiance)}};
                            },
                        },
                        l.shape);
    j["name"] = l.name;
    j["shadows"] = l.shadows;
    return j;
}

} // namespace

json scene_to_json(const Scene& scene) {
    json j;
    j["format"] = scene.format;
    j["name"] = scene.name;
    j["description"] = scene.description;
    j["image"] = {{"width", scene.image.width},
                  {"height", scene.image.height},
                  {"samples", scene.image.samples}};
    const Camera& c = scene.camera;
    j["camera"] = {{"type", c.type == CameraType::perspective ? "perspective" : "orthographic"},
                   {"position", vec(c.position)},
                   {"look_at", vec(c.look_at)},
                   {"up", vec(c.up)},
                   {"fov", c.fov},
                   {"height", c.height},
                   {"near", c.near},
                   {"far", c.far}};
    j["world"] = {{"background", vec(scene.world.background)},
                  {"ambient", vec(scene.world.ambient)}};
    j["lights"] = json::array();
    for (const auto& l : scene.lights)
        j["lights"].push_back(light_json(l));
    j["materials"] = json::array();
    for (const auto& m : scene.materials)
        j["materials"].push_back(material_json(m));
    j["objects"] = json::array();
    for (const auto& o : scene.objects) {
        json jo = shape_json(o.shape);
        jo["name"] = o.name;
        jo["material"] = o.material;
        jo["transform"] = transform_json(o.transform);
        j["objects"].push_back(jo);
    }
    return j;
}

} // namespace cl
