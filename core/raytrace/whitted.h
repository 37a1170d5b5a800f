#pragma once
/// The `raytrace` method: ray casting and recursive Whitted ray tracing on EmbreeScene, with
/// distribution sampling of area lights. See whitted.cpp for the parameter block.

#include "core/scene/method.h"

#include <memory>

namespace cl {

class RaytraceMethod final : public Method {
  public:
    std::string name() const override { return "raytrace"; }
    std::string description() const override;
    std::vector<Knob> knobs() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    std::vector<Pass> passes(const Scene& scene) const override;
    Expected<RenderResult> render(const Scene& scene, const Options& options) const override;
};

/// Factory for the method table (reports/suite/registry.cpp).
std::unique_ptr<Method> make_raytrace_method();

} // namespace cl
