cmake_minimum_required(VERSION 3.25)
project(crosslight VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

# Compiler flags live on two INTERFACE targets that every library, executable and test links
# (PRIVATE), not on global options, so a target's flags are visible in its own CMakeLists and
# a third-party project that adds ours as a subdirectory keeps its own.
# cl_fp_strict: floating point is what this project tests, so it is pinned: no contraction of
# a*b+c into FMA (results would differ between compilers and flags), and never fast-math (it
# drops NaN/Inf semantics that the renderers must count, not lose).
add_library(cl_fp_strict INTERFACE)
target_compile_options(cl_fp_strict INTERFACE -ffp-contract=off -fno-fast-math)
# cl_warnings: missing-field-initializers is off because designated initialisers that leave
# defaulted members out are the style of our option structs.
add_library(cl_warnings INTERFACE)
target_compile_options(cl_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                                             -Wno-missing-field-initializers)
# A fast-math flag handed in from outside (a preset, the environment) would silently undo
# cl_fp_strict for every NaN and Inf the suite counts: refuse it.
foreach(_flags_var CMAKE_CXX_FLAGS CMAKE_CXX_FLAGS_RELEASE CMAKE_CXX_FLAGS_RELWITHDEBINFO
                   CMAKE_CXX_FLAGS_DEBUG)
  if("${${_flags_var}}" MATCHES "-ffast-math|-Ofast|-ffinite-math-only")
    message(FATAL_ERROR "${_flags_var} has a fast-math flag; crosslight's numerics need IEEE semantics")
  endif()
endforeach()

option(CROSSLIGHT_TESTS "Build the tests" ON)

# Every dependency comes from Debian 12 (see README's dependency table).
find_package(embree 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
# Debian's OpenImageIO 2.4 config names /usr/include/opencv4 as an include directory, which
# exists only when libopencv-dev is installed; we never use OIIO's OpenCV API, so drop
# include directories that do not exist instead of pulling in OpenCV.
foreach(_oiio_target OpenImageIO::OpenImageIO OpenImageIO::OpenImageIO_Util)
  get_target_property(_dirs ${_oiio_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(_dirs)
    set(_kept "")
    foreach(_d IN LISTS _dirs)
      if(EXISTS "${_d}")
        list(APPEND _kept "${_d}")
      endif()
    endforeach()
    set_target_properties(${_oiio_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_kept}")
  endif()
endforeach()
find_package(TBB REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SQLite3 REQUIRED)

add_subdirectory(core)
add_subdirectory(oracles)
add_subdirectory(reports)

if(CROSSLIGHT_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Every target we compile links cl_fp_strict and cl_warnings: a new library or executable that
# forgot them would build with the compiler's default floating point. Checked here, at
# configure time, over every directory's targets.
function(cl_check_flag_targets dir)
  get_property(_targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(_t IN LISTS _targets)
    get_target_property(_type ${_t} TYPE)
    if(_type STREQUAL "INTERFACE_LIBRARY" OR _type STREQUAL "UTILITY")
      continue()
    endif()
    get_target_property(_libs ${_t} LINK_LIBRARIES)
    if(NOT "cl_fp_strict" IN_LIST _libs OR NOT "cl_warnings" IN_LIST _libs)
      message(FATAL_ERROR "target ${_t} (${dir}) does not link cl_fp_strict and cl_warnings")
    endif()
  endforeach()
  get_property(_subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(_d IN LISTS _subdirs)
    cl_check_flag_targets(${_d})
  endforeach()
endfunction()
cl_check_flag_targets(${PROJECT_SOURCE_DIR})
