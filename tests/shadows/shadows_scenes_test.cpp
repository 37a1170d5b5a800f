// The box-on-plane scenes (scenes/shadows): shadow maps of the scene's real tessellated meshes
// against the ray tracer's exact shadow rays (AOV "shadow:key"), pixel by pixel.
//
// The maps are filled by the reference depth pass (fill_by_ray_casting: exact depths at texel
// centres) and by the raster method's depth-only pass (raster::render_depth); the whole raster
// method with shadows is tested in shadows_raster_method_test.cpp. The world point of each pixel comes
// from the ray tracer's depth AOV along the pixel-centre camera ray, its normal from the normal
// AOV, so both sides shade the same surface points.

#include "core/shadows/planar.h"
#include "core/shadows/shadow_volume.h"
#include "core/shadows/shadows.h"

#include "core/raytrace/camera.h"
#include "core/raytrace/whitted.h"
#include "core/scene/loader.h"
#include "core/scene/tessellate.h"

#include "raster_depth_pass.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <optional>

using namespace cl;
using namespace cl::shadows;

namespace {

struct MaskResult {
    int pixels = 0, shadowed = 0, mismatches = 0, edge_mismatches = 0;
};

Options knobs(std::map<std::string, std::string> kv) {
    Options o;
    for (const auto& [k, v] : kv)
        o.values[k] = SettingValue{v, SourceLoc{"--set", 1, 1}};
    return o;
}

/// The raster method's path: knobs -> settings -> one map per light -> depth pass -> lookups.
/// `bias_override` replaces the settings' bias (for the can-fail case).
MaskResult compare_masks(const std::string& file, const Options& options,
                         const BiasSettings* bias_override = nullptr, bool rasterized = false) {
    MaskResult r;
    Expected<Scene> scene =
        load_scene(std::filesystem::path(CL_SOURCE_DIR) / "scenes/shadows" / file);
    EXPECT_TRUE(scene.has_value()) << (scene ? "" : scene.error().format());
    if (!scene) return r;
    std::vector<TriangleMesh> meshes;
    for (const Object& o : scene->objects) {
        Expected<TriangleMesh> m = tessellate(o);
        EXPECT_TRUE(m.has_value());
        if (m) meshes.push_back(*m);
    }
    const Expected<ShadowSettings> settings = parse_shadow_settings(options);
    EXPECT_TRUE(settings.has_value());
    if (!settings) return r;
    Expected<std::vector<LightShadowMap>> maps = prepare_shadow_maps(*scene, meshes, *settings);
    EXPECT_TRUE(maps.has_value());
    if (!maps) return r;
    EXPECT_EQ(maps->size(), 1u);
    ShadowMap& map = maps->at(0).map;
    if (rasterized)
        shadows::testing::rasterize_depth(map, meshes);
    else
        fill_by_ray_casting(map, meshes);
    const BiasSettings bias = bias_override ? *bias_override : bias_for(map, *settings);
    const FilterSettings filter = filter_for(*scene, maps->at(0), *settings);

    const Expected<RenderResult> rt = make_raytrace_method()->render(*scene, Options{});
    EXPECT_TRUE(rt.has_value());
    if (!rt) return r;
    const Image& depth = rt->aovs.at("depth");
    const Image& normal = rt->aovs.at("normal");
    const Image& mask = rt->aovs.at("shadow:key");
    const rt::CameraSetup cam(*scene);
    const int W = scene->image.width, H = scene->image.height;
    std::vector<int> ours(size_t(W * H), -1), truth(size_t(W * H), -1);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (!(depth.at(x, y, 0) > 0)) continue; // background
            const rt::Ray ray = cam.ray(x + 0.5, y + 0.5);
            const Vec3 p = ray.o + ray.d * double(depth.at(x, y, 0));
            const Vec3 n(normal.at(x, y, 0), normal.at(x, y, 1), normal.at(x, y, 2));
            const ShadowSample s = shadow_visibility(map, p, n, bias, filter);
            ours[size_t(y * W + x)] = s.visibility >= 0.5;
            truth[size_t(y * W + x)] = mask.at(x, y, 0) >= 0.5;
        }
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const int t = truth[size_t(y * W + x)];
            if (t < 0) continue;
            ++r.pixels;
            r.shadowed += t == 0;
            if (ours[size_t(y * W + x)] == t) continue;
            ++r.mismatches;
            // An edge pixel: the exact mask changes within its 8 neighbours, so the pixel's
            // centre is within one pixel of the shadow boundary (a map texel is smaller than a
            // pixel's footprint here: 5 m / 1024 vs ~4 m / 96).
            bool edge = false;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= W || yy >= H) continue;
                    const int o = truth[size_t(yy * W + xx)];
                    edge = edge || (o >= 0 && o != t);
                }
            r.edge_mismatches += edge;
        }
    return r;
}

} // namespace

// Default knobs (bias = slope, pcf = 1) except map_size = 1024 (the reference depth pass is
// O(texels x triangles)); the bias constant is bias_for's 2^-20 of the far depth.
TEST(ShadowScenes, BoxOnPlaneShadowMapsMatchTheRayTracedMaskOffTheEdges) {
    const Options options = knobs({{"map_size", "1024"}});
    for (const char* file :
         {"box-on-plane-point.toml", "box-on-plane-spot.toml", "box-on-plane-directional.toml"}) {
        const MaskResult r = compare_masks(file, options);
        std::printf(
            "[scenes] %s: %d pixels, %d shadowed (ray traced), %d mismatches (%d on edges)\n", file,
            r.pixels, r.shadowed, r.mismatches, r.edge_mismatches);
        EXPECT_GT(r.shadowed, 200) << file;
        EXPECT_EQ(r.mismatches - r.edge_mismatches, 0) << file; // off the edges: none
        // The same with the map rendered by the raster pipeline's stages.
        const MaskResult rr = compare_masks(file, options, nullptr, true);
        std::printf("[scenes] %s, rasterized map: %d mismatches (%d on edges)\n", file,
                    rr.mismatches, rr.edge_mismatches);
        EXPECT_EQ(rr.mismatches - rr.edge_mismatches, 0) << file;
        // Can fail: without any bias the lit floor is covered in acne (SM-1: ~50%).
        if (std::string(file) == "box-on-plane-directional.toml") {
            BiasSettings none;
            none.model = BiasModel::constant;
            const MaskResult acne = compare_masks(file, options, &none);
            std::printf("[scenes] %s without bias: %d mismatches\n", file, acne.mismatches);
            EXPECT_GT(acne.mismatches - acne.edge_mismatches, r.pixels / 10);
        }
    }
}

TEST(ShadowScenes, ShadowKnobsAreCheckedWithTheirLocation) {
    EXPECT_EQ(shadow_knobs().size(), 5u);
    const Expected<ShadowSettings> d = parse_shadow_settings(Options{});
    ASSERT_TRUE(d.has_value());
    EXPECT_EQ(d->technique, Technique::map);
    EXPECT_EQ(d->map_size, 2048);
    EXPECT_EQ(d->bias.model, BiasModel::slope);
    EXPECT_EQ(d->filter.kind, FilterKind::nearest);
    const Expected<ShadowSettings> pcf =
        parse_shadow_settings(knobs({{"pcf", "5"}, {"bias", "receiver"}}));
    ASSERT_TRUE(pcf.has_value());
    EXPECT_EQ(pcf->filter.kind, FilterKind::pcf);
    EXPECT_EQ(pcf->filter.width, 5.0);
    EXPECT_EQ(pcf->bias.model, BiasModel::receiver);
    const Expected<ShadowSettings> bad = parse_shadow_settings(knobs({{"bias", "huge"}}));
    ASSERT_FALSE(bad.has_value());
    EXPECT_EQ(bad.error().kind, ErrorKind::bad_input);
    EXPECT_EQ(bad.error().loc.file, "--set");
    EXPECT_FALSE(parse_shadow_settings(knobs({{"map_size", "0"}})).has_value());
}

// ---- stencil volumes and planar projection on the same scenes ------------------------------

namespace {

struct Frame {
    Scene scene;
    std::vector<TriangleMesh> meshes;
    RenderResult rt;
};

std::optional<Frame> render_frame(const std::string& file) {
    Expected<Scene> scene =
        load_scene(std::filesystem::path(CL_SOURCE_DIR) / "scenes/shadows" / file);
    if (!scene) return std::nullopt;
    Frame f{*scene, {}, {}};
    for (const Object& o : f.scene.objects) {
        Expected<TriangleMesh> m = tessellate(o);
        if (!m) return std::nullopt;
        f.meshes.push_back(*m);
    }
    Expected<RenderResult> rt = make_raytrace_method()->render(f.scene, Options{});
    if (!rt) return std::nullopt;
    f.rt = std::move(*rt);
    return f;
}

Vec4 homogeneous(const Light& l) {
    if (const auto* d = std::get_if<DirectionalLight>(&l.shape))
        return directional_light_h(d->direction);
    if (const auto* p = std::get_if<PointLight>(&l.shape)) return point_light_h(p->position);
    return point_light_h(
        std::get<SpotLight>(l.shape).position); // the cone limits light, not shadow
}

/// Counts pixels where `shadowed(x, y, p, t, ray)` disagrees with the ray-traced mask, and how
/// many of those are edge pixels (the exact mask changes among the 8 neighbours).
template <class F> MaskResult compare(const Frame& f, F&& shadowed, bool floor_only) {
    MaskResult r;
    const Image& depth = f.rt.aovs.at("depth");
    const Image& normal = f.rt.aovs.at("normal");
    const Image& mask = f.rt.aovs.at("shadow:key");
    const rt::CameraSetup cam(f.scene);
    const int W = f.scene.image.width, H = f.scene.image.height;
    auto truth = [&](int x, int y) { return mask.at(x, y, 0) >= 0.5 ? 1 : 0; };
    // Floor pixels: the hit is on y = 0 (within the float depth AOV's 2^-24 relative error of
    // a ~5 m distance: 1e-3 m is far above it and far below the box's 0.7 m top).
    auto valid = [&](int x, int y) {
        if (!(depth.at(x, y, 0) > 0)) return false;
        if (!floor_only) return true;
        const rt::Ray ray = cam.ray(x + 0.5, y + 0.5);
        return normal.at(x, y, 1) > 0.999f &&
               std::abs((ray.o + ray.d * double(depth.at(x, y, 0))).y) < 1e-3;
    };
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            if (!valid(x, y)) continue;
            const rt::Ray ray = cam.ray(x + 0.5, y + 0.5);
            const double t = double(depth.at(x, y, 0));
            const int ours = shadowed(ray, t, ray.o + ray.d * t) ? 0 : 1;
            ++r.pixels;
            r.shadowed += truth(x, y) == 0;
            if (ours == truth(x, y)) continue;
            ++r.mismatches;
            bool edge = false;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx >= 0 && yy >= 0 && xx < W && yy < H && depth.at(xx, yy, 0) > 0)
                        edge = edge || truth(xx, yy) != truth(x, y);
                }
            r.edge_mismatches += edge;
        }
    return r;
}

} // namespace

// shadows = volume: the closed box by its silhouette volume, the open floor quad by the
// per-triangle fallback (SV-5), z-fail with the far plane at infinity, counted along each
// pixel's ray (the stencil a rasterizer must produce). The visible surface's own light cap lies
// at the visible depth: as GL's LESS depth test, a crossing at the surface counts as behind it,
// with the ray tracer's float depth AOV (2^-24 relative) absorbed by a 2^-18 relative margin.
TEST(ShadowScenes, BoxOnPlaneStencilVolumesMatchTheRayTracedMaskOffTheEdges) {
    for (const char* file :
         {"box-on-plane-point.toml", "box-on-plane-spot.toml", "box-on-plane-directional.toml"}) {
        const std::optional<Frame> f = render_frame(file);
        ASSERT_TRUE(f.has_value()) << file;
        const StencilCamera cam{
            camera_frame(f->scene.camera.position, f->scene.camera.look_at, f->scene.camera.up)
                .forward,
            f->scene.camera.near, true};
        auto run = [&](const Vec4& light) {
            std::vector<ShadowVolume> volumes;
            int closed_meshes = 0;
            for (const TriangleMesh& m : f->meshes) {
                Expected<AdjacencyMesh> adj = build_adjacency(m, SourceLoc{});
                closed_meshes += adj.has_value();
                volumes.push_back(adj ? build_shadow_volume(*adj, light)
                                      : build_triangle_volumes(m, light));
            }
            EXPECT_EQ(closed_meshes, 1); // the box; the floor quad is open
            return compare(
                *f,
                [&](const rt::Ray& ray, double t, const Vec3&) {
                    int count = 0;
                    for (const ShadowVolume& v : volumes)
                        count += stencil_count(volume_crossings(v, ray.o, ray.d), ray.d,
                                               t * (1 - 0x1p-18), StencilMode::zfail, cam)
                                     .count();
                    return count != 0;
                },
                false);
        };
        const Vec4 light = homogeneous(f->scene.lights.at(0));
        const MaskResult r = run(light);
        std::printf(
            "[scenes] %s volumes (z-fail): %d pixels, %d shadowed, %d mismatches (%d on edges)\n",
            file, r.pixels, r.shadowed, r.mismatches, r.edge_mismatches);
        // Can fail: the light moved by 0.6 m (w = 1) or its direction turned (w = 0).
        const MaskResult moved = run(light + Vec4(0.6, 0, 0, 0));
        EXPECT_GT(moved.mismatches - moved.edge_mismatches, 0) << file;
        EXPECT_GT(r.shadowed, 100);
        EXPECT_EQ(r.mismatches - r.edge_mismatches, 0) << file;
    }
}

// shadows = planar: the box's triangles projected onto the floor plane y = 0 (guarded), floor
// pixels only (planar shadows do not shade the occluder itself).
TEST(ShadowScenes, BoxOnPlanePlanarShadowsMatchTheRayTracedMaskOnTheFloor) {
    for (const char* file :
         {"box-on-plane-point.toml", "box-on-plane-spot.toml", "box-on-plane-directional.toml"}) {
        const std::optional<Frame> f = render_frame(file);
        ASSERT_TRUE(f.has_value()) << file;
        const Vec4 light = homogeneous(f->scene.lights.at(0));
        const Plane floor = plane_through({0, 0, 0}, {0, 1, 0});
        std::vector<std::vector<Vec3>> polys;
        const TriangleMesh& box = f->meshes.at(1);
        for (size_t t = 0; t < box.triangle_count(); ++t) {
            const std::array<Vec3, 3> tri = {Vec3(box.positions[box.indices[3 * t]]),
                                             Vec3(box.positions[box.indices[3 * t + 1]]),
                                             Vec3(box.positions[box.indices[3 * t + 2]])};
            std::vector<Vec3> p = planar_shadow_polygon(tri, floor, light, true);
            if (!p.empty()) polys.push_back(std::move(p));
        }
        auto inside = [](const std::vector<Vec3>& poly, const Vec3& q) {
            int pos = 0, neg = 0; // convex polygon in the x-z plane: same side of every edge
            for (size_t i = 0; i < poly.size(); ++i) {
                const Vec3 a = poly[i], b = poly[(i + 1) % poly.size()];
                const double c = (b.x - a.x) * (q.z - a.z) - (b.z - a.z) * (q.x - a.x);
                pos += c > 0;
                neg += c < 0;
            }
            return pos == 0 || neg == 0;
        };
        const MaskResult r = compare(
            *f,
            [&](const rt::Ray&, double, const Vec3& p) {
                for (const auto& poly : polys)
                    if (inside(poly, p)) return true;
                return false;
            },
            true);
        // Can fail: the polygons of a light moved by 0.6 m (or turned) miss the true shadow.
        const Vec4 moved_light = light + Vec4(0.6, 0, 0, 0);
        std::vector<std::vector<Vec3>> moved_polys;
        for (size_t t = 0; t < box.triangle_count(); ++t) {
            const std::array<Vec3, 3> tri = {Vec3(box.positions[box.indices[3 * t]]),
                                             Vec3(box.positions[box.indices[3 * t + 1]]),
                                             Vec3(box.positions[box.indices[3 * t + 2]])};
            std::vector<Vec3> p = planar_shadow_polygon(tri, floor, moved_light, true);
            if (!p.empty()) moved_polys.push_back(std::move(p));
        }
        const MaskResult moved = compare(
            *f,
            [&](const rt::Ray&, double, const Vec3& p) {
                for (const auto& poly : moved_polys)
                    if (inside(poly, p)) return true;
                return false;
            },
            true);
        EXPECT_GT(moved.mismatches - moved.edge_mismatches, 0) << file;
        std::printf(
            "[scenes] %s planar: %d floor pixels, %d shadowed, %d mismatches (%d on edges)\n", file,
            r.pixels, r.shadowed, r.mismatches, r.edge_mismatches);
        EXPECT_GT(r.shadowed, 100);
        EXPECT_EQ(r.mismatches - r.edge_mismatches, 0) << file;
    }
}
