#pragma once
/// \file
/// Reader for ESRI ASCII grids (.asc), e.g. digital elevation models for the simulator's
/// real-terrain worlds.

#include <cstddef>
#include <string>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/io/detail/esri_ascii_parse.hpp"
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
  const detail::EsriAsciiHeader header = detail::read_esri_header(scanner, name);
  EsriAsciiGrid grid;
  grid.nodata_value = header.nodata_value;
  grid.cellsize_m = header.cellsize;
  grid.x_lower_left_m = header.x_centre ? header.x_ll - 0.5 * header.cellsize : header.x_ll;
  grid.y_lower_left_m = header.y_centre ? header.y_ll - 0.5 * header.cellsize : header.y_ll;
  const std::size_t data_bytes =
      header.first_data_line_number != 0 ? size - static_cast<std::size_t>(header.first_data_line.data() - text) : 0;
  grid.nodata_cells = detail::read_esri_values(scanner, header, data_bytes, grid.values, name);
  return grid;
}

/// Reads an ESRI ASCII grid file (see parse_esri_ascii()).
inline EsriAsciiGrid read_esri_ascii(const std::string& path) {
  const auto bytes = detail::read_file_bytes(path);
  return parse_esri_ascii(bytes.data(), bytes.size(), path);
}

}  // namespace offroad
