// Semantic labels matched to kept points: the readers' dropped-record lists on synthetic scans,
// the real labelled RELLIS-3D OS1 frame against its README, and label files of the wrong size.
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "io_test_helpers.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/label_reader.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::test::append_le_f32;
using offroad::test::expect_parse_error;

void append_le_u32(std::string& out, std::uint32_t value) {
  for (int k = 0; k < 4; ++k) out += static_cast<char>((value >> (8 * k)) & 0xffu);
}

/// Records 0..9 with x = record, except the all-zero ones at 0, 3, 4 and 9 (ends included).
const std::vector<std::uint32_t> kZeroRecords = {0, 3, 4, 9};
bool is_zero_record(std::uint32_t r) {
  for (auto z : kZeroRecords) {
    if (z == r) return true;
  }
  return false;
}

TEST(LabelReader, BothReadersListTheDroppedRecordsAndLabelsFollowTheKeptPoints) {
  std::string bin, pcd = "FIELDS y x _ z\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 10\nPOINTS 10\nDATA binary\n", labels;
  std::string ascii = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 10\nPOINTS 10\nDATA ascii\n";
  for (std::uint32_t r = 0; r < 10; ++r) {
    const float x = is_zero_record(r) ? 0.0f : static_cast<float>(r);
    ascii += std::to_string(static_cast<int>(x)) + " 0 0\n";
    for (float v : {x, 0.0f, 0.0f, 1.0f}) append_le_f32(bin, v);
    for (float v : {0.0f, x, 7.0f, 0.0f}) append_le_f32(pcd, v);  // the padding field '_' holds 7
    append_le_u32(labels, (r << 16) | (100u + r));                // instance id in the high bits
  }
  const offroad::PointCloudRead reads[3] = {offroad::parse_kitti_scan(bin.data(), bin.size(), "s.bin"),
                                            offroad::parse_pcd(pcd.data(), pcd.size(), "s.pcd"),
                                            offroad::parse_pcd(ascii.data(), ascii.size(), "a.pcd")};
  for (const auto& scan : reads) {
    EXPECT_EQ(scan.stats.records, 10u);
    EXPECT_EQ(scan.stats.zero_points_dropped, 4u);
    EXPECT_EQ(scan.stats.dropped_records, kZeroRecords);
    ASSERT_EQ(scan.cloud.size(), 6u);
    const std::vector<std::uint16_t> l = offroad::parse_semantic_labels(labels.data(), labels.size(), "s.label", scan);
    ASSERT_EQ(l.size(), scan.cloud.size());
    for (std::size_t i = 0; i < l.size(); ++i) {
      // Point i came from record x; its label is 100 + x.
      EXPECT_EQ(l[i], 100 + static_cast<int>(scan.cloud.xyz(i).x())) << i;
    }
  }
}

TEST(LabelReader, WrongSizeIsRefusedNamingTheFile) {
  std::string bin;
  for (float v : {1.0f, 2.0f, 3.0f, 4.0f, 0.0f, 0.0f, 0.0f, 4.0f}) append_le_f32(bin, v);
  const offroad::PointCloudRead scan = offroad::parse_kitti_scan(bin.data(), bin.size());
  ASSERT_EQ(scan.stats.records, 2u);
  for (std::size_t bytes : {0u, 4u, 7u, 9u, 12u}) {
    const std::string labels(bytes, '\0');
    expect_parse_error(
        [&] { offroad::parse_semantic_labels(labels.data(), labels.size(), "s.label", scan); },
        {"s.label: ", "label file of " + std::to_string(bytes) + " bytes", "2 point records need 8 bytes"});
  }
  const std::string right(8, '\0');
  EXPECT_EQ(offroad::parse_semantic_labels(right.data(), right.size(), "s.label", scan).size(), 1u);
  expect_parse_error([&] { offroad::read_semantic_labels("/nonexistent/s.label", scan); },
                     {"/nonexistent/s.label: ", "cannot open file"});
}

TEST(LabelReader, RealRellisOs1FrameHasTheReadmeClassCounts) {
  OFFROAD_REQUIRE_DATA(scan_path, "lidar/rellis3d_os1_000104.bin");
  OFFROAD_REQUIRE_DATA(label_path, "lidar/rellis3d_os1_000104.label");
  const offroad::PointCloudRead scan = offroad::read_kitti_scan(scan_path.string());
  EXPECT_EQ(scan.stats.records, 131072u);
  EXPECT_EQ(scan.cloud.size(), 77708u);
  EXPECT_EQ(scan.stats.dropped_records.size(), 131072u - 77708u);
  const std::vector<std::uint16_t> labels = offroad::read_semantic_labels(label_path.string(), scan);
  ASSERT_EQ(labels.size(), 77708u);
  std::map<int, std::size_t> counts;
  for (std::uint16_t l : labels) ++counts[l];
  // README, frame 000104, valid points (RELLIS-3D ontology ids).
  const std::map<int, std::size_t> readme = {{0, 14920}, {3, 18040},  {4, 17872}, {17, 1310}, {18, 595},
                                             {19, 3360}, {23, 20242}, {31, 1269}, {33, 100}};
  EXPECT_EQ(counts, readme);

  // The dropped records are void, so every record's label, dropped ones included, adds up too.
  const auto bytes = offroad::detail::read_file_bytes(label_path.string());
  std::size_t void_dropped = 0;
  for (std::uint32_t r : scan.stats.dropped_records) void_dropped += offroad::detail::load_le_u32(&bytes[4 * r]) == 0;
  EXPECT_EQ(void_dropped, scan.stats.dropped_records.size());
}

}  // namespace
