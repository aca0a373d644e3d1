// NextScanHeightError and percentile() against analytic answers: a flat plane scanned twice (0
// everywhere), a plane raised between scans (the rise everywhere), a static scene seen from two
// poses whose maps are offset (0: cells are matched in the world), the radius, and numpy's
// percentile rule worked by hand.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/error.hpp"
#include "offroad/evaluation/height_error.hpp"
#include "offroad_alloc_counter.hpp"  // this executable's only include of it

namespace offroad {
namespace {

constexpr double kRes = 0.2;

TerrainMapperParams small_map() {
  TerrainMapperParams p;
  p.grid.size_cells = 128;  // 25.6 m: holds a 12 m scan radius around either pose
  p.grid.resolution_m = kRes;
  p.scans = 4;
  p.rasterizer.roi_radius_m = 12.0;
  return p;
}

Eigen::Isometry3f pose_at(float x, float y, float z, float yaw) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(x, y, z);
  return pose;
}

/// A world-fixed lattice (0.1 m, offset 0.05 m: four points per 0.2 m cell, each 0.05 m inside it)
/// within 11 m of the sensor, at height height(gx, gy) of its world cell, in the sensor frame.
std::vector<Eigen::Vector3f> scan_of(const std::function<float(int, int)>& height, const Eigen::Isometry3f& pose) {
  std::vector<Eigen::Vector3f> points;
  const Eigen::Vector3f t = pose.translation();
  const Eigen::Isometry3f to_sensor = pose.inverse();
  for (int j = -120; j <= 120; ++j) {
    for (int i = -120; i <= 120; ++i) {
      const double x = std::floor(t.x() / 0.1) * 0.1 + i * 0.1 + 0.05;
      const double y = std::floor(t.y() / 0.1) * 0.1 + j * 0.1 + 0.05;
      if (std::hypot(x - t.x(), y - t.y()) > 11.0) continue;
      const auto gx = static_cast<int>(std::floor(x / kRes));
      const auto gy = static_cast<int>(std::floor(y / kRes));
      const Eigen::Vector3f world(static_cast<float>(x), static_cast<float>(y), height(gx, gy));
      points.push_back(to_sensor * world);
    }
  }
  return points;
}

/// Number of global cells whose centres lie within r of (x, y): the cells the measurement must add
/// when both scans cover them.
std::size_t cells_within(double x, double y, double r) {
  std::size_t n = 0;
  for (int gy = -200; gy <= 200; ++gy) {
    for (int gx = -200; gx <= 200; ++gx) {
      n += std::hypot((gx + 0.5) * kRes - x, (gy + 0.5) * kRes - y) <= r ? 1u : 0u;
    }
  }
  return n;
}

/// Maps scan 0, then measures scan 1 (rasterized alone) against the map before it.
NextScanHeightError measure(const std::function<float(int, int)>& scene0, const std::function<float(int, int)>& scene1,
                            const Eigen::Isometry3f& pose0, const Eigen::Isometry3f& pose1, double radius_m) {
  const TerrainMapperParams p = small_map();
  TerrainMapper<> mapper(p);
  mapper.update(scan_of(scene0, pose0), pose0);
  ScanLayers layers(p.grid);
  ScanRasterizer rasterizer(p.rasterizer);
  rasterizer.rasterize(scan_of(scene1, pose1), pose1, layers);
  NextScanHeightError error;
  const Eigen::Vector3f t = pose1.translation();
  error.add(layers, mapper.fused(), Eigen::Vector2d(t.x(), t.y()), radius_m);
  return error;
}

float flat(int, int) { return 0.0f; }
float raised(int, int) { return 0.3f; }
/// Varies from cell to cell, so matching the wrong cells gives errors of tenths of a metre.
float bumpy(int gx, int gy) {
  return static_cast<float>(0.4 * std::sin(0.9 * static_cast<double>(gx)) +
                            0.3 * std::cos(1.7 * static_cast<double>(gy)));
}

TEST(NextScanHeightError, FlatPlaneScannedTwiceIsZeroEverywhere) {
  const NextScanHeightError e = measure(flat, flat, pose_at(0, 0, 1, 0), pose_at(0.7f, 0.3f, 1, 0), 8.0);
  EXPECT_EQ(e.count(), cells_within(0.7f, 0.3f, 8.0));
  for (const float v : e.errors()) ASSERT_EQ(v, 0.0f);
  EXPECT_EQ(e.percentile(100), 0.0);
}

TEST(NextScanHeightError, PlaneRaisedBetweenScansGivesTheRiseEverywhere) {
  const NextScanHeightError e = measure(flat, raised, pose_at(0, 0, 1, 0), pose_at(0.7f, 0.3f, 1, 0), 8.0);
  EXPECT_EQ(e.count(), cells_within(0.7f, 0.3f, 8.0));
  for (const float v : e.errors()) ASSERT_NEAR(v, 0.3, 1e-6);
  EXPECT_NEAR(e.percentile(50), 0.3, 1e-6);
}

TEST(NextScanHeightError, CellsAreMatchedInTheWorldNotByArrayIndex) {
  const Eigen::Isometry3f pose0 = pose_at(0, 0, 1, 0);
  const Eigen::Isometry3f pose1 = pose_at(1.3f, -0.7f, 1.05f, 0.4f);
  // The two vehicle-centred maps are offset by (6, -4) cells, and the scene differs across that
  // offset, so an index-matched comparison could not give 0.
  const GridGeometry g0 = GridGeometry::centred_on(0, 0, 128, kRes);
  const GridGeometry g1 = GridGeometry::centred_on(1.3f, -0.7f, 128, kRes);
  ASSERT_EQ(g1.origin_gx - g0.origin_gx, 6);
  ASSERT_EQ(g1.origin_gy - g0.origin_gy, -4);
  double across_offset = 0;
  for (int g = -20; g <= 20; ++g)
    across_offset = std::max(across_offset, std::abs(bumpy(g, g) - bumpy(g + 6, g - 4)) + 0.0);
  ASSERT_GT(across_offset, 0.3);

  const NextScanHeightError e = measure(bumpy, bumpy, pose0, pose1, 8.0);
  EXPECT_EQ(e.count(), cells_within(1.3f, -0.7f, 8.0));
  double worst = 0;
  for (const float v : e.errors()) worst = std::max(worst, static_cast<double>(v));
  EXPECT_LT(worst, 1e-5);  // float rounding of the round trip through the sensor frame
}

TEST(NextScanHeightError, OnlyCellsWithinTheRadiusCount) {
  for (const double r : {0.05, 1.01, 3.3, 6.05}) {  // no cell centre on the circle
    // The sensor at a cell centre: radius 0.05 m holds exactly that cell.
    const NextScanHeightError e = measure(flat, raised, pose_at(0, 0, 1, 0), pose_at(0.1f, 0.1f, 1, 0), r);
    EXPECT_EQ(e.count(), cells_within(0.1f, 0.1f, r)) << "radius " << r;
  }
  EXPECT_EQ(cells_within(0.1f, 0.1f, 0.05), 1u);
  EXPECT_EQ(cells_within(0.1f, 0.1f, 1.01), 81u);  // lattice points with |(i, j)| <= 5: Gauss's N(5) = 81
}

TEST(NextScanHeightError, CellsTheFusedMapDoesNotHoldAreSkipped) {
  TerrainMapperParams p = small_map();
  TerrainMapper<> empty(p);  // nothing fused: every fused max height is NaN
  ScanLayers layers(p.grid);
  ScanRasterizer rasterizer(p.rasterizer);
  rasterizer.rasterize(scan_of(flat, pose_at(0, 0, 1, 0)), pose_at(0, 0, 1, 0), layers);
  NextScanHeightError e;
  EXPECT_EQ(e.add(layers, empty.fused(), Eigen::Vector2d::Zero(), 8.0), 0u);
  EXPECT_TRUE(std::isnan(e.percentile(50)));
}

TEST(NextScanHeightError, AddAllocatesNothingWithinTheReservation) {
  const TerrainMapperParams p = small_map();
  TerrainMapper<> mapper(p);
  const Eigen::Isometry3f pose = pose_at(0, 0, 1, 0);
  const std::vector<Eigen::Vector3f> points = scan_of(flat, pose);
  mapper.update(points, pose);
  ScanLayers layers(p.grid);
  ScanRasterizer rasterizer(p.rasterizer);
  rasterizer.rasterize(points, pose, layers);
  NextScanHeightError e(3 * 128 * 128);
  const long before = test::allocations();
  std::size_t added = 0;
  for (int k = 0; k < 3; ++k) added += e.add(layers, mapper.fused(), Eigen::Vector2d::Zero(), 20.0);
  EXPECT_EQ(test::allocations(), before);
  EXPECT_EQ(added, e.count());
  EXPECT_GT(added, 3u * 7000u);  // about pi 11^2 / 0.04 = 9500 cells a scan
  e.clear();
  EXPECT_EQ(e.count(), 0u);
}

TEST(Percentile, NumpysLinearRuleByHand) {
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 50), 2.5);  // h = 1.5
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 90), 3.7);  // h = 2.7: 3 + 0.7 (4 - 3)
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 0), 1.0);
  EXPECT_DOUBLE_EQ(percentile({1, 2, 3, 4}, 100), 4.0);
  EXPECT_DOUBLE_EQ(percentile({5, 1, 4, 2, 3}, 25), 2.0);  // unsorted; h = 1 exactly
  EXPECT_DOUBLE_EQ(percentile({10, 0}, 30), 3.0);          // h = 0.3: 0 + 0.3 (10 - 0)
  EXPECT_DOUBLE_EQ(percentile({7}, 99), 7.0);
  EXPECT_DOUBLE_EQ(percentile({3, 3, 1, 3}, 10), 1.6);          // sorted 1 3 3 3, h = 0.3: 1 + 0.3 (3 - 1)
  EXPECT_DOUBLE_EQ(percentile({2, std::nan(""), 4}, 50), 3.0);  // NaN dropped
  EXPECT_TRUE(std::isnan(percentile({}, 50)));
  EXPECT_THROW(percentile({1, 2}, 101), InvalidParameter);
  EXPECT_THROW(percentile({1, 2}, -1), InvalidParameter);
  EXPECT_THROW(percentile({1, 2}, std::nan("")), InvalidParameter);
}

}  // namespace
}  // namespace offroad
