#pragma once
/// \file
/// Reader for KITTI / SemanticKITTI-layout scans (.bin): little-endian float32 x, y, z,
/// intensity per point, no header, N = file size / 16.

#include <cstddef>
#include <string>

#include "offroad/core/error.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/point_cloud.hpp"

namespace offroad {

/// Parses a KITTI-layout scan held in memory; `name` is used in error messages.
///
/// All-zero points (x = y = z = 0, any intensity) mean "no return" and are dropped and counted;
/// points with NaN/Inf are kept and counted (the mapper skips them). An empty buffer or a size
/// that is not a multiple of 16 throws ParseError naming `name`, the incomplete record (1-based)
/// and its byte offset. Never reads outside [data, data + size).
inline PointCloudRead parse_kitti_scan(const void* data, std::size_t size, const std::string& name = "<memory>") {
  constexpr std::size_t kRecordBytes = 16;
  if (size == 0) throw ParseError(name, 0, "empty file: a KITTI scan needs 16 bytes per point");
  if (size % kRecordBytes != 0) {
    const std::size_t complete = size / kRecordBytes;
    throw ParseError(name, static_cast<long>(complete + 1),
                     "truncated KITTI scan: " + std::to_string(size) + " bytes is not a multiple of 16; record " +
                         std::to_string(complete + 1) + " at byte offset " + std::to_string(complete * kRecordBytes) +
                         " has only " + std::to_string(size % kRecordBytes) + " of 16 bytes");
  }
  const auto* bytes = static_cast<const unsigned char*>(data);
  const std::size_t records = size / kRecordBytes;
  PointCloudRead out;
  detail::PointAppender append(out, records);
  for (std::size_t i = 0; i < records; ++i) {
    const unsigned char* p = bytes + i * kRecordBytes;
    append.add(detail::load_le_f32(p), detail::load_le_f32(p + 4), detail::load_le_f32(p + 8),
               detail::load_le_f32(p + 12));
  }
  append.finish();
  return out;
}

/// Reads a KITTI-layout scan file. Throws ParseError naming the file when it is missing,
/// unreadable, empty or truncated (see parse_kitti_scan()).
inline PointCloudRead read_kitti_scan(const std::string& path) {
  const auto bytes = detail::read_file_bytes(path);
  return parse_kitti_scan(bytes.data(), bytes.size(), path);
}

}  // namespace offroad
