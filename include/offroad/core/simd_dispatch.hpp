#pragma once
/// \file
/// Wider builds of a hot loop, chosen at run time. A default x86-64 build targets SSE2, which leaves
/// most of a current CPU's vector unit unused, and `-march=native` would make the library unusable
/// on older machines. So a kernel is compiled more than once: its baseline build, and the same
/// source inside functions marked OFFROAD_TARGET_AVX2 or OFFROAD_TARGET_AVX512, which the caller
/// picks once, at construction, with cpu_has_avx2() / cpu_has_avx512().
///
/// Invariant: every build of a kernel performs the same IEEE operations in the same order without
/// FMA contraction, so its results are the baseline build's bit for bit. A kernel author ensures it
/// with one thing: the functions a wider build runs (its OFFROAD_TARGET_* entry and every helper
/// with floating-point arithmetic inlined into it) are defined between OFFROAD_NO_FP_CONTRACT_BEGIN
/// and OFFROAD_NO_FP_CONTRACT_END. (docs/simd.md: how to write a kernel.)
///
/// Switches (define them to 0 to build the baseline only):
/// - OFFROAD_AVX2_DISPATCH: 1 on x86-64 with GCC or Clang when the baseline is below AVX2.
///   OFFROAD_SCAN_AVX2_DISPATCH is its former name and still sets it.
/// - OFFROAD_AVX512_DISPATCH: 1 on x86-64 with GCC or Clang when the baseline is below AVX-512F.

#if !defined(OFFROAD_AVX2_DISPATCH)
#if defined(OFFROAD_SCAN_AVX2_DISPATCH)
#define OFFROAD_AVX2_DISPATCH OFFROAD_SCAN_AVX2_DISPATCH
#elif defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(__AVX2__)
#define OFFROAD_AVX2_DISPATCH 1
#else
#define OFFROAD_AVX2_DISPATCH 0
#endif
#endif

#if !defined(OFFROAD_AVX512_DISPATCH)
#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(__AVX512F__)
#define OFFROAD_AVX512_DISPATCH 1
#else
#define OFFROAD_AVX512_DISPATCH 0
#endif
#endif

/// Forces a helper into each build of its caller: a call would run the helper's baseline build.
#if defined(__GNUC__) || defined(__clang__)
#define OFFROAD_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define OFFROAD_ALWAYS_INLINE inline
#endif

// No FMA contraction in a region of kernels. AVX-512 implies FMA, and both compilers would then fuse
// `a * b + c` into one rounding (GCC's default -ffp-contract=fast, Clang's "on"). GCC decides per
// function after inlining, so the OFFROAD_TARGET_* attributes carry its switch and these macros are
// empty; Clang decides per expression when it parses it, so its pragma must cover the source of
// every function a wider build inlines: hence a region, not an attribute.
#if defined(__clang__)
#define OFFROAD_NO_FP_CONTRACT_BEGIN _Pragma("float_control(push)") _Pragma("clang fp contract(off)")
#define OFFROAD_NO_FP_CONTRACT_END _Pragma("float_control(pop)")
#define OFFROAD_DETAIL_GCC_NO_FP_CONTRACT
#else
#define OFFROAD_NO_FP_CONTRACT_BEGIN
#define OFFROAD_NO_FP_CONTRACT_END
#define OFFROAD_DETAIL_GCC_NO_FP_CONTRACT , optimize("fp-contract=off")
#endif

namespace offroad::detail {

/// The builds of a kernel, narrowest first.
enum class SimdLevel { kBaseline, kAvx2, kAvx512 };

}  // namespace offroad::detail

#if OFFROAD_AVX2_DISPATCH || OFFROAD_AVX512_DISPATCH
#include <immintrin.h>
#endif

#if OFFROAD_AVX2_DISPATCH
/// Marks the entry of a kernel's AVX2 build (AVX2 has no FMA; the switch is there for uniformity).
#define OFFROAD_TARGET_AVX2 __attribute__((target("avx2") OFFROAD_DETAIL_GCC_NO_FP_CONTRACT))

namespace offroad::detail {

/// True when the CPU runs AVX2 (checked once).
inline bool cpu_has_avx2() {
  static const bool has = __builtin_cpu_supports("avx2");
  return has;
}

}  // namespace offroad::detail
#endif

#if OFFROAD_AVX512_DISPATCH
/// Marks the entry of a kernel's AVX-512 (F, VL, BW, DQ) build.
#define OFFROAD_TARGET_AVX512 \
  __attribute__((target("avx512f,avx512vl,avx512bw,avx512dq") OFFROAD_DETAIL_GCC_NO_FP_CONTRACT))

namespace offroad::detail {

/// True when the CPU runs AVX-512 F, VL, BW and DQ (checked once).
inline bool cpu_has_avx512() {
  static const bool has = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl") &&
                          __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq");
  return has;
}

}  // namespace offroad::detail
#endif
