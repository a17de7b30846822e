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
set(SS_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined (presets asan, fuzz)")
option(SS_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; preset fuzz)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # Paths relative to the checkout, so that every clone (CI's included) shares the cache.
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CMAKE_COMMAND} -E env CCACHE_BASEDIR=${CMAKE_SOURCE_DIR}
      ${CCACHE_PROGRAM})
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
# Floating point: nothing here reads errno or the exception flags, so sqrt is one instruction and
# a loop whose lanes compute both sides of a choice can run in vector registers (the AVX-512
# paths of the contact law and the sphere kernel, src/core/lanes.h); and no multiply-add is fused,
# so those paths and the one-at-a-time code round every operation alike. Each value
# is the same correctly rounded IEEE result (no reassociation, no fast-math).
add_compile_options(-fno-math-errno -fno-trapping-math -ffp-contract=off)
if(SS_NATIVE)
  add_compile_options(-march=native)
endif()
if(SS_SANITIZE)
  add_compile_options(-fsanitize=${SS_SANITIZE} -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${SS_SANITIZE})
endif()
if(SS_BUILD_FUZZ)
  # Every library instrumented for coverage; the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link)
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
if(SS_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
