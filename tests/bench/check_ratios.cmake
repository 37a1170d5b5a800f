# cl_bench_ratios: `cl_bench --ratios FILE` writes one JSON object with exactly the seven ratio
# names, each a number or null (null: its cases were not run). Run with
#   cmake -DCL_BENCH=... -DOUT=... -P check_ratios.cmake
# The filter runs only the two packet cases behind camera_packets_vs_bare (the mesh fixture the
# smoke test builds too, ~1 s), so that one value must be a positive number.
file(REMOVE "${OUT}")
execute_process(
  COMMAND "${CL_BENCH}" --ratios "${OUT}" --benchmark_min_time=0.01
          "--benchmark_filter=^BM_EmbreeBare_Intersect16/|^BM_Ours_PrimaryRays16/"
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cl_bench --ratios exited ${rc}")
endif()
if(NOT EXISTS "${OUT}")
  message(FATAL_ERROR "cl_bench --ratios wrote no ${OUT}")
endif()
file(READ "${OUT}" json)
string(JSON n ERROR_VARIABLE err LENGTH "${json}")
if(err)
  message(FATAL_ERROR "${OUT}: not a JSON object: ${err}")
endif()
set(names whitted_vs_povray camera_packets_vs_bare raster_fill_vs_llvmpipe
          raster_million_vs_llvmpipe pathtrace_paths_vs_cycles pathtrace_time_to_error_vs_cycles
          radiosity_time_to_error_vs_cycles)
list(LENGTH names want)
if(NOT n EQUAL want)
  message(FATAL_ERROR "${OUT}: ${n} members, want ${want}: ${json}")
endif()
foreach(name IN LISTS names)
  string(JSON type ERROR_VARIABLE err TYPE "${json}" ${name})
  if(err)
    message(FATAL_ERROR "${OUT}: no member ${name}: ${json}")
  endif()
  if(NOT type STREQUAL "NUMBER" AND NOT type STREQUAL "NULL")
    message(FATAL_ERROR "${OUT}: ${name} is ${type}, want a number or null")
  endif()
endforeach()
string(JSON packets GET "${json}" camera_packets_vs_bare)
string(JSON type TYPE "${json}" camera_packets_vs_bare)
if(NOT type STREQUAL "NUMBER" OR packets LESS_EQUAL 0)
  message(FATAL_ERROR "${OUT}: camera_packets_vs_bare = ${packets}, want a positive number")
endif()
message(STATUS "ratios: ${json}")
