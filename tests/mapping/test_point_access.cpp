// for_each_point over every supported layout yields the same points in the same order, without
// copying (the Eigen::Map cases read the caller's buffer), and the rasterizer gives identical
// layers whatever the layout.
#include <gtest/gtest.h>

#include <Eigen/StdVector>
#include <array>
#include <list>
#include <random>
#include <vector>

#include "offroad/core/point_access.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"
#include "offroad_test_data.hpp"

namespace {

struct PclLikePoint {  // the shape of pcl::PointXYZI
  float x, y, z, intensity;
};
struct DoublePoint {
  double x, y, z;
};

using Triple = std::array<float, 3>;

template <typename Points>
std::vector<Triple> collect(const Points& points) {
  std::vector<Triple> out;
  offroad::for_each_point(points, [&](float x, float y, float z) { out.push_back({x, y, z}); });
  EXPECT_EQ(offroad::point_count(points), out.size());
  return out;
}

class PointAccess : public ::testing::Test {
 protected:
  void SetUp() override {
    std::mt19937 rng(5);
    std::uniform_real_distribution<float> d(-50.0f, 50.0f);
    for (int i = 0; i < 257; ++i) expected_.push_back({d(rng), d(rng), d(rng)});
    // Raw KITTI-style buffer: x, y, z, intensity per point.
    for (const auto& p : expected_) raw4_.insert(raw4_.end(), {p[0], p[1], p[2], 7.0f});
    for (const auto& p : expected_) raw3_.insert(raw3_.end(), {p[0], p[1], p[2]});
  }
  std::vector<Triple> expected_;
  std::vector<float> raw4_, raw3_;
};

TEST_F(PointAccess, AllLayoutsGiveTheSamePoints) {
  const auto n = static_cast<Eigen::Index>(expected_.size());
  std::vector<PclLikePoint> pcl;
  std::list<DoublePoint> listed;
  std::vector<Eigen::Vector3f> v3;
  std::vector<Eigen::Vector4f, Eigen::aligned_allocator<Eigen::Vector4f>> v4;
  for (const auto& p : expected_) {
    pcl.push_back({p[0], p[1], p[2], 1.0f});
    listed.push_back({p[0], p[1], p[2]});
    v3.emplace_back(p[0], p[1], p[2]);
    v4.emplace_back(p[0], p[1], p[2], 1.0f);
  }
  EXPECT_EQ(collect(pcl), expected_);
  EXPECT_EQ(collect(listed), expected_);
  EXPECT_EQ(collect(v3), expected_);
  EXPECT_EQ(collect(v4), expected_);

  // Nx4 and Nx3 row-major maps over raw floats (a point per row).
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>> kitti(raw4_.data(), n, 4);
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>> rows3(raw3_.data(), n, 3);
  EXPECT_EQ(collect(kitti), expected_);
  EXPECT_EQ(collect(rows3), expected_);
  // 3xN column-major (a point per column) over the same contiguous x, y, z triples.
  const Eigen::Map<const Eigen::Matrix3Xf> cols3(raw3_.data(), 3, n);
  EXPECT_EQ(collect(cols3), expected_);
  // Both dimensions dynamic: the storage order decides.
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> dyn_rows(raw4_.data(),
                                                                                                         n, 4);
  const Eigen::Map<const Eigen::MatrixXf> dyn_cols(raw3_.data(), 3, n);
  EXPECT_EQ(collect(dyn_rows), expected_);
  EXPECT_EQ(collect(dyn_cols), expected_);
  static_assert(offroad::kEigenPointsAreRows<Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>>);
  static_assert(!offroad::kEigenPointsAreRows<Eigen::Matrix3Xf>);
  static_assert(offroad::kEigenPointsAreRows<Eigen::Matrix<double, Eigen::Dynamic, 3>>);
}

TEST_F(PointAccess, MapsReadTheCallersBufferWithoutCopying) {
  const auto n = static_cast<Eigen::Index>(expected_.size());
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>> kitti(raw4_.data(), n, 4);
  raw4_[4 * 10 + 2] = 123.0f;  // a change after mapping is seen: the map aliases the buffer
  const auto got = collect(kitti);
  EXPECT_EQ(got[10][2], 123.0f);
}

TEST_F(PointAccess, RasterizerGivesIdenticalLayersForEveryLayout) {
  offroad::WrappingGridParams grid;
  grid.size_cells = 128;
  grid.resolution_m = 0.5;
  offroad::ScanRasterizer rasterizer;
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.translate(Eigen::Vector3f(-3.0f, 4.0f, 1.0f));
  pose.rotate(Eigen::AngleAxisf(0.3f, Eigen::Vector3f(0.2f, 0.1f, 1.0f).normalized()));
  const auto n = static_cast<Eigen::Index>(expected_.size());
  std::vector<PclLikePoint> pcl;
  for (const auto& p : expected_) pcl.push_back({p[0], p[1], p[2], 1.0f});
  const Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>> kitti(raw4_.data(), n, 4);
  const Eigen::Map<const Eigen::Matrix3Xf> cols3(raw3_.data(), 3, n);

  offroad::ScanLayers a(grid), b(grid), c(grid);
  const auto sa = rasterizer.rasterize(pcl, pose, a);
  const auto sb = rasterizer.rasterize(kitti, pose, b);
  const auto sc = rasterizer.rasterize(cols3, pose, c);
  ASSERT_GT(sa.points_used, 30u);
  EXPECT_EQ(sa.points_used, sb.points_used);
  EXPECT_EQ(sa.points_used, sc.points_used);
  offroad::GridArray<float> la, lb, lc;
  for (auto layer : {offroad::ScanLayer::kMaxHeight, offroad::ScanLayer::kMinHeight, offroad::ScanLayer::kCertainty,
                     offroad::ScanLayer::kObstacle}) {
    a.extract(layer, la);
    b.extract(layer, lb);
    c.extract(layer, lc);
    EXPECT_TRUE((la == lb || (la.isNaN() && lb.isNaN())).all());
    EXPECT_TRUE((la == lc || (la.isNaN() && lc.isNaN())).all());
  }
}

}  // namespace
