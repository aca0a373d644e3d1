#pragma once
/// \file
/// Export of a published cost map (a CostView, e.g. TerrainMapper::cost_view()) as ROS consumers
/// read it: Nav2 `Costmap2D` bytes (nav2_costmap_2d's cost values) and `nav_msgs/OccupancyGrid`
/// values, each with the geometry a message needs. No ROS header is needed; the caller owns the
/// output buffer (e.g. `msg.data` resized to width x height once), so an export allocates nothing.
///
/// Per cell (docs/costmap.md, "Export to Nav2 and nav_msgs/OccupancyGrid"), with P = the published
/// cost is lethal, S = the cost function's composed cost (before inflation) is lethal, U = nothing
/// is known of the cell (height, slope and step NaN, certainty not > 0, no obstacle flag):
///   P and not S          -> 253 INSCRIBED_INFLATED_OBSTACLE (made lethal by inflation only)
///   U (otherwise)        -> 255 NO_INFORMATION
///   P and S              -> 254 LETHAL_OBSTACLE
///   otherwise            -> clamp(floor((cost - free_cost) * scale + 0.5), 0, 252),
///                           scale = 252 / (max_cost - free_cost)
/// Without the layers (costs only) S = P and U = false: every lethal cell is 254, none is 255.
/// The OccupancyGrid value is nav2's own translation of those bytes (Costmap2DPublisher):
/// 0 -> 0, 1..252 -> 1 + 97 (b - 1) / 251 (integer division), 253 -> 99, 254 -> 100, 255 -> -1.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <type_traits>
#include <utility>

#include "offroad/core/bit_select.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/costmap/cost_map.hpp"

namespace offroad {

/// Nav2 cost values (nav2_costmap_2d/cost_values.hpp).
inline constexpr std::uint8_t kNav2FreeSpace = 0;
inline constexpr std::uint8_t kNav2MaxNonObstacle = 252;
inline constexpr std::uint8_t kNav2InscribedInflatedObstacle = 253;
inline constexpr std::uint8_t kNav2LethalObstacle = 254;
inline constexpr std::uint8_t kNav2NoInformation = 255;

/// nav_msgs/OccupancyGrid values as nav2 publishes its costs (0..100, -1 unknown).
inline constexpr std::int8_t kOccupancyFree = 0;
inline constexpr std::int8_t kOccupancyInscribed = 99;
inline constexpr std::int8_t kOccupancyLethal = 100;
inline constexpr std::int8_t kOccupancyUnknown = -1;

/// What nav_msgs/MapMetaData (and nav2_msgs/CostmapMetaData) need: the map-frame position of the
/// corner of cell (0, 0) (its lowest x and y; orientation identity), the cell size, and the size.
/// Data are row-major: element iy * width + ix is cell (ix, iy), x along a row, row 0 at the
/// lowest y — our [iy, ix] layout, so no row is flipped.
struct RosGridGeometry {
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  double resolution_m = 0.0;
  std::uint32_t width = 0;
  std::uint32_t height = 0;

  /// width x height: the size the output buffer must have.
  std::size_t cells() const { return static_cast<std::size_t>(width) * height; }
};

/// The ROS placement of a grid placed by `geometry` (docs/conventions.md: corner of cell (0, 0) =
/// (origin_gx, origin_gy) x resolution).
inline RosGridGeometry ros_grid_geometry(const GridGeometry& geometry) {
  RosGridGeometry g;
  g.origin_x_m = geometry.origin_x_m();
  g.origin_y_m = geometry.origin_y_m();
  g.resolution_m = geometry.resolution_m;
  g.width = static_cast<std::uint32_t>(geometry.width > 0 ? geometry.width : 0);
  g.height = static_cast<std::uint32_t>(geometry.height > 0 ? geometry.height : 0);
  return g;
}

/// How finite costs become Nav2 bytes 0..252: linear, free_cost -> 0, max_cost -> 252, rounded to
/// the nearest byte and clamped (see the file comment). Lethal, inscribed and unknown cells are
/// recognised by kind, never by value, so no finite cost reaches 253..255.
struct Nav2CostMapping {
  /// Costs at or below this are FREE_SPACE (0).
  float free_cost = 0.0f;
  /// Finite costs at or above this are MAX_NON_OBSTACLE (252). The default is DefaultCost's
  /// obstacle_cost (and Inflation's inflated_cost): the largest finite cost at their defaults.
  float max_cost = 100.0f;

  /// Throws InvalidParameter naming the offending field.
  void validate() const {
    require(std::isfinite(free_cost) && free_cost >= 0.0f, "free_cost", "must be finite and >= 0");
    require(std::isfinite(max_cost) && max_cost > free_cost, "max_cost", "must be finite and > free_cost");
  }
  /// Bytes per unit of cost, as the export computes it: float(252 / (max_cost - free_cost)), in double.
  float scale() const {
    return static_cast<float>(252.0 / (static_cast<double>(max_cost) - static_cast<double>(free_cost)));
  }
};

/// nav2's translation of a Costmap2D byte to an OccupancyGrid value (see the file comment).
constexpr std::int8_t occupancy_value_of(std::uint8_t nav2_cost) {
  if (nav2_cost == kNav2FreeSpace) return kOccupancyFree;
  if (nav2_cost == kNav2InscribedInflatedObstacle) return kOccupancyInscribed;
  if (nav2_cost == kNav2LethalObstacle) return kOccupancyLethal;
  if (nav2_cost == kNav2NoInformation) return kOccupancyUnknown;
  return static_cast<std::int8_t>(1 + (97 * (nav2_cost - 1)) / 251);
}

namespace detail {

/// occupancy_value_of() without a branch or a table (16-bit lanes: 97 b + 154 < 2^16), so the
/// translation vectorizes: SSE2 has no byte gather, and a table lookup per byte stays scalar.
constexpr std::int8_t occupancy_value_in_lanes(std::uint8_t nav2_cost) {
  // 1 + floor(97 (b - 1) / 251) = floor((97 b + 154) / 251), which is also 0 at b = 0.
  const auto scaled = static_cast<std::uint8_t>(static_cast<std::uint16_t>(97u * nav2_cost + 154u) / 251u);
  // 253 -> 99 and 254 -> 100 are b - 154; 255 -> -1 is the byte 0xff.
  const auto special = static_cast<std::uint8_t>((nav2_cost - 154u) | (nav2_cost == kNav2NoInformation ? 0xffu : 0u));
  return static_cast<std::int8_t>(nav2_cost > kNav2MaxNonObstacle ? special : scaled);
}

/// The lane formula is nav2's table for every byte (checked at compile time).
constexpr bool occupancy_lanes_match_table() {
  for (int b = 0; b < 256; ++b) {
    const auto byte = static_cast<std::uint8_t>(b);
    if (occupancy_value_in_lanes(byte) != occupancy_value_of(byte)) return false;
  }
  return true;
}
static_assert(occupancy_lanes_match_table(), "occupancy_value_in_lanes must equal occupancy_value_of");

/// What the layers say of a block of cells, decided from whole-block reductions (they vectorize
/// without the per-cell narrowing of masks to bytes that a per-cell unknown test costs): no cell,
/// every cell or some cells unknown.
inline constexpr int kBlockNoUnknown = 0;
inline constexpr int kBlockAllUnknown = 1;
inline constexpr int kBlockMixed = 2;

/// An int lane of all ones where `condition` holds, else zero.
inline int lane_mask(bool condition) { return -static_cast<int>(condition); }

/// Nothing is known of the cell: what CostMap calls unknown in every layer.
inline bool unknown_ros_cell(float height, float certainty, float slope, float step, std::uint8_t obstacle) {
  return (height != height) & !(certainty > 0.0f) & (slope != slope) & (step != step) & (obstacle == 0);
}

/// `condition ? a : b` on ints through masks, so the byte loops vectorize.
inline int int_select(bool condition, int a, int b) {
  const int mask = lane_mask(condition);
  return (a & mask) | (b & ~mask);
}

/// Per-row pointers of the layers (step / obstacle may be null: NaN / 0).
struct RosExportRow {
  const float* height = nullptr;
  const float* certainty = nullptr;
  const float* slope = nullptr;
  const float* step = nullptr;
  const std::uint8_t* obstacle = nullptr;
};

/// The layers of `row` from cell x0 on (the absent ones stay null).
inline RosExportRow shifted_row(const RosExportRow& row, std::ptrdiff_t x0) {
  RosExportRow r;
  r.height = row.height + x0;
  r.certainty = row.certainty + x0;
  r.slope = row.slope + x0;
  r.step = row.step != nullptr ? row.step + x0 : nullptr;
  r.obstacle = row.obstacle != nullptr ? row.obstacle + x0 : nullptr;
  return r;
}

/// First pass over a row, branch-free and vectorized (float lanes until one conversion to int).
/// Invariant after it: out[ix] is 254 exactly where the published cost is lethal (+inf or NaN),
/// 255 where the cell is unknown and not lethal (only when kLayers), and the scaled byte 0..252
/// elsewhere. A lethal cost clamps to 252 like any large one (NaN fails `t < 252` too), and its
/// 254 is 252 | 2; an unknown cell's 255 is any byte | 0xff: two selects in float lanes, the rest in ints.
/// kStep / kObstacle: those optional layers are present.
template <bool kLayers, bool kStep, bool kObstacle>
void nav2_first_pass(const float* OFFROAD_RESTRICT cost, const RosExportRow& row, float free_cost, float scale,
                     std::uint8_t* OFFROAD_RESTRICT out, std::ptrdiff_t w) {
  const float* OFFROAD_RESTRICT height = row.height;
  const float* OFFROAD_RESTRICT certainty = row.certainty;
  const float* OFFROAD_RESTRICT slope = row.slope;
  const float* OFFROAD_RESTRICT step = row.step;
  const std::uint8_t* OFFROAD_RESTRICT obstacle = row.obstacle;
  for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
    const float c = cost[ix];
    float t = (c - free_cost) * scale + 0.5f;
    t = bit_select(t < 252.0f, t, 252.0f);
    t = bit_select(t > 0.0f, t, 0.0f);
    const int lethal = lane_mask(!(c < kLethalCost));
    int byte = static_cast<int>(t) | (lethal & 2);
    if constexpr (kLayers) {
      // Each test is its own int lane mask: a chain of bools would be narrowed to bytes per test.
      int unknown =
          lane_mask(height[ix] != height[ix]) & lane_mask(!(certainty[ix] > 0.0f)) & lane_mask(slope[ix] != slope[ix]);
      if constexpr (kStep) unknown &= lane_mask(step[ix] != step[ix]);
      if constexpr (kObstacle) unknown &= lane_mask(static_cast<int>(obstacle[ix]) == 0);
      byte |= unknown & ~lethal & 0xff;
    }
    out[ix] = static_cast<std::uint8_t>(byte);
  }
}

/// The cells of a block that the first pass made 254: the cost function, branch-free over the
/// whole block (it vectorizes like CostMap's composition), decides 254 (a lethal source) or 253
/// (lethal by inflation only); an unknown cell lethal by its own unknown cost is 255. kKnown: what
/// unknown_block() said of the block (kNone / kAll: no cell is tested for unknown again).
template <int kKnown, bool kStep, bool kObstacle, typename CostFn>
void nav2_resolve_lethal(const float* OFFROAD_RESTRICT height, const float* OFFROAD_RESTRICT certainty,
                         const float* OFFROAD_RESTRICT slope, const float* OFFROAD_RESTRICT step,
                         const std::uint8_t* OFFROAD_RESTRICT obstacle, const CostFn& cost_fn,
                         std::uint8_t* OFFROAD_RESTRICT out, std::ptrdiff_t n) {
  constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
  for (std::ptrdiff_t ix = 0; ix < n; ++ix) {
    CostCell cell;
    cell.height_m = height[ix];
    cell.certainty = certainty[ix];
    cell.slope = slope[ix];
    cell.step_height_m = kStep ? step[ix] : kNaN;
    cell.obstacle = kObstacle && obstacle[ix] != 0;
    const bool source = !(static_cast<float>(cost_fn(cell)) < kLethalCost);
    bool unknown = kKnown == kBlockAllUnknown;
    if constexpr (kKnown == kBlockMixed) {
      unknown = unknown_ros_cell(cell.height_m, cell.certainty, cell.slope, cell.step_height_m,
                                 static_cast<std::uint8_t>(cell.obstacle));
    }
    const int resolved = int_select(source, int_select(unknown, kNav2NoInformation, kNav2LethalObstacle),
                                    kNav2InscribedInflatedObstacle);
    out[ix] = static_cast<std::uint8_t>(int_select(out[ix] == kNav2LethalObstacle, resolved, out[ix]));
  }
}

/// The second pass over a block: only a block holding a 254 of the first pass (lethal cells are a
/// few per cent, in clusters) runs the cost function. (Runs of 16 cells instead of the block's 64
/// are no faster: inflated lethal cells fill most runs they touch.)
template <int kKnown, bool kStep, bool kObstacle, typename CostFn>
void nav2_lethal_block(const RosExportRow& block, const CostFn& cost_fn, std::uint8_t* out, std::ptrdiff_t n) {
  unsigned any = 0;
  for (std::ptrdiff_t i = 0; i < n; ++i) any |= static_cast<unsigned>(out[i] == kNav2LethalObstacle);
  if (any == 0) return;
  nav2_resolve_lethal<kKnown, kStep, kObstacle>(block.height, block.certainty, block.slope, block.step, block.obstacle,
                                                cost_fn, out, n);
}

/// Throws InvalidParameter unless `costs` holds a map and `out` is exactly width x height.
template <typename Out>
void check_ros_export(const CostView& costs, const Out* out, std::size_t out_size) {
  require(costs.data() != nullptr && costs.width() > 0 && costs.height() > 0, "costs",
          "must view a non-empty cost map");
  require(out != nullptr, "out", "must not be null");
  const std::size_t cells = ros_grid_geometry(costs.geometry()).cells();
  if (out_size != cells) {
    throw InvalidParameter("out_size", "must be width x height = " + std::to_string(cells) + " of the cost map, not " +
                                           std::to_string(out_size));
  }
}

/// Throws InvalidParameter naming the first layer that is missing or not placed like `costs`.
inline void check_ros_layers(const CostView& costs, const CostLayers& layers) {
  const GridGeometry& g = costs.geometry();
  const auto fits = [&g](const auto& view) {
    const GridGeometry& v = view.geometry();
    return view.data() != nullptr && v.width == g.width && v.height == g.height && v.origin_gx == g.origin_gx &&
           v.origin_gy == g.origin_gy;
  };
  constexpr const char* kProblem = "must be given, with the cost map's size and origin";
  require(fits(layers.height), "layers.height", kProblem);
  require(fits(layers.certainty), "layers.certainty", kProblem);
  require(fits(layers.slope), "layers.slope", kProblem);
  require(layers.step_height.data() == nullptr || fits(layers.step_height), "layers.step_height",
          "must have the cost map's size and origin (or be absent)");
  require(layers.obstacle.data() == nullptr || fits(layers.obstacle), "layers.obstacle",
          "must have the cost map's size and origin (or be absent)");
}

/// kNone: no height is NaN, so no cell is unknown (the common known block costs one layer).
/// kAll: every cell is unknown. kMixed: anything else, tested cell by cell.
template <bool kStep, bool kObstacle>
int unknown_block(const RosExportRow& row, std::ptrdiff_t n) {
  const float* OFFROAD_RESTRICT height = row.height;
  const float* OFFROAD_RESTRICT certainty = row.certainty;
  const float* OFFROAD_RESTRICT slope = row.slope;
  const float* OFFROAD_RESTRICT step = row.step;
  int any_nan_height = 0;
  for (std::ptrdiff_t i = 0; i < n; ++i) any_nan_height |= lane_mask(height[i] != height[i]);
  if (any_nan_height == 0) return kBlockNoUnknown;
  int all = -1;
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    all &= lane_mask(height[i] != height[i]) & lane_mask(!(certainty[i] > 0.0f)) & lane_mask(slope[i] != slope[i]);
    if constexpr (kStep) all &= lane_mask(step[i] != step[i]);
  }
  if constexpr (kObstacle) {
    unsigned any_obstacle = 0;
    for (std::ptrdiff_t i = 0; i < n; ++i) any_obstacle |= row.obstacle[i];
    if (any_obstacle != 0) all = 0;
  }
  return all != 0 ? kBlockAllUnknown : kBlockMixed;
}

/// The first pass over a block whose every cell is unknown: no cost is converted, since each is
/// 254 (lethal, for the second pass to resolve) or 255.
inline void nav2_unknown_block(const float* OFFROAD_RESTRICT cost, std::uint8_t* OFFROAD_RESTRICT out,
                               std::ptrdiff_t n) {
  for (std::ptrdiff_t i = 0; i < n; ++i) out[i] = cost[i] < kLethalCost ? kNav2NoInformation : kNav2LethalObstacle;
}

/// Both passes over a row with the layers, block by block (a block's layers are still in L1 for
/// the second): a block that is all known converts its costs alone, one that is all unknown only
/// tests them for lethal (most of a map is one or the other: the terrain disk and the unseen
/// rest); only mixed blocks run the per-cell unknown test. Same bytes as nav2_first_pass<true>
/// over the whole row followed by the cost function at every 254.
template <bool kStep, bool kObstacle, typename CostFn>
void nav2_layered_row(const float* cost, const RosExportRow& row, const CostFn& cost_fn, float free_cost, float scale,
                      std::uint8_t* out, std::ptrdiff_t w) {
  constexpr std::ptrdiff_t kBlock = 64;
  for (std::ptrdiff_t x0 = 0; x0 < w; x0 += kBlock) {
    const std::ptrdiff_t n = std::min(kBlock, w - x0);
    const RosExportRow block = shifted_row(row, x0);
    const int kind = unknown_block<kStep, kObstacle>(block, n);
    if (kind == kBlockMixed) {
      nav2_first_pass<true, kStep, kObstacle>(cost + x0, block, free_cost, scale, out + x0, n);
      nav2_lethal_block<kBlockMixed, kStep, kObstacle>(block, cost_fn, out + x0, n);
    } else if (kind == kBlockAllUnknown) {
      nav2_unknown_block(cost + x0, out + x0, n);
      nav2_lethal_block<kBlockAllUnknown, kStep, kObstacle>(block, cost_fn, out + x0, n);
    } else {
      nav2_first_pass<false, false, false>(cost + x0, block, free_cost, scale, out + x0, n);
      nav2_lethal_block<kBlockNoUnknown, kStep, kObstacle>(block, cost_fn, out + x0, n);
    }
  }
}

/// Both passes, row by row, with the optional layers resolved once, not per cell.
template <bool kStep, bool kObstacle, typename CostFn>
void nav2_layered_rows(const CostView& costs, const CostLayers& layers, const CostFn& cost_fn,
                       const Nav2CostMapping& mapping, std::uint8_t* out) {
  const std::ptrdiff_t w = costs.width();
  const float scale = mapping.scale();
  for (int iy = 0; iy < costs.height(); ++iy) {
    RosExportRow row;
    row.height = layers.height.row(iy);
    row.certainty = layers.certainty.row(iy);
    row.slope = layers.slope.row(iy);
    row.step = kStep ? layers.step_height.row(iy) : nullptr;
    row.obstacle = kObstacle ? layers.obstacle.row(iy) : nullptr;
    nav2_layered_row<kStep, kObstacle>(costs.row(iy), row, cost_fn, mapping.free_cost, scale, out + iy * w, w);
  }
}

/// Bytes -> OccupancyGrid values in place (signed and unsigned char may alias).
inline void translate_to_occupancy(std::int8_t* values, std::size_t n) {
  const std::uint8_t* bytes = reinterpret_cast<const std::uint8_t*>(values);
  for (std::size_t i = 0; i < n; ++i) values[i] = occupancy_value_in_lanes(bytes[i]);
}

}  // namespace detail

/// Nav2 bytes from the published costs alone: lethal -> 254, the rest scaled (no 253, no 255:
/// those need the layers, below). `out` holds width x height bytes, row-major, row 0 at the
/// lowest y. Returns the message geometry. Throws InvalidParameter naming `mapping`'s field,
/// `costs`, `out` or `out_size`.
inline RosGridGeometry export_nav2_costmap(const CostView& costs, const Nav2CostMapping& mapping, std::uint8_t* out,
                                           std::size_t out_size) {
  mapping.validate();
  detail::check_ros_export(costs, out, out_size);
  const std::ptrdiff_t w = costs.width();
  const float scale = mapping.scale();
  for (int iy = 0; iy < costs.height(); ++iy) {
    detail::nav2_first_pass<false, false, false>(costs.row(iy), detail::RosExportRow{}, mapping.free_cost, scale,
                                                 out + iy * w, w);
  }
  return ros_grid_geometry(costs.geometry());
}

/// Nav2 bytes with 253 and 255: `layers` and `cost_fn` are what the cost map was composed from
/// (height, certainty and slope required; step height and obstacle optional, as CostMap reads
/// them), so a lethal cell whose composed cost is lethal is 254 and one lethal by inflation only
/// is 253; an unknown cell is 255 (file comment). Throws as the other overload, and naming the
/// first bad layer (`layers.height`, ...).
template <typename CostFn>
RosGridGeometry export_nav2_costmap(const CostView& costs, const CostLayers& layers, const CostFn& cost_fn,
                                    const Nav2CostMapping& mapping, std::uint8_t* out, std::size_t out_size) {
  mapping.validate();
  detail::check_ros_export(costs, out, out_size);
  detail::check_ros_layers(costs, layers);
  const bool step = layers.step_height.data() != nullptr;
  const bool obstacle = layers.obstacle.data() != nullptr;
  if (step && obstacle) {
    detail::nav2_layered_rows<true, true>(costs, layers, cost_fn, mapping, out);
  } else if (step) {
    detail::nav2_layered_rows<true, false>(costs, layers, cost_fn, mapping, out);
  } else if (obstacle) {
    detail::nav2_layered_rows<false, true>(costs, layers, cost_fn, mapping, out);
  } else {
    detail::nav2_layered_rows<false, false>(costs, layers, cost_fn, mapping, out);
  }
  return ros_grid_geometry(costs.geometry());
}

/// OccupancyGrid values from the published costs alone: export_nav2_costmap() translated as nav2
/// publishes its costs (file comment). Same buffer, geometry and errors.
inline RosGridGeometry export_occupancy_grid(const CostView& costs, const Nav2CostMapping& mapping, std::int8_t* out,
                                             std::size_t out_size) {
  const RosGridGeometry g = export_nav2_costmap(costs, mapping, reinterpret_cast<std::uint8_t*>(out), out_size);
  detail::translate_to_occupancy(out, out_size);
  return g;
}

/// OccupancyGrid values with 99 (inscribed) and -1 (unknown), from the layers as above.
template <typename CostFn>
RosGridGeometry export_occupancy_grid(const CostView& costs, const CostLayers& layers, const CostFn& cost_fn,
                                      const Nav2CostMapping& mapping, std::int8_t* out, std::size_t out_size) {
  const RosGridGeometry g =
      export_nav2_costmap(costs, layers, cost_fn, mapping, reinterpret_cast<std::uint8_t*>(out), out_size);
  detail::translate_to_occupancy(out, out_size);
  return g;
}

/// The layers a TerrainMapper-like `mapper` composed its cost map from (views of height_filled(),
/// certainty_filled(), slope(), step_height() and obstacle_mask(), placed by geometry()): with
/// mapper.cost_view() and mapper.cost_function() what the layered exports take. Valid until the
/// mapper's next update().
template <typename Mapper>
CostLayers cost_layers_of(const Mapper& mapper) {
  const GridGeometry& g = mapper.geometry();
  CostLayers layers;
  layers.height = GridView<const float>(mapper.height_filled(), g);
  layers.certainty = GridView<const float>(mapper.certainty_filled(), g);
  layers.slope = GridView<const float>(mapper.slope(), g);
  layers.step_height = GridView<const float>(mapper.step_height(), g);
  layers.obstacle = GridView<const std::uint8_t>(mapper.obstacle_mask(), g);
  return layers;
}

namespace detail {
template <typename T, typename = void>
struct IsTerrainMapperLike : std::false_type {};
template <typename T>
struct IsTerrainMapperLike<
    T, std::void_t<decltype(std::declval<const T&>().cost_view()), decltype(std::declval<const T&>().height_filled()),
                   decltype(std::declval<const T&>().cost_function())>> : std::true_type {};
}  // namespace detail

/// The whole Nav2 export of a TerrainMapper (or `pipeline.mapper()`): its published costs, with
/// its layers and cost function, so 253 and 255 are recognised.
template <typename Mapper, typename = std::enable_if_t<detail::IsTerrainMapperLike<Mapper>::value>>
RosGridGeometry export_nav2_costmap(const Mapper& mapper, const Nav2CostMapping& mapping, std::uint8_t* out,
                                    std::size_t out_size) {
  return export_nav2_costmap(mapper.cost_view(), cost_layers_of(mapper), mapper.cost_function(), mapping, out,
                             out_size);
}

/// The whole OccupancyGrid export of a TerrainMapper (or `pipeline.mapper()`).
template <typename Mapper, typename = std::enable_if_t<detail::IsTerrainMapperLike<Mapper>::value>>
RosGridGeometry export_occupancy_grid(const Mapper& mapper, const Nav2CostMapping& mapping, std::int8_t* out,
                                      std::size_t out_size) {
  return export_occupancy_grid(mapper.cost_view(), cost_layers_of(mapper), mapper.cost_function(), mapping, out,
                               out_size);
}

}  // namespace offroad
