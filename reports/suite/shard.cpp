#include "reports/suite/shard.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <numeric>

namespace cl {

namespace {

/// A positive decimal with nothing around it ("01" is fine, "+1", " 1" and "1.0" are not).
bool parse_count(std::string_view text, int& out) {
    if (text.empty() || text.size() > 9) return false; // 9 digits: no int overflow
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    return ec == std::errc() && end == text.data() + text.size();
}

} // namespace

Expected<ShardSpec> parse_shard(const std::string& text) {
    const SourceLoc at{"<command line>", 0, 0};
    const size_t slash = text.find('/');
    int i = 0, n = 0;
    if (slash == std::string::npos || !parse_count(std::string_view(text).substr(0, slash), i) ||
        !parse_count(std::string_view(text).substr(slash + 1), n))
        return make_error(at, fmt::format("--shard '{}': expected I/N, e.g. 1/4", text));
    if (n < 1 || n > k_max_shards)
        return make_error(
            at, fmt::format("--shard '{}': the shard count must be in 1..{}", text, k_max_shards));
    if (i < 1 || i > n)
        return make_error(
            at, fmt::format("--shard '{}': the shard number must be in 1..{} (shards count from 1)",
                            text, n));
    return ShardSpec{i - 1, n};
}

std::vector<int> assign_shards(const std::vector<ShardItem>& items, int count) {
    std::vector<size_t> order(items.size());
    std::iota(order.begin(), order.end(), size_t(0));
    std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
        if (items[a].cost != items[b].cost) return items[a].cost > items[b].cost;
        return items[a].name < items[b].name;
    });
    std::vector<double> load(size_t(std::max(count, 1)), 0.0);
    std::vector<int> shard(items.size(), 0);
    for (size_t k : order) {
        const auto least = std::min_element(load.begin(), load.end()); // first of equal loads
        shard[k] = int(least - load.begin());
        *least += items[k].cost;
    }
    return shard;
}

} // namespace cl
