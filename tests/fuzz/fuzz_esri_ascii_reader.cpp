/// \file
/// libFuzzer target: offroad::parse_esri_ascii on arbitrary bytes. ParseError is the expected
/// outcome for bad input. On success, against an independent reading of the same text (header
/// by strtoll/strtod, values by strtod): the grid has the header's nrows x ncols, the data holds
/// exactly that many values, every cell is the file's value (north row first, flipped) narrowed
/// to float, NaN exactly where the file has NODATA_value or nan, and nodata_cells counts them.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "offroad/core/error.hpp"
#include "offroad/io/esri_ascii_reader.hpp"

namespace {

bool lower_equals(std::string_view a, const char* b) {
  std::size_t i = 0;
  for (; i < a.size() && b[i] != '\0'; ++i) {
    const char c = (a[i] >= 'A' && a[i] <= 'Z') ? static_cast<char>(a[i] - 'A' + 'a') : a[i];
    if (c != b[i]) return false;
  }
  return i == a.size() && b[i] == '\0';
}

// IEEE round-to-nearest, overflowing to +-inf: defined for clang (its float range includes
// +-inf, so -fsanitize=float-cast-overflow does not apply), an independent reference for the
// reader's narrow_to_float.
float expected_float(double v) { return static_cast<float>(v); }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  offroad::EsriAsciiGrid g;
  try {
    g = offroad::parse_esri_ascii(data, size, "fuzz.asc");
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(e.file() == "fuzz.asc", "ParseError does not name the file");
    return 0;
  }
  OFFROAD_FUZZ_CHECK(g.cellsize_m > 0.0 && std::isfinite(g.cellsize_m), "cellsize not positive and finite");
  OFFROAD_FUZZ_CHECK(std::isfinite(g.x_lower_left_m) && std::isfinite(g.y_lower_left_m), "corner not finite");
  OFFROAD_FUZZ_CHECK(std::isfinite(g.nodata_value), "NODATA_value not finite");

  // Independent reading: tokens split at blanks and newlines; the header is every line before
  // the first one whose first token starts like a number or is one (nan, inf).
  std::vector<std::string> tokens;
  std::vector<bool> line_start;
  {
    std::string current;
    bool at_line_start = true;
    for (std::size_t i = 0; i <= size; ++i) {
      const char c = i < size ? static_cast<char>(data[i]) : '\n';
      if (c == '\n' || offroad_fuzz::is_blank(c)) {
        if (!current.empty()) {
          tokens.push_back(current);
          line_start.push_back(at_line_start);
          at_line_start = false;
          current.clear();
        }
        if (c == '\n') at_line_start = true;
      } else {
        current += c;
      }
    }
  }
  long long ncols = -1, nrows = -1;
  double nodata = -9999.0;
  std::size_t t = 0;
  for (; t < tokens.size(); t += 2) {
    const char c = tokens[t].front();
    if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.') break;
    char* end = nullptr;
    std::strtod(tokens[t].c_str(), &end);
    if (end == tokens[t].c_str() + tokens[t].size()) break;  // nan, inf, infinity, nan(...)
    OFFROAD_FUZZ_CHECK(t + 1 < tokens.size() && !line_start[t + 1], "accepted a header keyword without value");
    if (lower_equals(tokens[t], "ncols")) ncols = std::strtoll(tokens[t + 1].c_str(), nullptr, 10);
    if (lower_equals(tokens[t], "nrows")) nrows = std::strtoll(tokens[t + 1].c_str(), nullptr, 10);
    if (lower_equals(tokens[t], "nodata_value")) nodata = std::strtod(tokens[t + 1].c_str(), nullptr);
  }
  OFFROAD_FUZZ_CHECK(ncols >= 1 && nrows >= 1, "accepted without positive ncols and nrows");
  OFFROAD_FUZZ_CHECK(g.values.rows() == nrows && g.values.cols() == ncols, "grid dims != header");
  OFFROAD_FUZZ_CHECK(g.nodata_value == nodata, "nodata_value != header");
  const auto total = static_cast<std::size_t>(ncols * nrows);
  OFFROAD_FUZZ_CHECK(tokens.size() - t == total, "value count != ncols * nrows");

  std::size_t nodata_cells = 0, nan_cells = 0;
  for (std::size_t k = 0; k < total; ++k) {
    const double v = std::strtod(tokens[t + k].c_str(), nullptr);
    const bool is_nodata = v == nodata || std::isnan(v);
    nodata_cells += is_nodata ? 1 : 0;
    const auto iy =
        static_cast<Eigen::Index>(static_cast<std::size_t>(nrows) - 1 - k / static_cast<std::size_t>(ncols));
    const auto ix = static_cast<Eigen::Index>(k % static_cast<std::size_t>(ncols));
    const float stored = g.values(iy, ix);
    nan_cells += std::isnan(stored) ? 1 : 0;
    if (is_nodata) {
      OFFROAD_FUZZ_CHECK(std::isnan(stored), "NODATA cell is not NaN");
    } else {
      OFFROAD_FUZZ_CHECK(stored == expected_float(v), "cell differs from the file's value");
    }
  }
  OFFROAD_FUZZ_CHECK(nodata_cells == g.nodata_cells, "nodata_cells != NODATA values in the file");
  OFFROAD_FUZZ_CHECK(nan_cells == g.nodata_cells, "NaN cells != nodata_cells (NaN only for NODATA)");
  return 0;
}
