#pragma once
/// The `raster` method: a tiled, multi-threaded software rasterizer (ARCHITECTURE.md "Methods and knobs"). The
/// stages are in pipeline.h, the shading and the definitions shared with the OpenGL twin in
/// shading.h; raster.cpp has the parameter block (knobs, counters, AOVs).

#include "core/scene/method.h"

#include <memory>

namespace cl {

class RasterMethod final : public Method {
  public:
    std::string name() const override { return "raster"; }
    std::string description() const override;
    std::vector<Knob> knobs() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    std::vector<Pass> passes(const Scene& scene) const override;
    Expected<RenderResult> render(const Scene& scene, const Options& options) const override;
};

/// Raster's knob declarations (RasterMethod::knobs()): also what the OpenGL oracle reads the
/// scene's [check.settings.raster] with, so the twins agree on names, ranges and defaults.
std::vector<Knob> raster_knobs();

/// Factory for the method table (reports/suite/registry.cpp).
std::unique_ptr<Method> make_raster_method();

} // namespace cl
