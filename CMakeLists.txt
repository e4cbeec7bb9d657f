cmake_minimum_required(VERSION 3.22)
project(kiln VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
# Global settings only when kiln is the top-level project, not inside another one's
# add_subdirectory(kiln). (PROJECT_IS_TOP_LEVEL: CMake 3.21.)
if(PROJECT_IS_TOP_LEVEL)
  if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
  endif()
  set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
endif()
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(KILN_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(KILN_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(KILN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(KILN_FUZZ "Build the libFuzzer targets of tests/fuzz (needs clang++)" OFF)

# Before the modules: raster/ reads the install layout (GNUInstallDirs) for its image-module lookup.
include(GNUInstallDirs)
include(cmake/KilnDependencies.cmake)
include(cmake/KilnWarnings.cmake)

add_subdirectory(mesh)
add_subdirectory(param)
add_subdirectory(raster)
add_subdirectory(bake)
add_subdirectory(pipeline)
add_subdirectory(cli)
add_subdirectory(python)  # the Python module (option KILN_BUILD_PYTHON; skipped without pybind11)

# libkiln.so, <kiln/kiln.h>, <kiln/version.h>, the kiln:: targets, install and find_package(kiln).
include(cmake/KilnPackage.cmake)

if(KILN_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/install)
endif()
if(KILN_FUZZ AND PROJECT_IS_TOP_LEVEL)
  add_subdirectory(tests/fuzz)
endif()
if(KILN_BUILD_BENCH)
  add_subdirectory(bench)
endif()
