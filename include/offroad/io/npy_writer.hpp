#pragma once
/// \file
/// Writing float32 grids as NumPy .npy files (format version 1.0) and reading them back.
///
/// A file is the 6-byte magic "\x93NUMPY", version bytes 1 0, a little-endian uint16 header
/// length, and an ASCII dict `{'descr': '<f4', 'fortran_order': False, 'shape': (rows, cols), }`
/// padded with spaces and ended by '\n' so that the data starts at a multiple of 64 bytes, then
/// rows * cols little-endian float32 in C (row-major) order: element [iy, ix] (docs/conventions.md).

#include <Eigen/Core>
#include <algorithm>
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/io/file_bytes.hpp"

namespace offroad {

/// The complete .npy v1.0 header (magic through the final '\n') for a C-order array of shape
/// (rows, cols) whose elements numpy describes as `descr` (e.g. "<f4", "<f8"); its length is a
/// multiple of 64.
inline std::string npy_header(std::string_view descr, std::size_t rows, std::size_t cols) {
  std::string dict = "{'descr': '" + std::string(descr) + "', 'fortran_order': False, 'shape': (" +
                     std::to_string(rows) + ", " + std::to_string(cols) + "), }";
  constexpr std::size_t kPreamble = 10;  // magic (6) + version (2) + header length (2)
  const std::size_t unpadded = kPreamble + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  if (dict.size() > 0xffff) throw Error("npy header longer than 65535 bytes (format 1.0 limit)");
  std::string header("\x93NUMPY\x01\x00", 8);
  header += static_cast<char>(dict.size() & 0xff);
  header += static_cast<char>((dict.size() >> 8) & 0xff);
  return header + dict;
}

/// The .npy v1.0 header of a float32 array of shape (rows, cols).
inline std::string npy_header_float32(std::size_t rows, std::size_t cols) { return npy_header("<f4", rows, cols); }

/// Writes rows x cols float32 values from `data` (row-major) to `path` as .npy.
///
/// The bytes go to `path + ".partial"` first, which is renamed over `path` only after a
/// successful close: a failure leaves no partial file behind (and any old `path` untouched).
/// Throws offroad::Error naming the file on any I/O failure.
inline void write_npy(const std::string& path, const float* data, std::size_t rows, std::size_t cols) {
  const std::string temp = path + ".partial";
  const auto fail = [&](const char* what, int error_number) {
    std::remove(temp.c_str());
    return Error(path + ": " + what + ": " + std::strerror(error_number));
  };
  const std::string header = npy_header_float32(rows, cols);
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (file == nullptr) throw fail("cannot create file", errno);
  bool ok = std::fwrite(header.data(), 1, header.size(), file) == header.size();
  // Little-endian bytes regardless of the host, in chunks.
  unsigned char chunk[4096];
  const std::size_t total = rows * cols;
  for (std::size_t i = 0; ok && i < total;) {
    std::size_t used = 0;
    for (; i < total && used + 4 <= sizeof chunk; ++i, used += 4) {
      std::uint32_t bits;
      std::memcpy(&bits, data + i, sizeof bits);
      chunk[used] = static_cast<unsigned char>(bits);
      chunk[used + 1] = static_cast<unsigned char>(bits >> 8);
      chunk[used + 2] = static_cast<unsigned char>(bits >> 16);
      chunk[used + 3] = static_cast<unsigned char>(bits >> 24);
    }
    ok = std::fwrite(chunk, 1, used, file) == used;
  }
  const int write_errno = errno;
  if (std::fclose(file) != 0 && ok) throw fail("cannot finish writing", errno);
  if (!ok) throw fail("cannot write", write_errno);
  if (std::rename(temp.c_str(), path.c_str()) != 0) throw fail("cannot rename the finished file into place", errno);
}

/// Writes any float Eigen array or matrix (e.g. GridArray<float>) as .npy of shape
/// (rows, cols), element [r, c] = a(r, c), whatever the storage order of `a`.
template <typename Derived>
void write_npy(const std::string& path, const Eigen::DenseBase<Derived>& a) {
  static_assert(std::is_same_v<typename Derived::Scalar, float>, "write_npy writes float32 arrays");
  if constexpr (static_cast<bool>(Derived::IsRowMajor) && (Derived::Flags & Eigen::DirectAccessBit) != 0 &&
                Derived::InnerStrideAtCompileTime == 1) {
    if (a.derived().outerStride() == a.cols()) {
      write_npy(path, a.derived().data(), static_cast<std::size_t>(a.rows()), static_cast<std::size_t>(a.cols()));
      return;
    }
  }
  const GridArray<float> copy = a.derived().array();
  write_npy(path, copy.data(), static_cast<std::size_t>(copy.rows()), static_cast<std::size_t>(copy.cols()));
}

/// Parses a 2-D float32 .npy (version 1.0 or 2.0, '<f4', C order) held in memory; `name` is
/// used in error messages. A 1-D shape (n,) gives one row. Throws ParseError (with the byte
/// offset) on anything else. Meant for tests and tools; never reads outside the buffer.
inline GridArray<float> parse_npy_float32(const void* data, std::size_t size, const std::string& name = "<memory>") {
  const auto* bytes = static_cast<const unsigned char*>(data);
  const auto fail = [&](std::size_t offset, const std::string& problem) {
    return ParseError(name, 0, "byte offset " + std::to_string(offset) + ": " + problem);
  };
  if (size < 10 || std::memcmp(bytes, "\x93NUMPY", 6) != 0) throw fail(0, "not a .npy file (bad magic)");
  const unsigned major = bytes[6];
  std::size_t header_len = 0, preamble = 0;
  if (major == 1) {
    header_len = static_cast<std::size_t>(bytes[8]) | (static_cast<std::size_t>(bytes[9]) << 8);
    preamble = 10;
  } else if (major == 2 || major == 3) {
    if (size < 12) throw fail(8, "truncated header length");
    header_len = detail::load_le_u32(bytes + 8);
    preamble = 12;
  } else {
    throw fail(6, "unsupported .npy format version " + std::to_string(major));
  }
  if (header_len > size - preamble) throw fail(preamble, "truncated header");
  const std::string_view dict(reinterpret_cast<const char*>(bytes + preamble), header_len);
  if (dict.empty() || dict.back() != '\n') throw fail(preamble + header_len, "header does not end with a newline");
  const auto value_of = [&](std::string_view key) -> std::string_view {
    const std::size_t k = dict.find(key);
    if (k == std::string_view::npos) throw fail(preamble, "header has no " + std::string(key));
    std::size_t v = dict.find(':', k + key.size());
    if (v == std::string_view::npos) throw fail(preamble + k, "header key without value");
    ++v;
    while (v < dict.size() && dict[v] == ' ') ++v;
    return dict.substr(v);
  };
  const std::string_view descr = value_of("'descr'");
  if (descr.substr(0, 5) != "'<f4'") throw fail(preamble, "dtype is not '<f4' (little-endian float32)");
  if (value_of("'fortran_order'").substr(0, 5) != "False") throw fail(preamble, "fortran_order is not False");
  std::string_view shape = value_of("'shape'");
  if (shape.empty() || shape.front() != '(') throw fail(preamble, "shape is not a tuple");
  shape = shape.substr(1, shape.find(')') == std::string_view::npos ? 0 : shape.find(')') - 1);
  std::vector<std::int64_t> dims;
  for (std::size_t pos = 0; pos < shape.size();) {
    const std::size_t comma = std::min(shape.find(',', pos), shape.size());
    std::string_view item = shape.substr(pos, comma - pos);
    while (!item.empty() && item.front() == ' ') item.remove_prefix(1);
    while (!item.empty() && item.back() == ' ') item.remove_suffix(1);
    if (!item.empty()) {
      std::int64_t d = 0;
      if (!detail::parse_count(item, d) || d > (std::int64_t{1} << 31)) {
        throw fail(preamble, "bad shape entry " + detail::quoted(item));
      }
      dims.push_back(d);
    }
    pos = comma + 1;
  }
  if (dims.size() == 1) dims.insert(dims.begin(), 1);
  if (dims.size() != 2) throw fail(preamble, "shape is not 1-D or 2-D");
  const std::size_t offset = preamble + header_len;
  const auto count = static_cast<std::size_t>(dims[0]) * static_cast<std::size_t>(dims[1]);
  if ((size - offset) / 4 < count || (size - offset) != count * 4) {
    throw fail(offset,
               "data has " + std::to_string(size - offset) + " bytes, shape needs " + std::to_string(count) + " x 4");
  }
  GridArray<float> out(static_cast<Eigen::Index>(dims[0]), static_cast<Eigen::Index>(dims[1]));
  for (std::size_t i = 0; i < count; ++i) out.data()[i] = detail::load_le_f32(bytes + offset + 4 * i);
  return out;
}

/// Reads a 2-D float32 .npy file (see parse_npy_float32()).
inline GridArray<float> read_npy_float32(const std::string& path) {
  const auto bytes = detail::read_file_bytes(path);
  return parse_npy_float32(bytes.data(), bytes.size(), path);
}

}  // namespace offroad
