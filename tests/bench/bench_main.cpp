/// cl_bench: the ray tracer's throughput as ratios against peers measured in the same run
/// (ARCHITECTURE.md "Performance"). Google Benchmark prints each case with a rays/s counter; the custom
/// main() then prints the ratios, which are the figures that matter (absolute times depend on
/// the machine). Every case runs on 2 threads (cl::set_thread_count(2), which also caps the TBB
/// workers Embree builds and traces with), split into the renderer's 16 x 16 pixel tiles.
///
/// Cases
/// - Mesh scene: a UV sphere of 316 segments (99,224 triangles, core/scene/tessellate.h) on a
///   2-triangle floor, both as Mesh objects of the public scene model, 512 x 512 pixel-centre
///   camera rays built with whitted.cpp's camera convention.
///   - BM_EmbreeBare_Intersect1 / _Intersect16 / _Occluded1 / _Occluded16: Embree 3 called
///     directly on a scene built here from the same tessellated triangles, with the same flags
///     as core/raytrace/embree_scene.cpp (rtcNewDevice(nullptr), RTC_SCENE_FLAG_ROBUST,
///     RTC_BUILD_QUALITY_HIGH, coherent context). 16-wide packets are 4 x 4 pixel blocks.
///   - BM_Ours_Intersect: EmbreeScene::intersect() only (our wrapper around rtcIntersect1).
///   - BM_Ours_Intersect16 / BM_Ours_PrimaryRays16: the same through EmbreeScene::intersect16()
///     on 4 x 4 pixel packets (what RaytraceMethod::render does for camera rays), the second
///     with surface() per hit.
///   - BM_Ours_ShadowRays16: EmbreeScene::occluded16() on the same shadow rays, packed 16 at a
///     time in pixel order within each tile (as render() packs the lanes of a block that hit).
///   - BM_Ours_PrimaryRays: what the renderer does per camera ray before shading:
///     EmbreeScene::intersect(coherent) + EmbreeScene::surface() (the hit solved again in
///     double, embree_scene.h's precision model). Double rays precomputed (ray generation is
///     not counted in either ours or bare).
///   - BM_Ours_RenderNoLights: RaytraceMethod::render of the scene with no lights and a black
///     background: the whole render path (BVH build, camera rays, hit solving, AOVs) per
///     iteration, rays/s = camera rays / wall time.
///   - BM_Ours_ShadowRays: EmbreeScene::occluded() on the shadow rays the renderer would cast
///     from the primary hits toward one point light (offset_ray_origin, t_far just before the
///     light, only where the light is above the shading normal); the bare cases trace the very
///     same rays.
/// - BM_Povray_Whitted: 3 Lambert spheres (analytic) + a floor quad, one point light, 512^2,
///   one ray per pixel: RaytraceMethod::render against PovrayOracle (OracleConfig{}: no cache).
///   POV's own "Trace Time" (provenance settings["trace_time"]) against our render()'s whole
///   wall time (includes our BVH build and AOVs, so it is conservative for us); both the
///   minimum of 3 runs. Image agreement from reports/metrics/metrics.h compare_images(ours, pov).
/// - BM_Raster / BM_GL: the raster method against llvmpipe (crosslight-gl), raster_bench.cpp.
///
/// `--ratios FILE` (before or among the benchmark flags) also writes the headline ratios as one
/// JSON object of name -> number, for CI and the history (ratio_names below); a ratio whose
/// cases were not run (a filter, a missing peer) is null, and the summary's last lines say why.

#include "core/base/file_io.h"
#include "core/base/parallel.h"
#include "core/math/robust.h"
#include "core/math/transform.h"
#include "core/raytrace/embree_scene.h"
#include "core/raytrace/whitted.h"
#include "core/scene/tessellate.h"
#include "oracles/povray/povray.h"
#include "raster_bench.h"
#include "reports/metrics/metrics.h"

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include <time.h>
#include <unistd.h>

namespace {

using namespace cl;

constexpr int bench_threads = 2;
constexpr int W = 512, H = 512;
constexpr int tile = 16; // whitted.cpp's tile_size
constexpr int sphere_segments = 316;
const Vec3 light_pos{3.0, 4.0, 3.0};

/// Final rays/s of each case (the last, longest run of each benchmark function), for the summary.
std::map<std::string, double> g_rate;     ///< rays per wall second
std::map<std::string, double> g_cpu_rate; ///< rays per process-CPU second
std::map<std::string, std::string> g_note;
std::optional<double> g_pov_speed_ratio; ///< POV trace time / our render time, once measured
std::mutex g_mutex;
int64_t g_triangles = 0, g_shadow_rays = 0; ///< of the mesh scene, once built

using Clock = std::chrono::steady_clock;

/// CPU seconds of the whole process (every thread): rays per CPU second does not drop when
/// another process takes cores from this run, which rays per wall second does.
double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

Material lambert(std::string name, Rgb albedo) {
    Material m;
    m.name = std::move(name);
    m.model = Lambert{albedo};
    return m;
}

Object object(Shape shape, const std::string& material, int index) {
    Object o;
    o.shape = std::move(shape);
    o.material = material;
    o.material_index = index;
    return o;
}

Object mesh_object(TriangleMesh mesh, const std::string& file, const std::string& material,
                   int index) {
    Mesh m;
    m.file = file;
    m.smooth = true;
    m.data = std::make_shared<const TriangleMesh>(std::move(mesh));
    return object(m, material, index);
}

/// The ~100k-triangle scene, built through the public scene model and our tessellation.
Scene mesh_scene(bool with_light) {
    Scene s;
    s.name = "bench-100k";
    s.image = {W, H, 1};
    s.camera.position = {0, 1.3, 3.2};
    s.camera.look_at = {0, 0.9, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 45;
    s.camera.near = 0.01;
    s.camera.far = 100;
    s.world.background = Rgb(0.0);
    s.materials.push_back(lambert("grey", {0.7, 0.7, 0.7}));
    Sphere sp;
    sp.center = {0, 1, 0};
    sp.radius = 1.0;
    sp.segments = sphere_segments;
    s.objects.push_back(mesh_object(tessellate_sphere(sp), "sphere.obj", "grey", 0));
    s.objects.push_back(mesh_object(tessellate_quad(Quad{{0, 0, 0}, {10, 0, 0}, {0, 0, -10}}),
                                    "floor.obj", "grey", 0));
    if (with_light) {
        Light l;
        l.name = "key";
        l.shape = PointLight{light_pos, {50, 50, 50}};
        s.lights.push_back(l);
    }
    return s;
}

/// Embree 3 used directly, configured like EmbreeScene (embree_scene.cpp).
struct BareEmbree {
    RTCDevice device = nullptr;
    RTCScene scene = nullptr;
    explicit BareEmbree(const std::vector<TriangleMesh>& meshes) {
        device = rtcNewDevice(nullptr);
        scene = rtcNewScene(device);
        rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
        rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_HIGH);
        for (const TriangleMesh& m : meshes) {
            RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
            auto* v = static_cast<float*>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                        3 * sizeof(float), m.positions.size()));
            for (size_t i = 0; i < m.positions.size(); ++i) {
                v[3 * i] = m.positions[i].x;
                v[3 * i + 1] = m.positions[i].y;
                v[3 * i + 2] = m.positions[i].z;
            }
            auto* idx = static_cast<uint32_t*>(
                rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                        3 * sizeof(uint32_t), m.triangle_count()));
            std::copy(m.indices.begin(), m.indices.end(), idx);
            rtcCommitGeometry(g);
            rtcAttachGeometry(scene, g);
            rtcReleaseGeometry(g);
        }
        rtcCommitScene(scene);
    }
    ~BareEmbree() {
        rtcReleaseScene(scene);
        rtcReleaseDevice(device);
    }
};

struct DRay {
    Vec3 o, d;
    float t_near = 0, t_far = 0;
    RtRay embree() const { return {Vec3f(o), Vec3f(d), t_near, t_far}; }
};

/// whitted.cpp's perspective camera (CameraSetup), pixel centres.
std::vector<DRay> camera_rays(const Scene& s) {
    const CameraFrame f = camera_frame(s.camera.position, s.camera.look_at, s.camera.up);
    const double half_h = std::tan(0.5 * s.camera.fov * (std::numbers::pi / 180.0));
    const double aspect = double(W) / double(H);
    std::vector<DRay> rays(size_t(W) * H);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const double px = x + 0.5, py = y + 0.5;
            const double cx = (2.0 * px / W - 1.0) * half_h * aspect;
            const double cy = (1.0 - 2.0 * py / H) * half_h;
            DRay& r = rays[size_t(y) * W + x];
            r.o = s.camera.position;
            r.d = normalize(f.forward + f.right * cx + f.up * cy);
            const double cz = dot(r.d, f.forward);
            r.t_near = float(s.camera.near / cz);
            r.t_far = float(s.camera.far / cz);
        }
    return rays;
}

/// Everything the mesh cases share, built once.
struct MeshFixture {
    Scene scene;       ///< with the point light
    Scene scene_unlit; ///< no lights, black background
    std::unique_ptr<EmbreeScene> ours;
    std::unique_ptr<BareEmbree> bare;
    std::vector<DRay> rays;
    std::vector<RtRay> frays;
    std::vector<RtRay> shadow; ///< per pixel
    std::vector<unsigned char> has_shadow;
    int64_t shadow_count = 0;
    int64_t triangles = 0;
    std::string error;

    MeshFixture() : scene(mesh_scene(true)), scene_unlit(mesh_scene(false)) {
        auto rt = EmbreeScene::build(scene);
        if (!rt) {
            error = rt.error().message;
            return;
        }
        ours = std::move(*rt);
        triangles = ours->triangle_count();
        std::vector<TriangleMesh> meshes;
        for (const Object& o : scene.objects) {
            auto m = tessellate(o);
            if (!m) {
                error = m.error().message;
                return;
            }
            meshes.push_back(std::move(*m));
        }
        bare = std::make_unique<BareEmbree>(meshes);
        rays = camera_rays(scene);
        for (const DRay& r : rays)
            frays.push_back(r.embree());
        // The renderer's shadow rays from each primary hit (whitted.cpp Tracer::visible).
        shadow.resize(rays.size());
        has_shadow.assign(rays.size(), 0);
        for (size_t i = 0; i < rays.size(); ++i) {
            const RtHit h = ours->intersect(frays[i], true);
            if (h.object < 0) continue;
            const SurfaceHit s = ours->surface(rays[i].o, rays[i].d, h);
            const bool front = dot(rays[i].d, s.ng) < 0.0;
            const Vec3 ng = front ? s.ng : -s.ng, ns = front ? s.ns : -s.ns;
            const Vec3 wi = normalize(light_pos - s.p);
            if (dot(ns, wi) <= 0.0) continue; // no contribution: the renderer casts no ray
            RtRay r;
            r.o = offset_ray_origin(Vec3f(s.p), Vec3f(ng), Vec3f(wi), ours->ray_offset());
            const Vec3 to = light_pos - Vec3(r.o);
            const double dist = length(to);
            r.d = Vec3f(to / dist);
            r.t_near = 0.0f;
            r.t_far = next_float_down(float(dist));
            shadow[i] = r;
            has_shadow[i] = 1;
            ++shadow_count;
        }
        g_triangles = triangles;
        g_shadow_rays = shadow_count;
    }
};

MeshFixture& fixture() {
    static MeshFixture f;
    return f;
}

bool ready(benchmark::State& state) {
    const MeshFixture& f = fixture();
    if (!f.error.empty()) {
        state.SkipWithError(("mesh scene failed: " + f.error).c_str());
        return false;
    }
    return true;
}

/// Our ray as Embree's single ray (the same fields every bare loop fills).
RTCRay rtc_ray(const RtRay& r) {
    RTCRay ray;
    ray.org_x = r.o.x, ray.org_y = r.o.y, ray.org_z = r.o.z;
    ray.dir_x = r.d.x, ray.dir_y = r.d.y, ray.dir_z = r.d.z;
    ray.tnear = r.t_near, ray.tfar = r.t_far;
    ray.time = 0, ray.mask = 0xFFFFFFFFu, ray.id = 0, ray.flags = 0;
    return ray;
}

/// Our ray into lane k of a 16-wide packet.
void set_lane(RTCRay16& p, int k, const RtRay& r) {
    p.org_x[k] = r.o.x, p.org_y[k] = r.o.y, p.org_z[k] = r.o.z;
    p.dir_x[k] = r.d.x, p.dir_y[k] = r.d.y, p.dir_z[k] = r.d.z;
    p.tnear[k] = r.t_near, p.tfar[k] = r.t_far;
    p.time[k] = 0, p.mask[k] = 0xFFFFFFFFu, p.id[k] = unsigned(k), p.flags[k] = 0;
}

RTCIntersectContext coherent_context() {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    return ctx;
}

/// rays/s: per wall second (UseRealTime); rays/cpu_s: per CPU second of the process.
void finish(benchmark::State& state, double rays_per_iter, double cpu0, double sink) {
    benchmark::DoNotOptimize(sink);
    const double cpu = process_cpu_seconds() - cpu0;
    state.counters["rays/s"] =
        benchmark::Counter(rays_per_iter, benchmark::Counter::kIsIterationInvariantRate);
    if (cpu > 0) state.counters["rays/cpu_s"] = rays_per_iter * double(state.iterations()) / cpu;
}

/// The timed loop of a tile benchmark: `count(x0, y0, x1, y1)` over every tile of the image
/// (parallel), its counts summed into the sink so the work cannot be optimised away, and
/// `rays` per iteration reported.
template <class Count>
void count_per_tile(benchmark::State& state, double rays, const Count& count) {
    double sink = 0;
    const double cpu0 = process_cpu_seconds();
    for (auto _ : state) {
        std::atomic<int64_t> total{0};
        parallel_tiles(W, H, tile,
                       [&](int x0, int y0, int x1, int y1) { total += count(x0, y0, x1, y1); });
        sink += double(total.load());
    }
    finish(state, rays, cpu0, sink);
}

// ---- primary rays ---------------------------------------------------------------------------

void BM_EmbreeBare_Intersect1(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(W) * H, [&](int x0, int y0, int x1, int y1) {
        RTCIntersectContext ctx = coherent_context();
        int64_t n = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const RtRay& r = f.frays[size_t(y) * W + x];
                RTCRayHit rh;
                rh.ray = rtc_ray(r);
                rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
                rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
                rtcIntersect1(f.bare->scene, &ctx, &rh);
                n += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
            }
        return n;
    });
}

void BM_EmbreeBare_Intersect16(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(W) * H, [&](int x0, int y0, int x1, int y1) {
        RTCIntersectContext ctx = coherent_context();
        alignas(64) RTCRayHit16 p;
        alignas(64) int valid[16];
        int64_t n = 0;
        for (int by = y0; by < y1; by += 4)
            for (int bx = x0; bx < x1; bx += 4) {
                for (int k = 0; k < 16; ++k) {
                    const int x = bx + (k & 3), y = by + (k >> 2);
                    valid[k] = (x < x1 && y < y1) ? -1 : 0;
                    const RtRay& r = f.frays[size_t(std::min(y, H - 1)) * W + std::min(x, W - 1)];
                    set_lane(p.ray, k, r);
                    p.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
                    p.hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
                }
                rtcIntersect16(valid, f.bare->scene, &ctx, &p);
                for (int k = 0; k < 16; ++k)
                    n += valid[k] && p.hit.geomID[k] != RTC_INVALID_GEOMETRY_ID;
            }
        return n;
    });
}

void BM_Ours_Intersect(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(W) * H, [&](int x0, int y0, int x1, int y1) {
        int64_t n = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x)
                n += f.ours->intersect(f.rays[size_t(y) * W + x].embree(), true).object >= 0;
        return n;
    });
}

/// The rays of the 4 x 4 block at (bx, by) inside the tile (x1, y1): count, in packet order.
int block_rays(const MeshFixture& f, int bx, int by, int x1, int y1, RtRay* out,
               const DRay** src = nullptr) {
    int n = 0;
    for (int y = by; y < std::min(by + 4, y1); ++y)
        for (int x = bx; x < std::min(bx + 4, x1); ++x) {
            const DRay& r = f.rays[size_t(y) * W + x];
            if (src) src[n] = &r;
            out[n++] = r.embree();
        }
    return n;
}

void BM_Ours_Intersect16(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(W) * H, [&](int x0, int y0, int x1, int y1) {
        int64_t n = 0;
        RtRay rays[16];
        RtHit h[16];
        for (int by = y0; by < y1; by += 4)
            for (int bx = x0; bx < x1; bx += 4) {
                const int m = block_rays(f, bx, by, x1, y1, rays);
                f.ours->intersect16(rays, m, h, true);
                for (int k = 0; k < m; ++k)
                    n += h[k].object >= 0;
            }
        return n;
    });
}

void BM_Ours_PrimaryRays16(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    double sink = 0;
    const double cpu0 = process_cpu_seconds();
    for (auto _ : state) {
        std::vector<double> part(size_t((W / tile) * (H / tile)), 0.0);
        parallel_tiles(W, H, tile, [&](int x0, int y0, int x1, int y1) {
            double acc = 0;
            RtRay rays[16];
            RtHit h[16];
            const DRay* src[16];
            for (int by = y0; by < y1; by += 4)
                for (int bx = x0; bx < x1; bx += 4) {
                    const int m = block_rays(f, bx, by, x1, y1, rays, src);
                    f.ours->intersect16(rays, m, h, true);
                    for (int k = 0; k < m; ++k) {
                        if (h[k].object < 0) continue;
                        const SurfaceHit s = f.ours->surface(src[k]->o, src[k]->d, h[k]);
                        acc += s.t + s.ns.x;
                    }
                }
            part[size_t((y0 / tile) * (W / tile) + x0 / tile)] = acc;
        });
        for (double v : part)
            sink += v;
    }
    finish(state, double(W) * H, cpu0, sink);
}

void BM_Ours_PrimaryRays(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    double sink = 0;
    const double cpu0 = process_cpu_seconds();
    for (auto _ : state) {
        std::vector<double> part(size_t((W / tile) * (H / tile)), 0.0);
        parallel_tiles(W, H, tile, [&](int x0, int y0, int x1, int y1) {
            double acc = 0;
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x) {
                    const DRay& r = f.rays[size_t(y) * W + x];
                    const RtHit h = f.ours->intersect(r.embree(), true);
                    if (h.object < 0) continue;
                    const SurfaceHit s = f.ours->surface(r.o, r.d, h);
                    acc += s.t + s.ns.x;
                }
            part[size_t((y0 / tile) * (W / tile) + x0 / tile)] = acc;
        });
        for (double v : part)
            sink += v;
    }
    finish(state, double(W) * H, cpu0, sink);
}

void BM_Ours_RenderNoLights(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    const RaytraceMethod method;
    double sink = 0;
    const double cpu0 = process_cpu_seconds();
    for (auto _ : state) {
        auto res = method.render(f.scene_unlit, Options{});
        if (!res) {
            state.SkipWithError(("render failed: " + res.error().message).c_str());
            return;
        }
        sink += res->counters["rays_camera"];
    }
    finish(state, double(W) * H, cpu0, sink);
}

// ---- shadow rays ----------------------------------------------------------------------------

void BM_EmbreeBare_Occluded1(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(f.shadow_count), [&](int x0, int y0, int x1, int y1) {
        RTCIntersectContext ctx = coherent_context();
        int64_t n = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const size_t i = size_t(y) * W + x;
                if (!f.has_shadow[i]) continue;
                const RtRay& r = f.shadow[i];
                RTCRay ray = rtc_ray(r);
                rtcOccluded1(f.bare->scene, &ctx, &ray);
                n += ray.tfar == -std::numeric_limits<float>::infinity();
            }
        return n;
    });
}

void BM_EmbreeBare_Occluded16(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(f.shadow_count), [&](int x0, int y0, int x1, int y1) {
        RTCIntersectContext ctx = coherent_context();
        alignas(64) RTCRay16 p;
        alignas(64) int valid[16];
        int64_t n = 0;
        for (int by = y0; by < y1; by += 4)
            for (int bx = x0; bx < x1; bx += 4) {
                int any = 0;
                for (int k = 0; k < 16; ++k) {
                    const int x = bx + (k & 3), y = by + (k >> 2);
                    const size_t i = size_t(std::min(y, H - 1)) * W + std::min(x, W - 1);
                    valid[k] = (x < x1 && y < y1 && f.has_shadow[i]) ? -1 : 0;
                    any |= valid[k];
                    const RtRay& r = f.shadow[i];
                    set_lane(p, k, r);
                }
                if (!any) continue;
                rtcOccluded16(valid, f.bare->scene, &ctx, &p);
                for (int k = 0; k < 16; ++k)
                    n += valid[k] && p.tfar[k] == -std::numeric_limits<float>::infinity();
            }
        return n;
    });
}

void BM_Ours_ShadowRays(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(f.shadow_count), [&](int x0, int y0, int x1, int y1) {
        int64_t n = 0;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x) {
                const size_t i = size_t(y) * W + x;
                if (f.has_shadow[i]) n += f.ours->occluded(f.shadow[i], true);
            }
        return n;
    });
}

void BM_Ours_ShadowRays16(benchmark::State& state) {
    if (!ready(state)) return;
    const MeshFixture& f = fixture();
    count_per_tile(state, double(f.shadow_count), [&](int x0, int y0, int x1, int y1) {
        int64_t n = 0;
        RtRay rays[16];
        bool occ[16];
        int m = 0;
        auto flush = [&] {
            f.ours->occluded16(rays, m, occ, true);
            for (int k = 0; k < m; ++k)
                n += occ[k];
            m = 0;
        };
        for (int by = y0; by < y1; by += 4)
            for (int bx = x0; bx < x1; bx += 4) {
                for (int y = by; y < std::min(by + 4, y1); ++y)
                    for (int x = bx; x < std::min(bx + 4, x1); ++x) {
                        const size_t i = size_t(y) * W + x;
                        if (f.has_shadow[i]) rays[m++] = f.shadow[i];
                    }
                if (m > 0) flush(); // one packet per block, as render() does
            }
        return n;
    });
}

// ---- POV-Ray peer ---------------------------------------------------------------------------

/// The peer scene of ARCHITECTURE.md "Performance": 3 spheres + a plane, one point light, 512^2, no AA.
Scene whitted_scene() {
    Scene s;
    s.name = "bench-whitted";
    s.image = {W, H, 1};
    s.camera.position = {0, 1.5, 6};
    s.camera.look_at = {0, 0.5, 0};
    s.camera.up = {0, 1, 0};
    s.camera.fov = 45;
    s.camera.near = 0.01;
    s.camera.far = 100;
    s.materials.push_back(lambert("red", {0.8, 0.2, 0.2}));
    s.materials.push_back(lambert("green", {0.2, 0.8, 0.2}));
    s.materials.push_back(lambert("blue", {0.2, 0.2, 0.8}));
    s.materials.push_back(lambert("floor", {0.7, 0.7, 0.7}));
    s.objects.push_back(object(Sphere{{-1.4, 0.6, 0}, 0.6, 64}, "red", 0));
    s.objects.push_back(object(Sphere{{0, 0.6, -0.6}, 0.6, 64}, "green", 1));
    s.objects.push_back(object(Sphere{{1.4, 0.6, 0}, 0.6, 64}, "blue", 2));
    s.objects.push_back(object(Quad{{0, 0, 0}, {20, 0, 0}, {0, 0, -20}}, "floor", 3));
    Light l;
    l.name = "key";
    l.shape = PointLight{{3, 5, 4}, {60, 60, 60}};
    s.lights.push_back(l);
    return s;
}

/// Seconds from POV-Ray's "Trace Time:  0 hours  0 minutes  0 seconds (0.131 seconds)".
std::optional<double> parse_trace_time(const std::string& text) {
    std::smatch m;
    if (std::regex_search(text, m, std::regex(R"(\(\s*([0-9.]+)\s*seconds\s*\))")))
        return std::stod(m[1]);
    if (std::regex_search(
            text, m, std::regex(R"(([0-9]+)\s*hours\s*([0-9]+)\s*minutes\s*([0-9.]+)\s*seconds)")))
        return std::stod(m[1]) * 3600 + std::stod(m[2]) * 60 + std::stod(m[3]);
    return std::nullopt;
}

std::optional<double> log_number(const std::string& log, const std::string& label) {
    std::smatch m;
    if (std::regex_search(log, m, std::regex(label + R"(\s*([0-9]+))"))) return std::stod(m[1]);
    return std::nullopt;
}

void BM_Povray_Whitted(benchmark::State& state) {
    const Scene scene = whitted_scene();
    const RaytraceMethod method;
    double ours_best = std::numeric_limits<double>::infinity(), ours_cpu = 0;
    RenderResult ours;
    for (auto _ : state) {
        const double c0 = process_cpu_seconds();
        auto r = method.render(scene, Options{});
        const double cpu = process_cpu_seconds() - c0;
        if (!r) {
            state.SkipWithError(("raytrace failed: " + r.error().message).c_str());
            return;
        }
        if (r->wall_seconds < ours_best) {
            ours_best = r->wall_seconds;
            ours_cpu = cpu; // process CPU of all threads (render()'s own cpu_seconds is std::clock)
            ours = std::move(*r);
        }
    }
    const std::string version = povray_version();
    if (version.empty()) {
        std::lock_guard lock(g_mutex);
        g_note["povray"] = "skipped: povray is not installed (povray --version gave nothing)";
        state.SkipWithError("skipped: povray is not installed");
        return;
    }
    const PovrayOracle pov{OracleConfig{}};
    if (const auto why = pov.unsupported(scene); !why.empty()) {
        state.SkipWithError(("skipped: povray cannot render the scene: " + why.front()).c_str());
        return;
    }
    double pov_best = std::numeric_limits<double>::infinity(), pov_wall = 0;
    std::optional<Reference> ref;
    for (int run = 0; run < 3; ++run) {
        const auto work = std::filesystem::temp_directory_path() /
                          fmt::format("cl_bench_pov_{}_{}", ::getpid(), run);
        std::filesystem::remove_all(work);
        std::filesystem::create_directories(work);
        auto r = pov.render(scene, Quality::ci, work);
        std::filesystem::remove_all(work);
        if (!r) {
            state.SkipWithError(("povray failed: " + r.error().message).c_str());
            return;
        }
        const auto it = r->provenance.settings.find("trace_time");
        const auto t =
            it == r->provenance.settings.end() ? std::nullopt : parse_trace_time(it->second);
        if (!t) {
            state.SkipWithError("povray's log has no parsable Trace Time");
            return;
        }
        if (*t < pov_best) {
            pov_best = *t;
            pov_wall = r->provenance.wall_seconds;
            ref = std::move(*r);
        }
    }
    const double our_rays = ours.counters["rays_camera"] + ours.counters["rays_shadow"];
    const auto pov_rays = log_number(ref->provenance.log, "Rays:");
    const auto pov_shadow = log_number(ref->provenance.log, "Shadow Ray Tests:");
    const double pov_ray_count = pov_rays && pov_shadow ? *pov_rays + *pov_shadow : our_rays;
    auto cmp = compare_images(ours.image, ref->image);
    // "Trace Time: ... \n  using 2 thread(s) with 0.195 CPU-seconds total" (POV-Ray 3.7's log).
    std::optional<double> pov_cpu;
    {
        std::smatch m;
        if (std::regex_search(
                ref->provenance.log, m,
                std::regex(
                    R"(Trace Time:[^\n]*\n\s*using \d+ thread\(s\) with ([0-9.]+) CPU-seconds)")))
            pov_cpu = std::stod(m[1]);
    }

    std::lock_guard lock(g_mutex);
    g_rate["Ours_Whitted"] = our_rays / ours_best;
    g_rate["Povray_Whitted"] = pov_ray_count / pov_best;
    std::string note = fmt::format(
        "  {}\n"
        "  ours: render() wall {:.4f} s (min of {} runs, incl. BVH build + AOVs), {:.0f} camera + "
        "{:.0f} shadow rays = {:.2f} Mrays/s\n"
        "  POV : Trace Time {:.4f} s (min of 3; POV process wall {:.2f} s incl. start-up), {:.0f} "
        "rays = "
        "{:.2f} Mrays/s{}\n"
        "  speed ratio ours/POV (POV trace time / our render time): {:.2f}x   [ARCHITECTURE.md "
        "target >= 4x]\n",
        version, ours_best, state.iterations(), ours.counters["rays_camera"],
        ours.counters["rays_shadow"], our_rays / ours_best * 1e-6, pov_best, pov_wall,
        pov_ray_count, pov_ray_count / pov_best * 1e-6,
        pov_rays && pov_shadow ? fmt::format(" (from POV's log: {:.0f} rays + {:.0f} shadow tests)",
                                             *pov_rays, *pov_shadow)
                               : " (POV log had no ray counts: our count used)",
        pov_best / ours_best);
    if (cmp) {
        const auto& m = cmp->metrics;
        note += fmt::format(
            "  image agreement ours vs POV (compare_images defaults: rel_floor 0.01, "
            "threshold 1%): max_rel {:.4g}, fraction_over {:.4g}, mean_rel {:.4g}, "
            "rmse {:.4g}, gain {:.5f}\n",
            m.at("max_rel"), m.at("fraction_over"), m.at("mean_rel"), m.at("rmse"), cmp->gain);
        state.counters["max_rel"] = m.at("max_rel");
        state.counters["fraction_over"] = m.at("fraction_over");
    } else {
        note += "  image agreement: compare_images failed: " + cmp.error().message + "\n";
    }
    if (pov_cpu && ours_cpu > 0) {
        g_cpu_rate["Ours_Whitted"] = our_rays / ours_cpu;
        g_cpu_rate["Povray_Whitted"] = pov_ray_count / *pov_cpu;
        note += fmt::format(
            "  CPU time: ours {:.4f} CPU-s, POV trace {:.4f} CPU-s (its log): ratio {:.2f}x\n",
            ours_cpu, *pov_cpu, *pov_cpu / ours_cpu);
    } else {
        note += "  CPU time: POV's log has no trace CPU-seconds\n";
    }
    g_note["povray"] = note;
    state.counters["ours_s"] = ours_best;
    state.counters["pov_trace_s"] = pov_best;
    state.counters["speed_ratio"] = pov_best / ours_best;
    g_pov_speed_ratio = pov_best / ours_best;
}

BENCHMARK(BM_EmbreeBare_Intersect1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_EmbreeBare_Intersect16)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Ours_Intersect)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Ours_Intersect16)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Ours_PrimaryRays16)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Ours_ShadowRays16)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Ours_PrimaryRays)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Ours_RenderNoLights)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_EmbreeBare_Occluded1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_EmbreeBare_Occluded16)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Ours_ShadowRays)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Repetitions(5)
    ->DisplayAggregatesOnly(true);
BENCHMARK(BM_Povray_Whitted)
    ->Iterations(5)
    ->Repetitions(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

/// The console output, plus the median over repetitions of each case's counters for the summary
/// (a case run once, e.g. under a filter with --benchmark_repetitions=1, keeps its one run).
class SummaryReporter : public benchmark::ConsoleReporter {
  public:
    void ReportRuns(const std::vector<Run>& runs) override {
        ConsoleReporter::ReportRuns(runs);
        for (const Run& r : runs) {
            if (r.error_occurred) continue;
            std::string name = r.run_name.function_name;
            if (name.rfind("BM_", 0) == 0) name = name.substr(3);
            const bool median = r.run_type == Run::RT_Aggregate && r.aggregate_name == "median";
            const bool single = r.run_type == Run::RT_Iteration;
            if (!median && !(single && !m_median.count(name))) continue;
            if (auto it = r.counters.find("rays/s"); it != r.counters.end())
                g_rate[name] = it->second.value;
            if (auto it = r.counters.find("rays/cpu_s"); it != r.counters.end())
                g_cpu_rate[name] = it->second.value;
            if (median) m_median.insert(name);
        }
    }

  private:
    std::set<std::string> m_median;
};

/// num / den (den2: the faster of den and den2), per wall second and per CPU second.
void ratio(const char* label, const char* num, const char* den, const char* den2 = nullptr) {
    auto pick = [&](const std::map<std::string, double>& m,
                    std::string& which) -> std::optional<double> {
        const auto n = m.find(num);
        auto d = m.find(den);
        if (den2) {
            const auto d2 = m.find(den2);
            if (d2 != m.end() && (d == m.end() || d2->second > d->second)) d = d2;
        }
        if (n == m.end() || d == m.end()) return std::nullopt;
        which = d->first;
        return n->second / d->second;
    };
    std::string wd, cd;
    const auto w = pick(g_rate, wd), c = pick(g_cpu_rate, cd);
    if (!w) {
        std::printf("  %-46s n/a (case not run)\n", label);
        return;
    }
    std::printf("  %-46s wall %6.3f   cpu %6.3f   (%s / %s)\n", label, *w, c ? *c : NAN, num,
                wd.c_str());
}

void print_summary() {
    std::printf("\n==== cl_bench summary: %d threads (cl::set_thread_count), ratios, not absolute "
                "times ====\n",
                thread_count());
    std::printf("Mrays per wall second (median of repetitions) | Mrays per process-CPU second "
                "(both threads):\n");
    for (const auto& [k, v] : g_rate) {
        const auto c = g_cpu_rate.find(k);
        std::printf("  %-28s %8.2f | %8.2f\n", k.c_str(), v * 1e-6,
                    c == g_cpu_rate.end() ? NAN : c->second * 1e-6);
    }
    std::printf("primary rays, %lld triangles, %dx%d:\n", static_cast<long long>(g_triangles), W,
                H);
    ratio("ours(intersect+surface) / bare Intersect1", "Ours_PrimaryRays", "EmbreeBare_Intersect1");
    ratio("ours(intersect+surface) / best bare API", "Ours_PrimaryRays", "EmbreeBare_Intersect1",
          "EmbreeBare_Intersect16");
    ratio("ours(intersect only) / bare Intersect1", "Ours_Intersect", "EmbreeBare_Intersect1");
    ratio("ours(intersect only) / best bare API", "Ours_Intersect", "EmbreeBare_Intersect1",
          "EmbreeBare_Intersect16");
    ratio("ours packets(intersect16) / bare Intersect16", "Ours_Intersect16",
          "EmbreeBare_Intersect16");
    ratio("ours packets(intersect16+surface) / bare Intersect16", "Ours_PrimaryRays16",
          "EmbreeBare_Intersect16");
    ratio("ours(full render, no lights) / best bare API", "Ours_RenderNoLights",
          "EmbreeBare_Intersect1", "EmbreeBare_Intersect16");
    ratio("bare Intersect16 / bare Intersect1", "EmbreeBare_Intersect16", "EmbreeBare_Intersect1");
    std::printf("shadow rays (%lld rays toward one point light):\n",
                static_cast<long long>(g_shadow_rays));
    ratio("ours occluded / bare Occluded1", "Ours_ShadowRays", "EmbreeBare_Occluded1");
    ratio("ours occluded / best bare API", "Ours_ShadowRays", "EmbreeBare_Occluded1",
          "EmbreeBare_Occluded16");
    ratio("ours packets(occluded16) / bare Occluded16", "Ours_ShadowRays16",
          "EmbreeBare_Occluded16");
    std::printf(
        "POV-Ray peer (3 Lambert spheres + floor quad, point light, 512^2, 1 ray/pixel):\n%s",
        g_note.count("povray") ? g_note["povray"].c_str() : "  n/a (case not run)\n");
    cl::bench::print_raster_summary();
}

/// One headline ratio: > 1 when crosslight is faster (camera_packets_vs_bare: bounded by 1,
/// our packets plus hit solving against bare Embree packets); null with the reason why.
struct Ratio {
    const char* name;
    std::optional<double> value;
    std::string why_null;
};

std::vector<Ratio> headline_ratios() {
    auto rate_ratio = [](const char* num, const char* den) -> std::optional<double> {
        const auto n = g_rate.find(num), d = g_rate.find(den);
        if (n == g_rate.end() || d == g_rate.end() || !(d->second > 0)) return std::nullopt;
        return n->second / d->second;
    };
    const char* not_run = "its cases were not run (filter) or were skipped";
    // Not measured, never guessed: cl_bench has no Cycles case yet. Each of these needs Blender
    // rendering the same scene to a series of sample counts (an error-against-time curve per
    // side), minutes of Blender per run: not cheap enough to add beside the others for now.
    const char* no_cycles = "not measured: cl_bench has no Cycles case (it would time Blender's "
                            "error-against-time curve beside ours)";
    const auto packets = rate_ratio("Ours_PrimaryRays16", "EmbreeBare_Intersect16");
    // clang-format off
    std::vector<Ratio> r = {
        {"whitted_vs_povray",                 g_pov_speed_ratio,                                   not_run},
        {"camera_packets_vs_bare",            packets,                                             not_run},
        {"raster_fill_vs_llvmpipe",           bench::raster_fps_ratio("fill", 1024),               not_run},
        {"raster_million_vs_llvmpipe",        bench::raster_fps_ratio("million", 1024),            not_run},
        {"pathtrace_paths_vs_cycles",         std::nullopt,                                        no_cycles},
        {"pathtrace_time_to_error_vs_cycles", std::nullopt,                                        no_cycles},
        {"radiosity_time_to_error_vs_cycles", std::nullopt,                                        no_cycles},
    };
    // clang-format on
    return r;
}

/// Writes the headline ratios to `path` (nulls where not measured) and lists them on stdout.
bool write_ratios(const std::string& path) {
    nlohmann::ordered_json j = nlohmann::ordered_json::object();
    std::printf("headline ratios (--ratios %s):\n", path.c_str());
    for (const Ratio& r : headline_ratios()) {
        j[r.name] = r.value ? nlohmann::ordered_json(*r.value) : nlohmann::ordered_json(nullptr);
        if (r.value)
            std::printf("  %-36s %.3f\n", r.name, *r.value);
        else
            std::printf("  %-36s null: %s\n", r.name, r.why_null.c_str());
    }
    if (Status s = write_file(path, j.dump(2) + "\n"); !s) {
        std::fprintf(stderr, "%s\n", s.error().format().c_str()); // names the file and OS error
        return false;
    }
    return true;
}

/// Takes `--ratios FILE` / `--ratios=FILE` out of the arguments (Google Benchmark refuses
/// flags it does not know). Returns false when FILE is missing.
bool take_ratios_flag(std::vector<char*>& args, std::string& path) {
    for (size_t i = 1; i < args.size(); ++i) {
        const std::string a = args[i];
        if (a == "--ratios") {
            if (i + 1 >= args.size()) return false;
            path = args[i + 1];
            args.erase(args.begin() + long(i), args.begin() + long(i) + 2);
            return true;
        }
        if (a.rfind("--ratios=", 0) == 0) {
            path = a.substr(9);
            args.erase(args.begin() + long(i));
            return !path.empty();
        }
    }
    return true;
}

} // namespace

int main(int argc, char** argv) {
    cl::set_thread_count(bench_threads);
    // Repetitions of different cases interleaved in random order, so load from other processes
    // on the machine spreads over all cases instead of hitting one (unless the caller chose).
    std::vector<char*> args(argv, argv + argc);
    std::string ratios_path;
    if (!take_ratios_flag(args, ratios_path)) {
        std::fprintf(stderr, "cl_bench: error: --ratios needs a file name\n");
        return 2;
    }
    static char interleave[] = "--benchmark_enable_random_interleaving=true";
    bool chosen = false;
    for (int i = 1; i < argc; ++i)
        chosen =
            chosen || std::string(argv[i]).rfind("--benchmark_enable_random_interleaving", 0) == 0;
    if (!chosen) args.push_back(interleave);
    int n = int(args.size());
    benchmark::Initialize(&n, args.data());
    if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
    SummaryReporter reporter;
    const size_t ran = benchmark::RunSpecifiedBenchmarks(&reporter);
    print_summary();
    benchmark::Shutdown();
    if (!ratios_path.empty() && !write_ratios(ratios_path)) return 1;
    return ran > 0 ? 0 : 1; // a filter that matches nothing fails the smoke test
}
