// NormalizedConvolution against a direct (non-separable) 2D reference, exactness where data
// exist, and holes in planes and ramps.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "offroad/filters/normalized_convolution.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::GridArray;
using offroad::NormalizedConvolution;
using offroad::NormalizedConvolutionParams;

template <typename Scalar>
struct Reference {
  GridArray<Scalar> height, certainty, support;
};

// Direct 2D evaluation of the documented rule, in long double, with a 2D (non-separable) kernel
// built from the Gaussian formula independently of the class.
template <typename Scalar>
Reference<Scalar> reference(const GridArray<Scalar>& h, const GridArray<Scalar>& c,
                            const NormalizedConvolutionParams& p) {
  const int rows = static_cast<int>(h.rows());
  const int cols = static_cast<int>(h.cols());
  const int r = p.radius_cells;
  std::vector<long double> g2(static_cast<std::size_t>((2 * r + 1) * (2 * r + 1)));
  long double total = 0;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      const long double v =
          std::exp(-static_cast<long double>(dx * dx + dy * dy) / (2.0L * p.sigma_cells * p.sigma_cells));
      g2[static_cast<std::size_t>((dy + r) * (2 * r + 1) + dx + r)] = v;
      total += v;
    }
  }
  Reference<Scalar> out{GridArray<Scalar>(rows, cols), GridArray<Scalar>(rows, cols), GridArray<Scalar>(rows, cols)};
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      long double num = 0, den = 0;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= rows || xx >= cols) continue;
          const Scalar hv = h(yy, xx), cv = c(yy, xx);
          if (!std::isfinite(hv) || !(cv > 0)) continue;
          const long double wgt = g2[static_cast<std::size_t>((dy + r) * (2 * r + 1) + dx + r)] / total;
          num += wgt * cv * hv;
          den += wgt * cv;
        }
      }
      out.support(y, x) = static_cast<Scalar>(den);
      const bool observed = std::isfinite(h(y, x)) && c(y, x) > p.observed_min_certainty;
      if (observed) {
        out.height(y, x) = h(y, x);
        out.certainty(y, x) = c(y, x);
      } else if (den >= p.min_support) {
        out.height(y, x) = static_cast<Scalar>(num / den);
        out.certainty(y, x) = static_cast<Scalar>(den);
      } else {
        out.height(y, x) = std::numeric_limits<Scalar>::quiet_NaN();
        out.certainty(y, x) = 0;
      }
    }
  }
  return out;
}

template <typename Scalar>
bool same_bits(Scalar a, Scalar b) {
  return std::memcmp(&a, &b, sizeof(Scalar)) == 0;
}

template <typename Scalar>
class NormalizedConvolutionTest : public ::testing::Test {};
using Scalars = ::testing::Types<float, double>;
// Readable test names (float/double); a name generator also keeps clang's -Wpedantic quiet about
// the macro's empty variadic argument.
struct ScalarNames {
  template <typename T>
  static std::string GetName(int) {
    return std::is_same_v<T, float> ? "float" : "double";
  }
};
TYPED_TEST_SUITE(NormalizedConvolutionTest, Scalars, ScalarNames);

TYPED_TEST(NormalizedConvolutionTest, MatchesDirect2DReferenceOnRandomMaps) {
  using Scalar = TypeParam;
  const unsigned seed = 20261213;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double tol = std::is_same_v<Scalar, float> ? 2e-5 : 1e-12;
  for (int trial = 0; trial < 6; ++trial) {
    NormalizedConvolutionParams p;
    p.radius_cells = 1 + trial % 4;
    p.sigma_cells = 0.6 + 0.4 * trial;
    p.min_support = 0.02 + 0.05 * trial;
    p.observed_min_certainty = trial % 2 == 0 ? 0.0 : 0.5;
    const int rows = 37 + trial, cols = 53 - trial;
    GridArray<Scalar> h(rows, cols), c(rows, cols);
    const double hole_fraction = 0.2 + 0.12 * trial;
    long expected_invalid = 0;
    for (int y = 0; y < rows; ++y) {
      for (int x = 0; x < cols; ++x) {
        h(y, x) = static_cast<Scalar>(10.0 * uni(rng) - 5.0);
        c(y, x) = uni(rng) < hole_fraction ? Scalar(0) : static_cast<Scalar>(uni(rng) < 0.5 ? 1.0 : uni(rng));
        const double bad = uni(rng);
        if (bad < 0.03) {
          expected_invalid += c(y, x) > 0;
          h(y, x) = std::numeric_limits<Scalar>::quiet_NaN();
        } else if (bad < 0.04) {
          expected_invalid += c(y, x) > 0;
          h(y, x) = std::numeric_limits<Scalar>::infinity();
        } else if (bad < 0.05) {
          expected_invalid += 1;
          c(y, x) = std::numeric_limits<Scalar>::quiet_NaN();
        } else if (c(y, x) == 0 && bad < 0.3) {
          h(y, x) = std::numeric_limits<Scalar>::quiet_NaN();  // the usual encoding of unknown
        }
      }
    }
    const auto ref = reference(h, c, p);
    NormalizedConvolution<Scalar> nc(p, cols, rows);
    GridArray<Scalar> hf, cf;
    const auto stats = nc.apply(h, c, hf, cf);
    ASSERT_EQ(hf.rows(), rows);
    ASSERT_EQ(cf.cols(), cols);
    EXPECT_EQ(stats.invalid, expected_invalid);
    long observed = 0, filled = 0, unknown = 0, compared = 0;
    for (int y = 0; y < rows; ++y) {
      for (int x = 0; x < cols; ++x) {
        const bool is_observed = std::isfinite(h(y, x)) && c(y, x) > p.observed_min_certainty;
        const double margin = std::abs(static_cast<double>(ref.support(y, x)) - p.min_support);
        if (is_observed) {
          ++observed;
          EXPECT_TRUE(same_bits(hf(y, x), h(y, x))) << y << "," << x;
          EXPECT_TRUE(same_bits(cf(y, x), c(y, x))) << y << "," << x;
          continue;
        }
        if (margin < 1e-4) continue;  // the threshold decision is within rounding: either is right
        ++compared;
        if (std::isnan(ref.height(y, x))) {
          ++unknown;
          EXPECT_TRUE(std::isnan(hf(y, x))) << y << "," << x << " got " << hf(y, x);
          EXPECT_EQ(cf(y, x), Scalar(0));
        } else {
          ++filled;
          EXPECT_NEAR(hf(y, x), ref.height(y, x), tol * 10) << y << "," << x;
          EXPECT_NEAR(cf(y, x), ref.certainty(y, x), tol) << y << "," << x;
        }
      }
    }
    EXPECT_EQ(stats.observed, observed);
    EXPECT_GT(filled, 20) << "the test must exercise filling";
    EXPECT_GT(unknown + (trial < 2 ? 1 : 0), 0);
    EXPECT_GT(compared, rows * cols / 10);
    EXPECT_EQ(stats.observed + stats.filled + stats.unknown, static_cast<long>(rows) * cols);
  }
}

TYPED_TEST(NormalizedConvolutionTest, FullyCertainMapIsReturnedExactly) {
  using Scalar = TypeParam;
  const unsigned seed = 7;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 3.0);
  GridArray<Scalar> h(64, 48), c = GridArray<Scalar>::Ones(64, 48);
  for (Eigen::Index i = 0; i < h.size(); ++i) h.data()[i] = static_cast<Scalar>(normal(rng));
  for (const double observed_min : {0.0, 0.999}) {
    NormalizedConvolutionParams p;
    p.observed_min_certainty = observed_min;
    NormalizedConvolution<Scalar> nc(p, 48, 64);
    GridArray<Scalar> hf, cf;
    const auto stats = nc.apply(h, c, hf, cf);
    EXPECT_EQ(stats.observed, 64 * 48);
    EXPECT_EQ(stats.filled, 0);
    EXPECT_EQ(stats.unknown, 0);
    for (Eigen::Index i = 0; i < h.size(); ++i) {
      ASSERT_TRUE(same_bits(hf.data()[i], h.data()[i]));
      ASSERT_EQ(cf.data()[i], Scalar(1));
    }
  }
}

TYPED_TEST(NormalizedConvolutionTest, HoleInAPlaneIsFilledWithThePlane) {
  using Scalar = TypeParam;
  const int n = 40;
  GridArray<Scalar> h = GridArray<Scalar>::Constant(n, n, Scalar(2.75)), c = GridArray<Scalar>::Ones(n, n);
  // A 4 x 4 hole, and a hole touching the grid's corner (zero padding must not pull it down).
  for (int y = 10; y < 14; ++y)
    for (int x = 20; x < 24; ++x) h(y, x) = std::numeric_limits<Scalar>::quiet_NaN(), c(y, x) = 0;
  for (int y = 0; y < 2; ++y)
    for (int x = 0; x < 2; ++x) h(y, x) = std::numeric_limits<Scalar>::quiet_NaN(), c(y, x) = 0;
  NormalizedConvolution<Scalar> nc(NormalizedConvolutionParams{}, n, n);
  GridArray<Scalar> hf, cf;
  const auto stats = nc.apply(h, c, hf, cf);
  EXPECT_EQ(stats.filled, 16 + 4);
  EXPECT_EQ(stats.unknown, 0);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      ASSERT_NEAR(hf(y, x), Scalar(2.75), Scalar(1e-5)) << y << "," << x;
      ASSERT_GT(cf(y, x), Scalar(0));
      ASSERT_LE(cf(y, x), Scalar(1));
    }
  }
  // The centre of the hole is the least supported cell of it.
  EXPECT_LT(cf(11, 21), cf(10, 20));
}

TYPED_TEST(NormalizedConvolutionTest, HoleInARampIsFilledWithTheRamp) {
  using Scalar = TypeParam;
  const int n = 48;
  const double res = 0.2, slope = 0.3;
  auto ramp = [&](int x) { return static_cast<Scalar>(slope * (x + 0.5) * res); };
  GridArray<Scalar> h(n, n), c = GridArray<Scalar>::Ones(n, n);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) h(y, x) = ramp(x);
  // A band of unknown rows across the ramp: along x the data are symmetric about every cell, so
  // the filled value is the ramp itself (away from the x edges, where the grid ends).
  for (int y = 20; y < 24; ++y)
    for (int x = 0; x < n; ++x) h(y, x) = std::numeric_limits<Scalar>::quiet_NaN(), c(y, x) = 0;
  // A square hole: the data around an off-centre cell are not symmetric, so zeroth-order
  // normalized convolution is biased towards the nearer side, but by less than slope * radius.
  for (int y = 34; y < 38; ++y)
    for (int x = 20; x < 24; ++x) h(y, x) = std::numeric_limits<Scalar>::quiet_NaN(), c(y, x) = 0;
  NormalizedConvolutionParams p;
  NormalizedConvolution<Scalar> nc(p, n, n);
  GridArray<Scalar> hf, cf;
  nc.apply(h, c, hf, cf);
  const double tol = std::is_same_v<Scalar, float> ? 2e-5 : 1e-12;
  for (int y = 20; y < 24; ++y)
    for (int x = p.radius_cells; x < n - p.radius_cells; ++x) ASSERT_NEAR(hf(y, x), ramp(x), tol) << y << "," << x;
  for (int y = 34; y < 38; ++y) {
    for (int x = 20; x < 24; ++x) {
      ASSERT_FALSE(std::isnan(hf(y, x)));
      EXPECT_LE(std::abs(hf(y, x) - ramp(x)), slope * res * p.radius_cells);
    }
    // Symmetric about the hole's centre line: mirrored cells are biased by opposite amounts.
    EXPECT_NEAR(hf(y, 20) - ramp(20), -(hf(y, 23) - ramp(23)), 1e-4);
  }
}

TYPED_TEST(NormalizedConvolutionTest, MinimumSupportBoundsHowFarItFills) {
  using Scalar = TypeParam;
  const int n = 40;
  NormalizedConvolutionParams p;
  p.radius_cells = 4;
  p.sigma_cells = 1.5;
  p.min_support = 0.1;
  // Data on rows y < 20 only (a straight edge); away from the x edges the support at a row d
  // cells past the edge is the 1D tail sum_{k >= d} g[k].
  GridArray<Scalar> h = GridArray<Scalar>::Constant(n, n, Scalar(1)), c = GridArray<Scalar>::Zero(n, n);
  c.topRows(20).setOnes();
  h.bottomRows(20).setConstant(std::numeric_limits<Scalar>::quiet_NaN());
  NormalizedConvolution<Scalar> nc(p, n, n);
  GridArray<Scalar> hf, cf;
  nc.apply(h, c, hf, cf);
  const auto& g = nc.kernel();
  for (int d = 1; d <= 19; ++d) {
    double tail = 0;
    for (int k = d; k <= p.radius_cells; ++k) tail += g[static_cast<std::size_t>(p.radius_cells + k)];
    const int y = 19 + d;
    const int x = n / 2;
    if (tail >= p.min_support) {
      EXPECT_NEAR(cf(y, x), tail, 1e-5) << "d=" << d;
      EXPECT_NEAR(hf(y, x), Scalar(1), 1e-5);
    } else {
      EXPECT_TRUE(std::isnan(hf(y, x))) << "d=" << d;
      EXPECT_EQ(cf(y, x), Scalar(0));
    }
    if (d > p.radius_cells) {
      EXPECT_TRUE(std::isnan(hf(y, x))) << "never beyond the kernel";
    }
  }
  // At these parameters two rows are filled: tail(2) = 0.15, tail(3) = 0.045.
  EXPECT_FALSE(std::isnan(hf(21, n / 2)));
  EXPECT_TRUE(std::isnan(hf(22, n / 2)));
}

TYPED_TEST(NormalizedConvolutionTest, InPlaceEqualsOutOfPlace) {
  using Scalar = TypeParam;
  const unsigned seed = 99;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  GridArray<Scalar> h(30, 30), c(30, 30);
  for (Eigen::Index i = 0; i < h.size(); ++i) {
    const bool known = uni(rng) < 0.6;
    h.data()[i] = known ? static_cast<Scalar>(uni(rng)) : std::numeric_limits<Scalar>::quiet_NaN();
    c.data()[i] = known ? Scalar(1) : Scalar(0);
  }
  NormalizedConvolution<Scalar> nc(NormalizedConvolutionParams{}, 30, 30);
  GridArray<Scalar> hf, cf;
  nc.apply(h, c, hf, cf);
  nc.apply(h, c, h, c);
  for (Eigen::Index i = 0; i < h.size(); ++i) {
    ASSERT_TRUE(same_bits(h.data()[i], hf.data()[i]));
    ASSERT_TRUE(same_bits(c.data()[i], cf.data()[i]));
  }
}

// apply() with a support rectangle (the cells with weight) equals apply() on the whole grid, bit
// for bit, in the cells it writes (the support grown by the radius), and writes nothing else; at
// radii with compile-time taps (3) and without (7), on widths that are not a multiple of 8.
TYPED_TEST(NormalizedConvolutionTest, SupportRegionEqualsWholeGrid) {
  using Scalar = TypeParam;
  const unsigned seed = 1618;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int rows = 57, cols = 83;
  const Scalar nan = std::numeric_limits<Scalar>::quiet_NaN();
  for (const int radius : {3, 7}) {
    for (const offroad::CellRect support :
         {offroad::CellRect{11, 9, 60, 40}, offroad::CellRect{0, 30, 83, 57}, offroad::CellRect{40, 0, 41, 1}}) {
      GridArray<Scalar> h(rows, cols), c(rows, cols);
      for (int y = 0; y < rows; ++y) {
        for (int x = 0; x < cols; ++x) {
          const bool inside = support.contains(x, y);
          const bool known = inside && uni(rng) < 0.6;
          // Outside the support: no weight, but any height (the rule ignores it).
          h(y, x) = known || uni(rng) < 0.5 ? static_cast<Scalar>(4.0 * uni(rng)) : nan;
          c(y, x) = known ? static_cast<Scalar>(uni(rng) < 0.5 ? 1.0 : uni(rng)) : Scalar(0);
        }
      }
      NormalizedConvolutionParams p;
      p.radius_cells = radius;
      p.sigma_cells = 0.5 * radius;
      p.min_support = 0.05;
      NormalizedConvolution<Scalar> nc(p, cols, rows);
      GridArray<Scalar> hf, cf;
      const auto full = nc.apply(h, c, hf, cf);
      const Scalar sentinel = Scalar(-777);
      GridArray<Scalar> hr = GridArray<Scalar>::Constant(rows, cols, sentinel), cr = hr;
      const auto part = nc.apply(h, c, hr, cr, support);
      EXPECT_EQ(part.observed, full.observed);
      EXPECT_EQ(part.filled, full.filled);
      EXPECT_EQ(part.unknown, full.unknown);
      EXPECT_EQ(part.invalid, full.invalid);
      if (support.cells() > 1) {
        EXPECT_GT(full.filled, 0);
      }
      const offroad::CellRect out = nc.output_region(support);
      EXPECT_EQ(out, support.grown(radius, cols, rows));
      for (int y = 0; y < rows; ++y) {
        for (int x = 0; x < cols; ++x) {
          if (out.contains(x, y)) {
            ASSERT_TRUE(same_bits(hr(y, x), hf(y, x))) << radius << ": " << y << "," << x;
            ASSERT_TRUE(same_bits(cr(y, x), cf(y, x))) << radius << ": " << y << "," << x;
          } else {
            ASSERT_TRUE(std::isnan(hf(y, x)) && cf(y, x) == Scalar(0)) << "unknown outside the region";
            ASSERT_EQ(hr(y, x), sentinel);
            ASSERT_EQ(cr(y, x), sentinel);
          }
        }
      }
    }
  }
}

// A radius beyond the compile-time taps (runtime loop) against the direct 2D reference.
TYPED_TEST(NormalizedConvolutionTest, LargeRadiusMatchesDirect2DReference) {
  using Scalar = TypeParam;
  const unsigned seed = 8;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const int rows = 40, cols = 45;
  GridArray<Scalar> h(rows, cols), c(rows, cols);
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      const bool known = uni(rng) < 0.3;
      h(y, x) = known ? static_cast<Scalar>(uni(rng)) : std::numeric_limits<Scalar>::quiet_NaN();
      c(y, x) = known ? static_cast<Scalar>(uni(rng)) : Scalar(0);
    }
  }
  NormalizedConvolutionParams p;
  p.radius_cells = 9;
  p.sigma_cells = 3.0;
  p.min_support = 0.01;
  const auto ref = reference(h, c, p);
  NormalizedConvolution<Scalar> nc(p, cols, rows);
  GridArray<Scalar> hf, cf;
  nc.apply(h, c, hf, cf);
  const double tol = std::is_same_v<Scalar, float> ? 2e-5 : 1e-12;
  long compared = 0;
  for (int y = 0; y < rows; ++y) {
    for (int x = 0; x < cols; ++x) {
      if (std::abs(static_cast<double>(ref.support(y, x)) - p.min_support) < 1e-4) continue;
      ++compared;
      if (std::isnan(ref.height(y, x))) {
        ASSERT_TRUE(std::isnan(hf(y, x)));
      } else {
        ASSERT_NEAR(hf(y, x), ref.height(y, x), tol * 10) << y << "," << x;
        ASSERT_NEAR(cf(y, x), ref.certainty(y, x), tol) << y << "," << x;
      }
    }
  }
  EXPECT_GT(compared, rows * cols / 2);
}

// The AVX-512 build of the float sweep (used where the CPU has it) gives the SSE2 build's bits
// and counts: radii with compile-time taps (1..5) and the runtime-radius path (7), widths that
// leave 16-, 8- and 1-cell tails, NaN / Inf heights, NaN and partial certainties, support regions.
TEST(NormalizedConvolutionBuilds, Avx512BuildEqualsTheSse2BuildBitForBit) {
  const unsigned seed = 4711;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::printf("[ fill ] AVX-512 build: %s\n",
              NormalizedConvolution<float>(NormalizedConvolutionParams{}, 8, 8).uses_avx512() ? "used" : "not used");
  for (const int radius : {1, 2, 3, 5, 7}) {
    for (const int cols : {61, 96, 131}) {
      const int rows = 45;
      NormalizedConvolutionParams wide;
      wide.radius_cells = radius;
      wide.sigma_cells = 0.5 + 0.4 * radius;
      wide.observed_min_certainty = radius % 2 == 0 ? 0.5 : 0.0;
      NormalizedConvolutionParams narrow = wide;
      narrow.use_avx512_if_available = false;
      NormalizedConvolution<float> a(wide, cols, rows), b(narrow, cols, rows);
      EXPECT_FALSE(b.uses_avx512());
      GridArray<float> h(rows, cols), c(rows, cols);
      for (int y = 0; y < rows; ++y) {
        for (int x = 0; x < cols; ++x) {
          h(y, x) = static_cast<float>(6.0 * uni(rng) - 3.0);
          const double u = uni(rng);
          c(y, x) = u < 0.35 ? 0.0f : u < 0.7 ? 1.0f : static_cast<float>(uni(rng));
          const double bad = uni(rng);
          if (bad < 0.02) h(y, x) = std::numeric_limits<float>::quiet_NaN();
          if (bad > 0.98) h(y, x) = std::numeric_limits<float>::infinity();
          if (bad > 0.49 && bad < 0.5) c(y, x) = std::numeric_limits<float>::quiet_NaN();
        }
      }
      for (const offroad::CellRect support :
           {offroad::CellRect::all(cols, rows), offroad::CellRect{5, 3, cols - 9, rows - 2}}) {
        GridArray<float> h0, c0, h1, c1;
        const auto s0 = a.apply(h, c, h0, c0, support);
        const auto s1 = b.apply(h, c, h1, c1, support);
        EXPECT_EQ(s0.observed, s1.observed);
        EXPECT_EQ(s0.filled, s1.filled);
        EXPECT_EQ(s0.unknown, s1.unknown);
        EXPECT_EQ(s0.invalid, s1.invalid);
        const offroad::CellRect out = a.output_region(support);
        for (int y = out.y0; y < out.y1; ++y) {
          for (int x = out.x0; x < out.x1; ++x) {
            ASSERT_TRUE(same_bits(h0(y, x), h1(y, x))) << radius << " " << cols << " " << y << "," << x;
            ASSERT_TRUE(same_bits(c0(y, x), c1(y, x))) << radius << " " << cols << " " << y << "," << x;
          }
        }
      }
    }
  }
}

TEST(NormalizedConvolutionParams, ValidateNamesTheField) {
  auto expect_field = [](NormalizedConvolutionParams p, const char* field) {
    try {
      p.validate();
      ADD_FAILURE() << "no exception for " << field;
    } catch (const offroad::InvalidParameter& e) {
      EXPECT_EQ(e.parameter(), field);
    }
  };
  NormalizedConvolutionParams p;
  p.sigma_cells = 0;
  expect_field(p, "sigma_cells");
  p = {};
  p.radius_cells = 0;
  expect_field(p, "radius_cells");
  p = {};
  p.min_support = 0;
  expect_field(p, "min_support");
  p = {};
  p.observed_min_certainty = 1.0;
  expect_field(p, "observed_min_certainty");
  p = {};
  p.min_support = std::numeric_limits<double>::quiet_NaN();
  expect_field(p, "min_support");
  EXPECT_THROW(offroad::NormalizedConvolutionf(NormalizedConvolutionParams{}, 0, 5), offroad::InvalidParameter);
}

}  // namespace
