#pragma once
// float64 .npy output of the C++ reference programs (tests/python/pyref_<part>.cpp): doubles keep
// every bit the pytest compares. The header is the library's (io/npy_writer.hpp); the values are
// written as the host holds them, little-endian on every machine these tests run on.

#include <cstddef>
#include <fstream>
#include <string>

#include "offroad/core/error.hpp"
#include "offroad/io/npy_writer.hpp"

namespace offroad::pyref {

/// Writes rows x cols doubles from `data` (row-major) to `path` as a '<f8' .npy.
inline void write_npy_float64(const std::string& path, const double* data, std::size_t rows, std::size_t cols) {
  const std::string header = npy_header("<f8", rows, cols);
  std::ofstream out(path, std::ios::binary);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(rows * cols * sizeof(double)));
  if (!out) throw Error(path + ": cannot write");
}

}  // namespace offroad::pyref
