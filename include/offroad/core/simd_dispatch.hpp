#pragma once
/// \file
/// A second, AVX-512 build of a hot loop, chosen at run time. A default x86-64 build targets SSE2,
/// which leaves most of a current Xeon's vector unit unused; `-march=native` would make the library
/// unusable on older machines. So a filter compiles its loop twice — once for the baseline, once
/// inside a function marked OFFROAD_TARGET_AVX512 — and picks the second when cpu_has_avx512().
///
/// Same bits: AVX-512 implies FMA, and both compilers would then contract `a * b + c` into one
/// rounding (GCC's default -ffp-contract=fast, Clang's "on"), so OFFROAD_TARGET_AVX512 switches
/// contraction off for GCC, and every function with arithmetic that is inlined into one starts with
/// OFFROAD_NO_FP_CONTRACT for Clang.
/// The rest (add, sub, mul, div, sqrt, compares) rounds as in the baseline, lane for lane.
///
/// OFFROAD_AVX512_DISPATCH is 1 on x86-64 with GCC or Clang when the baseline is below AVX-512F;
/// define it to 0 to build the baseline only.

#if !defined(OFFROAD_AVX512_DISPATCH)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(__AVX512F__)
#define OFFROAD_AVX512_DISPATCH 1
#else
#define OFFROAD_AVX512_DISPATCH 0
#endif
#endif

/// First statement of a function body whose arithmetic must not be contracted into FMAs by Clang,
/// also when it is inlined into an OFFROAD_TARGET_AVX512 function (Clang's pragma is lexical: it
/// covers the statements of the body it opens, so every inlined helper needs its own).
#if defined(__clang__)
#define OFFROAD_NO_FP_CONTRACT _Pragma("clang fp contract(off)")
#else
#define OFFROAD_NO_FP_CONTRACT
#endif

#if OFFROAD_AVX512_DISPATCH
#include <immintrin.h>

#if defined(__clang__)
#define OFFROAD_TARGET_AVX512 __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq")))
#else
#define OFFROAD_TARGET_AVX512 __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq"), optimize("fp-contract=off")))
#endif

namespace offroad::detail {

/// True when the CPU runs AVX-512 F, VL, BW and DQ (checked once).
inline bool cpu_has_avx512() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
  return has;
}

}  // namespace offroad::detail
#endif
