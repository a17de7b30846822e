// The program's vector paths ("lanes"): a hot loop compiled for AVX-512 by a target attribute on
// that one function, so the rest of the program stays baseline x86-64, and run only where the CPU
// has AVX-512 F, DQ and VL. A lane computes what the one-at-a-time code computes, operation by
// operation (no fused multiply-add: the project builds with -ffp-contract=off), so both give the
// same bits; each vector path has a test that compares them (tests/*/*lanes*_test.cpp).
#pragma once

#if defined(__x86_64__) && defined(__clang__)
#define SS_LANES 1
#define SS_LANES_TARGET __attribute__((target("avx512f,avx512dq,avx512vl"), min_vector_width(512)))
#elif defined(__x86_64__) && defined(__GNUC__)
#define SS_LANES 1
#define SS_LANES_TARGET __attribute__((target("avx512f,avx512dq,avx512vl,prefer-vector-width=512")))
#else
#define SS_LANES 0
#define SS_LANES_TARGET
#endif

namespace ss {

/// Whether this build and CPU run the vector paths.
inline bool cpu_has_lanes() {
#if SS_LANES
  static const bool ok = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512dq") &&
           __builtin_cpu_supports("avx512vl");
  }();
  return ok;
#else
  return false;
#endif
}

}  // namespace ss
