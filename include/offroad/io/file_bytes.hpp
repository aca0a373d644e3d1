#pragma once
/// \file
/// Reading a whole file into memory and the small bounded text scanner shared by the readers.
/// Every parser works on a (pointer, size) buffer and never reads past it, so the same code
/// serves files and fuzzers.

#include <cerrno>
#include <charconv>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "offroad/core/error.hpp"

namespace offroad::detail {

/// The whole content of `path`. Throws ParseError naming the file when it cannot be opened or
/// read (missing file, a directory, an I/O error).
inline std::vector<unsigned char> read_file_bytes(const std::string& path) {
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) throw ParseError(path, 0, std::string("cannot open file: ") + std::strerror(errno));
  std::vector<unsigned char> bytes;
  unsigned char chunk[1 << 16];
  for (;;) {
    const std::size_t got = std::fread(chunk, 1, sizeof chunk, file);
    bytes.insert(bytes.end(), chunk, chunk + got);
    if (got < sizeof chunk) break;
  }
  const bool failed = std::ferror(file) != 0;
  const int error_number = errno;
  std::fclose(file);
  if (failed) throw ParseError(path, 0, std::string("cannot read file: ") + std::strerror(error_number));
  return bytes;
}

/// Splits a buffer into lines ('\n' separated; a trailing '\r' is removed so CRLF files work).
class LineScanner {
 public:
  LineScanner(const char* data, std::size_t size) : data_(data), size_(size) {}

  /// The next line without its terminator; false at the end of the buffer.
  bool next(std::string_view& line) {
    if (pos_ >= size_) return false;
    const char* begin = data_ + pos_;
    const void* newline = std::memchr(begin, '\n', size_ - pos_);
    std::size_t length =
        newline != nullptr ? static_cast<std::size_t>(static_cast<const char*>(newline) - begin) : size_ - pos_;
    pos_ += length + (newline != nullptr ? 1 : 0);
    if (length > 0 && begin[length - 1] == '\r') --length;
    line = std::string_view(begin, length);
    ++line_number_;
    return true;
  }
  /// 1-based number of the line last returned by next().
  long line_number() const { return line_number_; }
  /// Byte offset of the first byte after the line last returned (where binary data starts).
  std::size_t offset() const { return pos_; }

 private:
  const char* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
  long line_number_ = 0;
};

inline bool is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

/// Splits `line` at runs of blanks into `tokens` (cleared first).
inline void split_blanks(std::string_view line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
}

/// The next blank-separated token of `line` starting at `pos` (advanced); empty at the end.
inline std::string_view next_token(std::string_view line, std::size_t& pos) {
  while (pos < line.size() && is_space(line[pos])) ++pos;
  const std::size_t start = pos;
  while (pos < line.size() && !is_space(line[pos])) ++pos;
  return line.substr(start, pos - start);
}

/// Parses the whole token as a decimal floating-point number (locale independent; "nan" and
/// "inf" accepted, a leading '+' too). False for anything else.
inline bool parse_double(std::string_view token, double& value) {
  if (!token.empty() && token.front() == '+') {
    token.remove_prefix(1);
    // from_chars takes a '-': "+-5" must not pass as -5.
    if (!token.empty() && (token.front() == '+' || token.front() == '-')) return false;
  }
  if (token.empty()) return false;
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  if (result.ec == std::errc::result_out_of_range) {
    // Overflow to +-inf and underflow to 0, as strtod does; the value is still a number.
    // Tell overflow from underflow by the sign of the written exponent.
    const bool negative = token.front() == '-';
    const auto e = token.find_first_of("eE");
    const bool tiny = e != std::string_view::npos && e + 1 < token.size() && token[e + 1] == '-';
    const double magnitude = tiny ? 0.0 : std::numeric_limits<double>::infinity();
    value = negative ? -magnitude : magnitude;
    return result.ptr == end;
  }
  return result.ec == std::errc() && result.ptr == end;
}

/// Parses the whole token as a non-negative decimal integer that fits in int64.
inline bool parse_count(std::string_view token, std::int64_t& value) {
  if (!token.empty() && token.front() == '+') token.remove_prefix(1);
  if (!token.empty() && token.front() == '-') return false;  // "-0" and "+-0" are not counts
  const char* end = token.data() + token.size();
  const auto result = std::from_chars(token.data(), end, value);
  return !token.empty() && result.ec == std::errc() && result.ptr == end && value >= 0;
}

/// Case-insensitive ASCII comparison.
inline bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const auto lower = [](char c) { return (c >= 'A' && c <= 'Z') ? static_cast<char>(c - 'A' + 'a') : c; };
    if (lower(a[i]) != lower(b[i])) return false;
  }
  return true;
}

/// A token quoted for an error message, cut to a readable length.
inline std::string quoted(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (std::size_t i = 0; i < token.size() && i < kMax; ++i) {
    const char c = token[i];
    out += (c >= 32 && c < 127) ? c : '?';
  }
  if (token.size() > kMax) out += "...";
  return out + "'";
}

/// A double narrowed to float with IEEE round-to-nearest and no undefined behaviour: values
/// that round to +-FLT_MAX give +-FLT_MAX (so "3.40282347e+38", FLT_MAX printed with 9 digits,
/// reads back as FLT_MAX, not inf), only those at or beyond FLT_MAX + half an ulp become +-inf.
inline float narrow_to_float(double value) {
  constexpr double kMax = static_cast<double>(std::numeric_limits<float>::max());
  constexpr double kHalfUlp = kMax / 16777215.0 / 2.0;  // FLT_MAX = (2^24 - 1) ulp; exact in double
  constexpr double kOverflow = kMax + kHalfUlp;         // 2^128 - 2^103: the first value rounding to inf
  constexpr float kInf = std::numeric_limits<float>::infinity();
  if (value >= kOverflow) return kInf;
  if (value <= -kOverflow) return -kInf;
  if (value > kMax) return std::numeric_limits<float>::max();
  if (value < -kMax) return -std::numeric_limits<float>::max();
  return static_cast<float>(value);
}

/// Little-endian loads from a byte buffer, independent of the host byte order and alignment.
inline std::uint32_t load_le_u32(const unsigned char* p) {
  return static_cast<std::uint32_t>(p[0]) | (static_cast<std::uint32_t>(p[1]) << 8) |
         (static_cast<std::uint32_t>(p[2]) << 16) | (static_cast<std::uint32_t>(p[3]) << 24);
}
inline std::uint64_t load_le_u64(const unsigned char* p) {
  return static_cast<std::uint64_t>(load_le_u32(p)) | (static_cast<std::uint64_t>(load_le_u32(p + 4)) << 32);
}
inline float load_le_f32(const unsigned char* p) {
  const std::uint32_t bits = load_le_u32(p);
  float value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}
inline double load_le_f64(const unsigned char* p) {
  const std::uint64_t bits = load_le_u64(p);
  double value;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

}  // namespace offroad::detail
