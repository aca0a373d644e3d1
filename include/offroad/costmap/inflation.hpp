#pragma once
/// \file
/// Inflation of a cost grid by the robot radius, through a truncated Euclidean distance transform:
/// the time depends on the grid size and the radius only, never on how many obstacle cells there
/// are (a circle stamped per obstacle cell grows with their number).

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/bit_select.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/filters/cell_rect.hpp"
#include "offroad/filters/distance_transform.hpp"

namespace offroad {

/// Configuration of Inflation.
struct InflationParams {
  /// Cell size in metres.
  double resolution_m = 0.2;
  /// Radius of the robot's footprint circle, metres: a cell whose centre lies within this distance
  /// of an obstacle cell's centre costs at least `inflated_cost` (kLethalCost near a lethal cell).
  double robot_radius_m = 0.6;
  /// Cells whose cost is >= this (or lethal) are obstacle sources. Match it to the cost function:
  /// the default is DefaultCostParams::obstacle_cost.
  float obstacle_min_cost = 100.0f;
  /// Least cost of a cell within robot_radius_m of a non-lethal obstacle source.
  float inflated_cost = 100.0f;
  /// Optional decaying cost beyond the radius, metres: at distance d in (radius, radius + decay],
  /// a cell costs at least inflated_cost * exp(-decay_rate_per_m (d - radius)). 0 turns it off.
  double decay_distance_m = 0.0;
  /// Decay rate of the cost beyond the radius, 1/m.
  double decay_rate_per_m = 3.0;

  void validate() const {
    require(std::isfinite(resolution_m) && resolution_m > 0.0, "resolution_m", "must be finite and > 0");
    require(std::isfinite(robot_radius_m) && robot_radius_m >= 0.0, "robot_radius_m", "must be finite and >= 0");
    require(std::isfinite(decay_distance_m) && decay_distance_m >= 0.0, "decay_distance_m", "must be finite and >= 0");
    require((robot_radius_m + decay_distance_m) / resolution_m <= TruncatedDistanceTransform::kMaxRadiusCells,
            "robot_radius_m", "radius + decay_distance_m must be at most 126 cells");
    require(std::isfinite(decay_rate_per_m) && decay_rate_per_m >= 0.0, "decay_rate_per_m", "must be finite and >= 0");
    require(obstacle_min_cost > 0.0f, "obstacle_min_cost", "must be > 0 (+inf: only lethal cells are sources)");
    require(std::isfinite(inflated_cost) && inflated_cost >= 0.0f, "inflated_cost", "must be finite and >= 0");
  }
};

/// What one Inflation::apply() saw and did, cell counts.
struct InflationStats {
  long obstacle_sources = 0;  ///< cells with cost >= obstacle_min_cost (lethal included)
  long lethal_sources = 0;    ///< lethal cells before inflation (NaN costs included)
  long lethal = 0;            ///< lethal cells after inflation
};

/// In-place inflation of a dense cost grid (element (iy, ix)). After apply(), per cell, with d_L
/// and d_O the distances between cell centres to the nearest lethal and the nearest obstacle
/// source:
///   d_L <= radius                          -> kLethalCost
///   otherwise d_O <= radius                -> max(cost, inflated_cost)
///   otherwise d_O <= radius + decay        -> max(cost, inflated_cost exp(-rate (d_O - radius)))
///   otherwise                              -> cost unchanged
/// A NaN cost is lethal and becomes kLethalCost. Inflation spreads a class (lethal, obstacle), not
/// each source's own value: that is what makes it a distance transform rather than a max filter.
class Inflation {
 public:
  /// Sized for width x height grids. Throws InvalidParameter on bad parameters or sizes.
  Inflation(const InflationParams& params, int width, int height)
      : params_(params),
        width_(width),
        height_(height),
        radius_cells_((params_.validate(), params.robot_radius_m / params.resolution_m)),
        edt_(width, height,
             std::max(1, static_cast<int>(std::ceil(
                             (params.robot_radius_m + params.decay_distance_m) / params.resolution_m - 1e-9)))) {
    obstacle_.resize(height, width);
    lethal_.resize(height, width);
    near_obstacle_.resize(height, width);
    near_lethal_.resize(height, width);
    if (params_.decay_distance_m > 0.0) {
      squared_.resize(height, width);
      const int far = edt_.far_value();
      decay_lut_.assign(static_cast<std::size_t>(far) + 1, 0.0f);
      const double r = radius_cells_;
      const double outer = (params_.robot_radius_m + params_.decay_distance_m) / params_.resolution_m;
      for (int d2 = 0; d2 <= far; ++d2) {
        const double d = std::sqrt(static_cast<double>(d2));
        float value = 0.0f;
        if (d <= r * (1.0 + 1e-9)) {
          value = params_.inflated_cost;
        } else if (d <= outer * (1.0 + 1e-9)) {
          value = static_cast<float>(params_.inflated_cost *
                                     std::exp(-params_.decay_rate_per_m * (d - r) * params_.resolution_m));
        }
        decay_lut_[static_cast<std::size_t>(d2)] = value;
      }
    }
  }

  const InflationParams& params() const { return params_; }
  /// The robot radius in cells.
  double radius_cells() const { return radius_cells_; }

  /// Inflates `costs` in place (see the class comment). Allocates nothing.
  InflationStats apply(GridArray<float>& costs) { return apply(costs, CellRect::all(width_, height_)); }

  /// The same for the cells inside `region` (clipped to the grid), taking every cell outside it as
  /// no source; nothing outside `region` is read or written. When no cell outside `region` is a
  /// source and none is within reach_cells() of one inside, this is bit for bit apply(costs).
  InflationStats apply(GridArray<float>& costs, const CellRect& region) {
    OFFROAD_ASSERT(costs.rows() == height_ && costs.cols() == width_, "cost grid size mismatch");
    InflationStats stats;
    const CellRect rg = region.clipped(width_, height_);
    if (rg.empty()) return stats;
    const std::ptrdiff_t stride = width_;
    const std::ptrdiff_t rw = rg.width();
    const float obstacle_min = params_.obstacle_min_cost;
    {
      // 32-bit counters (a grid has fewer than 2^31 cells): 64-bit ones cost a widening per cell.
      unsigned obstacles = 0;
      unsigned lethal = 0;
      for (int iy = rg.y0; iy < rg.y1; ++iy) {
        const std::ptrdiff_t at = iy * stride + rg.x0;
        const float* c = costs.data() + at;
        std::uint8_t* o = obstacle_.data() + at;
        std::uint8_t* l = lethal_.data() + at;
        for (std::ptrdiff_t i = 0; i < rw; ++i) {
          const bool is_lethal_cell = !(c[i] < kLethalCost);
          const bool is_obstacle = !(c[i] < obstacle_min);
          o[i] = static_cast<std::uint8_t>(is_obstacle);
          l[i] = static_cast<std::uint8_t>(is_lethal_cell);
          obstacles += static_cast<unsigned>(is_obstacle);
          lethal += static_cast<unsigned>(is_lethal_cell);
        }
      }
      stats.obstacle_sources = static_cast<long>(obstacles);
      stats.lethal_sources = static_cast<long>(lethal);
    }
    if (stats.obstacle_sources == 0) return stats;  // nothing to inflate, nothing lethal

    const bool decay = params_.decay_distance_m > 0.0;
    if (decay) {
      edt_.squared_distance(obstacle_, squared_, rg);
    } else {
      edt_.within(obstacle_, radius_cells_, near_obstacle_, rg);
    }
    if (stats.lethal_sources > 0) {
      edt_.within(lethal_, radius_cells_, near_lethal_, rg);
    } else {
      // Cheaper than a transform of an empty mask.
      for (int iy = rg.y0; iy < rg.y1; ++iy) near_lethal_.row(iy).segment(rg.x0, rw).setZero();
    }

    // One pass over the costs: NaN -> lethal, obstacle floor (or decay), lethal disk.
    unsigned lethal_after = 0;
    for (int iy = rg.y0; iy < rg.y1; ++iy) {
      const std::ptrdiff_t at = iy * stride + rg.x0;
      float* c = costs.data() + at;
      const std::uint8_t* nl = near_lethal_.data() + at;
      if (decay) {
        const std::int16_t* sq = squared_.data() + at;
        const float* lut = decay_lut_.data();
        for (std::ptrdiff_t i = 0; i < rw; ++i) {
          const float cost = std::max(detail::bit_select(c[i] == c[i], c[i], kLethalCost), lut[sq[i]]);
          c[i] = detail::bit_select(nl[i] != 0, kLethalCost, cost);
          lethal_after += static_cast<unsigned>(!(c[i] < kLethalCost));
        }
      } else {
        const std::uint8_t* no = near_obstacle_.data() + at;
        const float inflated = params_.inflated_cost;
        for (std::ptrdiff_t i = 0; i < rw; ++i) {
          const float cost = std::max(detail::bit_select(c[i] == c[i], c[i], kLethalCost),
                                      detail::bit_select(no[i] != 0, inflated, 0.0f));
          c[i] = detail::bit_select(nl[i] != 0, kLethalCost, cost);
          lethal_after += static_cast<unsigned>(!(c[i] < kLethalCost));
        }
      }
    }
    stats.lethal = static_cast<long>(lethal_after);
    return stats;
  }

  /// How far (cells, along x or y) inflation can change a cost from a source: radius + decay.
  int reach_cells() const { return edt_.radius_cells(); }

 private:
  InflationParams params_;
  int width_;
  int height_;
  double radius_cells_;
  TruncatedDistanceTransform edt_;
  SourceMask obstacle_, lethal_, near_obstacle_, near_lethal_;
  GridArray<std::int16_t> squared_;
  std::vector<float> decay_lut_;  // cost floor per squared distance (cells^2), when decay is on
};

}  // namespace offroad
