#pragma once
/// \file
/// The per-cell inputs of the cost composition and the default cost function, which follows the
/// paper (and the terrain maps it builds on): an obstacle is expensive but crossable, only a step
/// above a lethal height is forbidden, elsewhere the cost grows with slope and uncertainty.

#include <algorithm>
#include <cmath>

#include "offroad/core/bit_select.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"

namespace offroad {

/// What a cost function sees of one cell. Unknown values are NaN (certainty 0).
struct CostCell {
  float height_m = 0.0f;       ///< filled height (NaN: unknown)
  float certainty = 0.0f;      ///< filled certainty in [0, 1]
  float slope = 0.0f;          ///< |grad H| in metres per metre (NaN: unknown)
  float step_height_m = 0.0f;  ///< max - min height inside the cell (NaN: unknown or not supplied)
  bool obstacle = false;       ///< the mapping layer's obstacle flag (false when not supplied)
};

/// Parameters of DefaultCost; costs are dimensionless, per cell.
struct DefaultCostParams {
  /// Cost per metre-per-metre of slope |grad H|.
  float slope_weight = 10.0f;
  /// Cost per unit of uncertainty (1 - certainty, certainty clamped to [0, 1]).
  float uncertainty_weight = 2.0f;
  /// Cost of an obstacle cell: large but finite, so that a small rock or log is crossed when
  /// nothing else is possible.
  float obstacle_cost = 100.0f;
  /// A cell whose step height (max - min) exceeds this is an obstacle even without the flag (the
  /// paper's threshold, 0.5 m).
  float obstacle_step_height_m = 0.5f;
  /// A cell whose step height exceeds this is lethal (kLethalCost). +inf never forbids a cell.
  float lethal_step_height_m = 1.0f;
  /// Cost of a non-obstacle cell whose height or slope is unknown; may be kLethalCost.
  float unknown_cost = 5.0f;

  void validate() const {
    require(std::isfinite(slope_weight) && slope_weight >= 0.0f, "slope_weight", "must be finite and >= 0");
    require(std::isfinite(uncertainty_weight) && uncertainty_weight >= 0.0f, "uncertainty_weight",
            "must be finite and >= 0");
    require(std::isfinite(obstacle_cost) && obstacle_cost > 0.0f, "obstacle_cost", "must be finite and > 0");
    require(std::isfinite(obstacle_step_height_m) && obstacle_step_height_m > 0.0f, "obstacle_step_height_m",
            "must be finite and > 0");
    require(lethal_step_height_m >= obstacle_step_height_m, "lethal_step_height_m",
            "must be >= obstacle_step_height_m (use +inf to never forbid a cell)");
    require(unknown_cost >= 0.0f, "unknown_cost", "must be >= 0 (kLethalCost allowed)");
  }
};

/// The default cost function (docs/costmap.md):
///   step > lethal_step_height_m                      -> kLethalCost
///   obstacle flag or step > obstacle_step_height_m   -> obstacle_cost
///   height or slope unknown                          -> unknown_cost
///   otherwise   slope_weight |grad H| + uncertainty_weight (1 - clamp(certainty, 0, 1))
/// A NaN step height compares false everywhere, i.e. no step information.
class DefaultCost {
 public:
  explicit DefaultCost(const DefaultCostParams& params = {}) : p_(params) { p_.validate(); }

  const DefaultCostParams& params() const { return p_; }

  float operator()(const CostCell& cell) const {
    // Written as masks and selects, not early returns, so that CostMap's per-cell loop vectorizes
    // (a float ?: does not, see docs/conventions.md, "Hot loops"). Same result as the cascade in the class comment.
    const float step = cell.step_height_m;
    const bool lethal = step > p_.lethal_step_height_m;
    const bool obstacle = cell.obstacle | (step > p_.obstacle_step_height_m);
    const bool known = ((cell.height_m - cell.height_m) == 0.0f) & ((cell.slope - cell.slope) == 0.0f);
    // Clamp to [0, 1], NaN -> 0 (selects: std::min/max against a constant stay scalar).
    const float positive = detail::bit_select(cell.certainty > 0.0f, cell.certainty, 0.0f);
    const float certainty = detail::bit_select(positive < 1.0f, positive, 1.0f);
    const float terrain = p_.slope_weight * cell.slope + p_.uncertainty_weight * (1.0f - certainty);
    const float base = detail::bit_select(known, terrain, p_.unknown_cost);
    return detail::bit_select(lethal, kLethalCost, detail::bit_select(obstacle, p_.obstacle_cost, base));
  }

 private:
  DefaultCostParams p_;
};

}  // namespace offroad
