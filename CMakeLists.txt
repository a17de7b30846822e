cmake_minimum_required(VERSION 3.25)
project(shapestudy VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SS_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SS_BUILD_BENCH "Build the Google Benchmark kernels and whole-run benchmarks" ON)
option(SS_NATIVE "Compile for this machine's CPU (-march=native)" OFF)
option(SS_ROLLING "Compile the rolling-resistance sub-models (OFF: only rolling = none, for the cost benchmark)" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# --- dependencies: all Debian packages (see README) ---
find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(CLI11 CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
# Wired for the later representations (potential particles, level sets, mesh walls):
find_package(CGAL 5.5 REQUIRED CONFIG)
find_package(ccd 2.0 REQUIRED CONFIG)
find_package(fcl 0.7 REQUIRED CONFIG)
list(APPEND CMAKE_MODULE_PATH /usr/lib/x86_64-linux-gnu/cmake/OpenVDB)
find_package(OpenVDB 10 REQUIRED)
find_package(MPI COMPONENTS CXX)

set(SS_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(SS_NATIVE)
  add_compile_options(-march=native)
endif()

# Version string recorded in every result file.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE SS_GIT OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET)
if(NOT SS_GIT)
  set(SS_GIT "unknown")
endif()

add_subdirectory(src)
add_subdirectory(apps)

if(SS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(SS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
