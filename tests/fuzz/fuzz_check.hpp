#pragma once
/// \file
/// Shared pieces of the libFuzzer targets: the invariant check that traps (so libFuzzer records
/// the input as a finding) and the invariants every point reader's result must satisfy.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string_view>

#include "offroad/io/point_cloud.hpp"

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "the fuzz targets compare parsed values with the input bytes and assume a little-endian host"
#endif

/// Traps (a finding) when `condition` is false, after saying which invariant broke.
#define OFFROAD_FUZZ_CHECK(condition, message)                                                                      \
  do {                                                                                                              \
    if (!(condition)) {                                                                                             \
      std::fprintf(stderr, "fuzz invariant violated: %s [%s] at %s:%d\n", message, #condition, __FILE__, __LINE__); \
      __builtin_trap();                                                                                             \
    }                                                                                                               \
  } while (0)

/// Marks a target's own reference code (brute-force oracles, invariant checks): no coverage
/// instrumentation there, so that libFuzzer neither spends time tracing its comparisons nor
/// counts their branches as progress. Only the library's code should steer the search.
#define OFFROAD_FUZZ_REFERENCE __attribute__((no_sanitize("coverage")))

namespace offroad_fuzz {

/// Same bits (NaN payloads and the sign of zero included).
inline bool same_bits(float a, float b) { return std::memcmp(&a, &b, sizeof a) == 0; }

/// Equal as values, any NaN equal to any NaN (for values that went through text or double).
inline bool same_value(float a, float b) { return (std::isnan(a) && std::isnan(b)) || a == b; }

/// The same blank set as the readers' tokenizer ('\n' separates lines).
inline bool is_blank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// Invariants of every reader's PointCloudRead: the counts add up, no stored point is all-zero
/// (they are dropped), and the non-finite count is exactly the stored points with NaN/Inf x, y, z.
inline void check_cloud_invariants(const offroad::PointCloudRead& r) {
  const auto& cloud = r.cloud;
  OFFROAD_FUZZ_CHECK(cloud.buffer().size() == 4 * cloud.size(), "buffer holds 4 floats per point");
  OFFROAD_FUZZ_CHECK(r.stats.zero_points_dropped <= r.stats.records, "more zero points dropped than records");
  OFFROAD_FUZZ_CHECK(cloud.size() == r.stats.records - r.stats.zero_points_dropped,
                     "points kept != records - zero points dropped");
  std::size_t non_finite = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* p = cloud.data() + 4 * i;
    OFFROAD_FUZZ_CHECK(!(p[0] == 0.0f && p[1] == 0.0f && p[2] == 0.0f), "an all-zero point was kept");
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) ++non_finite;
  }
  OFFROAD_FUZZ_CHECK(non_finite == r.stats.non_finite_points, "non_finite_points != stored NaN/Inf points");
  OFFROAD_FUZZ_CHECK(r.stats.non_finite_points <= cloud.size(), "more non-finite points than points");
}

}  // namespace offroad_fuzz
