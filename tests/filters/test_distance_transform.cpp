// Truncated and full Euclidean distance transforms against brute force on random masks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "offroad/filters/distance_transform.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::EuclideanDistanceTransform;
using offroad::GridArray;
using offroad::SourceMask;
using offroad::TruncatedDistanceTransform;

SourceMask random_mask(int rows, int cols, double density, std::mt19937& rng) {
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  SourceMask m(rows, cols);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = uni(rng) < density ? std::uint8_t{1} : std::uint8_t{0};
  return m;
}

// Squared distance to the nearest source by looking at every source; -1 when there is none.
GridArray<long> brute_force(const SourceMask& m) {
  GridArray<long> d = GridArray<long>::Constant(m.rows(), m.cols(), -1);
  for (int y = 0; y < m.rows(); ++y) {
    for (int x = 0; x < m.cols(); ++x) {
      long best = -1;
      for (int sy = 0; sy < m.rows(); ++sy)
        for (int sx = 0; sx < m.cols(); ++sx)
          if (m(sy, sx) != 0) {
            const long dd = static_cast<long>(sx - x) * (sx - x) + static_cast<long>(sy - y) * (sy - y);
            if (best < 0 || dd < best) best = dd;
          }
      d(y, x) = best;
    }
  }
  return d;
}

struct Case {
  int rows, cols;
  double density;
};

TEST(TruncatedDistanceTransform, SquaredDistanceMatchesBruteForce) {
  const unsigned seed = 31337;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  long exact_cells = 0;
  for (const Case c :
       {Case{40, 57, 0.002}, Case{63, 31, 0.01}, Case{50, 50, 0.05}, Case{17, 90, 0.2}, Case{33, 33, 0.0}}) {
    const SourceMask m = random_mask(c.rows, c.cols, c.density, rng);
    const auto truth = brute_force(m);
    for (const int radius : {1, 3, 8, 15}) {
      TruncatedDistanceTransform edt(c.cols, c.rows, radius);
      GridArray<std::int16_t> out;
      edt.squared_distance(m, out);
      const long far = static_cast<long>(radius + 1) * (radius + 1);
      ASSERT_EQ(edt.far_value(), far);
      for (int y = 0; y < c.rows; ++y) {
        for (int x = 0; x < c.cols; ++x) {
          const long expected = truth(y, x) < 0 ? far : std::min(truth(y, x), far);
          ASSERT_EQ(out(y, x), expected) << "radius " << radius << " cell " << y << "," << x;
          exact_cells += expected < far && expected > 0;
        }
      }
    }
  }
  EXPECT_GT(exact_cells, 10000);
}

TEST(TruncatedDistanceTransform, WithinIsTheDiskDilation) {
  const unsigned seed = 2718;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  for (const Case c : {Case{45, 61, 0.003}, Case{52, 38, 0.03}, Case{30, 70, 0.15}}) {
    const SourceMask m = random_mask(c.rows, c.cols, c.density, rng);
    const auto truth = brute_force(m);
    TruncatedDistanceTransform edt(c.cols, c.rows, 16);
    for (const double radius : {0.0, 1.0, 1.5, 2.5, 3.0, 7.3, 15.0, 16.0}) {
      SourceMask out;
      const long count = edt.within(m, radius, out);
      long expected_count = 0;
      for (int y = 0; y < c.rows; ++y) {
        for (int x = 0; x < c.cols; ++x) {
          const bool in = truth(y, x) >= 0 && static_cast<double>(truth(y, x)) <= radius * radius + 1e-9;
          expected_count += in;
          ASSERT_EQ(out(y, x), in ? 1 : 0) << "radius " << radius << " cell " << y << "," << x;
        }
      }
      EXPECT_EQ(count, expected_count);
    }
  }
}

TEST(TruncatedDistanceTransform, RejectsRadiiOutsideItsRange) {
  EXPECT_THROW(TruncatedDistanceTransform(10, 10, 0), offroad::InvalidParameter);
  EXPECT_THROW(TruncatedDistanceTransform(10, 10, 127), offroad::InvalidParameter);
  EXPECT_NO_THROW(TruncatedDistanceTransform(10, 10, 126));
}

TEST(TruncatedDistanceTransform, LargestRadiusDoesNotOverflow) {
  // 2 (R + 1)^2 is the largest intermediate value of the 16-bit row pass.
  SourceMask m = SourceMask::Zero(300, 300);
  m(0, 0) = 1;
  TruncatedDistanceTransform edt(300, 300, TruncatedDistanceTransform::kMaxRadiusCells);
  GridArray<std::int16_t> out;
  edt.squared_distance(m, out);
  const int far = edt.far_value();
  for (int y = 0; y < 300; y += 7)
    for (int x = 0; x < 300; x += 5) ASSERT_EQ(out(y, x), std::min(x * x + y * y, far)) << y << "," << x;
}

TEST(EuclideanDistanceTransform, MatchesBruteForce) {
  const unsigned seed = 1618;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  for (const Case c :
       {Case{40, 57, 0.001}, Case{63, 31, 0.01}, Case{50, 50, 0.05}, Case{17, 90, 0.3}, Case{64, 64, 0.9}}) {
    const SourceMask m = random_mask(c.rows, c.cols, c.density, rng);
    const auto truth = brute_force(m);
    EuclideanDistanceTransform edt(c.cols, c.rows);
    GridArray<float> out;
    edt.squared_distance(m, out);
    for (int y = 0; y < c.rows; ++y) {
      for (int x = 0; x < c.cols; ++x) {
        if (truth(y, x) < 0) {
          ASSERT_TRUE(std::isinf(out(y, x)));
        } else {
          ASSERT_EQ(out(y, x), static_cast<float>(truth(y, x))) << y << "," << x;
        }
      }
    }
  }
}

TEST(EuclideanDistanceTransform, EmptyMaskIsInfiniteAndSingleSourceIsExact) {
  EuclideanDistanceTransform edt(37, 23);
  SourceMask m = SourceMask::Zero(23, 37);
  GridArray<float> out;
  edt.squared_distance(m, out);
  EXPECT_TRUE((out == std::numeric_limits<float>::infinity()).all());
  m(5, 30) = 1;
  edt.squared_distance(m, out);
  for (int y = 0; y < 23; ++y)
    for (int x = 0; x < 37; ++x) ASSERT_EQ(out(y, x), static_cast<float>((x - 30) * (x - 30) + (y - 5) * (y - 5)));
}

}  // namespace
