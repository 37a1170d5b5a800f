#pragma once
/// The one place that talks to TBB. Work is split into fixed tiles whose results depend only
/// on the tile, never on which thread ran it, so output is identical for any thread count.

#include <cstdint>
#include <functional>

namespace cl {

/// Sets the maximum number of worker threads for the whole process (0 = all cores).
/// 1 gives the documented single-thread path: everything runs on the calling thread.
void set_thread_count(int threads);
int thread_count();

/// Calls body(begin, end) over [0, count) in chunks of at most `grain` items, in parallel.
void parallel_for(int64_t count, int64_t grain, const std::function<void(int64_t, int64_t)>& body);

/// Calls body(i) for every i in [0, count), in index order, at most `jobs` at once (0 = as many
/// as thread_count()). The jobs run on parallel_for's worker threads, so the thread count of
/// set_thread_count bounds them and the parallel_for calls inside them together; with one
/// thread they run one by one on the calling thread. For coarse work (the suite's cells).
void parallel_jobs(int64_t count, int jobs, const std::function<void(int64_t)>& body);

/// Calls body(x0, y0, x1, y1) for each tile of a width x height image, in parallel.
void parallel_tiles(int width, int height, int tile,
                    const std::function<void(int, int, int, int)>& body);

} // namespace cl
