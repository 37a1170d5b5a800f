#pragma once
/// The `ao` method: ray-traced ambient occlusion on EmbreeScene, the cosine-weighted
/// unoccluded fraction of the hemisphere above each visible point, for scenes that ask for it
/// with `[ambient_occlusion]` (scenes/FORMAT.md). See ao.cpp for the parameter block.

#include "core/scene/method.h"

#include <memory>

namespace cl {

class AoMethod final : public Method {
  public:
    std::string name() const override { return "ao"; }
    std::string description() const override;
    std::vector<Knob> knobs() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    std::vector<Pass> passes(const Scene& scene) const override;
    Expected<RenderResult> render(const Scene& scene, const Options& options) const override;
};

/// Factory for the method table (reports/suite/registry.cpp).
std::unique_ptr<Method> make_ao_method();

} // namespace cl
