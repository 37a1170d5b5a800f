#pragma once
/// The `pathtrace` method: unbiased path tracing for diffuse global illumination on
/// EmbreeScene (next-event estimation to every light, cosine-sampled continuation, exact
/// bounce counts, or unbounded with Russian roulette for bounces = "all"). See pathtrace.cpp
/// for the parameter block and the conventions.

#include "core/base/rng.h"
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

/// The 2-D sample source of one path (pathtrace.cpp, "Random numbers"; the `ao` method draws
/// its pairs from it too): dimension pair g = 0, 1, ... in a fixed order per path.
class PathSampler {
  public:
    PathSampler(bool sobol, uint32_t x, uint32_t y, uint32_t sample, uint32_t seed)
        : m_sobol(sobol), m_sample(sample), m_rng(Rng::for_sample(x, y, sample, seed)),
          m_pixel_seed((uint64_t(y) << 32 | x) ^ (uint64_t(seed) * 0x9e3779b97f4a7c15ULL)) {}

    /// The next dimension pair, in [0, 1)^2.
    void next_2d(double& u, double& v) {
        const uint32_t g = m_group++;
        if (m_sobol) {
            // One scramble seed per (pixel, seed, dimension pair): each pair is an independent
            // randomisation of the same (0,2)-sequence (Burley 2020's "padding" by shuffling).
            const uint32_t s = uint32_t(splitmix64(m_pixel_seed ^ splitmix64(g)) >> 32);
            sobol::scrambled_2d(m_sample, s, u, v);
        } else {
            u = m_rng.next_double();
            v = m_rng.next_double();
        }
    }

  private:
    bool m_sobol;
    uint32_t m_sample;
    uint32_t m_group = 0;
    Rng m_rng;
    uint64_t m_pixel_seed;
};

} // namespace cl
