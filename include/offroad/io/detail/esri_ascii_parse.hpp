#pragma once
/// \file
/// The steps of parse_esri_ascii(): the header, one keyword per line, its check, and the values.
/// Every error is a ParseError at the line it concerns.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/io/file_bytes.hpp"

namespace offroad::detail {

/// The header as read, and where the data begins.
struct EsriAsciiHeader {
  std::int64_t ncols = -1, nrows = -1;  // -1 = not given
  double x_ll = 0.0, y_ll = 0.0, cellsize = 0.0;
  bool x_centre = false, y_centre = false;                          // xllcenter / yllcenter given
  long seen_x = 0, seen_y = 0, seen_cellsize = 0, seen_nodata = 0;  // line of the keyword; 0 = absent
  double nodata_value = -9999.0;                                    // ESRI's default
  std::string_view first_data_line;
  long first_data_line_number = 0;  // 0 = the file has no data line
  long end_line = 0;                // first data line, or one past the last: where missing keywords are reported
};

/// True when a line's first token is a value, not a keyword: "nan" and "inf" are values too (NaN
/// cells count as NODATA), not unknown keywords.
inline bool is_esri_value(std::string_view token) {
  const char c = token.front();
  double value = 0.0;
  return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || parse_double(token, value);
}

/// Applies `key value` (value already checked to be finite) from line `here` to `h`.
inline void read_esri_keyword(EsriAsciiHeader& h, std::string_view key, std::string_view value_token, double value,
                              long here, const std::string& file) {
  const auto fail = [&](const std::string& problem) { return ParseError(file, here, problem); };
  const auto once = [&](long& slot) {
    if (slot != 0) throw fail("header keyword " + quoted(key) + " repeated");
    slot = here;
  };
  const auto as_size = [&]() {
    std::int64_t n = 0;
    if (!parse_count(value_token, n) || n < 1 || n > (1 << 20)) {
      throw fail(quoted(key) + " must be a positive integer up to 2^20, got " + quoted(value_token));
    }
    return n;
  };
  if (iequals(key, "ncols")) {
    if (h.ncols >= 0) throw fail("header keyword 'ncols' repeated");
    h.ncols = as_size();
  } else if (iequals(key, "nrows")) {
    if (h.nrows >= 0) throw fail("header keyword 'nrows' repeated");
    h.nrows = as_size();
  } else if (iequals(key, "xllcorner") || iequals(key, "xllcenter")) {
    once(h.seen_x);
    h.x_ll = value;
    h.x_centre = iequals(key, "xllcenter");
  } else if (iequals(key, "yllcorner") || iequals(key, "yllcenter")) {
    once(h.seen_y);
    h.y_ll = value;
    h.y_centre = iequals(key, "yllcenter");
  } else if (iequals(key, "cellsize")) {
    once(h.seen_cellsize);
    if (!(value > 0.0)) throw fail("cellsize must be positive");
    h.cellsize = value;
  } else if (iequals(key, "NODATA_value")) {
    once(h.seen_nodata);
    h.nodata_value = value;
  } else {
    throw fail("unknown ESRI ASCII header keyword " + quoted(key));
  }
}

/// Reads header lines (`keyword value`) up to the first line that starts with a value, which is
/// kept in `first_data_line`, then checks that every required keyword was given.
inline EsriAsciiHeader read_esri_header(LineScanner& scanner, const std::string& file) {
  EsriAsciiHeader h;
  std::string_view line;
  while (scanner.next(line)) {
    std::size_t pos = 0;
    const std::string_view key = next_token(line, pos);
    if (key.empty()) continue;
    const long here = scanner.line_number();
    if (is_esri_value(key)) {
      h.first_data_line = line;
      h.first_data_line_number = here;
      break;
    }
    const std::string_view value_token = next_token(line, pos);
    if (value_token.empty()) throw ParseError(file, here, "header keyword " + quoted(key) + " has no value");
    if (!next_token(line, pos).empty()) throw ParseError(file, here, "header line has more than one value");
    double value = 0.0;
    if (!parse_double(value_token, value) || !std::isfinite(value)) {
      throw ParseError(file, here, "header value " + quoted(value_token) + " is not a finite number");
    }
    read_esri_keyword(h, key, value_token, value, here, file);
  }
  h.end_line = h.first_data_line_number != 0 ? h.first_data_line_number : scanner.line_number() + 1;
  const auto require = [&](bool given, const char* what) {
    if (!given) throw ParseError(file, h.end_line, std::string("the header has no ") + what);
  };
  require(h.ncols >= 0, "ncols");
  require(h.nrows >= 0, "nrows");
  require(h.seen_x != 0, "xllcorner or xllcenter");
  require(h.seen_y != 0, "yllcorner or yllcenter");
  require(h.seen_cellsize != 0, "cellsize");
  if (h.ncols * h.nrows > (std::int64_t{1} << 26)) throw ParseError(file, h.end_line, "grid larger than 2^26 cells");
  return h;
}

/// Reads exactly ncols * nrows values from `first_data_line` on into `values` (resized here),
/// file row r (0 = north) into grid row nrows - 1 - r; NODATA and NaN cells become NaN. Returns
/// the number of such cells. `data_bytes` (from the first data line to the end) bounds the
/// allocation: each value takes at least one byte and a separator, so a header declaring more
/// values than that is truncated and must not make us allocate up to 2^26 cells. Such a grid is
/// still scanned (not stored), so the error names the same line and count as any truncation.
inline std::size_t read_esri_values(LineScanner& scanner, const EsriAsciiHeader& h, std::size_t data_bytes,
                                    GridArray<float>& values, const std::string& file) {
  const auto total = static_cast<std::size_t>(h.ncols * h.nrows);
  const auto cols = static_cast<std::size_t>(h.ncols);
  const auto rows = static_cast<std::size_t>(h.nrows);
  const double nodata_value = h.nodata_value;
  std::size_t nodata_cells = 0;
  const bool store = total <= (data_bytes + 1) / 2;
  if (store) values.resize(static_cast<Eigen::Index>(h.nrows), static_cast<Eigen::Index>(h.ncols));
  std::size_t read = 0;
  long here = h.first_data_line_number;
  std::string_view line = h.first_data_line;
  for (bool have = h.first_data_line_number != 0; have; have = scanner.next(line), here = scanner.line_number()) {
    std::size_t pos = 0;
    for (std::string_view token = next_token(line, pos); !token.empty(); token = next_token(line, pos)) {
      if (read == total) throw ParseError(file, here, "more values than ncols * nrows = " + std::to_string(total));
      double value = 0.0;
      if (!parse_double(token, value)) throw ParseError(file, here, "value " + quoted(token) + " is not a number");
      const std::size_t file_row = read / cols;
      const std::size_t col = read % cols;
      float stored = std::numeric_limits<float>::quiet_NaN();
      if (value == nodata_value || std::isnan(value)) {
        ++nodata_cells;
      } else {
        stored = narrow_to_float(value);
      }
      if (store) {
        values(static_cast<Eigen::Index>(rows - 1 - file_row), static_cast<Eigen::Index>(col)) = stored;
      }
      ++read;
    }
  }
  if (read != total) {
    throw ParseError(file, scanner.line_number() + 1,
                     "truncated grid: ncols * nrows = " + std::to_string(total) + " values declared, only " +
                         std::to_string(read) + " found");
  }
  return nodata_cells;
}

}  // namespace offroad::detail
