#pragma once
/// The depth-only pass of `shadows = map`: the raster method's own entry point
/// (core/raster/shadow_pass.h render_depth: no culling, texel centres, top-left rule), stored
/// into every face of the map. Kept as a name for the tests that compare it with the reference.

#include "core/raster/pipeline.h"
#include "core/raster/shadow_pass.h"
#include "core/shadows/shadow_map.h"

#include <vector>

namespace cl::shadows::testing {

/// Every face of the map from raster::render_depth with the face's view_proj, in `mode`.
inline void rasterize_depth(ShadowMap& map, const std::vector<TriangleMesh>& meshes,
                            raster::DepthMode mode = raster::DepthMode::reversed) {
    const int n = map.size();
    for (int f = 0; f < map.face_count(); ++f) {
        const std::vector<float> z =
            raster::render_depth(meshes, map.face(f).view_proj, n, n, mode);
        for (int y = 0; y < n; ++y)
            for (int x = 0; x < n; ++x)
                map.store_window(f, x, y, z[size_t(y) * size_t(n) + size_t(x)],
                                 mode == raster::DepthMode::reversed);
    }
}

} // namespace cl::shadows::testing
