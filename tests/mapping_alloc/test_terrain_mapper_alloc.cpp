// TerrainMapper::update() allocates nothing after construction. This executable replaces the
// global operator new to count allocations, which is why it is separate from offroad_test_mapping
// (the replacement affects the whole binary).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <limits>
#include <new>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad_test_data.hpp"

#include "offroad_alloc_counter.hpp"

namespace offroad {
namespace {

Eigen::Isometry3f pose_at(float x, float y, float yaw) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(x, y, 1.1f);
  return pose;
}

TEST(TerrainMapperAlloc, CountingWorks) {
  const long before = offroad::test::allocations();
  // A direct call of the replaceable function: unlike a new-expression, it may not be elided.
  void* p = ::operator new(64);
  ::operator delete(p);
  EXPECT_EQ(offroad::test::allocations() - before, 1);
}

/// The real scan, n = 10, moving 0.3 m per scan over 25 updates (the ring wraps, scans expire,
/// the ROI moves and clears cells): not one allocation after construction.
TEST(TerrainMapperAlloc, UpdateAllocatesNothing) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const PointCloud cloud = read_kitti_scan(path.string()).cloud;
  const auto points = cloud.points();
  TerrainMapperParams params;
  params.cost_map.inflation.decay_distance_m = 1.0;  // the decay path too
  TerrainMapper<> mapper(params);
  const long before = offroad::test::allocations();
  long cells = 0;
  for (int k = 0; k < 25; ++k) {
    const float s = 0.3f * static_cast<float>(k);
    const TerrainMapperStats& stats = mapper.update(points, pose_at(s, 0.5f * s, 0.02f * static_cast<float>(k)));
    cells += static_cast<long>(stats.scan.cells_observed);
  }
  mapper.clear();
  const long allocations = offroad::test::allocations() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(cells, 25 * 5000);
}

/// Bad input does not allocate either: after one warm-up scan, a 2-million-point scan (a fifth of
/// it NaN / Inf / 1e6 m / all-zero) and an empty scan cost not one allocation. Synthetic: runs
/// without the shared data.
TEST(TerrainMapperAlloc, TwoMillionPointAndEmptyScansAllocateNothing) {
  // Eigen storage (aligned malloc, not operator new): the counter sees only the mapper.
  using Cloud = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;
  Cloud big(2000000, 4);
  const float bad[] = {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity(), 1e6f, 0.0f};
  std::size_t invalid = 0;
  for (Eigen::Index i = 0; i < big.rows(); ++i) {
    // A deterministic spread over +-30 m and +-2 m of height.
    const float a = static_cast<float>(i % 1201) * 0.05f - 30.0f;
    const float b = static_cast<float>((i / 1201) % 1201) * 0.05f - 30.0f;
    big.row(i) << a, b, static_cast<float>(i % 41) * 0.1f - 2.0f, 1.0f;
    if (i % 5 == 0) {
      const float v = bad[(i / 5) % 4];
      if (v == 0.0f) {
        big.row(i).head<3>().setZero();  // "no return": invalid too
      } else {
        big(i, i % 3) = v;
      }
      ++invalid;
    }
  }
  const Cloud none(0, 4);
  TerrainMapperParams params;
  TerrainMapper<> mapper(params);
  mapper.update(big, pose_at(0.0f, 0.0f, 0.0f));  // warm-up: the ring's cell lists reach their size
  const long before = offroad::test::allocations();
  const TerrainMapperStats& stats = mapper.update(big, pose_at(0.3f, 0.1f, 0.05f));
  const std::size_t points_in = stats.scan.points_in, points_invalid = stats.scan.points_invalid;
  mapper.update(none, pose_at(0.6f, 0.2f, 0.1f));
  const std::size_t empty_in = mapper.stats().scan.points_in;
  mapper.update(big, pose_at(0.9f, 0.3f, 0.15f));
  const long allocations = offroad::test::allocations() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(points_in, static_cast<std::size_t>(big.rows()));
  EXPECT_EQ(points_invalid, invalid);
  EXPECT_EQ(empty_in, 0u);
}

}  // namespace
}  // namespace offroad
