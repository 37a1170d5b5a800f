#include "core/base/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <thread>
#include <vector>

using namespace cl;

TEST(Parallel, TilesCoverEveryPixelOnce) {
    for (int threads : {1, 2}) {
        set_thread_count(threads);
        const int w = 37, h = 19;
        std::vector<std::atomic<int>> hits(size_t(w * h));
        parallel_tiles(w, h, 8, [&](int x0, int y0, int x1, int y1) {
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x)
                    hits[size_t(y * w + x)]++;
        });
        for (const auto& v : hits)
            EXPECT_EQ(v.load(), 1);
    }
    set_thread_count(0);
}

TEST(Parallel, ForCoversRangeInChunks) {
    std::vector<std::atomic<int>> hits(1000);
    parallel_for(1000, 7, [&](int64_t b, int64_t e) {
        EXPECT_LE(e - b, 7);
        for (int64_t i = b; i < e; ++i)
            hits[size_t(i)]++;
    });
    for (const auto& v : hits)
        EXPECT_EQ(v.load(), 1);
    parallel_for(0, 1, [&](int64_t, int64_t) { FAIL() << "empty range must not call the body"; });
}

/// The suite's cells run on this one pool (they had a std::thread pool of their own that
/// --threads never reached): every job once, never more than `jobs` at once, and with one
/// thread all on the calling thread.
TEST(Parallel, JobsRunEachOnceAtMostJobsAtOnce) {
    set_thread_count(4);
    constexpr int64_t n = 64;
    std::vector<std::atomic<int>> hits(n);
    std::atomic<int> running{0}, most{0};
    parallel_jobs(n, 2, [&](int64_t i) {
        const int now = ++running;
        for (int m = most.load(); now > m && !most.compare_exchange_weak(m, now);) {
        }
        // Each job does some parallel work of its own, as a render inside a cell does.
        parallel_for(100, 10, [](int64_t, int64_t) {});
        hits[size_t(i)]++;
        --running;
    });
    for (const auto& v : hits)
        EXPECT_EQ(v.load(), 1);
    EXPECT_LE(most.load(), 2);
    set_thread_count(0);
}

TEST(Parallel, JobsWithOneThreadRunOnTheCallingThread) {
    set_thread_count(1);
    const auto caller = std::this_thread::get_id();
    int64_t order = 0;
    parallel_jobs(10, 4, [&](int64_t i) {
        EXPECT_EQ(std::this_thread::get_id(), caller);
        EXPECT_EQ(i, order++); // in index order, one by one
    });
    EXPECT_EQ(order, 10);
    parallel_jobs(0, 4, [](int64_t) { FAIL() << "no jobs, no call"; });
    set_thread_count(0);
}
