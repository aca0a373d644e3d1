#pragma once
/// \file
/// The cost map: obstacle, certainty, slope (and optionally step height) composed into one cost
/// per cell by a user-supplied function, then inflated by the robot radius. What A* and the
/// trajectory sampler read, through a CostView.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/bit_select.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/costmap/default_cost.hpp"
#include "offroad/costmap/inflation.hpp"
#include "offroad/filters/cell_rect.hpp"

namespace offroad {

/// The per-cell layers the cost map reads, all of the same size, element (ix, iy) of each view
/// describing the same cell. `height`, `certainty` and `slope` are required; `height`'s geometry
/// becomes the cost map's. `step_height` (max - min per cell, metres) and `obstacle` (nonzero =
/// obstacle) are optional: a default-constructed view (null data) reads as NaN and false.
struct CostLayers {
  GridView<const float> height;
  GridView<const float> certainty;
  GridView<const float> slope;
  GridView<const float> step_height;
  GridView<const std::uint8_t> obstacle;
};

/// Configuration of CostMap.
struct CostMapParams {
  /// Inflation by the robot radius (its resolution_m must match the layers').
  InflationParams inflation;
  /// false: the composed costs are published without inflation.
  bool inflate = true;

  void validate() const { inflation.validate(); }
};

/// What one CostMap::update() saw and did.
struct CostMapStats {
  InflationStats inflation;  ///< zero when inflation is off
  long lethal = 0;           ///< lethal cells in the published map
};

/// Composes per-cell costs with `CostFn` and inflates them.
///
/// `CostFn` is any callable `float(const CostCell&)` (a functor or a lambda); it is a template
/// parameter, so it is inlined into the per-cell loop: no virtual or indirect call per cell. It
/// returns a finite cost >= 0 or kLethalCost; NaN counts as lethal. The default, DefaultCost,
/// follows the paper (see default_cost.hpp and docs/costmap.md).
///
/// update() allocates nothing: every buffer is sized at construction for width x height.
template <typename CostFn = DefaultCost>
class CostMap {
  static_assert(std::is_invocable_r_v<float, const CostFn&, const CostCell&>,
                "CostFn must be callable as float(const CostCell&) const");

 public:
  /// Sized for width x height grids. Throws InvalidParameter on bad parameters or sizes.
  CostMap(const CostMapParams& params, int width, int height, CostFn cost_fn = CostFn())
      : params_((params.validate(), params)),
        width_((require(width > 0 && height > 0, "width/height", "must be > 0"), width)),
        height_(height),
        cost_fn_(std::move(cost_fn)),
        inflation_(params.inflation, width, height),
        costs_(GridArray<float>::Constant(height, width, kLethalCost)),
        nan_row_(static_cast<std::size_t>(width), std::numeric_limits<float>::quiet_NaN()),
        zero_row_(static_cast<std::size_t>(width), std::uint8_t{0}) {
    geometry_.width = width;
    geometry_.height = height;
    geometry_.resolution_m = params.inflation.resolution_m;
    CostCell unknown;
    unknown.height_m = std::numeric_limits<float>::quiet_NaN();
    unknown.certainty = 0.0f;
    unknown.slope = std::numeric_limits<float>::quiet_NaN();
    unknown.step_height_m = std::numeric_limits<float>::quiet_NaN();
    unknown.obstacle = false;
    unknown_cost_ = static_cast<float>(cost_fn_(unknown));
    // The region update needs the unknown cells' cost to be left alone by inflation and by the
    // lethal normalization: finite, and not an obstacle source.
    unknown_is_plain_ =
        std::isfinite(unknown_cost_) && (!params_.inflate || unknown_cost_ < params_.inflation.obstacle_min_cost);
    dirty_ = CellRect::all(width, height);
  }

  /// What the cost function gives a cell on which nothing is known (height, slope and step NaN,
  /// certainty 0, no obstacle flag).
  float unknown_cost() const { return unknown_cost_; }

  const CostMapParams& params() const { return params_; }
  const CostFn& cost_function() const { return cost_fn_; }

  /// Composes and (unless params.inflate is false) inflates the costs of `layers`.
  CostMapStats update(const CostLayers& layers) {
    dirty_ = CellRect::all(width_, height_);
    return update_region(layers, dirty_, dirty_);
  }

  /// The same when every cell outside `region` is unknown in every layer (height, slope and step
  /// NaN, certainty 0, no obstacle): those cells cost unknown_cost(), so only `region` is composed
  /// and only `region` grown by the inflation reach is inflated and published; the cells the last
  /// update touched outside that are reset to unknown_cost(). Bit for bit update(layers). When the
  /// unknown cost is itself an obstacle source or not finite, this is update(layers).
  CostMapStats update(const CostLayers& layers, const CellRect& region) {
    if (!unknown_is_plain_) return update(layers);
    const CellRect r = region.clipped(width_, height_);
    const CellRect touched = params_.inflate ? r.grown(inflation_.reach_cells(), width_, height_) : r;
    // Outside dirty_ every cost is unknown_cost_ already.
    const float u = unknown_cost_;
    for_each_segment_outside(dirty_, r, [&](int iy, int x0, int x1) {
      float* row = costs_.data() + static_cast<std::ptrdiff_t>(iy) * width_;
      std::fill(row + x0, row + x1, u);
    });
    dirty_ = touched;
    return update_region(layers, r, touched);
  }

  /// The published costs, element (iy, ix); lethal cells are kLethalCost (+inf).
  const GridArray<float>& costs() const { return costs_; }
  /// Placement of the costs: the geometry of the last update's layers.
  const GridGeometry& geometry() const { return geometry_; }
  /// Read-only view with geometry, for the planners. Valid until the next update() or destruction.
  CostView view() const { return CostView(costs_, geometry_); }

 private:
  // Composes `composed`, inflates and publishes `touched` (which holds `composed`).
  CostMapStats update_region(const CostLayers& layers, const CellRect& composed, const CellRect& touched) {
    check(layers);
    geometry_ = layers.height.geometry();
    const bool has_step = layers.step_height.data() != nullptr;
    const bool has_obstacle = layers.obstacle.data() != nullptr;
    const std::ptrdiff_t w = width_;
    const std::ptrdiff_t x0 = composed.x0;
    for (int iy = composed.y0; iy < composed.y1; ++iy) {
      compose_row(layers.height.row(iy) + x0, layers.certainty.row(iy) + x0, layers.slope.row(iy) + x0,
                  has_step ? layers.step_height.row(iy) + x0 : nan_row_.data(),
                  has_obstacle ? layers.obstacle.row(iy) + x0 : zero_row_.data(), costs_.data() + iy * w + x0,
                  composed.width());
    }
    CostMapStats stats;
    if (params_.inflate) {
      stats.inflation = inflation_.apply(costs_, touched);
    }
    // Publish lethal as exactly kLethalCost (NaN from a cost function included).
    unsigned lethal = 0;  // 32-bit: vectorizes without widening
    for (int iy = touched.y0; iy < touched.y1; ++iy) {
      float* out = costs_.data() + iy * w + touched.x0;
      const std::ptrdiff_t n = touched.width();
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        const bool bad = !(out[i] < kLethalCost);
        out[i] = detail::bit_select(bad, kLethalCost, out[i]);
        lethal += static_cast<unsigned>(bad);
      }
    }
    stats.lethal = static_cast<long>(lethal);
    return stats;
  }

  // Non-aliasing rows let the compiler vectorize a branch-free cost function (DefaultCost is).
  void compose_row(const float* OFFROAD_RESTRICT h, const float* OFFROAD_RESTRICT c, const float* OFFROAD_RESTRICT s,
                   const float* OFFROAD_RESTRICT step, const std::uint8_t* OFFROAD_RESTRICT obstacle,
                   float* OFFROAD_RESTRICT out, std::ptrdiff_t w) const {
    for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
      CostCell cell;
      cell.height_m = h[ix];
      cell.certainty = c[ix];
      cell.slope = s[ix];
      cell.step_height_m = step[ix];
      cell.obstacle = obstacle[ix] != 0;
      out[ix] = static_cast<float>(cost_fn_(cell));
    }
  }

  void check(const CostLayers& layers) const {
    const auto fits = [this](const auto& view) {
      return view.data() != nullptr && view.width() == width_ && view.height() == height_;
    };
    OFFROAD_ASSERT(fits(layers.height) && fits(layers.certainty) && fits(layers.slope),
                   "height, certainty and slope layers must be given, of the cost map's size");
    OFFROAD_ASSERT(layers.step_height.data() == nullptr || fits(layers.step_height), "step_height size mismatch");
    OFFROAD_ASSERT(layers.obstacle.data() == nullptr || fits(layers.obstacle), "obstacle size mismatch");
    OFFROAD_ASSERT(std::abs(layers.height.geometry().resolution_m - params_.inflation.resolution_m) <=
                       1e-9 * params_.inflation.resolution_m,
                   "layer resolution differs from params.inflation.resolution_m");
    static_cast<void>(layers);
    static_cast<void>(fits);
  }

  CostMapParams params_;
  int width_;
  int height_;
  CostFn cost_fn_;
  Inflation inflation_;
  GridArray<float> costs_;
  GridGeometry geometry_;
  std::vector<float> nan_row_;          // stands for a missing step-height layer
  std::vector<std::uint8_t> zero_row_;  // stands for a missing obstacle layer
  float unknown_cost_ = 0.0f;           // cost_fn_ of a cell on which nothing is known
  bool unknown_is_plain_ = false;       // finite and no obstacle source: region updates allowed
  CellRect dirty_;                      // outside it every cost is unknown_cost_
};

/// CostMap with a lambda (whose type cannot be spelled): `auto map = make_cost_map(p, w, h, fn);`.
template <typename CostFn>
CostMap<CostFn> make_cost_map(const CostMapParams& params, int width, int height, CostFn cost_fn) {
  return CostMap<CostFn>(params, width, height, std::move(cost_fn));
}

}  // namespace offroad
