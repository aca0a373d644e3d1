/// \file
/// libFuzzer target: offroad::parse_npy_float32 on arbitrary bytes. ParseError is the expected
/// outcome for bad input. On success: the shape is the header's (read here independently), the
/// data is exactly the 4 * rows * cols bytes after the header, bit for bit, and the array
/// survives a round trip through offroad's own header writer.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "offroad/core/error.hpp"
#include "offroad/io/npy_writer.hpp"

namespace {

// The shape tuple's numbers, read with strtoull from the digit runs between '(' and ')'.
std::vector<unsigned long long> shape_numbers(std::string_view dict) {
  std::vector<unsigned long long> out;
  const std::size_t key = dict.find("'shape'");
  if (key == std::string_view::npos) return out;
  const std::size_t colon = dict.find(':', key);
  const std::size_t open = dict.find('(', colon);
  const std::size_t close = dict.find(')', open);
  if (open == std::string_view::npos) return out;
  const std::string inside(dict.substr(open + 1, close == std::string_view::npos ? 0 : close - open - 1));
  for (std::size_t i = 0; i < inside.size();) {
    if (inside[i] >= '0' && inside[i] <= '9') {
      char* end = nullptr;
      out.push_back(std::strtoull(inside.c_str() + i, &end, 10));
      i = static_cast<std::size_t>(end - inside.c_str());
    } else {
      ++i;
    }
  }
  return out;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  offroad::GridArray<float> a;
  try {
    a = offroad::parse_npy_float32(data, size, "fuzz.npy");
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(e.file() == "fuzz.npy", "ParseError does not name the file");
    return 0;
  }
  OFFROAD_FUZZ_CHECK(size >= 10 && std::memcmp(data, "\x93NUMPY", 6) == 0, "accepted without the magic");
  const unsigned major = data[6];
  OFFROAD_FUZZ_CHECK(major >= 1 && major <= 3, "accepted an unknown version");
  const std::size_t preamble = major == 1 ? 10 : 12;
  OFFROAD_FUZZ_CHECK(size >= preamble, "accepted a truncated preamble");
  std::size_t header_len = std::size_t{data[8]} | (std::size_t{data[9]} << 8);
  if (major != 1) header_len |= (std::size_t{data[10]} << 16) | (std::size_t{data[11]} << 24);
  OFFROAD_FUZZ_CHECK(header_len <= size - preamble, "accepted a truncated header");
  const std::string_view dict(reinterpret_cast<const char*>(data) + preamble, header_len);
  OFFROAD_FUZZ_CHECK(dict.find("'<f4'") != std::string_view::npos, "accepted without '<f4'");
  OFFROAD_FUZZ_CHECK(dict.find("False") != std::string_view::npos, "accepted without fortran_order False");

  const auto dims = shape_numbers(dict);
  OFFROAD_FUZZ_CHECK(dims.size() == 1 || dims.size() == 2, "accepted a shape that is not 1-D or 2-D");
  const unsigned long long rows = dims.size() == 1 ? 1 : dims[0];
  const unsigned long long cols = dims.back();
  OFFROAD_FUZZ_CHECK(static_cast<unsigned long long>(a.rows()) == rows, "rows != the header's shape");
  OFFROAD_FUZZ_CHECK(static_cast<unsigned long long>(a.cols()) == cols, "cols != the header's shape");

  const std::size_t bytes = 4 * static_cast<std::size_t>(a.size());
  const std::size_t offset = preamble + header_len;
  OFFROAD_FUZZ_CHECK(size - offset == bytes, "data size != 4 * rows * cols");
  OFFROAD_FUZZ_CHECK(bytes == 0 || std::memcmp(a.data(), data + offset, bytes) == 0, "values differ from the data");

  // Round trip through the writer's header.
  std::string file =
      offroad::npy_header_float32(static_cast<std::size_t>(a.rows()), static_cast<std::size_t>(a.cols()));
  file.append(reinterpret_cast<const char*>(data) + offset, bytes);
  offroad::GridArray<float> b;
  try {
    b = offroad::parse_npy_float32(file.data(), file.size(), "roundtrip.npy");
  } catch (const offroad::ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    OFFROAD_FUZZ_CHECK(false, "round trip rejected");
  }
  OFFROAD_FUZZ_CHECK(b.rows() == a.rows() && b.cols() == a.cols(), "round trip changed the shape");
  OFFROAD_FUZZ_CHECK(bytes == 0 || std::memcmp(a.data(), b.data(), bytes) == 0, "round trip changed a value");
  return 0;
}
