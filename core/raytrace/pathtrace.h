#pragma once
/// The `pathtrace` method: unbiased path tracing for diffuse global illumination on
/// EmbreeScene (next-event estimation to every light, cosine-sampled continuation, exact
/// bounce counts, or unbounded with Russian roulette for bounces = "all"). See pathtrace.cpp
/// for the parameter block and the conventions.

#include "core/scene/method.h"

#include <cstdint>
#include <memory>

namespace cl {

class PathtraceMethod final : public Method {
  public:
    std::string name() const override { return "pathtrace"; }
    std::string description() const override;
    std::vector<Knob> knobs() const override;
    std::vector<std::string> unsupported(const Scene& scene) const override;
    std::vector<Pass> passes(const Scene& scene) const override;
    Expected<RenderResult> render(const Scene& scene, const Options& options) const override;
};

/// Factory for the method table (reports/suite/registry.cpp).
std::unique_ptr<Method> make_pathtrace_method();

/// Cosine-weighted direction about unit n from (u1, u2) in [0,1)^2 (Malley's method: uniform
/// on the disc, projected up; pdf cos / pi); cos_theta = the direction's cosine with n.
Vec3 cosine_direction(const Vec3& n, double u1, double u2, double& cos_theta);

/// What the stages read for `bounces = "all"` (the knob's word, core/scene/knob.h): no bound
/// on the bounce count. The knob means the same in pathtrace and radiosity (issue 11): an
/// integer k is direct light plus exactly k indirect bounces (0: direct only), "all" the
/// unbounded, converged series.
inline constexpr int64_t all_bounces = -1;

/// The 2-D Sobol points the `sobol` sampler is built from, exposed for the tests.
namespace sobol {
/// Unscrambled Sobol coordinate `dim` (0 or 1) of point `index`, as a 32-bit fraction.
uint32_t sample(uint32_t index, int dim);
/// Hash-based nested uniform (Owen) scramble of a 32-bit fraction (Burley 2020).
uint32_t owen_scramble(uint32_t x, uint32_t seed);
/// Point `index` of the shuffled, Owen-scrambled 2-D Sobol sequence for `seed`, in [0,1)^2.
void scrambled_2d(uint32_t index, uint32_t seed, double& u, double& v);
} // namespace sobol

} // namespace cl
