// Gradient of analytic surfaces and against a naive branchy reference with unknown cells.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <utility>

#include "offroad/filters/gradient.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::Gradient;
using offroad::GradientParams;
using offroad::GridArray;

template <typename Scalar>
class GradientTest : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
// Readable test names (float/double); a name generator also keeps clang's -Wpedantic quiet about
// the macro's empty variadic argument.
struct GradientScalarNames {
  template <typename T>
  static std::string GetName(int) {
    return std::is_same_v<T, float> ? "float" : "double";
  }
};
TYPED_TEST_SUITE(GradientTest, Scalars, GradientScalarNames);

template <typename Scalar>
double tolerance() {
  return std::is_same_v<Scalar, float> ? 2e-4 : 1e-9;
}

TYPED_TEST(GradientTest, PlaneIsExactEverywhereIncludingEdges) {
  using Scalar = TypeParam;
  const double res = 0.2, a = 0.35, b = -1.2;
  const int rows = 23, cols = 31;
  GridArray<Scalar> h(rows, cols);
  for (int y = 0; y < rows; ++y)
    for (int x = 0; x < cols; ++x) h(y, x) = static_cast<Scalar>(a * (x + 0.5) * res + b * (y + 0.5) * res + 4.0);
  Gradient<Scalar> grad(GradientParams{res}, cols, rows);
  GridArray<Scalar> s, gx, gy;
  EXPECT_EQ(grad.compute(h, s, gx, gy), rows * cols);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      ASSERT_NEAR(gx(y, x), a, tolerance<Scalar>() * 10) << y << "," << x;
      ASSERT_NEAR(gy(y, x), b, tolerance<Scalar>() * 10) << y << "," << x;
      ASSERT_NEAR(s(y, x), std::hypot(a, b), tolerance<Scalar>() * 10);
    }
  }
}

TYPED_TEST(GradientTest, ParaboloidCentralInsideOneSidedAtEdges) {
  using Scalar = TypeParam;
  const double res = 0.25, k = 0.4;
  const int n = 20;
  auto coord = [&](int i) { return (i + 0.5) * res - 2.5; };
  GridArray<Scalar> h(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) h(y, x) = static_cast<Scalar>(k * (coord(x) * coord(x) + coord(y) * coord(y)));
  Gradient<Scalar> grad(GradientParams{res}, n, n);
  GridArray<Scalar> s, gx, gy;
  grad.compute(h, s, gx, gy);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      // Central differences are exact on a quadratic; a one-sided difference is off by k * res.
      double ex = 2 * k * coord(x), ey = 2 * k * coord(y);
      if (x == 0) ex += k * res;
      if (x == n - 1) ex -= k * res;
      if (y == 0) ey += k * res;
      if (y == n - 1) ey -= k * res;
      ASSERT_NEAR(gx(y, x), ex, tolerance<Scalar>()) << y << "," << x;
      ASSERT_NEAR(gy(y, x), ey, tolerance<Scalar>()) << y << "," << x;
      ASSERT_NEAR(s(y, x), std::hypot(ex, ey), tolerance<Scalar>());
      if (x > 0 && x < n - 1) {
        ASSERT_NEAR(gx(y, x), 2 * k * coord(x), tolerance<Scalar>());
      }
    }
  }
}

// The documented rule, written with branches.
template <typename Scalar>
double naive_axis(const GridArray<Scalar>& h, int y, int x, int dy, int dx, double res) {
  const auto known = [&](int yy, int xx) {
    return yy >= 0 && xx >= 0 && yy < h.rows() && xx < h.cols() && std::isfinite(h(yy, xx));
  };
  if (!known(y, x)) return std::numeric_limits<double>::quiet_NaN();
  const bool m = known(y - dy, x - dx), p = known(y + dy, x + dx);
  const double c = h(y, x);
  if (m && p) return (h(y + dy, x + dx) - h(y - dy, x - dx)) / (2 * res);
  if (p) return (h(y + dy, x + dx) - c) / res;
  if (m) return (c - h(y - dy, x - dx)) / res;
  return std::numeric_limits<double>::quiet_NaN();
}

TYPED_TEST(GradientTest, MatchesNaiveReferenceNextToUnknownCells) {
  using Scalar = TypeParam;
  const unsigned seed = 4242;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double res = 0.2;
  const int rows = 41, cols = 29;
  GridArray<Scalar> h(rows, cols);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const double u = uni(rng);
      h(y, x) = u < 0.3    ? std::numeric_limits<Scalar>::quiet_NaN()
                : u < 0.32 ? std::numeric_limits<Scalar>::infinity()
                           : static_cast<Scalar>(3.0 * uni(rng));
    }
  }
  Gradient<Scalar> grad(GradientParams{res}, cols, rows);
  GridArray<Scalar> s, gx, gy;
  const long known = grad.compute(h, s, gx, gy);
  long expected_known = 0, one_sided = 0, isolated = 0;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const double ex = naive_axis(h, y, x, 0, 1, res), ey = naive_axis(h, y, x, 1, 0, res);
      if (std::isnan(ex)) {
        ASSERT_TRUE(std::isnan(gx(y, x))) << y << "," << x;
      } else {
        ASSERT_NEAR(gx(y, x), ex, tolerance<Scalar>() * 100) << y << "," << x;
      }
      if (std::isnan(ey)) {
        ASSERT_TRUE(std::isnan(gy(y, x))) << y << "," << x;
      } else {
        ASSERT_NEAR(gy(y, x), ey, tolerance<Scalar>() * 100) << y << "," << x;
      }
      const bool k = !std::isnan(ex) && !std::isnan(ey);
      expected_known += k;
      if (k) {
        ASSERT_NEAR(s(y, x), std::hypot(ex, ey), tolerance<Scalar>() * 100);
      } else {
        ASSERT_TRUE(std::isnan(s(y, x)));
      }
      if (std::isfinite(h(y, x)) && x > 0 && x + 1 < cols && std::isfinite(h(y, x - 1)) != std::isfinite(h(y, x + 1)))
        ++one_sided;
      if (std::isfinite(h(y, x)) && std::isnan(ex)) ++isolated;
    }
  }
  EXPECT_EQ(known, expected_known);
  EXPECT_GT(one_sided, 50) << "the map must exercise one-sided differences";
  EXPECT_GT(isolated, 5) << "and cells with no known neighbour";
}

// A map the size of the vector paths: smooth terrain with scattered NaN / Inf cells, an unknown
// block and an unknown row; widths not a multiple of 4, so every kind of block and tail occurs.
template <typename Scalar>
GridArray<Scalar> mostly_known_map(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  GridArray<Scalar> h(rows, cols);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const double u = uni(rng);
      h(y, x) = u < 0.02    ? std::numeric_limits<Scalar>::quiet_NaN()
                : u < 0.025 ? std::numeric_limits<Scalar>::infinity()
                            : static_cast<Scalar>(std::sin(0.1 * x) + 0.03 * y + 0.01 * uni(rng));
    }
  }
  for (int y = 20; y < 31; ++y)
    for (int x = 40; x < 57; ++x) h(y, x) = std::numeric_limits<Scalar>::quiet_NaN();
  for (int x = 0; x < cols; ++x) h(45, x) = std::numeric_limits<Scalar>::quiet_NaN();
  return h;
}

TYPED_TEST(GradientTest, LargeMapWithUnknownRegionsMatchesNaive) {
  using Scalar = TypeParam;
  const unsigned seed = 31337;
  OFFROAD_PRINT_SEED(seed);
  const double res = 0.2;
  const int rows = 67, cols = 131;
  const GridArray<Scalar> h = mostly_known_map<Scalar>(rows, cols, seed);
  Gradient<Scalar> grad(GradientParams{res}, cols, rows);
  GridArray<Scalar> s, gx, gy;
  const long known = grad.compute(h, s, gx, gy);
  long expected_known = 0;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const double ex = naive_axis(h, y, x, 0, 1, res), ey = naive_axis(h, y, x, 1, 0, res);
      ASSERT_EQ(std::isnan(gx(y, x)), std::isnan(ex)) << y << "," << x;
      ASSERT_EQ(std::isnan(gy(y, x)), std::isnan(ey)) << y << "," << x;
      if (!std::isnan(ex)) {
        ASSERT_NEAR(gx(y, x), ex, tolerance<Scalar>() * 100) << y << "," << x;
      }
      if (!std::isnan(ey)) {
        ASSERT_NEAR(gy(y, x), ey, tolerance<Scalar>() * 100) << y << "," << x;
      }
      if (!std::isnan(ex) && !std::isnan(ey)) {
        ++expected_known;
        ASSERT_NEAR(s(y, x), std::hypot(ex, ey), tolerance<Scalar>() * 100) << y << "," << x;
      } else {
        ASSERT_TRUE(std::isnan(s(y, x))) << y << "," << x;
      }
    }
  }
  EXPECT_EQ(known, expected_known);
  EXPECT_GT(known, rows * cols * 3 / 4);
}

// compute() on a region equals compute() on a grid that is unknown outside it, bit for bit, and
// leaves the cells outside the region alone.
TYPED_TEST(GradientTest, RegionEqualsWholeGridUnknownOutside) {
  using Scalar = TypeParam;
  const unsigned seed = 2718;
  OFFROAD_PRINT_SEED(seed);
  const int rows = 67, cols = 131;
  const GridArray<Scalar> h = mostly_known_map<Scalar>(rows, cols, seed);
  Gradient<Scalar> grad(GradientParams{0.2}, cols, rows);
  for (const offroad::CellRect r : {offroad::CellRect{13, 5, 118, 60}, offroad::CellRect{0, 0, cols, 1},
                                    offroad::CellRect{1, 2, 6, 67}, offroad::CellRect{-5, -5, 200, 200}}) {
    GridArray<Scalar> masked = GridArray<Scalar>::Constant(rows, cols, std::numeric_limits<Scalar>::quiet_NaN());
    const offroad::CellRect c = r.clipped(cols, rows);
    masked.block(c.y0, c.x0, c.height(), c.width()) = h.block(c.y0, c.x0, c.height(), c.width());
    GridArray<Scalar> s0, x0, y0;
    const long known0 = grad.compute(masked, s0, x0, y0);
    const Scalar sentinel = Scalar(12345);
    GridArray<Scalar> s1 = GridArray<Scalar>::Constant(rows, cols, sentinel), x1 = s1, y1 = s1;
    const long known1 = grad.compute(h, s1, x1, y1, r);
    EXPECT_EQ(known0, known1);
    for (int y = 0; y < rows; ++y) {
      for (int x = 0; x < cols; ++x) {
        if (c.contains(x, y)) {
          ASSERT_EQ(std::memcmp(&s0(y, x), &s1(y, x), sizeof(Scalar)), 0) << y << "," << x;
          ASSERT_EQ(std::memcmp(&x0(y, x), &x1(y, x), sizeof(Scalar)), 0) << y << "," << x;
          ASSERT_EQ(std::memcmp(&y0(y, x), &y1(y, x), sizeof(Scalar)), 0) << y << "," << x;
        } else {
          ASSERT_EQ(s1(y, x), sentinel);
          ASSERT_EQ(x1(y, x), sentinel);
          ASSERT_EQ(y1(y, x), sentinel);
        }
      }
    }
  }
}

// The AVX-512 build of the float pass (used where the CPU has it) gives the SSE2 build's bits, on
// whole grids and on regions, with every kind of block: all known, all unknown, mixed, and rows
// whose blocks start at another alignment (mostly_known_map needs at least 46 x 57 cells).
TEST(GradientBuilds, Avx512BuildEqualsTheSse2BuildBitForBit) {
  const unsigned seed = 9001;
  OFFROAD_PRINT_SEED(seed);
  GradientParams wide{0.2};
  GradientParams narrow{0.2};
  narrow.use_avx512_if_available = false;
  std::printf("[ gradient ] AVX-512 build: %s\n", Gradient<float>(wide, 8, 8).uses_avx512() ? "used" : "not used");
  for (const auto& size : {std::pair<int, int>{67, 131}, std::pair<int, int>{50, 200}, std::pair<int, int>{48, 61}}) {
    const int rows = size.first, cols = size.second;
    GridArray<float> h = mostly_known_map<float>(rows, cols, seed + static_cast<unsigned>(cols));
    Gradient<float> a(wide, cols, rows), b(narrow, cols, rows);
    EXPECT_FALSE(b.uses_avx512());
    for (const offroad::CellRect r : {offroad::CellRect::all(cols, rows), offroad::CellRect{3, 1, cols - 2, rows - 1},
                                      offroad::CellRect{17, 0, cols, rows}}) {
      GridArray<float> s0, x0, y0, s1, x1, y1;
      s0 = x0 = y0 = s1 = x1 = y1 = GridArray<float>::Zero(rows, cols);
      EXPECT_EQ(a.compute(h, s0, x0, y0, r), b.compute(h, s1, x1, y1, r));
      ASSERT_EQ(std::memcmp(s0.data(), s1.data(), sizeof(float) * static_cast<std::size_t>(s0.size())), 0);
      ASSERT_EQ(std::memcmp(x0.data(), x1.data(), sizeof(float) * static_cast<std::size_t>(x0.size())), 0);
      ASSERT_EQ(std::memcmp(y0.data(), y1.data(), sizeof(float) * static_cast<std::size_t>(y0.size())), 0);
    }
  }
}

// Rows of every width from 1 to 40 cells (a head, a tail and no whole block, or one or two) with
// about a fifth of the cells unknown, on whole grids and on a region starting at column 1: the
// AVX-512 build's masked edge blocks give the SSE2 build's bits.
TEST(GradientBuilds, NarrowRowsGiveTheSse2BuildsBits) {
  const unsigned seed = 4711;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> height(-2.0f, 2.0f), u(0.0f, 1.0f);
  GradientParams wide{0.2};
  GradientParams narrow{0.2};
  narrow.use_avx512_if_available = false;
  for (int cols = 1; cols <= 40; ++cols) {
    const int rows = 5;
    GridArray<float> h(rows, cols);
    for (int iy = 0; iy < rows; ++iy) {
      for (int ix = 0; ix < cols; ++ix)
        h(iy, ix) = u(rng) < 0.2f ? std::numeric_limits<float>::quiet_NaN() : height(rng);
    }
    Gradient<float> a(wide, cols, rows), b(narrow, cols, rows);
    for (const offroad::CellRect r : {offroad::CellRect::all(cols, rows), offroad::CellRect{1, 1, cols, rows - 1}}) {
      GridArray<float> s0, x0, y0, s1, x1, y1;
      s0 = x0 = y0 = s1 = x1 = y1 = GridArray<float>::Zero(rows, cols);
      EXPECT_EQ(a.compute(h, s0, x0, y0, r), b.compute(h, s1, x1, y1, r)) << cols;
      ASSERT_EQ(std::memcmp(s0.data(), s1.data(), sizeof(float) * static_cast<std::size_t>(s0.size())), 0) << cols;
      ASSERT_EQ(std::memcmp(x0.data(), x1.data(), sizeof(float) * static_cast<std::size_t>(x0.size())), 0) << cols;
      ASSERT_EQ(std::memcmp(y0.data(), y1.data(), sizeof(float) * static_cast<std::size_t>(y0.size())), 0) << cols;
    }
  }
}

TEST(GradientParams, ValidateNamesTheField) {
  try {
    GradientParams{0.0}.validate();
    ADD_FAILURE();
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "resolution_m");
  }
}

}  // namespace
