// BodyFilter (this executable's one user of the allocation counter): the points inside the body's box are dropped,
// every other point kept in order; the reference is a plain per-point box test written out in the test.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/mapping/body_filter.hpp"
#include "offroad_alloc_counter.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::BodyFilter;
using offroad::BodyFilterParams;

BodyFilterParams car_box() {
  BodyFilterParams p;
  p.min_m = Eigen::Vector3f(-2.0f, -1.0f, -1.5f);
  p.max_m = Eigen::Vector3f(2.5f, 1.0f, 0.2f);
  return p;
}

TEST(BodyFilter, DropsExactlyThePointsInsideTheBoxAndKeepsTheOrder) {
  const std::uint64_t seed = 20261220;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> u(-4.0f, 4.0f);
  std::vector<Eigen::Vector3f> points(5000);
  for (auto& p : points) p = Eigen::Vector3f(u(rng), u(rng), u(rng));
  points[7] = Eigen::Vector3f(2.5f, 1.0f, 0.2f);                                     // on the corner: inside
  points[8] = Eigen::Vector3f(0.0f, 0.0f, std::numeric_limits<float>::quiet_NaN());  // kept for the rasterizer
  const BodyFilterParams box = car_box();
  std::vector<Eigen::Vector3f> expected;
  for (const auto& p : points) {
    const bool inside = (p.array() >= box.min_m.array()).all() && (p.array() <= box.max_m.array()).all();
    if (!inside) expected.push_back(p);
  }
  BodyFilter filter(box, points.size());
  const BodyFilter::Points kept = filter.apply(points);
  ASSERT_EQ(static_cast<std::size_t>(kept.rows()), expected.size());
  EXPECT_EQ(filter.dropped(), points.size() - expected.size());
  EXPECT_GT(filter.dropped(), 100u);
  for (std::size_t i = 0; i < expected.size(); ++i) {
    const Eigen::Vector3f got = kept.row(static_cast<Eigen::Index>(i)).transpose();
    if (std::isnan(expected[i].z())) {
      EXPECT_TRUE(std::isnan(got.z()));
    } else {
      EXPECT_EQ(got, expected[i]) << i;
    }
  }
}

TEST(BodyFilter, TheDefaultBoxIsEmptyAndKeepsEverything) {
  const Eigen::Matrix<float, 3, Eigen::Dynamic> points = Eigen::Matrix<float, 3, Eigen::Dynamic>::Random(3, 100);
  BodyFilter filter;
  const BodyFilter::Points kept = filter.apply(points);
  ASSERT_EQ(kept.rows(), 100);
  EXPECT_EQ(filter.dropped(), 0u);
  EXPECT_EQ(Eigen::MatrixXf(kept.transpose()), Eigen::MatrixXf(points));
}

TEST(BodyFilter, AllocatesNothingOnceReserved) {
  std::vector<Eigen::Vector3f> points(1000, Eigen::Vector3f(3.0f, 0.0f, 0.0f));
  BodyFilter filter(car_box(), points.size());
  const long before = offroad::test::allocations();
  for (int k = 0; k < 10; ++k) filter.apply(points);
  EXPECT_EQ(offroad::test::allocations(), before);
}

TEST(BodyFilter, ValidateNamesTheField) {
  BodyFilterParams p = car_box();
  p.max_m.x() = -3.0f;
  try {
    BodyFilter f(p);
    FAIL() << "no throw";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("max_m"), std::string::npos) << e.what();
  }
  p = car_box();
  p.min_m.y() = std::numeric_limits<float>::quiet_NaN();
  EXPECT_THROW(BodyFilter{p}, offroad::InvalidParameter);
}

}  // namespace
