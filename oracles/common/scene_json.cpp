#include "oracles/common/scene_json.h"
#include "core/base/overloaded.h"

#include <nlohmann/json.hpp>

#include <stdexcept>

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

namespace {

// ---- the reader (scene_from_json) ----------------------------------------------------------

Vec3 vec_of(const json& j) {
    return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

Transform transform_of(const json& j) {
    return {vec_of(j.at("translate")), vec_of(j.at("rotate")), vec_of(j.at("scale"))};
}

CsgNode csg_node_of(const json& j);

Csg csg_of(const json& j) {
    const std::string op = j.at("op").get<std::string>();
    Csg c;
    c.op = op == "union"          ? CsgOp::union_
           : op == "intersection" ? CsgOp::intersection
                                  : CsgOp::difference;
    if (op != "union" && op != "intersection" && op != "difference")
        throw std::invalid_argument("csg op '" + op + "'");
    c.a = std::make_shared<const CsgNode>(csg_node_of(j.at("a")));
    c.b = std::make_shared<const CsgNode>(csg_node_of(j.at("b")));
    return c;
}

Shape shape_of(const json& j) {
    const std::string type = j.at("type").get<std::string>();
    if (type == "sphere")
        return Sphere{vec_of(j.at("center")), j.at("radius").get<double>(),
                      j.at("segments").get<int>()};
    if (type == "quad") return Quad{vec_of(j.at("position")), vec_of(j.at("u")), vec_of(j.at("v"))};
    if (type == "box") return Box{vec_of(j.at("min")), vec_of(j.at("max"))};
    if (type == "mesh") {
        Mesh m;
        m.file = j.at("file").get<std::string>();
        m.smooth = j.at("smooth").get<bool>();
        return m;
    }
    if (type == "csg") return csg_of(j);
    throw std::invalid_argument("shape type '" + type + "'");
}

CsgNode csg_node_of(const json& j) {
    CsgNode n;
    const Shape s = shape_of(j);
    if (const auto* sp = std::get_if<Sphere>(&s))
        n.shape = *sp;
    else if (const auto* b = std::get_if<Box>(&s))
        n.shape = *b;
    else if (const auto* c = std::get_if<Csg>(&s))
        n.shape = *c;
    else
        throw std::invalid_argument("a csg operand is a sphere, box or csg");
    n.transform = transform_of(j.at("transform"));
    return n;
}

MaterialModel model_of(const json& j) {
    const std::string type = j.at("type").get<std::string>();
    if (type == "lambert") return Lambert{vec_of(j.at("albedo"))};
    if (type == "phong")
        return Phong{vec_of(j.at("albedo")), vec_of(j.at("specular")),
                     j.at("exponent").get<double>()};
    if (type == "blinn-phong")
        return BlinnPhong{vec_of(j.at("albedo")), vec_of(j.at("specular")),
                          j.at("exponent").get<double>()};
    if (type == "cook-torrance")
        return CookTorrance{vec_of(j.at("albedo")), vec_of(j.at("specular")),
                            j.at("roughness").get<double>(), j.at("ior").get<double>()};
    if (type == "oren-nayar")
        return OrenNayar{vec_of(j.at("albedo")), j.at("roughness").get<double>()};
    if (type == "mirror") return Mirror{vec_of(j.at("reflectance"))};
    if (type == "glass") return Glass{j.at("ior").get<double>(), vec_of(j.at("tint"))};
    throw std::invalid_argument("material type '" + type + "'");
}

Material material_of(const json& j) {
    Material m;
    m.model = model_of(j);
    m.name = j.at("name").get<std::string>();
    m.emission = vec_of(j.at("emission"));
    if (j.contains("texture"))
        m.texture = TextureRef{j.at("texture").get<std::string>(), {}, {}, {}};
    const std::string filter = j.at("filter").get<std::string>(),
                      wrap = j.at("wrap").get<std::string>();
    m.filter = filter == "nearest"    ? TextureFilter::nearest
               : filter == "bilinear" ? TextureFilter::bilinear
                                      : TextureFilter::trilinear;
    m.wrap = wrap == "repeat" ? TextureWrap::repeat : TextureWrap::clamp;
    return m;
}

Light light_of(const json& j) {
    Light l;
    const std::string type = j.at("type").get<std::string>();
    if (type == "point")
        l.shape = PointLight{vec_of(j.at("position")), vec_of(j.at("intensity"))};
    else if (type == "directional")
        l.shape = DirectionalLight{vec_of(j.at("direction")), vec_of(j.at("irradiance"))};
    else if (type == "spot")
        l.shape = SpotLight{vec_of(j.at("position")), vec_of(j.at("direction")),
                            vec_of(j.at("intensity")), j.at("cone").get<double>(),
                            j.at("blend").get<double>()};
    else if (type == "area")
        l.shape = AreaLight{vec_of(j.at("position")), vec_of(j.at("u")), vec_of(j.at("v")),
                            vec_of(j.at("radiance"))};
    else
        throw std::invalid_argument("light type '" + type + "'");
    l.name = j.at("name").get<std::string>();
    l.shadows = j.at("shadows").get<bool>();
    return l;
}

Scene scene_of(const json& j) {
    Scene s;
    s.format = j.at("format").get<int>();
    s.name = j.at("name").get<std::string>();
    s.description = j.at("description").get<std::string>();
    const json& im = j.at("image");
    s.image = {im.at("width").get<int>(), im.at("height").get<int>(), im.at("samples").get<int>()};
    const json& c = j.at("camera");
    s.camera.type = c.at("type").get<std::string>() == "orthographic" ? CameraType::orthographic
                                                                      : CameraType::perspective;
    s.camera.position = vec_of(c.at("position"));
    s.camera.look_at = vec_of(c.at("look_at"));
    s.camera.up = vec_of(c.at("up"));
    s.camera.fov = c.at("fov").get<double>();
    s.camera.height = c.at("height").get<double>();
    s.camera.near = c.at("near").get<double>();
    s.camera.far = c.at("far").get<double>();
    s.world = {vec_of(j.at("world").at("background")), vec_of(j.at("world").at("ambient"))};
    for (const json& l : j.at("lights"))
        s.lights.push_back(light_of(l));
    for (const json& m : j.at("materials"))
        s.materials.push_back(material_of(m));
    for (const json& o : j.at("objects")) {
        Object obj;
        obj.shape = shape_of(o);
        obj.name = o.at("name").get<std::string>();
        obj.material = o.at("material").get<std::string>();
        obj.material_index = s.find_material(obj.material);
        obj.transform = transform_of(o.at("transform"));
        s.objects.push_back(std::move(obj));
    }
    return s;
}

} // namespace

Expected<Scene> scene_from_json(const json& j) {
    try {
        return scene_of(j);
    } catch (const json::exception& e) {
        return make_error(SourceLoc{}, std::string("scene JSON: ") + e.what());
    } catch (const std::invalid_argument& e) {
        return make_error(SourceLoc{}, std::string("scene JSON: unknown ") + e.what());
    }
}

} // namespace cl
