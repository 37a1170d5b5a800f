#pragma once
/// `crosslight validate --shard I/N`: which scenes one shard of a run renders. The unit of a
/// shard is a whole scene: its renders, references, comparisons, calibration, metamorphic
/// relations, break-point sweeps and studies all need the scene's images in one process, so a
/// scene is never split. Oracle references are shared between shards through the
/// content-addressed cache (--cache on shared storage), and the one thing that crosses scenes,
/// the distrust of an oracle that failed calibration on some scene (suite.cpp,
/// distrust_uncalibrated_oracles), is applied by `crosslight merge` over all shards.

#include "core/base/diagnostics.h"

#include <string>
#include <vector>

namespace cl {

/// One share of a run: `--shard I/N` with 1 <= I <= N, kept 0-based.
struct ShardSpec {
    int index = 0; ///< 0-based
    int count = 1;
};

/// At most this many shards: a Slurm job array's default MaxArraySize is 1001, and more shards
/// than that would each hold a scene or none.
inline constexpr int k_max_shards = 1000;

/// "I/N" (decimal, 1 <= I <= N <= k_max_shards), else bad input naming the flag.
Expected<ShardSpec> parse_shard(const std::string& text);

/// A scene as the balancer sees it: its name (the stable key) and what it is expected to cost.
struct ShardItem {
    std::string name;
    double cost = 0.0;
};

/// The shard (0-based) of each item, the same on every machine for the same items: longest
/// first (ties by name), each to the least loaded shard so far (ties to the lowest index).
std::vector<int> assign_shards(const std::vector<ShardItem>& items, int count);

} // namespace cl
