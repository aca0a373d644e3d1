#pragma once
/// \file
/// Reader for ESRI ASCII grids (.asc), e.g. digital elevation models for the simulator's
/// real-terrain worlds.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/io/file_bytes.hpp"

namespace offroad {

/// An ESRI ASCII grid in offroad's convention: `values(iy, ix)` with row iy = 0 the
/// SOUTHERNMOST row (+y north), so cell (ix, iy) covers world
/// [xll + ix * cellsize, xll + (ix + 1) * cellsize) x [yll + iy * cellsize, yll + (iy + 1) * cellsize).
struct EsriAsciiGrid {
  /// nrows x ncols values; NODATA cells are NaN.
  GridArray<float> values;
  /// World position of the lower-left corner of cell (0, 0) (converted from xllcenter /
  /// yllcenter when the file gives centres).
  double x_lower_left_m = 0.0;
  double y_lower_left_m = 0.0;
  double cellsize_m = 1.0;
  /// The file's NODATA_value (ESRI's default -9999 when the header has none).
  double nodata_value = -9999.0;
  /// Cells that held NODATA_value (now NaN).
  std::size_t nodata_cells = 0;
};

/// Parses an ESRI ASCII grid held in memory; `name` is used in error messages.
///
/// Header keywords (case-insensitive, any order, one per line): ncols, nrows, xllcorner or
/// xllcenter, yllcorner or yllcenter, cellsize, optional NODATA_value; then nrows * ncols
/// blank-separated numbers, first row northernmost (lines may wrap). Throws ParseError naming
/// `name` and the line for a missing/repeated/unknown keyword, non-positive sizes, a bad number,
/// too few or too many values. Never reads outside [data, data + size).
inline EsriAsciiGrid parse_esri_ascii(const void* data, std::size_t size, const std::string& name = "<memory>") {
  const char* text = static_cast<const char*>(data);
  if (size == 0) throw ParseError(name, 0, "empty file: no ESRI ASCII grid header");
  detail::LineScanner scanner(text, size);
  std::string_view line;
  std::int64_t ncols = -1, nrows = -1;
  double x_ll = 0.0, y_ll = 0.0, cellsize = 0.0;
  bool x_centre = false, y_centre = false;
  long seen_x = 0, seen_y = 0, seen_cellsize = 0, seen_nodata = 0;
  EsriAsciiGrid grid;
  const auto fail = [&](long where, const std::string& problem) { return ParseError(name, where, problem); };

  // Header: lines whose first token is a keyword; the first line starting with a number begins
  // the data.
  std::string_view first_data_line;
  long first_data_line_number = 0;
  while (scanner.next(line)) {
    std::size_t pos = 0;
    const std::string_view key = detail::next_token(line, pos);
    if (key.empty()) continue;
    const long here = scanner.line_number();
    const char c = key.front();
    double first_value = 0.0;
    // "nan" and "inf" are values too (NaN cells count as NODATA), not unknown keywords.
    if ((c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || detail::parse_double(key, first_value)) {
      first_data_line = line;
      first_data_line_number = here;
      break;
    }
    const std::string_view value_token = detail::next_token(line, pos);
    if (value_token.empty()) throw fail(here, "header keyword " + detail::quoted(key) + " has no value");
    if (!detail::next_token(line, pos).empty()) throw fail(here, "header line has more than one value");
    double value = 0.0;
    if (!detail::parse_double(value_token, value) || !std::isfinite(value)) {
      throw fail(here, "header value " + detail::quoted(value_token) + " is not a finite number");
    }
    const auto once = [&](long& slot) {
      if (slot != 0) throw fail(here, "header keyword " + detail::quoted(key) + " repeated");
      slot = here;
    };
    const auto as_size = [&]() {
      std::int64_t n = 0;
      if (!detail::parse_count(value_token, n) || n < 1 || n > (1 << 20)) {
        throw fail(here,
                   detail::quoted(key) + " must be a positive integer up to 2^20, got " + detail::quoted(value_token));
      }
      return n;
    };
    if (detail::iequals(key, "ncols")) {
      if (ncols >= 0) throw fail(here, "header keyword 'ncols' repeated");
      ncols = as_size();
    } else if (detail::iequals(key, "nrows")) {
      if (nrows >= 0) throw fail(here, "header keyword 'nrows' repeated");
      nrows = as_size();
    } else if (detail::iequals(key, "xllcorner") || detail::iequals(key, "xllcenter")) {
      once(seen_x);
      x_ll = value;
      x_centre = detail::iequals(key, "xllcenter");
    } else if (detail::iequals(key, "yllcorner") || detail::iequals(key, "yllcenter")) {
      once(seen_y);
      y_ll = value;
      y_centre = detail::iequals(key, "yllcenter");
    } else if (detail::iequals(key, "cellsize")) {
      once(seen_cellsize);
      if (!(value > 0.0)) throw fail(here, "cellsize must be positive");
      cellsize = value;
    } else if (detail::iequals(key, "NODATA_value")) {
      once(seen_nodata);
      grid.nodata_value = value;
    } else {
      throw fail(here, "unknown ESRI ASCII header keyword " + detail::quoted(key));
    }
  }
  const long header_end = first_data_line_number != 0 ? first_data_line_number : scanner.line_number() + 1;
  if (ncols < 0) throw fail(header_end, "the header has no ncols");
  if (nrows < 0) throw fail(header_end, "the header has no nrows");
  if (seen_x == 0) throw fail(header_end, "the header has no xllcorner or xllcenter");
  if (seen_y == 0) throw fail(header_end, "the header has no yllcorner or yllcenter");
  if (seen_cellsize == 0) throw fail(header_end, "the header has no cellsize");
  if (ncols * nrows > (std::int64_t{1} << 26)) throw fail(header_end, "grid larger than 2^26 cells");
  grid.cellsize_m = cellsize;
  grid.x_lower_left_m = x_centre ? x_ll - 0.5 * cellsize : x_ll;
  grid.y_lower_left_m = y_centre ? y_ll - 0.5 * cellsize : y_ll;

  // Data: file row r (0 = north) goes to grid row nrows - 1 - r.
  const auto total = static_cast<std::size_t>(ncols * nrows);
  const auto cols = static_cast<std::size_t>(ncols);
  // Each value takes at least one byte and a separator: a header declaring more values than the
  // data bytes can hold is truncated, and must not make us allocate up to 2^26 cells. Such a grid
  // is still scanned (not stored) so the error names the same line and count as any truncation.
  const std::size_t data_bytes =
      first_data_line_number != 0 ? size - static_cast<std::size_t>(first_data_line.data() - text) : 0;
  const bool store = total <= (data_bytes + 1) / 2;
  if (store) grid.values.resize(static_cast<Eigen::Index>(nrows), static_cast<Eigen::Index>(ncols));
  std::size_t read = 0;
  long here = first_data_line_number;
  line = first_data_line;
  for (bool have = first_data_line_number != 0; have; have = scanner.next(line), here = scanner.line_number()) {
    std::size_t pos = 0;
    for (std::string_view token = detail::next_token(line, pos); !token.empty();
         token = detail::next_token(line, pos)) {
      if (read == total) {
        throw fail(here, "more values than ncols * nrows = " + std::to_string(total));
      }
      double value = 0.0;
      if (!detail::parse_double(token, value)) throw fail(here, "value " + detail::quoted(token) + " is not a number");
      const std::size_t file_row = read / cols;
      const std::size_t col = read % cols;
      float stored = std::numeric_limits<float>::quiet_NaN();
      if (value == grid.nodata_value || std::isnan(value)) {
        ++grid.nodata_cells;
      } else {
        stored = detail::narrow_to_float(value);
      }
      if (store) {
        grid.values(static_cast<Eigen::Index>(static_cast<std::size_t>(nrows) - 1 - file_row),
                    static_cast<Eigen::Index>(col)) = stored;
      }
      ++read;
    }
  }
  if (read != total) {
    throw fail(scanner.line_number() + 1, "truncated grid: ncols * nrows = " + std::to_string(total) +
                                              " values declared, only " + std::to_string(read) + " found");
  }
  return grid;
}

/// Reads an ESRI ASCII grid file (see parse_esri_ascii()).
inline EsriAsciiGrid read_esri_ascii(const std::string& path) {
  const auto bytes = detail::read_file_bytes(path);
  return parse_esri_ascii(bytes.data(), bytes.size(), path);
}

}  // namespace offroad
