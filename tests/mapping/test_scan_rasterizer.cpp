// ScanRasterizer (Algorithm 1) against a brute-force reference: every point transformed with
// Eigen, binned with std::floor into a std::map keyed by global cell, then every cell of the ROI
// compared. On random clouds with bad points and 3D poses, and on the real RELLIS-3D VLP-32C scan.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "offroad/mapping/scan_rasterizer.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::ScanLayers;
using offroad::ScanRasterizer;
using offroad::ScanRasterizerParams;
using offroad::WrappingGridParams;

using Cloud = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;

Eigen::Isometry3f pose_from(double x, double y, double z, double roll, double pitch, double yaw) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  // R = Rz(yaw) Ry(pitch) Rx(roll) (ROS convention).
  pose.linear() = (Eigen::AngleAxisf(static_cast<float>(yaw), Eigen::Vector3f::UnitZ()) *
                   Eigen::AngleAxisf(static_cast<float>(pitch), Eigen::Vector3f::UnitY()) *
                   Eigen::AngleAxisf(static_cast<float>(roll), Eigen::Vector3f::UnitX()))
                      .toRotationMatrix();
  pose.translation() = Eigen::Vector3f(static_cast<float>(x), static_cast<float>(y), static_cast<float>(z));
  return pose;
}

struct RefCell {
  float max_h = -std::numeric_limits<float>::infinity();
  float min_h = std::numeric_limits<float>::infinity();
};

struct Reference {
  std::map<std::pair<std::int64_t, std::int64_t>, RefCell> cells;
  std::size_t used = 0, invalid = 0;
};

/// Algorithm 1, written the obvious way.
Reference brute_force(const Cloud& cloud, const Eigen::Isometry3f& pose, const WrappingGridParams& grid,
                      const ScanRasterizerParams& params) {
  Reference ref;
  const double res = grid.resolution_m;
  const int roi = grid.roi_cells();
  const auto rx = static_cast<std::int64_t>(std::floor(static_cast<double>(pose.translation().x()) / res)) - roi / 2;
  const auto ry = static_cast<std::int64_t>(std::floor(static_cast<double>(pose.translation().y()) / res)) - roi / 2;
  for (Eigen::Index i = 0; i < cloud.rows(); ++i) {
    const Eigen::Vector3f p = cloud.row(i).head<3>().transpose();
    if (!p.allFinite() || p.cwiseAbs().maxCoeff() > params.max_abs_coordinate_m || p.isZero(0.0f)) {
      ++ref.invalid;
      continue;
    }
    const Eigen::Vector3f w = pose * p;
    const float dx = w.x() - pose.translation().x();
    const float dy = w.y() - pose.translation().y();
    if (!(dx * dx + dy * dy < static_cast<float>(params.roi_radius_m * params.roi_radius_m))) continue;
    const auto gx = static_cast<std::int64_t>(std::floor(static_cast<double>(w.x()) / res));
    const auto gy = static_cast<std::int64_t>(std::floor(static_cast<double>(w.y()) / res));
    if (gx < rx || gx >= rx + roi || gy < ry || gy >= ry + roi) continue;
    RefCell& c = ref.cells[{gx, gy}];
    if (c.max_h < w.z()) c.max_h = w.z();
    if (c.min_h > w.z()) c.min_h = w.z();
    ++ref.used;
  }
  return ref;
}

void expect_matches(const Reference& ref, const ScanLayers& layers, const offroad::ScanStats& stats,
                    const ScanRasterizerParams& params, std::size_t points) {
  EXPECT_EQ(stats.points_in, points);
  EXPECT_EQ(stats.points_used, ref.used);
  EXPECT_EQ(stats.points_invalid, ref.invalid);
  EXPECT_EQ(stats.points_rejected, points - ref.used);
  EXPECT_EQ(stats.points_outside_roi, points - ref.used - ref.invalid);
  EXPECT_EQ(stats.cells_observed, ref.cells.size());
  std::size_t obstacles = 0, mismatches = 0;
  const auto& roi = layers.roi();
  for (std::int64_t gy = roi.origin_gy; gy < roi.origin_gy + roi.size; ++gy) {
    for (std::int64_t gx = roi.origin_gx; gx < roi.origin_gx + roi.size; ++gx) {
      const auto got = layers.cell(gx, gy);
      ASSERT_TRUE(got.has_value());
      const auto it = ref.cells.find({gx, gy});
      if (it == ref.cells.end()) {
        mismatches += got->certainty != 0.0f || got->obstacle != 0.0f;
        continue;
      }
      const bool obstacle = it->second.max_h - it->second.min_h > params.obstacle_threshold_m;
      obstacles += obstacle;
      mismatches += got->certainty != 1.0f || got->max_height_m != it->second.max_h ||
                    got->min_height_m != it->second.min_h || got->obstacle != (obstacle ? 1.0f : 0.0f);
    }
  }
  EXPECT_EQ(mismatches, 0u);
  EXPECT_EQ(stats.obstacle_cells, obstacles);
}

TEST(ScanRasterizer, MatchesBruteForceOnRandomCloudsAndPoses) {
  const std::uint64_t seed = 31337;
  OFFROAD_PRINT_SEED(seed);
  std::printf("[ rasterizer ] AVX2 build of the loops: %s, AVX-512 build: %s\n",
              ScanRasterizer().uses_avx2() ? "used" : "not used", ScanRasterizer().uses_avx512() ? "used" : "not used");
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> coord(-40.0f, 40.0f);
  std::uniform_real_distribution<float> height(-3.0f, 3.0f);
  std::uniform_real_distribution<double> angle(-0.3, 0.3);
  std::uniform_real_distribution<double> place(-100.0, 100.0);
  const int sizes[] = {64, 100, 128, 37};
  for (int trial = 0; trial < 40; ++trial) {
    WrappingGridParams grid;
    grid.size_cells = sizes[trial % 4];
    grid.resolution_m = trial % 3 == 0 ? 0.2 : trial % 3 == 1 ? 0.5 : 0.33;
    grid.roi_size_cells = trial % 2 == 0 ? 0 : grid.size_cells - 7;
    ScanRasterizerParams params;
    params.roi_radius_m = 5.0 + static_cast<double>(trial % 5) * 6.0;  // some wider than the ROI square
    params.obstacle_threshold_m = 0.5f;
    params.max_abs_coordinate_m = 35.0f;
    const std::size_t count = 2000 + static_cast<std::size_t>(rng() % 3000);
    Cloud cloud(static_cast<Eigen::Index>(count), 4);
    for (Eigen::Index i = 0; i < cloud.rows(); ++i) {
      cloud.row(i) << coord(rng), coord(rng), height(rng), 1.0f;
      const int bad = static_cast<int>(rng() % 50);
      const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
      if (bad == 0) cloud(i, static_cast<Eigen::Index>(rng() % 3)) = nan;
      if (bad == 1) cloud(i, static_cast<Eigen::Index>(rng() % 3)) = (rng() % 2) ? inf : -inf;
      if (bad == 2) cloud(i, 0) = 1e30f;
    }
    // Many points in a few cells, so that max/min and obstacles are exercised.
    for (Eigen::Index i = 0; i < cloud.rows() / 4; ++i) cloud.row(i).head<2>() << 0.7f, -1.1f;
    const auto pose = pose_from(place(rng), place(rng), place(rng) * 0.1, angle(rng), angle(rng), angle(rng) * 10.0);
    ScanLayers layers(grid);
    ScanRasterizer rasterizer(params);
    const auto stats = rasterizer.rasterize(cloud, pose, layers);
    ASSERT_TRUE(stats.pose_valid);
    const Reference ref = brute_force(cloud, pose, grid, params);
    expect_matches(ref, layers, stats, params, count);
    EXPECT_GT(stats.points_invalid, 0u);
    // The baseline (SSE2) and AVX2 builds of the loops, on the packed cloud and through the
    // gathering path (a range of points), give the same cells as the widest build used above
    // (AVX-512 or AVX2 where the CPU has them).
    ScanRasterizerParams baseline = params;
    baseline.use_avx2_if_available = false;
    ScanRasterizer plain(baseline);
    EXPECT_FALSE(plain.uses_avx2());
    EXPECT_FALSE(plain.uses_avx512());
    ScanRasterizerParams avx2_only = params;
    avx2_only.use_avx512_if_available = false;
    ScanRasterizer avx2(avx2_only);
    EXPECT_FALSE(avx2.uses_avx512());
    std::vector<Eigen::Vector3f> listed;
    for (Eigen::Index i = 0; i < cloud.rows(); ++i) listed.emplace_back(cloud(i, 0), cloud(i, 1), cloud(i, 2));
    ScanLayers packed_layers(grid), listed_layers(grid), avx2_layers(grid), avx2_listed_layers(grid);
    expect_matches(ref, packed_layers, plain.rasterize(cloud, pose, packed_layers), params, count);
    expect_matches(ref, listed_layers, rasterizer.rasterize(listed, pose, listed_layers), params, count);
    expect_matches(ref, avx2_layers, avx2.rasterize(cloud, pose, avx2_layers), params, count);
    expect_matches(ref, avx2_listed_layers, avx2.rasterize(listed, pose, avx2_listed_layers), params, count);
    // A second scan into the same layers starts fresh (only the cells of the first are reset).
    const auto pose2 = pose_from(place(rng), place(rng), 0.0, 0.0, 0.1, 1.0);
    const auto stats2 = rasterizer.rasterize(cloud, pose2, layers);
    expect_matches(brute_force(cloud, pose2, grid, params), layers, stats2, params, count);
  }
}

TEST(ScanRasterizer, NonFinitePoseRasterizesNothing) {
  WrappingGridParams grid;
  grid.size_cells = 32;
  ScanLayers layers(grid);
  ScanRasterizer rasterizer;
  std::vector<Eigen::Vector3f> points = {{1.0f, 2.0f, 0.0f}};
  auto pose = Eigen::Isometry3f::Identity();
  pose.translation().x() = std::numeric_limits<float>::quiet_NaN();
  const auto stats = rasterizer.rasterize(points, pose, layers);
  EXPECT_FALSE(stats.pose_valid);
  EXPECT_EQ(stats.points_rejected, 1u);
  EXPECT_EQ(layers.observed_cells().size(), 0u);
}

// A pose far beyond any terrain (found by fuzz_terrain_mapper: z = -FLT_MAX overflowed the hole
// filling downstream) is rejected like a NaN pose; one just inside the bound is used.
TEST(ScanRasterizer, AbsurdPoseHeightIsRejectedLikeANanPose) {
  WrappingGridParams grid;
  grid.size_cells = 32;
  ScanLayers layers(grid);
  ScanRasterizer rasterizer;
  std::vector<Eigen::Vector3f> points = {{1.0f, 2.0f, 0.0f}};
  auto pose = Eigen::Isometry3f::Identity();
  for (const float z : {-std::numeric_limits<float>::max(), 1.0e6f, -1.0e5f * 1.001f}) {
    pose.translation().z() = z;
    const auto stats = rasterizer.rasterize(points, pose, layers);
    EXPECT_FALSE(stats.pose_valid) << z;
    EXPECT_EQ(stats.points_rejected, 1u) << z;
    EXPECT_EQ(layers.observed_cells().size(), 0u) << z;
  }
  pose.translation().z() = -0.99e5f;
  const auto stats = rasterizer.rasterize(points, pose, layers);
  EXPECT_TRUE(stats.pose_valid);
  EXPECT_EQ(stats.points_used, 1u);
  const auto cell = layers.cell(5, 10);  // floor(1.0 / 0.2), floor(2.0 / 0.2)
  ASSERT_TRUE(cell.has_value());
  EXPECT_EQ(cell->max_height_m, -0.99e5f);
}

TEST(ScanRasterizer, InvalidParametersNameTheField) {
  ScanRasterizerParams params;
  params.roi_radius_m = -1.0;
  try {
    ScanRasterizer r(params);
    FAIL();
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "roi_radius_m");
  }
}

// Bad input at scale: 2 million points, a fifth of them NaN, Inf, |coordinate| = 1e6 (beyond
// max_abs_coordinate_m) or all-zero, through the default rasterizer on the paper's 512 x 512 map.
// The invalid ones are skipped and counted; every cell equals the brute-force reference. All-zero
// points are a driver's "no return": skipped and counted as invalid, so the sensor's own cell stays
// unobserved. An empty scan then gives an empty scan.
TEST(ScanRasterizer, TwoMillionPointsWithBadOnesAndAnEmptyScan) {
  const std::uint64_t seed = 2000000;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> coord(-30.0f, 30.0f);
  std::uniform_real_distribution<float> height(-2.0f, 2.0f);
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  const Eigen::Index count = 2000000;
  Cloud cloud(count, 4);
  std::size_t bad = 0, zero = 0;
  for (Eigen::Index i = 0; i < count; ++i) {
    cloud.row(i) << coord(rng), coord(rng), height(rng), 1.0f;
    const auto axis = static_cast<Eigen::Index>(rng() % 3);
    switch (rng() % 20) {
      case 0:
        cloud(i, axis) = nan;
        ++bad;
        break;
      case 1:
        cloud(i, axis) = (rng() % 2) ? inf : -inf;
        ++bad;
        break;
      case 2:
        cloud(i, axis) = (rng() % 2) ? 1e6f : -1e6f;
        ++bad;
        break;
      case 3:
        cloud.row(i).head<3>().setZero();
        ++zero;
        break;
      default:
        break;
    }
  }
  WrappingGridParams grid;  // 512 x 512 at 0.2 m
  ScanRasterizerParams params;
  ScanLayers layers(grid);
  ScanRasterizer rasterizer(params);
  const auto pose = pose_from(-12.3, 45.6, 1.1, 0.02, -0.03, 0.7);
  const auto stats = rasterizer.rasterize(cloud, pose, layers);
  ASSERT_TRUE(stats.pose_valid);
  EXPECT_EQ(stats.points_invalid, bad + zero);
  EXPECT_GT(bad, 250000u);
  EXPECT_GT(zero, 80000u);
  expect_matches(brute_force(cloud, pose, grid, params), layers, stats, params, static_cast<std::size_t>(count));

  // An empty scan: nothing counted, nothing observed, the layers are fresh.
  const Cloud empty(0, 4);
  const auto none = rasterizer.rasterize(empty, pose, layers);
  EXPECT_TRUE(none.pose_valid);
  EXPECT_EQ(none.points_in, 0u);
  EXPECT_EQ(none.points_used, 0u);
  EXPECT_EQ(none.cells_observed, 0u);
  EXPECT_EQ(layers.observed_cells().size(), 0u);
  expect_matches(brute_force(empty, pose, grid, params), layers, none, params, 0);
}

/// KITTI layout: little-endian float32 x, y, z, intensity; test-local reader.
Cloud read_kitti(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(bytes.size() % 16, 0u);
  Cloud cloud(static_cast<Eigen::Index>(bytes.size() / 16), 4);
  const std::uint32_t probe = 1;
  unsigned char first = 0;
  std::memcpy(&first, &probe, 1);
  EXPECT_EQ(first, 1) << "this reader assumes a little-endian host";
  std::memcpy(cloud.data(), bytes.data(), bytes.size());
  return cloud;
}

TEST(ScanRasterizer, RealRellisVlp32cScanMatchesBruteForce) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const Cloud cloud = read_kitti(path);
  ASSERT_EQ(cloud.rows(), 37334);
  WrappingGridParams grid;      // the paper's map: 512 x 512 at 0.2 m
  ScanRasterizerParams params;  // 25 m radius, 0.5 m obstacle threshold
  ScanLayers layers(grid);
  ScanRasterizer rasterizer(params);

  // Sensor at the origin, then tilted and moved (full 3D pose, negative coordinates).
  const Eigen::Isometry3f poses[] = {Eigen::Isometry3f::Identity(), pose_from(-37.3, 12.9, 1.2, 0.06, -0.09, 2.4)};
  for (const auto& pose : poses) {
    const auto stats = rasterizer.rasterize(cloud, pose, layers);
    const Reference ref = brute_force(cloud, pose, grid, params);
    expect_matches(ref, layers, stats, params, 37334);
    EXPECT_EQ(stats.points_invalid, 0u);  // README: no NaN/Inf in this scan
    EXPECT_GT(stats.points_used, 20000u);
    // The README puts the ground near z = -1.08 m in the sensor frame: the median min height of
    // the observed cells near the sensor (identity pose) sits there.
    if (pose.isApprox(Eigen::Isometry3f::Identity())) {
      std::vector<float> near_min;
      for (const auto& [cell, value] : ref.cells) {
        if (std::abs(cell.first) < 25 && std::abs(cell.second) < 25) near_min.push_back(value.min_h);
      }
      std::nth_element(near_min.begin(), near_min.begin() + static_cast<std::ptrdiff_t>(near_min.size() / 2),
                       near_min.end());
      EXPECT_NEAR(near_min[near_min.size() / 2], -1.08, 0.25);
    }
  }
}

}  // namespace
