#pragma once
/// The raster-vs-llvmpipe cases of cl_bench (raster_bench.cpp); bench_main.cpp's summary calls
/// this to print their fps, fragments/s and ratios.

#include <optional>

namespace cl::bench {

void print_raster_summary();

/// ours fps / llvmpipe fps (wall, tessellation excluded: the summary's first ratio) of a case
/// ("fill" or "million") at `size`, or nullopt when either side was not run or failed.
std::optional<double> raster_fps_ratio(const char* case_name, int size);

} // namespace cl::bench
