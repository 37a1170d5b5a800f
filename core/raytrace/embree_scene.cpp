#include "core/raytrace/embree_scene.h"

#include "core/base/check.h"
#include "core/math/robust.h"
#include "core/math/transform.h"
#include "core/raytrace/csg.h"
#include "core/raytrace/intersect.h"

#include <embree3/rtcore.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>

namespace cl {

namespace {

/// Determinant of the upper 3x3 (negative: the transform mirrors, so windings flip).
double det3(const Mat4& m) {
    return m(0, 0) * (m(1, 1) * m(2, 2) - m(1, 2) * m(2, 1)) -
           m(0, 1) * (m(1, 0) * m(2, 2) - m(1, 2) * m(2, 0)) +
           m(0, 2) * (m(1, 0) * m(2, 1) - m(1, 1) * m(2, 0));
}

/// The 8 corners of [lo, hi] through m, as a new axis-aligned box.
void transform_bounds(const Mat4& m, Vec3& lo, Vec3& hi) {
    Vec3 nlo(std::numeric_limits<double>::infinity()),
        nhi(-std::numeric_limits<double>::infinity());
    for (int c = 0; c < 8; ++c) {
        const Vec3 q =
            m.point(Vec3((c & 1) ? hi.x : lo.x, (c & 2) ? hi.y : lo.y, (c & 4) ? hi.z : lo.z));
        nlo = vmin(nlo, q);
        nhi = vmax(nhi, q);
    }
    lo = nlo;
    hi = nhi;
}

/// An object transform with its inverse and normal matrix.
struct Xform {
    bool identity = true;
    Mat4 m = Mat4::identity(), minv = Mat4::identity(), nmat = Mat4::identity();
    static Expected<Xform> from(const Transform& t) {
        Xform x;
        x.identity = t.is_identity();
        if (x.identity) return x;
        x.m = t.matrix();
        if (!x.m.inverse(x.minv) || !normal_matrix(x.m, x.nmat))
            return make_error({}, "singular object transform (a zero scale)");
        return x;
    }
    Vec3 to_object_point(const Vec3& p) const { return identity ? p : minv.point(p); }
    Vec3 to_object_vector(const Vec3& v) const { return identity ? v : minv.vector(v); }
    Vec3 to_world_point(const Vec3& p) const { return identity ? p : m.point(p); }
    Vec3 to_world_normal(const Vec3& n) const { return identity ? n : normalize(nmat.vector(n)); }
};

/// An analytic shape behind an Embree user geometry.
struct Analytic {
    virtual ~Analytic() = default;
    /// First boundary with t_min < t < t_max: t, world normal (any length), aux (box face).
    virtual bool hit(const Vec3& o, const Vec3& d, double t_min, double t_max, double& t, Vec3& n,
                     int& aux) const = 0;
    virtual void bounds(Vec3& lo, Vec3& hi) const = 0;
    virtual SurfaceHit surface(const Vec3& o, const Vec3& d, const RtHit& h) const = 0;
    /// The parameterisation at s.p (embree_scene.h SurfaceUv); false: the shape has none.
    virtual bool uv(const SurfaceHit&, const RtHit&, SurfaceUv&) const { return false; }
};

struct SphereShape final : Analytic {
    Vec3 c;
    double r = 1;
    Xform x;
    bool hit(const Vec3& o, const Vec3& d, double t_min, double t_max, double& t, Vec3& n,
             int& aux) const override {
        const Vec3 oo = x.to_object_point(o), dd = x.to_object_vector(d);
        const auto roots = intersect_sphere(oo, dd, c, r);
        if (!roots.hit) return false;
        if (roots.t0 > t_min && roots.t0 < t_max)
            t = roots.t0;
        else if (roots.t1 > t_min && roots.t1 < t_max)
            t = roots.t1;
        else
            return false;
        n = x.to_world_normal((oo + dd * t - c) / r);
        aux = 0;
        return true;
    }
    void bounds(Vec3& lo, Vec3& hi) const override {
        lo = c - Vec3(r);
        hi = c + Vec3(r);
        if (!x.identity) transform_bounds(x.m, lo, hi);
    }
    SurfaceHit surface(const Vec3& o, const Vec3& d, const RtHit& h) const override {
        const Vec3 oo = x.to_object_point(o), dd = x.to_object_vector(d);
        double t = h.t;
        if (const auto roots = intersect_sphere(oo, dd, c, r); roots.hit)
            t = std::fabs(roots.t0 - h.t) <= std::fabs(roots.t1 - h.t) ? roots.t0 : roots.t1;
        Vec3 q = oo + dd * t - c;
        q *= r / length(q); // reprojection onto the sphere (pbrt-v4 Sphere::Intersect)
        SurfaceHit s;
        s.p = x.to_world_point(c + q);
        s.ng = s.ns = x.to_world_normal(q / r);
        s.t = t;
        return s;
    }
    // q = r (sin th cos ph, cos th, -sin th sin ph), u = ph / 2pi, v = 1 - th / pi
    // (tessellate_sphere): dq/du = 2pi dq/dph = 2pi (q.z, 0, -q.x),
    // dq/dv = -pi dq/dth = -pi r (cos th cos ph, -sin th, -cos th sin ph).
    bool uv(const SurfaceHit& s, const RtHit&, SurfaceUv& out) const override {
        const Vec3 q = x.to_object_point(s.p) - c;
        const double ql = length(q);
        const double theta = std::acos(std::clamp(q.y / ql, -1.0, 1.0));
        double phi = std::atan2(-q.z, q.x);
        if (phi < 0) phi += 2 * std::numbers::pi;
        out.uv = Vec2(phi / (2 * std::numbers::pi), 1.0 - theta / std::numbers::pi);
        const double st = std::sin(theta), ct = std::cos(theta);
        const double sp = std::sin(phi), cp = std::cos(phi);
        const Vec3 dq_dphi(-r * st * sp, 0.0, -r * st * cp);
        const Vec3 dq_dtheta(r * ct * cp, -r * st, -r * ct * sp);
        const Vec3 dpdu = dq_dphi * (2 * std::numbers::pi), dpdv = dq_dtheta * -std::numbers::pi;
        out.dpdu = x.identity ? dpdu : x.m.vector(dpdu);
        out.dpdv = x.identity ? dpdv : x.m.vector(dpdv);
        return true;
    }
};

struct QuadShape final : Analytic {
    QuadGeometry q;
    Vec3 n_unit;
    bool swapped = false; ///< a mirroring transform swapped the scene's u and v (see build)
    bool hit(const Vec3& o, const Vec3& d, double t_min, double t_max, double& t, Vec3& n,
             int& aux) const override {
        if (!intersect_quad(q, o, d, t_min, t_max, t)) return false;
        n = n_unit;
        aux = 0;
        return true;
    }
    void bounds(Vec3& lo, Vec3& hi) const override {
        lo = hi = q.p0;
        for (const Vec3& p : {q.p0 + q.u, q.p0 + q.v, q.p0 + q.u + q.v}) {
            lo = vmin(lo, p);
            hi = vmax(hi, p);
        }
    }
    SurfaceHit surface(const Vec3& o, const Vec3& d, const RtHit& h) const override {
        double t = dot(q.n, q.p0 - o) / dot(q.n, d);
        if (!std::isfinite(t)) t = h.t;
        Vec3 p = o + d * t;
        p -= n_unit * dot(n_unit, p - q.p0); // exactly onto the plane (a rounding step)
        return {p, n_unit, n_unit, t};
    }
    // p = p0 + a U + b V: a, b by the dual basis of (U, V) in the plane (as intersect_quad).
    bool uv(const SurfaceHit& s, const RtHit&, SurfaceUv& out) const override {
        const Vec3 w = s.p - q.p0;
        const double a = dot(cross(w, q.v), q.n) * q.inv_nn;
        const double b = dot(cross(q.u, w), q.n) * q.inv_nn;
        out.uv = swapped ? Vec2(b, a) : Vec2(a, b);
        out.dpdu = swapped ? q.v : q.u;
        out.dpdv = swapped ? q.u : q.v;
        return true;
    }
};

struct BoxShape final : Analytic {
    Vec3 bmin, bmax;
    Xform x;
    bool hit(const Vec3& o, const Vec3& d, double t_min, double t_max, double& t, Vec3& n,
             int& aux) const override {
        const auto s = intersect_box(bmin, bmax, x.to_object_point(o), x.to_object_vector(d));
        if (!s.hit) return false;
        if (s.t_in > t_min && s.t_in < t_max) {
            t = s.t_in;
            aux = s.face_in;
        } else if (s.t_out > t_min && s.t_out < t_max) {
            t = s.t_out;
            aux = s.face_out;
        } else {
            return false;
        }
        n = x.to_world_normal(box_face_normal(aux));
        return true;
    }
    void bounds(Vec3& lo, Vec3& hi) const override {
        lo = bmin;
        hi = bmax;
        if (!x.identity) transform_bounds(x.m, lo, hi);
    }
    SurfaceHit surface(const Vec3& o, const Vec3& d, const RtHit& h) const override {
        const int face = int(h.u), axis = face / 2;
        const Vec3 oo = x.to_object_point(o), dd = x.to_object_vector(d);
        const double plane = (face % 2) ? bmax[axis] : bmin[axis];
        double t = (plane - oo[axis]) / dd[axis];
        if (!std::isfinite(t)) t = h.t;
        Vec3 p = oo + dd * t;
        p[axis] = plane; // exactly onto the face plane
        const Vec3 n = x.to_world_normal(box_face_normal(face));
        return {x.to_world_point(p), n, n, t};
    }
    // tessellate_box: the max face of `axis` has (s, t) = (axis+1, axis+2) mod 3, the min face
    // (axis+2, axis+1), so e_s x e_t is the outward normal; uv runs 0..1 from min to max.
    bool uv(const SurfaceHit& sh, const RtHit& h, SurfaceUv& out) const override {
        const int face = int(h.u), axis = face / 2;
        const bool max_face = face % 2 == 1;
        const int sa = max_face ? (axis + 1) % 3 : (axis + 2) % 3;
        const int ta = max_face ? (axis + 2) % 3 : (axis + 1) % 3;
        const Vec3 p = x.to_object_point(sh.p);
        const double es = bmax[sa] - bmin[sa], et = bmax[ta] - bmin[ta];
        out.uv = Vec2((p[sa] - bmin[sa]) / es, (p[ta] - bmin[ta]) / et);
        Vec3 dpdu(0.0), dpdv(0.0);
        dpdu[sa] = es;
        dpdv[ta] = et;
        out.dpdu = x.identity ? dpdu : x.m.vector(dpdu);
        out.dpdv = x.identity ? dpdv : x.m.vector(dpdv);
        return true;
    }
};

struct CsgShape final : Analytic {
    CsgTree tree;
    explicit CsgShape(CsgTree t) : tree(std::move(t)) {}
    bool hit(const Vec3& o, const Vec3& d, double t_min, double t_max, double& t, Vec3& n,
             int& aux) const override {
        aux = 0;
        return tree.first_hit(o, d, t_min, t_max, t, n);
    }
    void bounds(Vec3& lo, Vec3& hi) const override { tree.bounds(lo, hi); }
    SurfaceHit surface(const Vec3& o, const Vec3& d, const RtHit& h) const override {
        // The crossing of the double ray nearest Embree's t: same boundary, double precision.
        double t = h.t, best = std::numeric_limits<double>::infinity();
        Vec3 n = normalize(Vec3(h.ng));
        for (const auto& sp : tree.spans(o, d))
            for (const CsgCrossing* c : {&sp.in, &sp.out})
                if (std::fabs(c->t - h.t) < best) {
                    best = std::fabs(c->t - h.t);
                    t = c->t;
                    n = c->n;
                }
        return {o + d * t, n, n, t};
    }
};

struct MeshData {
    std::vector<Vec3f> positions, normals; ///< world space
    std::vector<Vec2f> uvs;                ///< empty or one per position
    std::vector<uint32_t> indices;
};

Vec3 to_double(const Vec3f& v) {
    return Vec3(v);
}

void analytic_bounds(const RTCBoundsFunctionArguments* args) {
    const auto* s = static_cast<const Analytic*>(args->geometryUserPtr);
    Vec3 lo, hi;
    s->bounds(lo, hi);
    // Rounded outward so the float box contains the double one.
    RTCBounds* b = args->bounds_o;
    b->lower_x = next_float_down(float(lo.x));
    b->lower_y = next_float_down(float(lo.y));
    b->lower_z = next_float_down(float(lo.z));
    b->upper_x = next_float_up(float(hi.x));
    b->upper_y = next_float_up(float(hi.y));
    b->upper_z = next_float_up(float(hi.z));
}

/// Lane i of Embree's N-wide ray, in double.
Vec3 lane_origin(RTCRayN* rays, unsigned N, unsigned i) {
    return Vec3(RTCRayN_org_x(rays, N, i), RTCRayN_org_y(rays, N, i), RTCRayN_org_z(rays, N, i));
}

Vec3 lane_direction(RTCRayN* rays, unsigned N, unsigned i) {
    return Vec3(RTCRayN_dir_x(rays, N, i), RTCRayN_dir_y(rays, N, i), RTCRayN_dir_z(rays, N, i));
}

/// Lane i's ray against the shape within the lane's [t_near, t_far]: the hit's t, normal and aux.
bool lane_hits(const Analytic& s, RTCRayN* rays, unsigned N, unsigned i, double& t, Vec3& n,
               int& aux) {
    return s.hit(lane_origin(rays, N, i), lane_direction(rays, N, i), RTCRayN_tnear(rays, N, i),
                 RTCRayN_tfar(rays, N, i), t, n, aux);
}

void analytic_intersect(const RTCIntersectFunctionNArguments* args) {
    const auto* s = static_cast<const Analytic*>(args->geometryUserPtr);
    const unsigned N = args->N;
    RTCRayN* rays = RTCRayHitN_RayN(args->rayhit, N);
    RTCHitN* hits = RTCRayHitN_HitN(args->rayhit, N);
    for (unsigned i = 0; i < N; ++i) {
        if (args->valid[i] != -1) continue;
        double t = 0;
        Vec3 n;
        int aux = 0;
        if (!lane_hits(*s, rays, N, i, t, n, aux)) continue;
        // t < t_far in double with t_far a float: rounding to float can reach t_far, not pass it.
        RTCRayN_tfar(rays, N, i) = float(t);
        RTCHitN_Ng_x(hits, N, i) = float(n.x);
        RTCHitN_Ng_y(hits, N, i) = float(n.y);
        RTCHitN_Ng_z(hits, N, i) = float(n.z);
        RTCHitN_u(hits, N, i) = float(aux);
        RTCHitN_v(hits, N, i) = 0.0f;
        RTCHitN_primID(hits, N, i) = args->primID;
        RTCHitN_geomID(hits, N, i) = args->geomID;
        RTCHitN_instID(hits, N, i, 0) = args->context->instID[0];
    }
}

void analytic_occluded(const RTCOccludedFunctionNArguments* args) {
    const auto* s = static_cast<const Analytic*>(args->geometryUserPtr);
    const unsigned N = args->N;
    RTCRayN* rays = args->ray;
    for (unsigned i = 0; i < N; ++i) {
        if (args->valid[i] != -1) continue;
        double t = 0;
        Vec3 n;
        int aux = 0;
        if (lane_hits(*s, rays, N, i, t, n, aux))
            RTCRayN_tfar(rays, N, i) = -std::numeric_limits<float>::infinity(); // "occluded"
    }
}

/// The intersection context of every query: coherent for camera rays, incoherent otherwise.
RTCIntersectContext intersect_context(bool coherent) {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags =
        coherent ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    return ctx;
}

/// An RtRay in Embree's single-ray layout: time 0, every mask bit, no flags.
RTCRay embree_ray(const RtRay& ray) {
    RTCRay r;
    r.org_x = ray.o.x;
    r.org_y = ray.o.y;
    r.org_z = ray.o.z;
    r.dir_x = ray.d.x;
    r.dir_y = ray.d.y;
    r.dir_z = ray.d.z;
    r.tnear = ray.t_near;
    r.tfar = ray.t_far;
    r.time = 0.0f;
    r.mask = 0xFFFFFFFFu;
    r.id = 0;
    r.flags = 0;
    return r;
}

/// A packet of `count` rays (lanes beyond it repeat ray 0 and are switched off in `valid`),
/// each lane as embree_ray() writes a single ray, its id the lane.
void fill_packet(RTCRay16& p, int* valid, const RtRay* rays, int count, int lanes) {
    for (int i = 0; i < lanes; ++i) {
        const bool on = i < count;
        valid[i] = on ? -1 : 0;
        const RtRay& r = rays[on ? i : 0];
        p.org_x[i] = r.o.x;
        p.org_y[i] = r.o.y;
        p.org_z[i] = r.o.z;
        p.dir_x[i] = r.d.x;
        p.dir_y[i] = r.d.y;
        p.dir_z[i] = r.d.z;
        p.tnear[i] = r.t_near;
        p.tfar[i] = r.t_far;
        p.time[i] = 0.0f;
        p.mask[i] = 0xFFFFFFFFu;
        p.id[i] = unsigned(i);
        p.flags[i] = 0;
    }
}

} // namespace

RtRay shadow_ray_to(const Vec3& p, const Vec3& ng, const LightSample& ls,
                    const RayOffsetScale& offset) {
    RtRay r;
    r.o = offset_ray_origin(Vec3f(p), Vec3f(ng), Vec3f(ls.wi), offset);
    r.t_near = 0.0f;
    if (std::isinf(ls.distance)) {
        r.d = Vec3f(ls.wi);
        r.t_far = std::numeric_limits<float>::infinity();
        return r;
    }
    const Vec3 to = ls.position - Vec3(r.o);
    const double dist = length(to);
    r.d = Vec3f(to / dist);
    r.t_far = next_float_down(float(dist));
    return r;
}

struct EmbreeScene::Impl {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    mutable std::mutex error_mutex;
    mutable std::vector<std::string> errors;
    std::vector<std::unique_ptr<Analytic>> analytic; ///< per object; null for meshes
    std::vector<std::unique_ptr<MeshData>> meshes;   ///< per object; null for analytic
    std::vector<int> geom_to_object;

    static void on_error(void* user, RTCError code, const char* str) {
        auto* self = static_cast<Impl*>(user);
        std::lock_guard<std::mutex> lock(self->error_mutex);
        self->errors.push_back(
            fmt::format("Embree error {}: {}", int(code), str ? str : "(no text)"));
    }
    ~Impl() {
        if (scene) rtcReleaseScene(scene);
        if (device) rtcReleaseDevice(device);
    }
};

EmbreeScene::EmbreeScene() : m_impl(std::make_unique<Impl>()) {}
EmbreeScene::~EmbreeScene() = default;

Status EmbreeScene::check_errors() const {
    std::lock_guard<std::mutex> lock(m_impl->error_mutex);
    if (m_impl->errors.empty()) return Ok{};
    Diagnostic d = make_error({}, m_impl->errors.front(), ErrorKind::tool);
    for (size_t i = 1; i < m_impl->errors.size(); ++i)
        d.notes.push_back(m_impl->errors[i]);
    m_impl->errors.clear();
    return d;
}

namespace {

/// A mesh object's triangles in world space: positions, normals (smooth meshes), uvs; a
/// mirroring transform flips the windings so the front face stays the front.
std::unique_ptr<MeshData> world_mesh(const Mesh& mesh, const Xform& xf) {
    const TriangleMesh& tm = *mesh.data;
    auto md = std::make_unique<MeshData>();
    md->positions.reserve(tm.positions.size());
    for (const auto& p : tm.positions)
        md->positions.push_back(Vec3f(xf.to_world_point(Vec3(p))));
    if (mesh.smooth && tm.normals.size() == tm.positions.size())
        for (const auto& n : tm.normals)
            md->normals.push_back(Vec3f(xf.to_world_normal(Vec3(n))));
    md->indices = tm.indices;
    if (tm.uvs.size() == tm.positions.size()) md->uvs = tm.uvs;
    if (!xf.identity && det3(xf.m) < 0.0) // a mirroring transform flips windings
        for (size_t t = 0; t + 2 < md->indices.size(); t += 3)
            std::swap(md->indices[t + 1], md->indices[t + 2]);
    return md;
}

/// The exact shape of a sphere, quad, box or CSG object (the message of a failure is the
/// object's error).
Expected<std::unique_ptr<Analytic>> analytic_shape(const Object& obj, const Xform& xf) {
    if (const auto* s = std::get_if<Sphere>(&obj.shape)) {
        auto sp = std::make_unique<SphereShape>();
        sp->c = s->center;
        sp->r = s->radius;
        sp->x = xf;
        return std::unique_ptr<Analytic>(std::move(sp));
    } else if (const auto* q = std::get_if<Quad>(&obj.shape)) {
        auto qs = std::make_unique<QuadShape>();
        Vec3 u = q->u, v = q->v, c = q->position;
        if (!xf.identity) {
            c = xf.m.point(c);
            u = xf.m.vector(u);
            v = xf.m.vector(v);
            if (det3(xf.m) < 0.0) { // keep the front face (see header), and the uv
                std::swap(u, v);
                qs->swapped = true;
            }
        }
        qs->q = QuadGeometry::from_centre(c, u, v);
        const double len = length(qs->q.n);
        if (!(len > 0.0) || !std::isfinite(len))
            return make_error(obj.loc, "degenerate quad (u x v = 0)");
        qs->n_unit = qs->q.n / len;
        return std::unique_ptr<Analytic>(std::move(qs));
    } else if (const auto* b = std::get_if<Box>(&obj.shape)) {
        auto bs = std::make_unique<BoxShape>();
        bs->bmin = vmin(b->min, b->max);
        bs->bmax = vmax(b->min, b->max);
        bs->x = xf;
        return std::unique_ptr<Analytic>(std::move(bs));
    } else {
        auto tree = CsgTree::build(std::get<Csg>(obj.shape), obj.transform);
        if (!tree) return tree.error();
        return std::unique_ptr<Analytic>(std::make_unique<CsgShape>(std::move(*tree)));
    }
}

} // namespace

namespace {

/// An object's error: "object 3 'name': what".
Diagnostic object_error(size_t oi, const Object& obj, const std::string& what) {
    return make_error(obj.loc, fmt::format("object {}{}: {}", oi,
                                           obj.name.empty() ? "" : " '" + obj.name + "'", what));
}

/// A triangle geometry of the mesh object's world-space triangles (kept in im.meshes[oi]).
Expected<RTCGeometry> mesh_geometry(EmbreeScene::Impl& im, const EmbreeScene& self, size_t oi,
                                    const Object& obj, const Xform& xf) {
    const Mesh& mesh = std::get<Mesh>(obj.shape);
    if (!mesh.data) return object_error(oi, obj, "mesh '" + mesh.file + "' has no loaded data");
    std::unique_ptr<MeshData> md = world_mesh(mesh, xf);
    for (uint32_t idx : md->indices)
        if (idx >= md->positions.size()) return object_error(oi, obj, "mesh index out of range");
    RTCGeometry g = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(
        g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), md->positions.size()));
    auto* ib = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t),
                                md->indices.size() / 3));
    if (!vb || !ib) {
        rtcReleaseGeometry(g);
        auto e = self.check_errors();
        return e ? object_error(oi, obj, "Embree could not allocate mesh buffers") : e.error();
    }
    for (size_t i = 0; i < md->positions.size(); ++i) {
        vb[3 * i] = md->positions[i].x;
        vb[3 * i + 1] = md->positions[i].y;
        vb[3 * i + 2] = md->positions[i].z;
    }
    std::copy(md->indices.begin(), md->indices.end(), ib);
    im.meshes[oi] = std::move(md);
    return g;
}

/// A user geometry of the object's exact shape (kept in im.analytic[oi]).
Expected<RTCGeometry> analytic_geometry(EmbreeScene::Impl& im, size_t oi, const Object& obj,
                                        const Xform& xf) {
    Expected<std::unique_ptr<Analytic>> made = analytic_shape(obj, xf);
    if (!made) return object_error(oi, obj, made.error().message);
    std::unique_ptr<Analytic> a = std::move(*made);
    RTCGeometry g = rtcNewGeometry(im.device, RTC_GEOMETRY_TYPE_USER);
    rtcSetGeometryUserPrimitiveCount(g, 1);
    rtcSetGeometryUserData(g, a.get());
    rtcSetGeometryBoundsFunction(g, &analytic_bounds, nullptr);
    rtcSetGeometryIntersectFunction(g, &analytic_intersect);
    rtcSetGeometryOccludedFunction(g, &analytic_occluded);
    im.analytic[oi] = std::move(a);
    return g;
}

/// Commits the object's geometry into the scene and records which object its id is.
void attach(EmbreeScene::Impl& im, RTCGeometry g, size_t oi) {
    rtcCommitGeometry(g);
    const unsigned id = rtcAttachGeometry(im.scene, g);
    rtcReleaseGeometry(g);
    if (im.geom_to_object.size() <= id) im.geom_to_object.resize(id + 1, -1);
    im.geom_to_object[id] = int(oi);
}

} // namespace

Expected<std::unique_ptr<EmbreeScene>> EmbreeScene::build(const Scene& scene) {
    std::unique_ptr<EmbreeScene> self(new EmbreeScene());
    Impl& im = *self->m_impl;
    im.device = rtcNewDevice(nullptr);
    if (!im.device)
        return make_error({},
                          fmt::format("cannot create an Embree device (error {})",
                                      int(rtcGetDeviceError(nullptr))),
                          ErrorKind::tool);
    rtcSetDeviceErrorFunction(im.device, &Impl::on_error, &im);
    im.scene = rtcNewScene(im.device);
    // Oracle mode: Embree's robust traversal (no culling of rays through edges/vertices).
    rtcSetSceneFlags(im.scene, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(im.scene, RTC_BUILD_QUALITY_HIGH);

    im.analytic.resize(scene.objects.size());
    im.meshes.resize(scene.objects.size());
    for (size_t oi = 0; oi < scene.objects.size(); ++oi) {
        const Object& obj = scene.objects[oi];
        auto xf = Xform::from(obj.transform);
        if (!xf) return object_error(oi, obj, xf.error().message);
        Expected<RTCGeometry> g = std::holds_alternative<Mesh>(obj.shape)
                                      ? mesh_geometry(im, *self, oi, obj, *xf)
                                      : analytic_geometry(im, oi, obj, *xf);
        if (!g) return g.error();
        if (im.meshes[oi]) self->m_triangles += int64_t(im.meshes[oi]->indices.size() / 3);
        attach(im, *g, oi);
        if (auto e = self->check_errors(); !e) return e.error();
    }
    rtcCommitScene(im.scene);
    if (auto e = self->check_errors(); !e) return e.error();
    RTCBounds b;
    rtcGetSceneBounds(im.scene, &b);
    // Empty scene: lower > upper, the extent is negative and for_extent keeps the constants.
    const double extent = std::max({double(b.upper_x) - b.lower_x, double(b.upper_y) - b.lower_y,
                                    double(b.upper_z) - b.lower_z});
    self->m_offset = RayOffsetScale::for_extent(extent);
    return self;
}

RtHit EmbreeScene::intersect(const RtRay& ray, bool coherent) const {
    RTCIntersectContext ctx = intersect_context(coherent);
    RTCRayHit rh;
    rh.ray = embree_ray(ray);
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(m_impl->scene, &ctx, &rh);
    RtHit h;
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
    h.object = m_impl->geom_to_object[rh.hit.geomID];
    h.t = rh.ray.tfar;
    h.u = rh.hit.u;
    h.v = rh.hit.v;
    h.prim = int(rh.hit.primID);
    h.ng = Vec3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
    return h;
}

bool EmbreeScene::occluded(const RtRay& ray, bool coherent) const {
    RTCIntersectContext ctx = intersect_context(coherent);
    RTCRay r = embree_ray(ray);
    rtcOccluded1(m_impl->scene, &ctx, &r);
    return r.tfar == -std::numeric_limits<float>::infinity();
}

void EmbreeScene::intersect16(const RtRay* rays, int count, RtHit* hits, bool coherent) const {
    CL_CHECK(count >= 0 && count <= packet_size);
    RTCIntersectContext ctx = intersect_context(coherent);
    alignas(64) int valid[packet_size];
    alignas(64) RTCRayHit16 rh;
    fill_packet(rh.ray, valid, rays, count, packet_size);
    for (int i = 0; i < packet_size; ++i) {
        rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.primID[i] = RTC_INVALID_GEOMETRY_ID;
        rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
    }
    rtcIntersect16(valid, m_impl->scene, &ctx, &rh);
    for (int i = 0; i < count; ++i) {
        RtHit& h = hits[i];
        h = RtHit{};
        if (rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) continue;
        h.object = m_impl->geom_to_object[rh.hit.geomID[i]];
        h.t = rh.ray.tfar[i];
        h.u = rh.hit.u[i];
        h.v = rh.hit.v[i];
        h.prim = int(rh.hit.primID[i]);
        h.ng = Vec3f(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
    }
}

void EmbreeScene::occluded16(const RtRay* rays, int count, bool* blocked, bool coherent) const {
    CL_CHECK(count >= 0 && count <= packet_size);
    RTCIntersectContext ctx = intersect_context(coherent);
    alignas(64) int valid[packet_size];
    alignas(64) RTCRay16 r16;
    fill_packet(r16, valid, rays, count, packet_size);
    rtcOccluded16(valid, m_impl->scene, &ctx, &r16);
    for (int i = 0; i < count; ++i)
        blocked[i] = r16.tfar[i] == -std::numeric_limits<float>::infinity();
}

SurfaceHit EmbreeScene::surface(const Vec3& o, const Vec3& d, const RtHit& hit) const {
    SurfaceHit s = solve_surface(o, d, hit);
    if (m_precision == Precision::f32) {
        s.p = ray_point_in<float>(o, d, hit.t);
        s.t = hit.t;
    }
    return s;
}

SurfaceHit EmbreeScene::solve_surface(const Vec3& o, const Vec3& d, const RtHit& hit) const {
    const size_t oi = size_t(hit.object);
    if (const auto& a = m_impl->analytic[oi]) return a->surface(o, d, hit);
    const MeshData& m = *m_impl->meshes[oi];
    const size_t t = size_t(hit.prim) * 3;
    const uint32_t i0 = m.indices[t], i1 = m.indices[t + 1], i2 = m.indices[t + 2];
    const Vec3 p0 = to_double(m.positions[i0]), p1 = to_double(m.positions[i1]),
               p2 = to_double(m.positions[i2]);
    const double u = hit.u, v = hit.v;
    SurfaceHit s;
    s.ng = normalize(cross(p1 - p0, p2 - p0)); // counter-clockwise front face
    s.t = dot(s.ng, p0 - o) / dot(s.ng, d);    // the double ray against the triangle's plane
    if (std::isfinite(s.t)) {
        s.p = o + d * s.t;
    } else {
        s.p = p0 + (p1 - p0) * u + (p2 - p0) * v; // barycentric point (PBRT 6.8.6 error bound)
        s.t = hit.t;
    }
    s.ns = s.ng;
    if (!m.normals.empty()) {
        const Vec3 n = to_double(m.normals[i0]) * (1.0 - u - v) + to_double(m.normals[i1]) * u +
                       to_double(m.normals[i2]) * v;
        const double len = length(n);
        if (len > 0.0) s.ns = n / len;
        if (dot(s.ns, s.ng) < 0.0)
            s.ns = -s.ns; // vertex normals against the winding: trust the winding
    }
    return s;
}

} // namespace cl

namespace cl {

bool shape_has_uv(const Object& object) {
    if (std::holds_alternative<Csg>(object.shape)) return false;
    if (const auto* mesh = std::get_if<Mesh>(&object.shape))
        return mesh->data && !mesh->data->uvs.empty() &&
               mesh->data->uvs.size() == mesh->data->positions.size();
    return true;
}

// Mesh: barycentrics (b1, b2) of p by the dual basis of the edges e1, e2 (double, from the
// re-solved p, not Embree's float u, v); uv = uv0 + b1 du1 + b2 du2. The tangents solve
// [e1 e2] = [dp/du dp/dv] [[du1 du2] [dv1 dv2]] (pbrt-v3 section 3.6.2).
bool EmbreeScene::surface_uv(const RtHit& hit, const SurfaceHit& s, SurfaceUv& out) const {
    const size_t oi = size_t(hit.object);
    if (const auto& a = m_impl->analytic[oi]) return a->uv(s, hit, out);
    const MeshData& m = *m_impl->meshes[oi];
    if (m.uvs.empty()) return false;
    const size_t t = size_t(hit.prim) * 3;
    const uint32_t i0 = m.indices[t], i1 = m.indices[t + 1], i2 = m.indices[t + 2];
    const Vec3 p0 = to_double(m.positions[i0]);
    const Vec3 e1 = to_double(m.positions[i1]) - p0, e2 = to_double(m.positions[i2]) - p0;
    const Vec3 n = cross(e1, e2);
    const double inv_nn = 1.0 / dot(n, n);
    const Vec3 w = s.p - p0;
    const double b1 = dot(cross(w, e2), n) * inv_nn, b2 = dot(cross(e1, w), n) * inv_nn;
    const Vec2 uv0(m.uvs[i0]), uv1(m.uvs[i1]), uv2(m.uvs[i2]);
    const Vec2 d1 = uv1 - uv0, d2 = uv2 - uv0;
    out.uv = uv0 + d1 * b1 + d2 * b2;
    const double det = d1.x * d2.y - d2.x * d1.y;
    if (det == 0.0 || !std::isfinite(1.0 / det)) {
        out.dpdu = out.dpdv = Vec3(0.0); // collinear uvs: no parameterisation to differentiate
    } else {
        const double inv = 1.0 / det;
        out.dpdu = (e1 * d2.y - e2 * d1.y) * inv;
        out.dpdv = (e2 * d1.x - e1 * d2.x) * inv;
    }
    return true;
}

} // namespace cl
