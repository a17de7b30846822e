// The program's vector paths ("lanes"): a hot loop compiled for AVX-512 by a target attribute on
// that one function, so the rest of the program stays baseline x86-64, and run only where the CPU
// has AVX-512 F, DQ and VL. A lane computes what the one-at-a-time code computes, operation by
// operation (no fused multiply-add: the project builds with -ffp-contract=off), so both give the
// same bits; each vector path has a test that compares them (tests/*/*lanes*_test.cpp).
#pragma once

#include <cstddef>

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

/// Pads lane arrays holding m entries to whole groups of 8: entries m up to the next
/// multiple of 8 copy entry m - 1. A vector loop then runs groups of 8 only, and no entry takes the
/// scalar copy of the whole loop that GCC adds for the last m mod 8; the padded lanes are
/// computed and not written back. Returns the padded count (0 for m = 0).
template <class... Arrays>
[[gnu::always_inline]] inline std::size_t pad_lanes(std::size_t m, Arrays*... arrays) {
  const std::size_t m8 = (m + 7) & ~std::size_t{7};
  for (std::size_t q = m; q < m8; ++q) ((arrays[q] = arrays[m - 1]), ...);
  return m8;
}

}  // namespace ss
