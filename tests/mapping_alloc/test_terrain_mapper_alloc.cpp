// TerrainMapper::update() allocates nothing after construction. This executable replaces the
// global operator new to count allocations, which is why it is separate from offroad_test_mapping
// (the replacement affects the whole binary).

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

#include "offroad/io/kitti_reader.hpp"
#include "offroad/mapping/terrain_mapper.hpp"
#include "offroad_test_data.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace offroad {
namespace {

Eigen::Isometry3f pose_at(float x, float y, float yaw) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(x, y, 1.1f);
  return pose;
}

TEST(TerrainMapperAlloc, CountingWorks) {
  const long before = g_allocations.load();
  std::vector<int>* v = new std::vector<int>(100);
  delete v;
  EXPECT_GE(g_allocations.load() - before, 2);  // the vector object and its buffer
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
  const long before = g_allocations.load();
  long cells = 0;
  for (int k = 0; k < 25; ++k) {
    const float s = 0.3f * static_cast<float>(k);
    const TerrainMapperStats& stats = mapper.update(points, pose_at(s, 0.5f * s, 0.02f * static_cast<float>(k)));
    cells += static_cast<long>(stats.scan.cells_observed);
  }
  mapper.clear();
  const long allocations = g_allocations.load() - before;
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(cells, 25 * 5000);
}

}  // namespace
}  // namespace offroad
