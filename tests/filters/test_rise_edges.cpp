// mark_rise_edges against a brute-force reference on random grids with unknown cells and random
// regions, and on a dome: the flagged ring is the foot of the dome, which the central-difference
// slope misses.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>

#include "offroad/filters/cell_rect.hpp"
#include "offroad/filters/gradient.hpp"
#include "offroad/filters/rise_edges.hpp"

namespace {

using offroad::CellRect;
using offroad::GridArray;
using offroad::mark_rise_edges;
constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

// Written from the definition, with no shared code: the neighbours inside the region that are
// known and higher than h + rise.
bool rises_naive(const GridArray<float>& h, float rise, const CellRect& r, int y, int x) {
  if (!std::isfinite(h(y, x))) return false;
  const int dy[4] = {-1, 1, 0, 0};
  const int dx[4] = {0, 0, -1, 1};
  for (int k = 0; k < 4; ++k) {
    const int ny = y + dy[k], nx = x + dx[k];
    if (ny < r.y0 || ny >= r.y1 || nx < r.x0 || nx >= r.x1) continue;
    const float n = h(ny, nx);
    if (std::isnan(n)) continue;
    // The documented comparison, in float: a height above h + rise (rounded as the library does).
    const float limit = h(y, x) + rise;
    if (n > limit) return true;
  }
  return false;
}

TEST(RiseEdges, MatchesBruteForceOnRandomGridsAndRegions) {
  const unsigned seed = 20261214;
  std::printf("[ seed     ] %u\n", seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  for (int trial = 0; trial < 200; ++trial) {
    const int rows = 1 + static_cast<int>(rng() % 17), cols = 1 + static_cast<int>(rng() % 23);
    GridArray<float> h(rows, cols);
    GridArray<std::uint8_t> mask(rows, cols);
    for (Eigen::Index i = 0; i < h.size(); ++i) {
      // Heights on a 0.05 m lattice, so that many differences equal the rise exactly (not a rise).
      h(i) = uni(rng) < 0.2f ? kNaN : 0.05f * static_cast<float>(rng() % 12);
      mask(i) = static_cast<std::uint8_t>(rng() % 4 == 0);
    }
    const GridArray<std::uint8_t> before = mask;
    const int x0 = static_cast<int>(rng() % static_cast<unsigned>(cols)) - 2;
    const int y0 = static_cast<int>(rng() % static_cast<unsigned>(rows)) - 2;
    const CellRect region{x0, y0, x0 + 1 + static_cast<int>(rng() % 30), y0 + 1 + static_cast<int>(rng() % 20)};
    const CellRect r = region.clipped(cols, rows);
    const float rise = trial % 3 == 0 ? 0.2f : 0.05f * static_cast<float>(1 + rng() % 6);
    const long flagged = mark_rise_edges(h, rise, region, mask);
    long expected = 0;
    for (int y = 0; y < rows; ++y) {
      for (int x = 0; x < cols; ++x) {
        const bool inside = x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1;
        const bool rises = inside && rises_naive(h, rise, r, y, x);
        expected += rises ? 1 : 0;
        ASSERT_EQ(mask(y, x), rises ? 1 : before(y, x)) << "trial " << trial << " cell " << y << "," << x;
      }
    }
    ASSERT_EQ(flagged, expected) << "trial " << trial;
  }
}

TEST(RiseEdges, InfiniteRiseFlagsNothingAndEmptyRegionIsANoOp) {
  GridArray<float> h(4, 4);
  h.setZero();
  h(1, 1) = 100.0f;
  GridArray<std::uint8_t> mask(4, 4);
  mask.setZero();
  EXPECT_EQ(mark_rise_edges(h, std::numeric_limits<float>::infinity(), CellRect::all(4, 4), mask), 0);
  EXPECT_EQ(mark_rise_edges(h, 0.1f, CellRect{2, 2, 2, 3}, mask), 0);
  EXPECT_EQ(mask.cast<int>().sum(), 0);
  EXPECT_EQ(mark_rise_edges(h, 0.1f, CellRect::all(4, 4), mask), 4);  // the four sides of the spike
}

// A dome 0.57 m tall and 0.6 m in radius (the rock of offroad_soak's contacts) on flat ground,
// 0.2 m cells. The cells the central-difference slope puts above 1 m/m do not reach the foot of
// the dome; the rise edges of 0.2 m (1 m/m across one cell) do: every ground cell with a
// neighbour on the dome more than 0.2 m up is flagged, and nothing far from the dome is.
TEST(RiseEdges, FlagsTheFootOfADomeThatTheCentralSlopeMisses) {
  const int n = 21;
  const double res = 0.2, radius = 0.6, top = 0.57;
  GridArray<float> h(n, n);
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const double dx = (x - 10) * res, dy = (y - 10) * res, d2 = (dx * dx + dy * dy) / (radius * radius);
      h(y, x) = static_cast<float>(d2 < 1.0 ? top * std::sqrt(1.0 - d2) : 0.0);
    }
  }
  offroad::Gradient<float> grad(offroad::GradientParams{res}, n, n);
  GridArray<float> slope, gx, gy;
  grad.compute(h, slope, gx, gy);
  GridArray<std::uint8_t> mask(n, n);
  mask.setZero();
  const long flagged = mark_rise_edges(h, 0.2f, CellRect::all(n, n), mask);
  EXPECT_GT(flagged, 0);
  int ground_next_to_dome = 0, missed_by_slope = 0;
  for (int y = 1; y + 1 < n; ++y) {
    for (int x = 1; x + 1 < n; ++x) {
      if (h(y, x) != 0.0f) continue;  // ground only
      const float higher = std::max(std::max(h(y - 1, x), h(y + 1, x)), std::max(h(y, x - 1), h(y, x + 1)));
      if (higher <= 0.2f) continue;
      ++ground_next_to_dome;
      EXPECT_EQ(mask(y, x), 1) << "foot cell " << y << "," << x << " not flagged";
      if (!(slope(y, x) > 1.0f)) ++missed_by_slope;
    }
  }
  EXPECT_GT(ground_next_to_dome, 0);
  // The reason the rule exists: the slope alone leaves part of the foot unflagged.
  EXPECT_GT(missed_by_slope, 0);
  // No cell far from the dome is flagged.
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      if (std::hypot((x - 10) * res, (y - 10) * res) > radius + 1.5 * res) {
        EXPECT_EQ(mask(y, x), 0);
      }
    }
  }
}

}  // namespace
