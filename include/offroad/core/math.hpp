#pragma once
/// \file
/// Small numeric helpers shared by every layer.

#include <cmath>
#include <cstdint>
#include <type_traits>

namespace offroad {

template <typename Scalar>
inline constexpr Scalar kPi = Scalar(3.141592653589793238462643383279502884L);

/// Wraps an angle to [-pi, pi).
template <typename Scalar>
inline Scalar wrap_angle(Scalar angle) {
  static_assert(std::is_floating_point_v<Scalar>, "wrap_angle needs a floating-point angle");
  const Scalar two_pi = Scalar(2) * kPi<Scalar>;
  Scalar wrapped = std::fmod(angle + kPi<Scalar>, two_pi);
  if (wrapped < Scalar(0)) wrapped += two_pi;
  return wrapped - kPi<Scalar>;
}

template <typename Scalar>
inline constexpr Scalar deg_to_rad(Scalar degrees) {
  return degrees * kPi<Scalar> / Scalar(180);
}

template <typename Scalar>
inline constexpr Scalar square(Scalar value) {
  return value * value;
}

/// floor(value) as an integer without calling std::floor: on the default x86-64 target (SSE2)
/// std::floor is a library call that costs 1.3-4x more in per-point loops. Valid for |value| well
/// inside the int range; callers reject absurd coordinates first.
template <typename Int = std::int32_t, typename Scalar>
inline Int floor_to_int(Scalar value) {
  const Int truncated = static_cast<Int>(value);
  return truncated - static_cast<Int>(value < static_cast<Scalar>(truncated));
}

/// Mathematical modulo: the result is in [0, modulus) for any sign of value.
template <typename Int>
inline constexpr Int positive_mod(Int value, Int modulus) {
  const Int r = value % modulus;
  return r < 0 ? r + modulus : r;
}

}  // namespace offroad
