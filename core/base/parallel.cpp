#include "core/base/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include <algorithm>
#include <atomic>
#include <memory>

namespace cl {

namespace {
std::unique_ptr<tbb::global_control> g_control;
int g_threads = 0;
} // namespace

void set_thread_count(int threads) {
    g_control.reset();
    g_threads = threads;
    if (threads > 0)
        g_control = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, static_cast<size_t>(threads));
}

int thread_count() {
    return g_threads > 0 ? g_threads : tbb::info::default_concurrency();
}

void parallel_for(int64_t count, int64_t grain, const std::function<void(int64_t, int64_t)>& body) {
    if (count <= 0) return;
    grain = std::max<int64_t>(grain, 1);
    if (thread_count() == 1) {
        for (int64_t b = 0; b < count; b += grain)
            body(b, std::min(count, b + grain));
        return;
    }
    // simple_partitioner splits down to the grain, so a chunk never exceeds it (the contract).
    tbb::parallel_for(
        tbb::blocked_range<int64_t>(0, count, static_cast<size_t>(grain)),
        [&](const tbb::blocked_range<int64_t>& r) { body(r.begin(), r.end()); },
        tbb::simple_partitioner());
}

void parallel_jobs(int64_t count, int jobs, const std::function<void(int64_t)>& body) {
    if (count <= 0) return;
    std::atomic<int64_t> next{0};
    // Isolated: a thread that waits inside a job's own parallel_for must not start another job
    // on top of it (that job could wait for a lock the first one holds).
    auto worker = [&] {
        for (int64_t i; (i = next.fetch_add(1)) < count;)
            tbb::this_task_arena::isolate([&] { body(i); });
    };
    const int64_t workers = std::min<int64_t>(count, jobs > 0 ? jobs : thread_count());
    if (thread_count() == 1 || workers <= 1) {
        worker();
        return;
    }
    tbb::task_group group;
    for (int64_t k = 0; k < workers; ++k)
        group.run(worker);
    group.wait();
}

void parallel_tiles(int width, int height, int tile,
                    const std::function<void(int, int, int, int)>& body) {
    const int tx = (width + tile - 1) / tile, ty = (height + tile - 1) / tile;
    parallel_for(int64_t(tx) * ty, 1, [&](int64_t b, int64_t e) {
        for (int64_t t = b; t < e; ++t) {
            const int x0 = int(t % tx) * tile, y0 = int(t / tx) * tile;
            body(x0, y0, std::min(width, x0 + tile), std::min(height, y0 + tile));
        }
    });
}

} // namespace cl
