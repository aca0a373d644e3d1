#pragma once
/// \file
/// Per-point semantic labels of SemanticKITTI / RELLIS-3D `.label` files, matched to the points a
/// scan reader kept.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/point_cloud.hpp"

namespace offroad {

/// Parses a .label file held in memory (`name` is used in error messages): one little-endian
/// uint32 per point record of the scan file, the semantic class in the low 16 bits (the high 16
/// bits, SemanticKITTI's instance id, are ignored). Returns the class of every point the reader
/// kept in `scan`, in scan.cloud order, so labels[i] belongs to scan.cloud point i: the records
/// listed in scan.stats.dropped_records (all-zero "no return" points) are skipped.
///
/// Throws ParseError naming `name` when the size is not 4 x scan.stats.records bytes, and Error
/// when `scan`'s counts disagree with its dropped-record list (a PointCloudRead not made by a
/// reader).
inline std::vector<std::uint16_t> parse_semantic_labels(const void* data, std::size_t size, const std::string& name,
                                                        const PointCloudRead& scan) {
  const PointCloudReadStats& stats = scan.stats;
  if (size % 4 != 0 || size / 4 != stats.records) {
    throw ParseError(name, 0,
                     "label file of " + std::to_string(size) +
                         " bytes does not match its scan: " + std::to_string(stats.records) + " point records need " +
                         std::to_string(4 * stats.records) + " bytes (one uint32 each)");
  }
  const std::vector<std::uint32_t>& dropped = stats.dropped_records;
  if (dropped.size() + scan.cloud.size() != stats.records) {
    throw Error(name + ": the scan lists " + std::to_string(dropped.size()) + " dropped records and " +
                std::to_string(scan.cloud.size()) + " points, but has " + std::to_string(stats.records) + " records");
  }
  const auto* bytes = static_cast<const unsigned char*>(data);
  std::vector<std::uint16_t> labels;
  labels.reserve(scan.cloud.size());
  std::size_t next_dropped = 0;  // dropped is ascending: a merge of the two sequences
  for (std::size_t record = 0; record < stats.records; ++record) {
    if (next_dropped < dropped.size() && dropped[next_dropped] == record) {
      ++next_dropped;
      continue;
    }
    labels.push_back(static_cast<std::uint16_t>(detail::load_le_u32(bytes + 4 * record) & 0xffffu));
  }
  if (labels.size() != scan.cloud.size()) {
    throw Error(name + ": the scan's dropped-record list is not ascending or names records beyond its end");
  }
  return labels;
}

/// Reads a .label file for `scan` (see parse_semantic_labels()); a missing or unreadable file is
/// a ParseError too.
inline std::vector<std::uint16_t> read_semantic_labels(const std::string& path, const PointCloudRead& scan) {
  const std::vector<unsigned char> bytes = detail::read_file_bytes(path);
  return parse_semantic_labels(bytes.data(), bytes.size(), path, scan);
}

}  // namespace offroad
