#pragma once
/// \file
/// Branch-free per-cell select for float/double kernels. GCC does not vectorize a floating-point
/// `c ? a : b` under its default -ftrapping-math (docs/conventions.md, "Hot loops"), but it does vectorize the same
/// select written as integer bit masks, so the per-cell kernels of filters/ and costmap/ use this.

#include <cstdint>
#include <cstring>
#include <type_traits>

/// Non-aliasing pointer qualifier for per-row kernels: with several input and output rows GCC gives
/// up on runtime alias checks and leaves the loop scalar. Supported by GCC, Clang and MSVC.
#define OFFROAD_RESTRICT __restrict

namespace offroad::detail {

template <typename Scalar>
using BitsOf = std::conditional_t<sizeof(Scalar) == 4, std::uint32_t, std::uint64_t>;

/// `condition ? a : b`, without a branch and without a floating-point select.
template <typename Scalar>
inline Scalar bit_select(bool condition, Scalar a, Scalar b) {
  static_assert(std::is_floating_point_v<Scalar> && (sizeof(Scalar) == 4 || sizeof(Scalar) == 8),
                "bit_select is for float and double");
  using Bits = BitsOf<Scalar>;
  Bits ua;
  Bits ub;
  std::memcpy(&ua, &a, sizeof(Scalar));
  std::memcpy(&ub, &b, sizeof(Scalar));
  const Bits mask = Bits(0) - static_cast<Bits>(condition);
  const Bits r = (ua & mask) | (ub & ~mask);
  Scalar out;
  std::memcpy(&out, &r, sizeof(Scalar));
  return out;
}

}  // namespace offroad::detail
