#pragma once
/// The `analytic` oracle: closed-form images of the calibration scenes it recognises, with a
/// mask of the pixels the closed form defines. See analytic.cpp for the parameter block and
/// the recognised scenes.

#include "oracles/common/oracle.h"

#include <memory>

namespace cl {

class AnalyticOracle final : public Oracle {
  public:
    std::string name() const override { return "analytic"; }
    std::string description() const override;
    std::string covers() const override;
    std::string shares() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    /// Renders ambient occlusion: closed forms of recognised quad arrangements (analytic.cpp, 6).
    std::string ambient_occlusion_unsupported() const override { return ""; }
    Expected<Reference> render(const Scene& scene, Quality quality,
                               const std::filesystem::path& work_dir) const override;
};

/// Factory for the oracle table (reports/suite/registry.cpp).
std::unique_ptr<Oracle> make_analytic_oracle();

} // namespace cl
