#include "core/raster/shadow_pass.h"

#include "core/base/parallel.h"
#include "core/math/transform.h"
#include "core/shadows/shadow_volume.h"

namespace cl::raster {

std::vector<float> render_depth(const std::vector<TriangleMesh>& meshes, const Mat4& view_proj,
                                int width, int height, DepthMode mode) {
    std::vector<float> zbuf(size_t(width) * size_t(height), depth_clear(mode));
    const Mat4 vp = viewport(width, height);
    // Horizontal bands in parallel, every band drawing every triangle in order: each sample is
    // written by one band only, so the result does not depend on the thread count.
    constexpr int max_bands = 16;
    const int band_rows = (height + max_bands - 1) / max_bands;
    const int bands = (height + band_rows - 1) / band_rows;
    parallel_for(bands, 1, [&](int64_t b0, int64_t b1) {
        std::vector<ClipVertex> poly, scratch;
        for (int64_t band = b0; band < b1; ++band) {
            const int row0 = int(band) * band_rows;
            const int row1 = std::min(height, row0 + band_rows) - 1;
            for (const TriangleMesh& mesh : meshes)
                for (size_t t = 0; t < mesh.triangle_count(); ++t) {
                    Vec4 c[3];
                    for (int k = 0; k < 3; ++k)
                        c[k] = view_proj *
                               Vec4(Vec3(mesh.positions[mesh.indices[3 * t + size_t(k)]]), 1.0);
                    rasterize_clip_triangle(
                        c, vp, width, height, mode, poly, scratch,
                        [&](int x, int y, double depth, bool) {
                            const float d = float(depth);
                            float& stored = zbuf[size_t(y) * size_t(width) + size_t(x)];
                            if (depth_passes(d, stored, mode)) stored = d;
                        },
                        row0, row1);
                }
        }
    });
    return zbuf;
}

void fill_shadow_map(shadows::ShadowMap& map, const std::vector<TriangleMesh>& meshes) {
    const int n = map.size();
    for (int f = 0; f < map.face_count(); ++f) {
        const std::vector<float> z =
            render_depth(meshes, map.face(f).view_proj, n, n, DepthMode::reversed);
        // Rows in parallel: each texel is written once, decoded independently.
        parallel_for(n, 64, [&](int64_t y0, int64_t y1) {
            for (int y = int(y0); y < int(y1); ++y)
                for (int x = 0; x < n; ++x)
                    map.store_window(f, x, y, z[size_t(y) * size_t(n) + size_t(x)], true);
        });
    }
}

std::vector<uint8_t> stencil_shadow_pass(const std::vector<TriangleMesh>& meshes, const Vec4& light,
                                         const Mat4& view_proj_inf, int width, int height,
                                         const std::vector<float>& scene_depth, VolumeMode mode,
                                         int* open_meshes) {
    std::vector<uint8_t> stencil(size_t(width) * size_t(height), 0);
    const Mat4 vp = viewport(width, height);
    std::vector<ClipVertex> poly, scratch;
    for (const TriangleMesh& mesh : meshes) {
        shadows::ShadowVolume vol;
        if (auto adj = shadows::build_adjacency(mesh, SourceLoc{})) {
            vol = shadows::build_shadow_volume(*adj, light);
        } else {
            vol = shadows::build_triangle_volumes(mesh, light);
            if (open_meshes) ++*open_meshes;
        }
        for (const shadows::HTriangle& h : vol.all()) {
            Vec4 c[3];
            for (int k = 0; k < 3; ++k)
                c[k] = view_proj_inf * h.v[size_t(k)];
            rasterize_clip_triangle(c, vp, width, height, DepthMode::standard, poly, scratch,
                                    [&](int x, int y, double depth, bool front) {
                                        const size_t i = size_t(y) * size_t(width) + size_t(x);
                                        const bool pass =
                                            depth + volume_depth_offset < double(scene_depth[i]);
                                        int delta = 0;
                                        if (mode == VolumeMode::zfail) {
                                            if (!pass) delta = front ? -1 : +1;
                                        } else if (pass) {
                                            delta = front ? +1 : -1;
                                        }
                                        if (delta != 0)
                                            stencil[i] = shadows::stencil_step(
                                                stencil[i], delta, shadows::StencilOps::wrap);
                                    });
        }
    }
    return stencil;
}

} // namespace cl::raster
