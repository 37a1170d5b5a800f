#pragma once
/// PCG32 (O'Neill 2014, pcg-random.org, "PCG: A Family of Simple Fast Space-Efficient
/// Statistically Good Algorithms for Random Number Generation"), seeded from (pixel, sample,
/// seed) so a sample's random numbers never depend on the thread that draws them.

#include <cstdint>

namespace cl {

/// SplitMix64 finaliser (Steele, Lea, Flood 2014; constants from Vigna's splitmix64.c): spreads
/// nearby inputs (pixel indices, dimension numbers) over the whole 64-bit range.
constexpr uint64_t splitmix64(uint64_t z) {
    z += 0x9e3779b97f4a7c15ULL;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

class Rng {
  public:
    /// The stream for one pixel sample: same (x, y, sample, seed), same numbers, always.
    static Rng for_sample(uint32_t x, uint32_t y, uint32_t sample, uint32_t seed = 0) {
        const uint64_t pixel = (uint64_t(y) << 32) | x;
        return Rng(splitmix64(pixel ^ splitmix64(seed)), (uint64_t(sample) << 1) | 1u);
    }

    Rng(uint64_t state, uint64_t stream) : m_inc((stream << 1u) | 1u) {
        next_u32();
        m_state += state;
        next_u32();
    }

    uint32_t next_u32() {
        const uint64_t old = m_state;
        m_state = old * 6364136223846793005ULL + m_inc;
        const auto xorshifted = static_cast<uint32_t>(((old >> 18u) ^ old) >> 27u);
        const auto rot = static_cast<uint32_t>(old >> 59u);
        return (xorshifted >> rot) | (xorshifted << ((32u - rot) & 31u));
    }

    /// Uniform in [0, 1): 24 random bits, so 1 - 2^-24 is the largest value (never 1).
    float next_float() { return float(next_u32() >> 8) * 0x1p-24f; }
    /// Uniform in [0, 1) with 53 random bits.
    double next_double() {
        const uint64_t hi = next_u32() >> 5, lo = next_u32() >> 6;
        return double((hi << 26) | lo) * 0x1p-53;
    }

  private:
    uint64_t m_state = 0x853c49e6748fea9bULL;
    uint64_t m_inc;
};

} // namespace cl
