#pragma once
/// \file
/// Reader for PCL's PCD point cloud files (version 0.7, tolerant of 0.5/0.6 headers): DATA ascii,
/// binary and binary_compressed (LZF, as PCL writes it); x, y, z in float32 or float64 in any field
/// order, an optional `intensity` field of any numeric type, every other field skipped.

#include <cstddef>
#include <string>

#include "offroad/core/error.hpp"
#include "offroad/io/detail/pcd_compressed.hpp"
#include "offroad/io/detail/pcd_data.hpp"
#include "offroad/io/detail/pcd_header.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/point_cloud.hpp"

namespace offroad {

/// Parses a PCD file held in memory; `name` is used in error messages.
///
/// Returns the x, y, z (and `intensity` when present, else 0) of every point, dropping and
/// counting all-zero points and keeping (and counting) NaN/Inf ones, which organised clouds use
/// for "no return". VIEWPOINT is checked but not applied: points are returned as stored.
/// Throws ParseError naming `name` and the line (header, ascii data) or byte offset (binary
/// data) for: an empty buffer, a header without DATA, unknown or repeated keywords, FIELDS /
/// SIZE / TYPE / COUNT that disagree, missing or non-float x/y/z, WIDTH * HEIGHT != POINTS,
/// bad numbers, lines with the wrong number of values, too few or too many points, truncated
/// binary data; for binary_compressed, a cut size header, a compressed size beyond the file, an
/// uncompressed size other than POINTS x the point size, and corrupt LZF (truncated, a back
/// reference before the start, output past the declared size, output short of it). Bytes after
/// the binary records or the compressed block are ignored. Never reads outside [data, data + size).
inline PointCloudRead parse_pcd(const void* data, std::size_t size, const std::string& name = "<memory>") {
  if (size == 0) throw ParseError(name, 0, "empty file: no PCD header");
  detail::LineScanner scanner(static_cast<const char*>(data), size);
  detail::PcdHeader header = detail::read_pcd_header(scanner, name);
  const detail::PcdLayout layout = detail::pcd_layout(header, name);
  if (header.data_kind == "binary") return detail::read_pcd_binary(data, size, scanner.offset(), layout, name);
  if (header.data_kind == "binary_compressed") {
    return detail::read_pcd_binary_compressed(data, size, scanner.offset(), layout, name);
  }
  return detail::read_pcd_ascii(scanner, size, scanner.offset(), layout, name);
}

/// Reads a PCD file; throws ParseError naming the file (see parse_pcd()).
inline PointCloudRead read_pcd(const std::string& path) {
  const auto bytes = detail::read_file_bytes(path);
  return parse_pcd(bytes.data(), bytes.size(), path);
}

}  // namespace offroad
