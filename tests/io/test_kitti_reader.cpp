// KITTI .bin reader: round trips through real files, every malformed size, the real RELLIS-3D
// scans, and arbitrary bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "io_test_helpers.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::test::append_le_f32;
using offroad::test::expect_parse_error;
using offroad::test::TempDir;

struct RawPoint {
  float x, y, z, i;
};

std::string encode(const std::vector<RawPoint>& points) {
  std::string bytes;
  for (const auto& p : points) {
    append_le_f32(bytes, p.x);
    append_le_f32(bytes, p.y);
    append_le_f32(bytes, p.z);
    append_le_f32(bytes, p.i);
  }
  return bytes;
}

TEST(KittiReader, RoundTripDropsZeroPointsAndKeepsNonFinite) {
  const unsigned seed = 20261213;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> coord(-120.0f, 120.0f);
  std::uniform_int_distribution<int> kind(0, 9);
  std::vector<RawPoint> points;
  std::vector<RawPoint> expected;
  std::size_t zeros = 0, non_finite = 0;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  for (int n = 0; n < 5000; ++n) {
    RawPoint p{coord(rng), coord(rng), coord(rng), coord(rng) + 120.0f};
    const int k = kind(rng);
    if (k == 0) {
      p.x = p.y = p.z = 0.0f;  // "no return", intensity may still be set (the OS1 does so)
    } else if (k == 1) {
      p.y = nan;
    } else if (k == 2) {
      p.z = -inf;
    } else if (k == 3) {
      p.x = 0.0f;  // only one zero coordinate: a real point
      p.y = -0.0f;
    }
    points.push_back(p);
    if (k == 0) {
      ++zeros;
    } else {
      expected.push_back(p);
      if (k == 1 || k == 2) ++non_finite;
    }
  }
  TempDir dir;
  const std::string path = dir.file("scan.bin");
  offroad::test::write_bytes(path, encode(points));

  const auto read = offroad::read_kitti_scan(path);
  EXPECT_EQ(read.stats.records, points.size());
  EXPECT_EQ(read.stats.zero_points_dropped, zeros);
  EXPECT_EQ(read.stats.non_finite_points, non_finite);
  ASSERT_EQ(read.cloud.size(), expected.size());
  const auto m = read.cloud.points();
  ASSERT_EQ(m.rows(), static_cast<Eigen::Index>(expected.size()));
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    // Bitwise equality, NaN included: the reader must not alter values.
    const float want[4] = {expected[i].x, expected[i].y, expected[i].z, expected[i].i};
    for (int c = 0; c < 4; ++c) {
      const float got = m(r, c);
      ASSERT_EQ(std::memcmp(&got, &want[c], sizeof got), 0) << "point " << i << " column " << c;
    }
    EXPECT_EQ(read.cloud.intensity(i), expected[i].i);
    if (std::isfinite(expected[i].y) && std::isfinite(expected[i].z)) {
      EXPECT_EQ(read.cloud.xyz(i), Eigen::Vector3f(expected[i].x, expected[i].y, expected[i].z));
    }
  }
  // The map views the cloud's own buffer.
  EXPECT_EQ(m.data(), read.cloud.data());

  // The buffer parser gives the same result.
  const std::string bytes = encode(points);
  const auto parsed = offroad::parse_kitti_scan(bytes.data(), bytes.size(), "mem");
  ASSERT_EQ(parsed.cloud.buffer().size(), read.cloud.buffer().size());
  EXPECT_EQ(std::memcmp(parsed.cloud.data(), read.cloud.data(), read.cloud.buffer().size() * sizeof(float)), 0);
}

TEST(KittiReader, AllZeroScanIsAnEmptyCloud) {
  const std::string bytes = encode({{0, 0, 0, 5}, {0, 0, 0, 0}});
  const auto read = offroad::parse_kitti_scan(bytes.data(), bytes.size());
  EXPECT_TRUE(read.cloud.empty());
  EXPECT_EQ(read.stats.records, 2u);
  EXPECT_EQ(read.stats.zero_points_dropped, 2u);
}

TEST(KittiReader, EmptyFileIsAnError) {
  TempDir dir;
  const std::string path = dir.file("empty.bin");
  offroad::test::write_bytes(path, "");
  expect_parse_error([&] { offroad::read_kitti_scan(path); }, {path, "empty"});
}

TEST(KittiReader, TruncatedFileNamesRecordAndOffset) {
  TempDir dir;
  const std::string full = encode({{1, 2, 3, 4}, {5, 6, 7, 8}, {9, 10, 11, 12}});
  for (std::size_t cut = 1; cut < full.size(); ++cut) {
    if (cut % 16 == 0) continue;
    const std::string path = dir.file("cut_" + std::to_string(cut) + ".bin");
    offroad::test::write_bytes(path, full.substr(0, cut));
    const std::size_t record = cut / 16 + 1;
    expect_parse_error(
        [&] { offroad::read_kitti_scan(path); },
        {path + ":" + std::to_string(record) + ":", "truncated", "record " + std::to_string(record),
         "byte offset " + std::to_string((record - 1) * 16), "only " + std::to_string(cut % 16) + " of 16 bytes"});
    try {
      offroad::read_kitti_scan(path);
    } catch (const offroad::ParseError& e) {
      EXPECT_EQ(e.file(), path);
      EXPECT_EQ(e.line(), static_cast<long>(record));
    }
  }
}

TEST(KittiReader, MissingFileAndDirectoryAreErrors) {
  TempDir dir;
  const std::string missing = dir.file("no_such_scan.bin");
  expect_parse_error([&] { offroad::read_kitti_scan(missing); }, {missing, "cannot open"});
  expect_parse_error([&] { offroad::read_kitti_scan(dir.path().string()); }, {dir.path().string(), "cannot"});
}

TEST(KittiReader, ArbitraryBytesNeverCrash) {
  const unsigned seed = 77;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> length(0, 200);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<unsigned char> bytes(length(rng));
    for (auto& b : bytes) b = static_cast<unsigned char>(byte(rng));
    try {
      const auto read = offroad::parse_kitti_scan(bytes.data(), bytes.size());
      ASSERT_EQ(bytes.size() % 16, 0u);
      ASSERT_EQ(read.stats.records, bytes.size() / 16);
      ASSERT_EQ(read.cloud.size() + read.stats.zero_points_dropped, read.stats.records);
    } catch (const offroad::ParseError&) {
      ASSERT_TRUE(bytes.empty() || bytes.size() % 16 != 0);
    }
  }
}

struct Extent {
  float min[4], max[4];
  double min_range, max_range;
};

Extent extent_of(const offroad::PointCloud& cloud) {
  Extent e{};
  const auto m = cloud.points();
  for (int c = 0; c < 4; ++c) {
    e.min[c] = m.col(c).minCoeff();
    e.max[c] = m.col(c).maxCoeff();
  }
  const Eigen::ArrayXf range = m.leftCols<3>().rowwise().norm().array();
  e.min_range = range.minCoeff();
  e.max_range = range.maxCoeff();
  return e;
}

// Figures from data/lidar/README.md.
TEST(KittiReader, RealRellisVlp32cScan) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const auto read = offroad::read_kitti_scan(path.string());
  EXPECT_EQ(read.stats.records, 37334u);
  EXPECT_EQ(read.stats.zero_points_dropped, 0u);
  EXPECT_EQ(read.stats.non_finite_points, 0u);
  ASSERT_EQ(read.cloud.size(), 37334u);
  const Extent e = extent_of(read.cloud);
  EXPECT_NEAR(e.min[0], -109.8, 0.05);
  EXPECT_NEAR(e.max[0], 109.8, 0.05);
  EXPECT_NEAR(e.min[1], -98.6, 0.05);
  EXPECT_NEAR(e.max[1], 125.5, 0.05);
  EXPECT_NEAR(e.min[2], -4.44, 0.005);
  EXPECT_NEAR(e.max[2], 12.38, 0.005);
  EXPECT_EQ(e.min[3], 0.0f);
  EXPECT_EQ(e.max[3], 235.0f);
  EXPECT_NEAR(e.min_range, 0.50, 0.005);
  EXPECT_NEAR(e.max_range, 127.4, 0.05);
}

TEST(KittiReader, RealRellisOs1ScanDropsNoReturnEntries) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_os1_000104.bin");
  const auto read = offroad::read_kitti_scan(path.string());
  EXPECT_EQ(read.stats.records, 131072u);
  EXPECT_EQ(read.stats.zero_points_dropped, 53364u);
  EXPECT_EQ(read.stats.non_finite_points, 0u);
  ASSERT_EQ(read.cloud.size(), 77708u);
  const Extent e = extent_of(read.cloud);
  EXPECT_NEAR(e.min_range, 0.82, 0.005);
  EXPECT_NEAR(e.max_range, 107.7, 0.05);
  EXPECT_NEAR(e.min[0], -49.5, 0.05);
  EXPECT_NEAR(e.max[0], 91.3, 0.05);
  EXPECT_NEAR(e.min[1], -85.7, 0.05);
  EXPECT_NEAR(e.max[1], 58.3, 0.05);
  EXPECT_NEAR(e.min[2], -3.93, 0.005);
  EXPECT_NEAR(e.max[2], 7.32, 0.01);  // README gives 2 decimals (7.3146 here)
  EXPECT_GE(e.min[3], 0.0f);
  EXPECT_LE(e.max[3], 0.0125f);
}

}  // namespace
