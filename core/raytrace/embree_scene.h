#pragma once
/// The ray tracer's geometry: one Embree 3 device and scene (RTC_SCENE_FLAG_ROBUST) holding
/// meshes as Embree triangles and spheres, quads, boxes and CSG as exact analytic user
/// geometry, one Embree geometry per scene object (geomID = object index).
///
/// Precision model (why the hit is solved again in double after Embree reports it):
/// - The method keeps every ray in double and hands Embree its float rounding. Embree finds
///   WHICH surface the ray meets first (analytic callbacks intersect the float ray promoted
///   to double; Embree stores t back as float, relative error 2^-24).
/// - surface() then solves that one surface again on the DOUBLE ray: the sphere root nearest
///   Embree's t (then reprojected onto the radius, pbrt-v4's pHit *= r / |pHit|), the quad's
///   and the box face's plane equation, the CSG crossing nearest Embree's t, the triangle's
///   plane (falling back to p = v0 + u e1 + v e2 when the ray is parallel to it). So a camera
///   ray's hit point and normal are exact to double rounding: the 2^-24 error of the float
///   ray direction (amplified ~30x by a spot light's smoothstep band) does not reach the
///   shading. Embree's float t is used only when the double ray misses that surface (a
///   silhouette within float rounding).
/// - Every secondary ray starts at offset_ray_origin() (core/math/robust.h), in float, with
///   the scene's ray_offset() (its near-origin step follows the scene's extent).
///
/// Object transforms: meshes are transformed to world space once (positions by M, normals
/// by the inverse transpose); quads are parallelograms in any affine map, so their corner
/// and edges are transformed (exact closed form in world space); spheres and boxes with a
/// non-identity transform intersect the ray taken to object space, o' = M^-1 o, d' = M^-1 d
/// (d' not renormalised, so t is the world t; this also covers non-uniform scale: ellipsoids,
/// parallelepipeds). Identity transforms skip the matrix entirely.
///
/// Embree errors: the device error callback appends to a mutex-guarded list owned by this
/// object (never prints); build() and check_errors() turn the list into a Diagnostic.

#include "core/base/diagnostics.h"
#include "core/math/precision.h"
#include "core/math/robust.h"
#include "core/math/vec.h"
#include "core/scene/scene.h"
#include "core/shading/lights.h"

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace cl {

/// A ray as Embree sees it (float), with its parameter range.
struct RtRay {
    Vec3f o, d;
    float t_near = 0.0f;
    float t_far = 0.0f;
};

/// THE shadow ray (raytrace, pathtrace and radiosity all trace this one): from p, moved off
/// the side of ng that ls.wi points to by offset_ray_origin (with the scene's `offset`,
/// EmbreeScene::ray_offset()), to the light sample and stopped
/// one float before it (an occluder exactly at the light's point is not one); unbounded along
/// ls.wi for a light at infinity.
RtRay shadow_ray_to(const Vec3& p, const Vec3& ng, const LightSample& ls,
                    const RayOffsetScale& offset);

/// What Embree reports.
struct RtHit {
    int object = -1; ///< index into Scene::objects; -1 = miss
    float t = 0.0f;
    float u = 0.0f, v = 0.0f; ///< triangle barycentrics; box: u = face index
    int prim = -1;            ///< triangle index for meshes
    Vec3f ng;                 ///< Embree's geometric normal (unnormalised)
};

/// The hit rebuilt in double (see the precision model above).
struct SurfaceHit {
    Vec3 p;       ///< on the surface
    Vec3 ng;      ///< unit geometric normal, front-face side (outward for solids)
    Vec3 ns;      ///< unit shading normal, same side as ng's front face
    double t = 0; ///< ray parameter of the double ray
};

/// The surface parameterisation at a hit, for texturing: uv and the world-space tangents
/// dp/du, dp/dv, in double from SurfaceHit::p. The conventions are the tessellation's
/// (core/scene/tessellate.cpp), so every renderer maps a texture the same way:
/// - quad: p = corner + u U + v V (uv (0,0) at position - U/2 - V/2), exact;
/// - sphere: uv = (phi / 2pi, 1 - theta/pi), theta from +Y, phi counter-clockwise seen from
///   +Y starting at +X (object space), the exact map the UV-sphere tessellation samples;
/// - box: per face uv 0..1 along the tessellation's (s, t) axes of that face;
/// - mesh: OBJ vt interpolated with barycentrics recomputed in double from p.
/// At a degenerate point (a sphere's pole, a triangle whose uvs are collinear) a tangent is 0.
struct SurfaceUv {
    Vec2 uv;
    Vec3 dpdu, dpdv;
};

/// Whether surface_uv() can parameterise this object: spheres, quads, boxes, meshes with vt.
bool shape_has_uv(const Object& object);

class EmbreeScene {
  public:
    /// Builds the device and scene. bad_input for what the scene cannot express here (a mesh
    /// without data, a singular transform), tool for an Embree error.
    static Expected<std::unique_ptr<EmbreeScene>> build(const Scene& scene);
    ~EmbreeScene();
    EmbreeScene(const EmbreeScene&) = delete;
    EmbreeScene& operator=(const EmbreeScene&) = delete;

    /// Closest hit in [t_near, t_far]. `coherent` hints Embree (camera rays, shadow rays).
    RtHit intersect(const RtRay& ray, bool coherent) const;
    /// Any hit in [t_near, t_far].
    bool occluded(const RtRay& ray, bool coherent) const;
    /// Packets (rtcIntersect16 / rtcOccluded16) of count <= 16 rays; lanes past count are
    /// masked off. Each lane's answer is the one intersect() / occluded() gives for that ray:
    /// the same robust traversal and the same float ray (tests/raytrace checks it hit for hit).
    static constexpr int packet_size = 16;
    void intersect16(const RtRay* rays, int count, RtHit* hits, bool coherent) const;
    void occluded16(const RtRay* rays, int count, bool* blocked, bool coherent) const;
    /// The hit point and normals in double, solved on the double ray (o, d) whose float
    /// rounding Embree traced (see the precision model above). Under precision() float the
    /// re-solve is left out: the hit point is o + t d in float32 with Embree's t, as a float32
    /// ray tracer has it (the `precision` knob, core/math/precision.h).
    SurfaceHit surface(const Vec3& o, const Vec3& d, const RtHit& hit) const;
    /// Same, for a ray that only exists in float (tests).
    SurfaceHit surface(const RtRay& ray, const RtHit& hit) const {
        return surface(Vec3(ray.o), Vec3(ray.d), hit);
    }

    /// The parameterisation at a hit (see SurfaceUv). False for shapes without one: CSG and
    /// meshes without texture coordinates (shape_has_uv() says which, from the scene alone).
    bool surface_uv(const RtHit& hit, const SurfaceHit& s, SurfaceUv& out) const;

    int64_t triangle_count() const { return m_triangles; }
    /// The size part of offset_ray_origin for this scene: RayOffsetScale::for_extent of the
    /// largest side of the bounds of every object (Embree's scene bounds), so every secondary
    /// ray of every method on it moves by amounts that follow the scene's size.
    const RayOffsetScale& ray_offset() const { return m_offset; }
    /// The arithmetic of surface()'s hit point (the methods' `precision` knob); double unless set.
    void set_precision(Precision p) { m_precision = p; }
    Precision precision() const { return m_precision; }
    /// Errors Embree reported since the last call (as one Diagnostic), or Ok.
    Status check_errors() const;

    struct Impl;

  private:
    EmbreeScene();
    /// surface() in double: the re-solve on the double ray.
    SurfaceHit solve_surface(const Vec3& o, const Vec3& d, const RtHit& hit) const;
    std::unique_ptr<Impl> m_impl;
    int64_t m_triangles = 0;
    RayOffsetScale m_offset;
    Precision m_precision = Precision::f64;
};

} // namespace cl
