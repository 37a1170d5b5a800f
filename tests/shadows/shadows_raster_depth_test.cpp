// Shadow maps rendered by the raster method's own pipeline stages (core/raster/pipeline.h:
// homogeneous clipping, window transform with reversed float depth, fixed-point edge setup with
// the top-left rule, coverage, screen-space depth interpolation, LESS/GREATER depth test) from
// each light face's view_proj, against the reference depth pass (exact ray-cast depths at texel
// centres) and against the ray tracer's shadow mask on the box-on-plane scenes.
//
// This is the depth-only pass the raster method will run for `shadows = map`; it lives in the
// test until core/raster exposes one (then this file calls that instead).

#include "core/shadows/shadows.h"

#include "raster_depth_pass.h"

#include "core/scene/loader.h"
#include "core/scene/tessellate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

using namespace cl;
using namespace cl::shadows;
using namespace cl::shadows::testing;

// Reversed float depth r decodes to linear depth with |Δd| <= 2^-24 d (f - d) / f per rounding
// for a perspective face (d = f n / (n + r (f - n)), Δr = 2^-24 r) and 2^-24 (f - d) for an
// orthographic one (d = f - r (f - n)): both <= 2^-24 f. The interpolation in double adds
// nothing comparable. Two roundings (the window depth, then its float storage) and the
// reference's own float storage: |Δd| <= 4 2^-24 f. Texels whose centre lies on a triangle edge may
// differ in which triangle covers them (top-left rule vs the ray test's closed edges): counted, not
// bounded.
TEST(ShadowRasterDepth, RasterizedMapsMatchTheReferenceDepthPass) {
    for (const char* file :
         {"box-on-plane-point.toml", "box-on-plane-spot.toml", "box-on-plane-directional.toml"}) {
        Expected<Scene> scene =
            load_scene(std::filesystem::path(CL_SOURCE_DIR) / "scenes/shadows" / file);
        ASSERT_TRUE(scene.has_value());
        std::vector<TriangleMesh> meshes;
        for (const Object& o : scene->objects)
            meshes.push_back(*tessellate(o));
        ShadowSettings s;
        s.map_size = 512;
        Expected<std::vector<LightShadowMap>> a = prepare_shadow_maps(*scene, meshes, s);
        Expected<std::vector<LightShadowMap>> b = prepare_shadow_maps(*scene, meshes, s);
        ASSERT_TRUE(a.has_value() && b.has_value());
        ShadowMap& raster_map = a->at(0).map;
        ShadowMap& ref_map = b->at(0).map;
        rasterize_depth(raster_map, meshes);
        fill_by_ray_casting(ref_map, meshes);
        long both = 0, coverage_differs = 0, over = 0;
        double worst = 0;
        for (int f = 0; f < raster_map.face_count(); ++f)
            for (int y = 0; y < raster_map.size(); ++y)
                for (int x = 0; x < raster_map.size(); ++x) {
                    const double dr = raster_map.depth(f, x, y), dt = ref_map.depth(f, x, y);
                    if (std::isinf(dr) != std::isinf(dt)) {
                        ++coverage_differs;
                        continue;
                    }
                    if (std::isinf(dr)) continue;
                    ++both;
                    const double rel = std::abs(dr - dt) / raster_map.face(f).far;
                    if (rel > 4 * 0x1p-24)
                        ++over;
                    else
                        worst = std::max(worst, rel);
                }
        std::printf(
            "[raster-depth] %s: %ld texels, max depth error %.2e of far (bound %.2e), %ld over, "
            "%ld coverage differences\n",
            file, both, worst, 4 * 0x1p-24, over, coverage_differs);
        EXPECT_GT(both, 100000);
        // Over the bound: only texels where the two passes pick different triangles (centres
        // on a shared edge: the box's edges and the floor-box contact). 1e-3 of the texels.
        EXPECT_LT(over, both / 1000);
        EXPECT_LT(coverage_differs, both / 1000);
        // Can fail: standard float depth (z_w near 1 keeps only ~2^-24 of (f-n)/(f n) d^2) breaks
        // the bound on most texels of the perspective maps.
        if (std::string(file) == "box-on-plane-point.toml") {
            Expected<std::vector<LightShadowMap>> c = prepare_shadow_maps(*scene, meshes, s);
            ShadowMap& standard = c->at(0).map;
            rasterize_depth(standard, meshes, raster::DepthMode::standard);
            long bad = 0;
            for (int f = 0; f < 6; ++f)
                for (int y = 0; y < standard.size(); ++y)
                    for (int x = 0; x < standard.size(); ++x) {
                        const double dr = standard.depth(f, x, y), dt = ref_map.depth(f, x, y);
                        if (std::isfinite(dr) && std::isfinite(dt) &&
                            std::abs(dr - dt) / standard.face(f).far > 4 * 0x1p-24)
                            ++bad;
                    }
            std::printf("[raster-depth] standard float depth: %ld texels over the bound\n", bad);
            EXPECT_GT(bad, both / 2);
        }
    }
}
