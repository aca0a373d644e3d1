#pragma once
/// \file
/// Structured input for the fuzz targets that are not file readers: reads numbers from the fuzzer's
/// bytes so that one byte choice steers a value towards the awkward cases (NaN, ±Inf, zero, huge,
/// denormal) that random bits almost never hit, while raw bits stay reachable. Past the end of the
/// input every read returns 0, so any prefix of an input is an input.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

namespace offroad_fuzz {

class FuzzInput {
 public:
  FuzzInput(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  bool empty() const { return pos_ >= size_; }
  std::size_t remaining() const { return pos_ < size_ ? size_ - pos_ : 0; }

  std::uint8_t u8() { return pos_ < size_ ? data_[pos_++] : 0; }
  std::uint16_t u16() { return static_cast<std::uint16_t>(u8() | (u8() << 8)); }
  std::uint32_t u32() { return static_cast<std::uint32_t>(u16()) | (static_cast<std::uint32_t>(u16()) << 16); }
  std::uint64_t u64() { return static_cast<std::uint64_t>(u32()) | (static_cast<std::uint64_t>(u32()) << 32); }
  bool flag() { return (u8() & 1u) != 0; }

  /// An integer in [lo, hi] (hi - lo < 2^16).
  int range(int lo, int hi) {
    const unsigned span = static_cast<unsigned>(hi - lo) + 1u;
    return lo + static_cast<int>((span <= 256u ? u8() : u16()) % span);
  }

  /// One of the awkward values, by index.
  static double special(std::uint8_t k) {
    constexpr double kInf = std::numeric_limits<double>::infinity();
    const double table[16] = {std::numeric_limits<double>::quiet_NaN(),
                              kInf,
                              -kInf,
                              0.0,
                              -0.0,
                              1e6,
                              -1e6,
                              1e9,
                              -1e30,
                              1e30,
                              static_cast<double>(std::numeric_limits<float>::max()),
                              -static_cast<double>(std::numeric_limits<float>::max()),
                              static_cast<double>(std::numeric_limits<float>::denorm_min()),
                              1e300,
                              -std::numeric_limits<double>::max(),
                              std::numeric_limits<double>::min()};
    return table[k & 15u];
  }

  /// A double: mostly small "ordinary" values of the given scale, sometimes an awkward value or
  /// raw bits (any double at all).
  double real(double scale) {
    const std::uint8_t mode = u8();
    if (mode < 16) return special(mode);
    if (mode < 20) {
      const std::uint64_t bits = u64();
      double v;
      std::memcpy(&v, &bits, sizeof v);
      return v;
    }
    // A signed 16-bit fraction of `scale`: fine steps, both signs, exact zero reachable.
    return static_cast<double>(static_cast<std::int16_t>(u16())) / 32768.0 * scale;
  }

  /// As real(), for floats (raw bits are 32-bit).
  float real_f(double scale) {
    const std::uint8_t mode = u8();
    if (mode < 16) return static_cast<float>(special(mode));
    if (mode < 20) {
      const std::uint32_t bits = u32();
      float v;
      std::memcpy(&v, &bits, sizeof v);
      return v;
    }
    return static_cast<float>(static_cast<double>(static_cast<std::int16_t>(u16())) / 32768.0 * scale);
  }

 private:
  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

}  // namespace offroad_fuzz
