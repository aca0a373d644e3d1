#pragma once
/// \file
/// `NextScanHeightError`: how well the fused map predicts the next scan (docs/evaluation.md).
/// For scan k, every global cell that scan k observes within a radius of the sensor and that the
/// fused map after scan k - 1 holds contributes |max z of scan k in the cell - fused max height|.
/// Cells are matched by their global (world) index, never by array position: the scan's layers
/// and the fused layers are centred on different sensor positions.
///
/// `percentile()` is numpy's default rule (linear interpolation between order statistics), so the
/// numbers agree with `numpy.percentile` over the same sample.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/grid/circular_map_buffer.hpp"
#include "offroad/grid/scan_layers.hpp"

namespace offroad {

/// The p-th percentile (p in [0, 100]) of `values` with numpy's default rule: sorted values
/// v[0..n-1], h = (n - 1) p / 100, result v[floor h] + (h - floor h) (v[floor h + 1] - v[floor h]).
/// NaN values are dropped first; NaN when nothing is left. Throws InvalidParameter("p") when p is
/// outside [0, 100] or NaN.
inline double percentile(std::vector<double> values, double p) {
  require(p >= 0.0 && p <= 100.0, "p", "must be in [0, 100]");
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return std::isnan(v); }), values.end());
  if (values.empty()) return std::numeric_limits<double>::quiet_NaN();
  const double h = static_cast<double>(values.size() - 1) * p / 100.0;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  // Two order statistics suffice: nth_element places v[lo], and v[lo + 1] is the minimum above it.
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(lo), values.end());
  const double below = values[lo];
  if (lo + 1 >= values.size()) return below;
  const double above = *std::min_element(values.begin() + static_cast<std::ptrdiff_t>(lo) + 1, values.end());
  const double fraction = h - static_cast<double>(lo);
  return below + fraction * (above - below);
}

/// Next-scan height error over a run: add() once per scan k >= 1, then percentile().
class NextScanHeightError {
 public:
  /// Reserves room for `reserve_cells` errors: add() allocates nothing while the run stays below.
  explicit NextScanHeightError(std::size_t reserve_cells = 0) { errors_.reserve(reserve_cells); }

  /// Adds the errors of one scan. `scan`: scan k rasterized alone (ScanRasterizer into ScanLayers
  /// at its pose); `fused_before`: the fused layers BEFORE scan k was added (TerrainMapper::fused()
  /// read before update()); `sensor_xy`: scan k's sensor position (world x, y). A cell counts when
  /// scan k observed it, its centre lies within `radius_m` (inclusive) of `sensor_xy`, and the
  /// fused max height there is finite. Returns the number of cells added. Cells are visited in
  /// the order of scan.observed_cells(). Allocates only when the errors outgrow the reservation.
  /// Precondition: both grids have the same resolution (0 cells are added otherwise).
  std::size_t add(const ScanLayers& scan, const FusedLayers& fused_before, const Eigen::Vector2d& sensor_xy,
                  double radius_m) {
    const GridGeometry& g = fused_before.geometry;
    const bool same_resolution = g.resolution_m == scan.resolution_m();
    OFFROAD_ASSERT(same_resolution, "the scan and the fused map need the same resolution");
    const bool shaped = fused_before.max_height_m.rows() == g.height && fused_before.max_height_m.cols() == g.width;
    OFFROAD_ASSERT(shaped, "the fused layers must match their geometry");
    if (!same_resolution || !shaped || !(radius_m >= 0.0)) return 0;
    const double res = g.resolution_m;
    const double r2 = radius_m * radius_m;
    const float* fused = fused_before.max_height_m.data();
    const std::size_t before = errors_.size();
    for (const std::int32_t storage : scan.observed_cells()) {
      const std::int64_t gx = scan.global_x_of(storage);
      const std::int64_t gy = scan.global_y_of(storage);
      const double dx = (static_cast<double>(gx) + 0.5) * res - sensor_xy.x();
      const double dy = (static_cast<double>(gy) + 0.5) * res - sensor_xy.y();
      if (dx * dx + dy * dy > r2) continue;
      const std::int64_t ix = gx - g.origin_gx;
      const std::int64_t iy = gy - g.origin_gy;
      if (ix < 0 || iy < 0 || ix >= g.width || iy >= g.height) continue;
      const float held = fused[iy * g.width + ix];
      if (!std::isfinite(held)) continue;
      const double error = std::abs(static_cast<double>(scan.at_storage(storage).max_height_m) - held);
      errors_.push_back(static_cast<float>(error));
    }
    return errors_.size() - before;
  }

  /// Errors added so far.
  std::size_t count() const { return errors_.size(); }
  /// The p-th percentile of the errors (p in [0, 100], numpy's rule, see offroad::percentile);
  /// NaN when empty. Copies the errors (not for a hot loop).
  double percentile(double p) const {
    return offroad::percentile(std::vector<double>(errors_.begin(), errors_.end()), p);
  }
  /// Every error in metres, in the order added.
  const std::vector<float>& errors() const { return errors_; }
  /// Forgets the errors; keeps the reservation.
  void clear() { errors_.clear(); }
  /// Grows the reservation to `cells` errors.
  void reserve(std::size_t cells) { errors_.reserve(cells); }

 private:
  std::vector<float> errors_;
};

}  // namespace offroad
