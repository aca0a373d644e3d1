#pragma once
/// \file
/// How AStarGrid reads a cost source and turns it into its padded grid of half step costs (not API).

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <utility>

#include "offroad/core/grid_geometry.hpp"

namespace offroad::detail {

template <typename C, typename = void>
struct AStarHasCostMethod : std::false_type {};
template <typename C>
struct AStarHasCostMethod<C, std::void_t<decltype(std::declval<const C&>().cost(0, 0))>> : std::true_type {};

template <typename C, typename = void>
struct AStarHasGeometry : std::false_type {};
template <typename C>
struct AStarHasGeometry<C, std::void_t<decltype(GridGeometry(std::declval<const C&>().geometry()))>> : std::true_type {
};

template <typename C, bool kHasCost = AStarHasCostMethod<C>::value>
struct AStarRawCost {
  using type = std::decay_t<decltype(std::declval<const C&>()(0, 0))>;
};
template <typename C>
struct AStarRawCost<C, true> {
  using type = std::decay_t<decltype(std::declval<const C&>().cost(0, 0))>;
};

/// Cost of cell (ix, iy) of a cost source as float (lethal = inf or NaN).
template <typename C>
inline float astar_cell_cost(const C& costs, int ix, int iy) {
  using Raw = typename AStarRawCost<C>::type;
  static_assert(std::is_same_v<Raw, bool> || std::is_floating_point_v<Raw>,
                "an AStarGrid cost source must return a floating-point cost (lethal = inf/NaN) or a bool "
                "occupancy (true = lethal); wrap integer grids in a struct with a cost(ix, iy) member");
  Raw value;
  if constexpr (AStarHasCostMethod<C>::value) {
    value = costs.cost(ix, iy);
  } else {
    value = costs(ix, iy);
  }
  if constexpr (std::is_same_v<Raw, bool>) {
    return value ? kLethalCost : 0.0f;
  } else {
    return static_cast<float>(value);
  }
}

/// Sources with `row(iy)` returning a pointer to float or double (GridView) are read row by row.
template <typename C, typename = void>
struct AStarHasRow : std::false_type {};
template <typename C>
struct AStarHasRow<C, std::void_t<decltype(std::declval<const C&>().row(0))>>
    : std::bool_constant<std::is_pointer_v<decltype(std::declval<const C&>().row(0))> &&
                         std::is_floating_point_v<
                             std::remove_cv_t<std::remove_pointer_t<decltype(std::declval<const C&>().row(0))>>>> {};

template <typename C>
inline GridGeometry astar_geometry(const C& costs) {
  if constexpr (AStarHasGeometry<C>::value) {
    return GridGeometry(costs.geometry());
  } else {
    GridGeometry g;
    g.width = costs.width();
    g.height = costs.height();
    g.resolution_m = 1.0;
    return g;
  }
}

/// Writes base + slope * max(cost, floor_cost) of every cell of `costs` into the padded grid
/// `padded` (row pitch `pitch`, a one-cell border left as it is). That form keeps lethal lethal
/// without a select: inf stays inf, NaN stays NaN (std::max returns its first argument when it is
/// NaN), inf * 0 is NaN. The loop over row pointers vectorizes.
template <typename Costs>
inline void astar_load_half_step_costs(const Costs& costs, float base, float slope, float floor_cost, float* padded,
                                       std::uint32_t pitch) {
  const int width = costs.width();
  const int height = costs.height();
  for (int iy = 0; iy < height; ++iy) {
    float* const out = padded + ((static_cast<std::uint32_t>(iy) + 1u) * pitch + 1u);
    if constexpr (AStarHasRow<Costs>::value) {
      const auto* const in = costs.row(iy);
      for (int ix = 0; ix < width; ++ix) out[ix] = base + slope * std::max(static_cast<float>(in[ix]), floor_cost);
    } else {
      for (int ix = 0; ix < width; ++ix) out[ix] = base + slope * std::max(astar_cell_cost(costs, ix, iy), floor_cost);
    }
  }
}

/// Whether every 61st of the `n` cells that is free has the same cost (a sample suffices: the
/// choice of queue it drives only affects speed, never the result).
inline bool astar_costs_look_uniform(const float* half_step_cost, std::size_t n) {
  float lo = kLethalCost;
  float hi = -kLethalCost;
  for (std::size_t i = 0; i < n; i += 61) {
    const float v = half_step_cost[i];
    if (v < kLethalCost) {
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }
  return !(hi > lo);
}

/// The largest finite one of `n` positive costs (0 without one). Positive floats' bits order as
/// int32 (inf, +NaN above 0x7f800000, -NaN negative): an integer max over the finite ones
/// vectorizes where a float max cannot.
inline float astar_largest_finite_cost(const float* half_step_cost, std::size_t n) {
  std::int32_t max_bits = 0;
  for (std::size_t i = 0; i < n; ++i) {
    std::int32_t bits;
    std::memcpy(&bits, half_step_cost + i, sizeof bits);
    max_bits = std::max(max_bits, bits < 0x7f800000 ? bits : 0);
  }
  float largest;
  std::memcpy(&largest, &max_bits, sizeof largest);
  return largest;
}

}  // namespace offroad::detail
