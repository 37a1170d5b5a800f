#include "oracles/common/scene_scale.h"
#include "core/base/overloaded.h"

#include <cmath>
#include <memory>

namespace cl {

namespace {

struct Extent {
    Vec3 lo{INFINITY, INFINITY, INFINITY};
    Vec3 hi{-INFINITY, -INFINITY, -INFINITY};
    void add(const Vec3& p) {
        lo = vmin(lo, p);
        hi = vmax(hi, p);
    }
    /// The 8 corners of [a, b] through m: an enclosing box of the transformed box.
    void add_box(const Vec3& a, const Vec3& b, const Mat4& m) {
        for (int i = 0; i < 8; ++i) {
            const Vec3 c{i & 1 ? b.x : a.x, i & 2 ? b.y : a.y, i & 4 ? b.z : a.z};
            add((m * Vec4(c, 1.0)).xyz());
        }
    }
};

void add_shape(Extent& e, const Shape& shape, const Mat4& m);

void add_csg_node(Extent& e, const CsgNode& n, const Mat4& m) {
    const Mat4 mn = m * n.transform.matrix();
    std::visit([&](const auto& s) { add_shape(e, Shape(s), mn); }, n.shape);
}

void add_shape(Extent& e, const Shape& shape, const Mat4& m) {
    std::visit(Overloaded{
                   [&](const Sphere& s) {
                       e.add_box(s.center - Vec3(s.radius), s.center + Vec3(s.radius), m);
                   },
                   [&](const Quad& q) {
                       for (double a : {-0.5, 0.5})
                           for (double b : {-0.5, 0.5})
                               e.add((m * Vec4(q.position + q.u * a + q.v * b, 1.0)).xyz());
                   },
                   [&](const Box& b) { e.add_box(b.min, b.max, m); },
                   [&](const Mesh& mesh) {
                       if (mesh.data)
                           for (const Vec3f& p : mesh.data->positions)
                               e.add((m * Vec4(Vec3(p), 1.0)).xyz());
                   },
                   [&](const Csg& c) {
                       add_csg_node(e, *c.a, m);
                       add_csg_node(e, *c.b, m);
                   },
               },
               shape);
}

// ---- scaling ------------------------------------------------------------------------------
//
// Every length times k, k > 0. Why the image is unchanged:
// - Camera: position and look_at times k, up and fov unchanged, orthographic height times k,
//   near and far times k. The ray through each pixel is the old ray scaled about the origin, so
//   it meets the scaled geometry at k p, p the old hit, at the same fraction of [near, far].
// - Angles are kept by a uniform scale: normals, cos(theta), reflection and refraction
//   directions, a spot light's angle off its axis and the BRDFs' arguments are unchanged.
// - Point and spot lights, intensity I (W/sr): E = I cos(theta) / r^2 and r becomes k r, so I
//   becomes k^2 I. (POV's and Blender's own translations of I then see k^2 I.)
// - Directional light, irradiance E (W/m^2): independent of distance, unchanged.
// - Area light, radiance L: E(x) = integral of L cos cos' / r^2 dA over the emitter; dA becomes
//   k^2 dA and r^2 becomes k^2 r^2, so E, and L, are unchanged (the area grows by k^2 in u x v).
// - Emission and the background are radiances, the Phong ambient I_a a radiance-like term:
//   unchanged. Albedo, reflectance, ior, exponents, roughness: dimensionless, unchanged.
// - Objects: shape parameters (sphere centre and radius, quad position, u, v, box corners, mesh
//   vertices, CSG operands) and every translation times k; rotations and the transforms' own
//   scale factors unchanged: T(k t) R S (k p) = k (T(t) R S p), at every level of a CSG.
// With k a power of two every product is exact, in double and in the meshes' float.

Transform scaled(Transform t, double k) {
    t.translate *= k;
    return t;
}

CsgNode scaled_node(const CsgNode& n, double k);

Shape scaled_shape(const Shape& shape, double k) {
    return std::visit(Overloaded{
                          [&](Sphere s) -> Shape {
                              s.center *= k;
                              s.radius *= k;
                              return s;
                          },
                          [&](Quad q) -> Shape {
                              q.position *= k;
                              q.u *= k;
                              q.v *= k;
                              return q;
                          },
                          [&](Box b) -> Shape {
                              b.min *= k;
                              b.max *= k;
                              return b;
                          },
                          [&](Mesh m) -> Shape {
                              if (m.data) {
                                  auto copy = std::make_shared<TriangleMesh>(*m.data);
                                  for (Vec3f& p : copy->positions)
                                      p *= float(k);
                                  m.data = std::move(copy);
                              }
                              return m;
                          },
                          [&](Csg c) -> Shape {
                              c.a = std::make_shared<const CsgNode>(scaled_node(*c.a, k));
                              c.b = std::make_shared<const CsgNode>(scaled_node(*c.b, k));
                              return c;
                          },
                      },
                      shape);
}

CsgNode scaled_node(const CsgNode& n, double k) {
    CsgNode out = n;
    out.transform = scaled(n.transform, k);
    // scaled_shape keeps the alternative: a sphere stays a sphere, a box a box, a CSG a CSG.
    std::visit([&](auto& s) { s = std::get<std::decay_t<decltype(s)>>(scaled_shape(Shape(s), k)); },
               out.shape);
    return out;
}

void scale_light(Light& l, double k) {
    std::visit(Overloaded{
                   [&](PointLight& p) {
                       p.position *= k;
                       p.intensity *= k * k;
                   },
                   [&](DirectionalLight&) {},
                   [&](SpotLight& s) {
                       s.position *= k;
                       s.intensity *= k * k;
                   },
                   [&](AreaLight& a) {
                       a.position *= k;
                       a.u *= k;
                       a.v *= k;
                   },
               },
               l.shape);
}

} // namespace

double scene_extent(const Scene& scene) {
    Extent e;
    e.add(scene.camera.position);
    for (const Light& l : scene.lights)
        std::visit(Overloaded{
                       [&](const PointLight& p) { e.add(p.position); },
                       [&](const DirectionalLight&) {},
                       [&](const SpotLight& s) { e.add(s.position); },
                       [&](const AreaLight& a) {
                           for (double x : {-0.5, 0.5})
                               for (double y : {-0.5, 0.5})
                                   e.add(a.position + a.u * x + a.v * y);
                       },
                   },
                   l.shape);
    for (const Object& o : scene.objects)
        add_shape(e, o.shape, o.transform.matrix());
    const Vec3 d = e.hi - e.lo;
    return max_component(d);
}

double normalizing_scale(const Scene& scene) {
    const double extent = scene_extent(scene);
    if (!(extent > 0.0) || !std::isfinite(extent)) return 1.0;
    if (extent >= k_min_extent && extent <= k_max_extent) return 1.0;
    // extent * 2^-e with e = floor(log2(extent)) - 1 lies in [2, 4).
    return std::ldexp(1.0, -(std::ilogb(extent) - 1));
}

Scene scaled_scene(const Scene& scene, double k) {
    Scene s = scene;
    if (k == 1.0) return s;
    Camera& c = s.camera;
    c.position *= k;
    c.look_at *= k;
    c.height *= k;
    c.near *= k;
    c.far *= k;
    if (s.ambient_occlusion) s.ambient_occlusion->max_distance *= k; // a length (inf stays inf)
    for (Light& l : s.lights)
        scale_light(l, k);
    for (Object& o : s.objects) {
        o.shape = scaled_shape(o.shape, k);
        o.transform = scaled(o.transform, k);
    }
    return s;
}

} // namespace cl
