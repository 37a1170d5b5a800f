#pragma once
/// The raster-vs-llvmpipe cases of cl_bench (raster_bench.cpp); bench_main.cpp's summary calls
/// this to print their fps, fragments/s and ratios.

namespace cl::bench {

void print_raster_summary();

} // namespace cl::bench
