// CircularMapBuffer's O(1)-in-n fusion against the naive O(n) weighted average of the paper,
// H = Σ h_i c_i f(i) / Σ c_i f(i), f(i) = (n - i) / n, evaluated in double from the last n scans
// kept verbatim (with the ROI clear applied to each of them).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <optional>
#include <random>
#include <unordered_map>

#include "offroad/grid/circular_map_buffer.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::CircularMapBuffer;
using offroad::CircularMapBufferParams;
using offroad::FusedLayers;
using offroad::ScanLayers;
using offroad::WrappingGridParams;

std::int64_t key(std::int64_t gx, std::int64_t gy) {
  return (gx + (1 << 20)) * (std::int64_t{1} << 22) + gy + (1 << 20);
}

struct NaiveCell {
  double max_h, min_h, obstacle;
  std::int64_t gx, gy;
};

struct NaiveFused {
  bool observed;
  double max_h, min_h, certainty, obstacle;
};

class NaiveFusion {
 public:
  NaiveFusion(int n, int roi, double res) : n_(n), roi_(roi), res_(res) { move_to(0.0, 0.0); }

  void move_to(double x, double y) {
    ox_ = static_cast<std::int64_t>(std::floor(x / res_)) - roi_ / 2;
    oy_ = static_cast<std::int64_t>(std::floor(y / res_)) - roi_ / 2;
    for (auto& scan : scans_) {
      for (auto it = scan.begin(); it != scan.end();) {
        it = in_roi(it->second.gx, it->second.gy) ? std::next(it) : scan.erase(it);
      }
    }
  }
  bool in_roi(std::int64_t gx, std::int64_t gy) const {
    return gx >= ox_ && gx < ox_ + roi_ && gy >= oy_ && gy < oy_ + roi_;
  }
  std::int64_t ox() const { return ox_; }
  std::int64_t oy() const { return oy_; }

  /// The newest scan's place taken by `scan` (a push when there is none).
  void replace_newest(const ScanLayers& scan) {
    if (scans_.empty()) return push(scan);
    scans_.pop_front();
    push(scan);
  }

  void push(const ScanLayers& scan) {
    std::unordered_map<std::int64_t, NaiveCell> cells;
    const auto& r = scan.roi();
    for (std::int64_t gy = r.origin_gy; gy < r.origin_gy + r.size; ++gy) {
      for (std::int64_t gx = r.origin_gx; gx < r.origin_gx + r.size; ++gx) {
        const auto c = scan.cell(gx, gy);
        if (c->certainty > 0.0f && in_roi(gx, gy)) {
          cells[key(gx, gy)] = NaiveCell{c->max_height_m, c->min_height_m, c->obstacle, gx, gy};
        }
      }
    }
    scans_.push_front(std::move(cells));
    if (static_cast<int>(scans_.size()) > n_) scans_.pop_back();
  }

  NaiveFused fused(std::int64_t gx, std::int64_t gy) const {
    double num_max = 0, num_min = 0, num_obs = 0, den = 0, total = 0;
    for (std::size_t i = 0; i < scans_.size(); ++i) {
      const double f = static_cast<double>(n_ - static_cast<int>(i)) / n_;
      total += f;
      const auto it = scans_[i].find(key(gx, gy));
      if (it == scans_[i].end()) continue;
      num_max += it->second.max_h * f;
      num_min += it->second.min_h * f;
      num_obs += it->second.obstacle * f;
      den += f;
    }
    if (den == 0) return {false, 0, 0, 0, 0};
    return {true, num_max / den, num_min / den, den / total, num_obs / den};
  }

 private:
  int n_, roi_;
  double res_;
  std::int64_t ox_ = 0, oy_ = 0;
  std::deque<std::unordered_map<std::int64_t, NaiveCell>> scans_;
};

/// A random scan near (x, y): some cells always hit (around the sensor), others at random, with
/// several points per cell so that max, min and the obstacle flag vary.
void random_scan(std::mt19937_64& rng, double x, double y, double base_height, ScanLayers& scan) {
  ASSERT_TRUE(scan.reset_centred_on(x, y));
  const auto& r = scan.roi();
  std::uniform_real_distribution<float> noise(-0.6f, 0.6f);
  std::uniform_real_distribution<double> coin(0.0, 1.0);
  const std::int64_t cx = r.origin_gx + r.size / 2, cy = r.origin_gy + r.size / 2;
  for (std::int64_t gy = r.origin_gy; gy < r.origin_gy + r.size; ++gy) {
    for (std::int64_t gx = r.origin_gx; gx < r.origin_gx + r.size; ++gx) {
      const bool near = std::abs(gx - cx) <= 3 && std::abs(gy - cy) <= 3;
      if (!near && coin(rng) > 0.4) continue;
      const double terrain = base_height + 0.05 * static_cast<double>(gx) - 0.03 * static_cast<double>(gy);
      const int points = 1 + static_cast<int>(rng() % 3);
      for (int p = 0; p < points; ++p) {
        ASSERT_TRUE(scan.add_point(gx, gy, static_cast<float>(terrain) + noise(rng)));
      }
    }
  }
  scan.finalize(0.5f);
}

struct CompareResult {
  double max_height_error = 0;
  double certainty_error = 0;
  std::size_t observed = 0;
};

void compare(const CircularMapBuffer& buffer, const NaiveFusion& naive, CompareResult& result) {
  FusedLayers layers;
  buffer.fuse_centred(layers);
  const auto& roi = buffer.roi();
  ASSERT_EQ(roi.origin_gx, naive.ox());
  ASSERT_EQ(roi.origin_gy, naive.oy());
  ASSERT_EQ(layers.geometry.origin_gx, roi.origin_gx);
  for (int iy = 0; iy < roi.size; ++iy) {
    for (int ix = 0; ix < roi.size; ++ix) {
      const std::int64_t gx = roi.origin_gx + ix, gy = roi.origin_gy + iy;
      const NaiveFused want = naive.fused(gx, gy);
      const auto cell = buffer.fused_at(gx, gy);
      ASSERT_TRUE(cell.has_value());
      const float got[4] = {layers.max_height_m(iy, ix), layers.min_height_m(iy, ix), layers.certainty(iy, ix),
                            layers.obstacle(iy, ix)};
      ASSERT_TRUE(std::isnan(cell->max_height_m) ? std::isnan(got[0]) : cell->max_height_m == got[0]);
      ASSERT_EQ(cell->certainty, got[2]);
      if (!want.observed) {
        ASSERT_TRUE(std::isnan(got[0]) && std::isnan(got[1])) << gx << "," << gy;
        ASSERT_EQ(got[2], 0.0f);
        ASSERT_EQ(got[3], 0.0f);
        continue;
      }
      ++result.observed;
      ASSERT_FALSE(std::isnan(got[0])) << gx << "," << gy;
      result.max_height_error = std::max(result.max_height_error, std::abs(got[0] - want.max_h));
      result.max_height_error = std::max(result.max_height_error, std::abs(got[1] - want.min_h));
      result.certainty_error = std::max(result.certainty_error, std::abs(got[2] - want.certainty));
      result.certainty_error = std::max(result.certainty_error, std::abs(got[3] - want.obstacle));
    }
  }
}

struct Config {
  int size, roi, scans, rebase;
  double res;

  CircularMapBufferParams params() const {
    CircularMapBufferParams p;
    p.grid.size_cells = size;
    p.grid.resolution_m = res;
    p.grid.roi_size_cells = roi;
    p.scans = scans;
    p.rebase_interval_scans = rebase;
    return p;
  }
};

TEST(CircularMapBuffer, MatchesNaiveFusionWithMovesClearsAndRebases) {
  const std::uint64_t seed = 77001;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  const Config configs[] = {{16, 16, 1, 4096, 0.2}, {16, 12, 2, 3, 0.2},     {13, 13, 3, 4096, 0.25},
                            {24, 20, 10, 7, 0.2},   {32, 32, 10, 4096, 0.5}, {9, 5, 4, 1, 1.0}};
  for (const Config& cfg : configs) {
    const CircularMapBufferParams params = cfg.params();
    CircularMapBuffer buffer(params);
    ScanLayers scan(params.grid);
    NaiveFusion naive(cfg.scans, cfg.roi, cfg.res);
    double x = 0, y = 0;
    CompareResult result;
    std::uniform_real_distribution<double> step(-1.5, 1.5);
    for (int s = 0; s < 300; ++s) {
      const int kind = static_cast<int>(rng() % 20);
      if (kind == 0) {
        x += cfg.size * cfg.res * 2.5;  // a jump longer than the map: everything is cleared
      } else if (kind == 1) {
        y -= cfg.size * cfg.res;  // exactly N cells
      } else {
        x += step(rng) * cfg.res;
        y += step(rng) * cfg.res;
      }
      ASSERT_TRUE(buffer.move_roi_to(x, y).has_value());
      naive.move_to(x, y);
      // The sensor is sometimes off the vehicle position: part of the scan falls outside the ROI.
      const double sx = x + (rng() % 4 == 0 ? step(rng) * cfg.res * 3 : 0.0);
      random_scan(rng, sx, y, -3.0 + 0.01 * s, scan);
      const auto stats = buffer.push(scan);
      ASSERT_TRUE(stats.accepted);
      ASSERT_EQ(stats.cells_added + stats.cells_outside_roi, scan.observed_cells().size());
      naive.push(scan);
      compare(buffer, naive, result);
    }
    EXPECT_LT(result.max_height_error, 1e-5) << "size " << cfg.size << " n " << cfg.scans;
    EXPECT_LT(result.certainty_error, 1e-6);
    EXPECT_GT(result.observed, 1000u);
  }
}

// replace_newest() mixed with push(), ROI moves (some longer than the map), rebases and clears:
// the fused layers equal the naive fusion of the scans kept, the replaced one gone. A scan that
// replaces the newest lands in storage cells whose previous occupant an ROI move just cleared,
// which is what the entered-sequence stamp is for.
TEST(CircularMapBuffer, MatchesNaiveFusionWithReplacementsOfTheNewest) {
  const std::uint64_t seed = 77002;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  const Config configs[] = {{16, 16, 1, 4096, 0.2}, {16, 12, 3, 3, 0.2}, {24, 20, 10, 7, 0.2}, {9, 5, 4, 1, 1.0}};
  for (const Config& cfg : configs) {
    const CircularMapBufferParams params = cfg.params();
    CircularMapBuffer buffer(params);
    ScanLayers scan(params.grid);
    NaiveFusion naive(cfg.scans, cfg.roi, cfg.res);
    double x = 0, y = 0;
    CompareResult result;
    int replaced = 0;
    std::uniform_real_distribution<double> step(-1.5, 1.5);
    for (int s = 0; s < 300; ++s) {
      const int kind = static_cast<int>(rng() % 20);
      if (kind == 0) {
        x += cfg.size * cfg.res * 2.5;
      } else if (kind == 1 && s > 150) {
        buffer.clear();
        naive = NaiveFusion(cfg.scans, cfg.roi, cfg.res);
        naive.move_to(x, y);
      } else {
        x += step(rng) * cfg.res;
        y += step(rng) * cfg.res;
      }
      ASSERT_TRUE(buffer.move_roi_to(x, y).has_value());
      naive.move_to(x, y);
      random_scan(rng, x, y, -3.0 + 0.01 * s, scan);
      if (rng() % 2 == 0) {
        const auto stats = buffer.replace_newest(scan);
        ASSERT_TRUE(stats.accepted);
        naive.replace_newest(scan);
        ++replaced;
      } else {
        ASSERT_TRUE(buffer.push(scan).accepted);
        naive.push(scan);
      }
      compare(buffer, naive, result);
    }
    EXPECT_GT(replaced, 100);
    EXPECT_LT(result.max_height_error, 1e-5) << "size " << cfg.size << " n " << cfg.scans;
    EXPECT_LT(result.certainty_error, 1e-6);
    EXPECT_GT(result.observed, 1000u);
  }
}

TEST(CircularMapBuffer, TenThousandScansStayOnTheNaiveFusion) {
  const std::uint64_t seed = 10000;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  CircularMapBufferParams params;
  params.grid.size_cells = 32;
  params.grid.resolution_m = 0.2;
  params.grid.roi_size_cells = 30;
  params.scans = 10;
  CircularMapBuffer buffer(params);
  ScanLayers scan(params.grid);
  NaiveFusion naive(params.scans, 30, 0.2);
  double x = 3.1, y = -7.3;
  CompareResult result;
  std::uniform_real_distribution<double> walk(-0.06, 0.06);
  for (int s = 0; s < 10000; ++s) {
    x += walk(rng);
    y += walk(rng);
    buffer.move_roi_to(x, y);
    naive.move_to(x, y);
    // Heights far from 0 make float drift visible: the paper's float running sums drift 0.09 m.
    random_scan(rng, x, y, 150.0, scan);
    buffer.push(scan);
    naive.push(scan);
    if (s % 50 == 49 || s > 9990) compare(buffer, naive, result);
  }
  std::printf("[ fusion   ] 10000 scans: max |height - naive| = %.3g m, certainty/obstacle %.3g\n",
              result.max_height_error, result.certainty_error);
  // Float output of ~150 m has an ulp of 1.5e-5: the fused value stays within rounding of naive.
  EXPECT_LT(result.max_height_error, 2e-5);
  EXPECT_LT(result.certainty_error, 1e-6);
}

TEST(CircularMapBuffer, SingleScanRingEqualsTheLastScan) {
  const std::uint64_t seed = 4242;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  CircularMapBufferParams params;
  params.grid.size_cells = 20;
  params.grid.resolution_m = 0.3;
  params.scans = 1;
  params.rebase_interval_scans = 5;
  CircularMapBuffer buffer(params);
  ScanLayers scan(params.grid);
  double x = -2.0, y = 1.0;
  for (int s = 0; s < 200; ++s) {
    x += 0.17;
    y -= 0.05;
    buffer.move_roi_to(x, y);
    random_scan(rng, x, y, 20.0, scan);
    buffer.push(scan);
    FusedLayers layers;
    buffer.fuse_centred(layers);
    ASSERT_EQ(scan.roi(), buffer.roi());
    for (int iy = 0; iy < 20; ++iy) {
      for (int ix = 0; ix < 20; ++ix) {
        const auto c = *scan.cell(layers.geometry.origin_gx + ix, layers.geometry.origin_gy + iy);
        ASSERT_EQ(layers.certainty(iy, ix), c.certainty);
        ASSERT_EQ(layers.obstacle(iy, ix), c.obstacle);
        if (c.certainty > 0) {
          ASSERT_EQ(layers.max_height_m(iy, ix), c.max_height_m);  // exact, not approximately
          ASSERT_EQ(layers.min_height_m(iy, ix), c.min_height_m);
        } else {
          ASSERT_TRUE(std::isnan(layers.max_height_m(iy, ix)));
        }
      }
    }
  }
}

// fuse_centred restores the defaults only where the previous fuse into the same FusedLayers
// wrote data: an output reused across scans, moves, seam crossings, jumps and clear() must equal,
// bit for bit, one fused from scratch.
TEST(CircularMapBuffer, ReusedOutputEqualsAFreshOne) {
  const std::uint64_t seed = 8086;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  CircularMapBufferParams params;
  params.grid.size_cells = 48;
  params.grid.roi_size_cells = 40;
  params.grid.resolution_m = 0.25;
  params.scans = 3;
  CircularMapBuffer buffer(params);
  ScanLayers scan(params.grid);
  std::uniform_real_distribution<double> step(-1.5, 1.5);
  std::uniform_real_distribution<double> coin(0.0, 1.0);
  std::uniform_real_distribution<float> height(-2.0f, 2.0f);
  const auto same_bits = [](const offroad::GridArray<float>& a, const offroad::GridArray<float>& b) {
    return a.size() == b.size() &&
           std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
  };
  FusedLayers kept;
  double x = 0.3, y = -0.7;
  for (int s = 0; s < 600; ++s) {
    const double event = coin(rng);
    if (event < 0.03) {
      x += 40.0;  // a jump longer than the map
    } else if (event < 0.05) {
      buffer.clear();
    } else {
      x += step(rng);
      y += step(rng);
    }
    buffer.move_roi_to(x, y);
    // A disc of data of random radius somewhere in the ROI, sometimes nothing at all.
    ASSERT_TRUE(scan.reset_centred_on(x, y));
    const auto& r = scan.roi();
    const double radius = coin(rng) < 0.1 ? -1.0 : coin(rng) * r.size / 2.0;
    const double cx = static_cast<double>(r.origin_gx) + coin(rng) * r.size;
    const double cy = static_cast<double>(r.origin_gy) + coin(rng) * r.size;
    for (std::int64_t gy = r.origin_gy; gy < r.origin_gy + r.size; ++gy) {
      for (std::int64_t gx = r.origin_gx; gx < r.origin_gx + r.size; ++gx) {
        const double dx = static_cast<double>(gx) - cx, dy = static_cast<double>(gy) - cy;
        if (dx * dx + dy * dy > radius * radius || coin(rng) > 0.6) continue;
        ASSERT_TRUE(scan.add_point(gx, gy, height(rng)));
        ASSERT_TRUE(scan.add_point(gx, gy, height(rng)));
      }
    }
    scan.finalize(0.5f);
    buffer.push(scan);
    if (s == 300) {
      kept.max_height_m.setConstant(7.0f);  // the user wrote into the layers...
      kept.obstacle.setConstant(7.0f);
      kept.forget_written();  // ...and said so
    }
    buffer.fuse_centred(kept);
    FusedLayers fresh;
    buffer.fuse_centred(fresh);
    ASSERT_EQ(kept.geometry.origin_gx, fresh.geometry.origin_gx) << "scan " << s;
    ASSERT_EQ(kept.geometry.origin_gy, fresh.geometry.origin_gy) << "scan " << s;
    ASSERT_TRUE(same_bits(kept.max_height_m, fresh.max_height_m)) << "scan " << s;
    ASSERT_TRUE(same_bits(kept.min_height_m, fresh.min_height_m)) << "scan " << s;
    ASSERT_TRUE(same_bits(kept.certainty, fresh.certainty)) << "scan " << s;
    ASSERT_TRUE(same_bits(kept.obstacle, fresh.obstacle)) << "scan " << s;
  }
}

TEST(CircularMapBuffer, RejectsAScanOfAnotherGrid) {
  CircularMapBufferParams params;
  params.grid.size_cells = 16;
  CircularMapBuffer buffer(params);
  WrappingGridParams other = params.grid;
  other.size_cells = 8;
  ScanLayers scan(other);
  scan.finalize(0.5f);
#ifdef NDEBUG
  EXPECT_FALSE(buffer.push(scan).accepted);
#endif
  params.scans = 0;
  EXPECT_THROW(CircularMapBuffer{params}, offroad::InvalidParameter);
}

}  // namespace
