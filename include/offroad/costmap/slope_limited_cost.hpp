#pragma once
/// \file
/// `SlopeLimitedCost`: DefaultCost plus the limits of a vehicle that must not touch an obstacle —
/// a cell is lethal when its slope exceeds what the vehicle can climb, or when the mapping layer
/// flagged it as an obstacle. Why the slope rule matters: a small, narrow obstacle (a 0.7 m
/// traffic cone seen by two or three beams from 15 m) rarely shows a max - min step above the
/// threshold inside one 0.2 m cell, and fused heights are weighted averages over the scans, so its
/// step stays under 0.5 m; but its top stands 0.7 m above the ground next to it, a slope of
/// 1.75 m/m across one cell, which no ground vehicle climbs.

#include <cmath>

#include "offroad/core/bit_select.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/costmap/default_cost.hpp"

namespace offroad {

struct SlopeLimitedCostParams {
  /// The DefaultCost terms for everything below the limits.
  DefaultCostParams base{};
  /// Slope (|grad H|, m/m) above which a cell is lethal; +inf disables the rule. 1.0 = 45 degrees.
  float lethal_slope = 1.0f;
  /// An obstacle-flagged cell is lethal (instead of base.obstacle_cost).
  bool lethal_obstacles = true;

  void validate() const {
    base.validate();
    require(lethal_slope > 0.0f, "lethal_slope", "must be > 0 (infinity disables it)");
  }
};

/// DefaultCost with a lethal slope and lethal obstacle flags (branch-free, like DefaultCost).
class SlopeLimitedCost {
 public:
  explicit SlopeLimitedCost(const SlopeLimitedCostParams& params = {}) : p_(params), base_(params.base) {
    p_.validate();
  }

  const SlopeLimitedCostParams& params() const { return p_; }

  float operator()(const CostCell& cell) const {
    const bool steep = cell.slope > p_.lethal_slope;  // NaN compares false: unknown is not lethal here
    const bool flagged = cell.obstacle & p_.lethal_obstacles;
    return detail::bit_select(steep | flagged, kLethalCost, base_(cell));
  }

 private:
  SlopeLimitedCostParams p_;
  DefaultCost base_;
};

}  // namespace offroad
