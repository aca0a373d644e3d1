#pragma once
/// \file
/// The per-cell inputs of the cost composition and the default cost function, which follows the
/// paper (and the terrain maps it builds on): an obstacle is expensive but crossable, only a step
/// above a lethal height is forbidden, elsewhere the cost grows with slope and uncertainty.

#include <algorithm>
#include <cmath>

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
    if (cell.step_height_m > p_.lethal_step_height_m) return kLethalCost;
    if (cell.obstacle || cell.step_height_m > p_.obstacle_step_height_m) return p_.obstacle_cost;
    const bool known = std::isfinite(cell.height_m) && std::isfinite(cell.slope);
    if (!known) return p_.unknown_cost;
    // Argument order makes a NaN certainty count as 0.
    const float certainty = std::min(1.0f, std::max(0.0f, cell.certainty));
    return p_.slope_weight * cell.slope + p_.uncertainty_weight * (1.0f - certainty);
  }

 private:
  DefaultCostParams p_;
};

}  // namespace offroad
