// Scan sequences: natural order of hand-made names, the three layouts a sequence path may have,
// every refusal naming the path, and the real KITTI 00 sequence.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "io_test_helpers.hpp"
#include "offroad/io/scan_sequence.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::natural_less;
using offroad::ScanFormat;
using offroad::test::append_le_f32;
using offroad::test::expect_parse_error;
using offroad::test::TempDir;
using offroad::test::write_bytes;

TEST(NaturalLess, HandMadeNamesSortByTheirNumbers) {
  // Written in the expected order by hand.
  const std::vector<std::string> expected = {"",       "0",          "00",      "1",       "01",   "2",     "9",
                                             "000009", "10",         "000010",  "099",     "100",  "a",     "a1",
                                             "a01",    "a2",         "a10",     "a10b",    "a11",  "b",     "scan2",
                                             "scan10", "scan10.bin", "scan10a", "scan100", "x1y2", "x1y10", "x2y1"};
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_FALSE(natural_less(expected[i], expected[i])) << expected[i];
    for (std::size_t j = i + 1; j < expected.size(); ++j) {
      EXPECT_TRUE(natural_less(expected[i], expected[j])) << "'" << expected[i] << "' < '" << expected[j] << "'";
      EXPECT_FALSE(natural_less(expected[j], expected[i])) << "'" << expected[j] << "' < '" << expected[i] << "'";
    }
  }
  std::vector<std::string> shuffled = {"000010.bin", "000002.bin", "000100.bin", "000009.bin", "000001.bin"};
  std::sort(shuffled.begin(), shuffled.end(), [](const auto& a, const auto& b) { return natural_less(a, b); });
  EXPECT_EQ(shuffled, (std::vector<std::string>{"000001.bin", "000002.bin", "000009.bin", "000010.bin", "000100.bin"}));
  // Digits beyond any integer type still compare: the runs are compared as text.
  EXPECT_TRUE(natural_less("s99999999999999999999999", "s100000000000000000000000"));
  // Non-digits compare bytewise, so '-' (0x2d) and '_' (0x5f) bracket the digits.
  EXPECT_TRUE(natural_less("a-", "a0"));
  EXPECT_TRUE(natural_less("a9", "a_"));
}

TEST(ScanFormat, ToString) {
  EXPECT_EQ(offroad::to_string(ScanFormat::kKittiBin), "kitti_bin");
  EXPECT_EQ(offroad::to_string(ScanFormat::kPcd), "pcd");
}

/// A valid one-point KITTI scan.
std::string one_point_bin(float x) {
  std::string bytes;
  for (float v : {x, 2.0f, 3.0f, 4.0f}) append_le_f32(bytes, v);
  return bytes;
}

TEST(ScanSequence, KittiLayoutPicksUpPosesAndCalibAndSortsNaturally) {
  TempDir dir;
  std::filesystem::create_directories(dir.path() / "velodyne");
  for (const char* name : {"10.bin", "2.bin", "1.bin"}) {
    write_bytes(dir.file(std::string("velodyne/") + name), one_point_bin(1.0f));
  }
  write_bytes(dir.file("velodyne/1.label"), "ignored");  // labels beside the scans are no scans
  write_bytes(dir.file("poses.txt"), "");
  write_bytes(dir.file("calib.txt"), "");
  const offroad::ScanSequence s = offroad::list_scan_sequence(dir.path().string());
  EXPECT_EQ(s.format, ScanFormat::kKittiBin);
  EXPECT_EQ(s.folder, (dir.path() / "velodyne").string());
  const auto velodyne = dir.path() / "velodyne";
  EXPECT_EQ(s.scans, (std::vector<std::string>{(velodyne / "1.bin").string(), (velodyne / "2.bin").string(),
                                               (velodyne / "10.bin").string()}));
  ASSERT_TRUE(s.poses.has_value());
  EXPECT_EQ(*s.poses, dir.file("poses.txt"));
  ASSERT_TRUE(s.calib.has_value());
  EXPECT_EQ(*s.calib, dir.file("calib.txt"));
  EXPECT_EQ(offroad::read_scan(s.scans[0], s.format).cloud.size(), 1u);
}

TEST(ScanSequence, PlainFolderAndSingleFile) {
  TempDir dir;
  const std::string pcd = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nPOINTS 1\nDATA ascii\n5 6 7\n";
  write_bytes(dir.file("b_10.pcd"), pcd);
  write_bytes(dir.file("b_9.PCD"), pcd);   // extensions in any case
  write_bytes(dir.file("poses.txt"), "");  // not the KITTI layout: not guessed
  const offroad::ScanSequence s = offroad::list_scan_sequence(dir.path().string());
  EXPECT_EQ(s.format, ScanFormat::kPcd);
  EXPECT_EQ(s.folder, dir.path().string());
  EXPECT_EQ(s.scans, (std::vector<std::string>{dir.file("b_9.PCD"), dir.file("b_10.pcd")}));
  EXPECT_FALSE(s.poses.has_value());
  EXPECT_FALSE(s.calib.has_value());
  const offroad::PointCloudRead r = offroad::read_scan(s.scans[1], s.format);
  ASSERT_EQ(r.cloud.size(), 1u);
  EXPECT_EQ(r.cloud.xyz(0).z(), 7.0f);

  const offroad::ScanSequence one = offroad::list_scan_sequence(dir.file("b_10.pcd"));
  EXPECT_EQ(one.format, ScanFormat::kPcd);
  EXPECT_EQ(one.folder, dir.path().string());
  EXPECT_EQ(one.scans, std::vector<std::string>{dir.file("b_10.pcd")});
  EXPECT_FALSE(one.poses.has_value());
}

TEST(ScanSequence, RefusalsNameThePath) {
  TempDir dir;
  const std::string missing = dir.file("nowhere");
  expect_parse_error([&] { offroad::list_scan_sequence(missing); }, {missing + ": ", "no such file or folder"});

  std::filesystem::create_directories(dir.path() / "empty");
  write_bytes(dir.file("empty/readme.txt"), "no scans here");
  expect_parse_error([&] { offroad::list_scan_sequence(dir.file("empty")); },
                     {dir.file("empty") + ": ", "holds no .bin or .pcd scan"});

  std::filesystem::create_directories(dir.path() / "kitti" / "velodyne");  // the layout, without scans
  expect_parse_error([&] { offroad::list_scan_sequence(dir.file("kitti")); },
                     {dir.file("kitti") + ": ", "velodyne", "holds no .bin or .pcd scan"});

  std::filesystem::create_directories(dir.path() / "mixed");
  write_bytes(dir.file("mixed/1.bin"), one_point_bin(1.0f));
  write_bytes(dir.file("mixed/2.bin"), one_point_bin(1.0f));
  write_bytes(dir.file("mixed/3.pcd"), "x");
  expect_parse_error([&] { offroad::list_scan_sequence(dir.file("mixed")); },
                     {dir.file("mixed") + ": ", "mixes .bin and .pcd scans (2 .bin, 1 .pcd)"});

  write_bytes(dir.file("notes.txt"), "text");
  expect_parse_error([&] { offroad::list_scan_sequence(dir.file("notes.txt")); },
                     {dir.file("notes.txt") + ": ", "not a scan"});
}

TEST(ScanSequence, RealKitti00SequenceIsTheKittiLayout) {
  OFFROAD_REQUIRE_DATA(root, "sequences/kitti00_000000-000015");
  const offroad::ScanSequence s = offroad::list_scan_sequence(root.string());
  EXPECT_EQ(s.format, ScanFormat::kPcd);
  EXPECT_EQ(s.folder, (root / "velodyne").string());
  ASSERT_EQ(s.scans.size(), 16u);
  for (std::size_t i = 0; i < s.scans.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06zu.pcd", i);
    EXPECT_EQ(s.scans[i], (root / "velodyne" / name).string());
  }
  ASSERT_TRUE(s.poses.has_value());
  EXPECT_EQ(*s.poses, (root / "poses.txt").string());
  ASSERT_TRUE(s.calib.has_value());
  EXPECT_EQ(*s.calib, (root / "calib.txt").string());
  // Frame 0 has 124,668 points (README: the known count of KITTI 00 frame 000000).
  EXPECT_EQ(offroad::read_scan(s.scans[0], s.format).cloud.size(), 124668u);
}

}  // namespace
