// WrappingGridMap against a non-wrapping reference: a big plain array indexed by global cell,
// with the ROI computed independently (std::floor), over thousands of random sequences of moves,
// writes and queries.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <random>
#include <utility>
#include <vector>

#include "offroad/grid/wrapping_grid_map.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::GridArray;
using offroad::GridGeometry;
using offroad::WrappingGridMap;
using offroad::WrappingGridParams;

template <typename T>
bool same(const T& a, const T& b) {
  if constexpr (std::is_floating_point_v<T>) {
    if (std::isnan(a) && std::isnan(b)) return true;
  }
  return a == b;
}

/// The plain reference: global cells [-half, half)^2, everything outside the ROI unknown.
template <typename T>
class ReferenceMap {
 public:
  ReferenceMap(std::int64_t half, int roi_size, double res, T unknown)
      : half_(half),
        side_(2 * half),
        roi_size_(roi_size),
        res_(res),
        unknown_(unknown),
        cells_(static_cast<std::size_t>(side_ * side_), unknown) {
    move_to(0.0, 0.0);
  }
  std::int64_t roi_x0() const { return rx_; }
  std::int64_t roi_y0() const { return ry_; }
  bool in_roi(std::int64_t gx, std::int64_t gy) const {
    return gx >= rx_ && gx < rx_ + roi_size_ && gy >= ry_ && gy < ry_ + roi_size_;
  }
  /// Returns the number of cells cleared.
  std::size_t move_to(double x, double y) {
    const auto nx = static_cast<std::int64_t>(std::floor(x / res_)) - roi_size_ / 2;
    const auto ny = static_cast<std::int64_t>(std::floor(y / res_)) - roi_size_ / 2;
    std::size_t cleared = 0;
    if (initialised_) {
      for (std::int64_t gy = ry_; gy < ry_ + roi_size_; ++gy) {
        for (std::int64_t gx = rx_; gx < rx_ + roi_size_; ++gx) {
          const bool stays = gx >= nx && gx < nx + roi_size_ && gy >= ny && gy < ny + roi_size_;
          if (!stays) {
            at(gx, gy) = unknown_;
            ++cleared;
          }
        }
      }
    }
    initialised_ = true;
    rx_ = nx;
    ry_ = ny;
    return cleared;
  }
  T& at(std::int64_t gx, std::int64_t gy) {
    EXPECT_TRUE(gx >= -half_ && gx < half_ && gy >= -half_ && gy < half_) << "reference area too small";
    return cells_[static_cast<std::size_t>((gy + half_) * side_ + (gx + half_))];
  }
  std::optional<T> get(std::int64_t gx, std::int64_t gy) {
    if (!in_roi(gx, gy)) return std::nullopt;
    return at(gx, gy);
  }
  bool set(std::int64_t gx, std::int64_t gy, T v) {
    if (!in_roi(gx, gy)) return false;
    at(gx, gy) = v;
    return true;
  }

 private:
  std::int64_t half_, side_;
  int roi_size_;
  double res_;
  T unknown_;
  std::vector<T> cells_;
  std::int64_t rx_ = 0, ry_ = 0;
  bool initialised_ = false;
};

template <typename T>
void run_oracle(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const int sizes[] = {1, 2, 3, 5, 7, 8, 13, 16};
  const double resolutions[] = {0.2, 0.25, 1.0, 0.37};
  const T unknown = std::is_floating_point_v<T> ? std::numeric_limits<T>::quiet_NaN() : T{0};
  std::uniform_int_distribution<int> value_dist(1, 1000000);
  std::size_t total_checks = 0;
  std::size_t seam_moves = 0;

  for (int sequence = 0; sequence < 1200; ++sequence) {
    const int n = sizes[rng() % std::size(sizes)];
    const int roi_choice = static_cast<int>(rng() % 3);
    const int roi = roi_choice == 0   ? n
                    : roi_choice == 1 ? std::max(1, n - 1)
                                      : 1 + static_cast<int>(rng() % static_cast<unsigned>(n));
    const double res = resolutions[rng() % std::size(resolutions)];
    WrappingGridParams params;
    params.size_cells = n;
    params.resolution_m = res;
    params.roi_size_cells = roi;
    WrappingGridMap<T> map(params);
    const std::int64_t range = 6 * n + 6;  // vehicle cell range
    ReferenceMap<T> ref(range + 3 * n + 8, roi, res, unknown);
    double vx = 0.0, vy = 0.0;

    for (int step = 0; step < 60; ++step) {
      const int kind = static_cast<int>(rng() % 10);
      if (kind < 4) {
        // Move: fractional, exact multiples of N (1, 2, 3 N), or onto the storage seam.
        const int how = static_cast<int>(rng() % 5);
        std::uniform_real_distribution<double> frac(-2.0 * n, 2.0 * n);
        if (how == 0 || how == 1) {
          vx += frac(rng) * res;
          vy += frac(rng) * res;
        } else if (how == 2) {
          const int k = 1 + static_cast<int>(rng() % 3);
          const int sign = (rng() % 2) ? 1 : -1;
          if (rng() % 2) {
            vx += sign * k * n * res;
          } else {
            vy += sign * k * n * res;
          }
        } else if (how == 3) {
          // ROI origin exactly at a multiple of N (the seam), plus a fraction inside the cell.
          const std::int64_t m = static_cast<std::int64_t>(rng() % 7) - 3;
          vx = (static_cast<double>(m * n + roi / 2) + 0.5) * res;
          ++seam_moves;
        } else {
          // Move along the seam: y walks while x sits on a seam column.
          vy += (static_cast<double>(rng() % 3) - 1.0) * res;
        }
        const double lim = static_cast<double>(range) * res;
        vx = std::clamp(vx, -lim, lim);
        vy = std::clamp(vy, -lim, lim);
        const std::size_t expected_cleared = ref.move_to(vx, vy);
        const auto cleared = map.move_roi_to(vx, vy);
        ASSERT_TRUE(cleared.has_value());
        // Clearing is exactly the cells leaving the ROI (proportional to them, not N^2).
        ASSERT_EQ(*cleared, expected_cleared) << "sequence " << sequence << " step " << step;
        ASSERT_EQ(map.roi().origin_gx, ref.roi_x0());
        ASSERT_EQ(map.roi().origin_gy, ref.roi_y0());
      } else if (kind < 8) {
        // Writes around and inside the ROI edges (some outside: both must refuse).
        for (int w = 0; w < 6; ++w) {
          const std::int64_t gx = ref.roi_x0() - 2 + static_cast<std::int64_t>(rng() % static_cast<unsigned>(roi + 4));
          const std::int64_t gy = ref.roi_y0() - 2 + static_cast<std::int64_t>(rng() % static_cast<unsigned>(roi + 4));
          const T v = static_cast<T>(value_dist(rng));
          ASSERT_EQ(map.set(gx, gy, v), ref.set(gx, gy, v));
        }
        // A write by world point with negative fractional coordinates.
        const double px = vx + (static_cast<double>(rng() % 1000) / 1000.0 - 0.5) * roi * res;
        const double py = vy + (static_cast<double>(rng() % 1000) / 1000.0 - 0.5) * roi * res;
        const T v = static_cast<T>(value_dist(rng));
        ASSERT_EQ(map.set_at(px, py, v), ref.set(static_cast<std::int64_t>(std::floor(px / res)),
                                                 static_cast<std::int64_t>(std::floor(py / res)), v));
      } else {
        // Full comparison over the ROI and N cells around it, including wrapped aliases.
        for (std::int64_t gy = ref.roi_y0() - n; gy < ref.roi_y0() + roi + n; ++gy) {
          for (std::int64_t gx = ref.roi_x0() - n; gx < ref.roi_x0() + roi + n; ++gx) {
            const auto a = map.get(gx, gy);
            const auto b = ref.get(gx, gy);
            ASSERT_EQ(a.has_value(), b.has_value()) << gx << "," << gy;
            if (a) {
              ASSERT_TRUE(same(*a, *b)) << gx << "," << gy << ": " << *a << " vs " << *b;
            }
            ++total_checks;
          }
        }
        // ROI iteration: every ROI cell once, in world order, with the reference's value.
        std::int64_t expect_gx = ref.roi_x0(), expect_gy = ref.roi_y0();
        std::size_t visited = 0;
        map.for_each_in_roi([&](std::int64_t gx, std::int64_t gy, const T& v) {
          EXPECT_EQ(gx, expect_gx);
          EXPECT_EQ(gy, expect_gy);
          EXPECT_TRUE(same(v, *ref.get(gx, gy)));
          ++visited;
          if (++expect_gx == ref.roi_x0() + roi) {
            expect_gx = ref.roi_x0();
            ++expect_gy;
          }
        });
        ASSERT_EQ(visited, static_cast<std::size_t>(roi) * static_cast<std::size_t>(roi));
        // Dense extraction of a view that sticks out of the ROI: unknown outside.
        GridGeometry view;
        view.width = roi + 3;
        view.height = roi + 1;
        view.resolution_m = res;
        view.origin_gx = ref.roi_x0() - 2 + static_cast<std::int64_t>(rng() % 3);
        view.origin_gy = ref.roi_y0() - 1 + static_cast<std::int64_t>(rng() % 3);
        GridArray<T> out;
        map.extract(view, out);
        for (int iy = 0; iy < view.height; ++iy) {
          for (int ix = 0; ix < view.width; ++ix) {
            const auto b = ref.get(view.origin_gx + ix, view.origin_gy + iy);
            ASSERT_TRUE(same(out(iy, ix), b ? *b : unknown)) << ix << "," << iy;
          }
        }
        GridArray<T> roi_out;
        const GridGeometry g = map.extract_roi(roi_out);
        ASSERT_EQ(g.origin_gx, ref.roi_x0());
        for (int iy = 0; iy < roi; ++iy) {
          for (int ix = 0; ix < roi; ++ix)
            ASSERT_TRUE(same(roi_out(iy, ix), *ref.get(g.origin_gx + ix, g.origin_gy + iy)));
        }
      }
    }
  }
  EXPECT_GT(total_checks, 100000u);
  EXPECT_GT(seam_moves, 100u);
}

TEST(WrappingGridMapOracle, FloatMatchesPlainReferenceOverRandomSequences) {
  const std::uint64_t seed = 20261213;
  OFFROAD_PRINT_SEED(seed);
  run_oracle<float>(seed);
}
TEST(WrappingGridMapOracle, DoubleMatchesPlainReferenceOverRandomSequences) {
  const std::uint64_t seed = 20261214;
  OFFROAD_PRINT_SEED(seed);
  run_oracle<double>(seed);
}
TEST(WrappingGridMapOracle, IntMatchesPlainReferenceOverRandomSequences) {
  const std::uint64_t seed = 20261215;
  OFFROAD_PRINT_SEED(seed);
  run_oracle<std::int32_t>(seed);
}

TEST(WrappingGridMap, NegativeCoordinatesUseFloor) {
  WrappingGridParams params;
  params.size_cells = 8;
  params.resolution_m = 0.2;
  WrappingGridMap<float> map(params);
  ASSERT_TRUE(map.set_at(-0.05, 0.05, 3.0f));  // cell (-1, 0), not (0, 0)
  EXPECT_EQ(*map.get(-1, 0), 3.0f);
  EXPECT_TRUE(std::isnan(*map.get(0, 0)));
  EXPECT_EQ(*map.get_at(-0.19, 0.19), 3.0f);
  EXPECT_FALSE(map.get_at(std::numeric_limits<double>::quiet_NaN(), 0.0).has_value());
  EXPECT_FALSE(map.move_roi_to(std::numeric_limits<double>::infinity(), 0.0).has_value());
  EXPECT_EQ(map.roi().origin_gx, -4);  // unchanged by the rejected move
}

TEST(WrappingGridMap, MoveLongerThanTheMapClearsEverything) {
  WrappingGridParams params;
  params.size_cells = 16;
  params.resolution_m = 0.5;
  WrappingGridMap<std::int32_t> map(params, -7);
  map.for_each_in_roi([](std::int64_t, std::int64_t, std::int32_t& v) { v = 5; });
  const auto cleared = map.move_roi_to(16 * 0.5 * 3.0, 0.0);  // 3 N away
  EXPECT_EQ(*cleared, 256u);
  for (int i = 0; i < 256; ++i) EXPECT_EQ(map.storage(static_cast<std::size_t>(i)), -7);
}

TEST(WrappingGridMap, NonFiniteOrAbsurdMovesAndLookupsAreRejected) {
  WrappingGridParams params;
  params.size_cells = 16;
  params.resolution_m = 0.5;
  WrappingGridMap<std::int32_t> map(params, -7);
  ASSERT_TRUE(map.move_roi_to(3.2, -1.7).has_value());
  map.for_each_in_roi(
      [](std::int64_t gx, std::int64_t gy, std::int32_t& v) { v = static_cast<std::int32_t>(gx * 100 + gy); });
  const auto roi = map.roi();
  std::vector<std::int32_t> before;
  for (int i = 0; i < 256; ++i) before.push_back(map.storage(static_cast<std::size_t>(i)));
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  // 1e300 m and 1e16 m are beyond WrapIndex::kMaxAbsCell (4e15 cells); 1e9 m is a legal far move.
  for (const auto& xy : {std::pair{nan, 0.0}, std::pair{0.0, -inf}, std::pair{1e300, 0.0}, std::pair{0.0, -1e16}}) {
    EXPECT_FALSE(map.move_roi_to(xy.first, xy.second).has_value()) << xy.first << "," << xy.second;
    EXPECT_FALSE(map.get_at(xy.first, xy.second).has_value());
    EXPECT_FALSE(map.set_at(xy.first, xy.second, 1));
  }
  EXPECT_EQ(map.roi().origin_gx, roi.origin_gx);
  EXPECT_EQ(map.roi().origin_gy, roi.origin_gy);
  for (int i = 0; i < 256; ++i)
    EXPECT_EQ(map.storage(static_cast<std::size_t>(i)), before[static_cast<std::size_t>(i)]);
  const auto far = map.move_roi_to(1e9, -1e9);
  ASSERT_TRUE(far.has_value());
  EXPECT_EQ(*far, 256u);
  EXPECT_EQ(map.roi().origin_gx, static_cast<std::int64_t>(std::floor(1e9 / 0.5)) - 8);
}

TEST(WrappingGridMap, PowerOfTwoAndOtherSizesWrapTheSame) {
  for (int n : {8, 9}) {
    offroad::WrapIndex idx(n, 0.2);
    EXPECT_EQ(idx.power_of_two(), n == 8);
    for (std::int64_t g = -50; g < 50; ++g) EXPECT_EQ(idx.wrap(g), ((g % n) + n) % n);
  }
}

TEST(WrappingGridMap, InvalidParametersNameTheField) {
  WrappingGridParams params;
  params.roi_size_cells = 600;
  try {
    WrappingGridMap<float> map(params);
    FAIL() << "expected InvalidParameter";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "roi_size_cells");
  }
  params = {};
  params.resolution_m = 0.0;
  EXPECT_THROW(WrappingGridMap<float>{params}, offroad::InvalidParameter);
}

}  // namespace
