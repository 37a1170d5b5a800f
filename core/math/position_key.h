#pragma once
/// A float position as a hash key: the bits of x, y and z, so two vertices weld exactly when
/// their coordinates are equal (tessellation's smooth normals, shadow volumes' edge adjacency).

#include "core/math/vec.h"

#include <bit>
#include <cstddef>
#include <cstdint>

namespace cl {

/// The bits of a position, -0 folded into +0.
struct PositionKey {
    uint32_t x, y, z;
    bool operator==(const PositionKey&) const = default;
};

/// Hash of a PositionKey for std::unordered_map.
struct PositionHash {
    size_t operator()(const PositionKey& k) const {
        // Odd 64-bit mixing constants (golden ratio, xxHash primes): each axis lands on other bits.
        return size_t(k.x) * 0x9E3779B97F4A7C15ull ^ size_t(k.y) * 0xC2B2AE3D27D4EB4Full ^
               size_t(k.z) * 0x165667B19E3779F9ull;
    }
};

/// The key of p.
inline PositionKey key_of(const Vec3f& p) {
    // + 0.0f turns -0 into +0, so the two zeros weld.
    return {std::bit_cast<uint32_t>(p.x + 0.0f), std::bit_cast<uint32_t>(p.y + 0.0f),
            std::bit_cast<uint32_t>(p.z + 0.0f)};
}

} // namespace cl
