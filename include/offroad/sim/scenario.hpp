#pragma once
/// \file
/// The simulated test worlds of issue 9, each built from a seed: `cones` (the paper's first field
/// test: a flat field with traffic cones, goal 40 m away), `trail` (the second: a ~50 m winding
/// trail walled by brush and trees), `forest` (dense trees; the straight line is blocked and the
/// free route zig-zags, so pure pursuit cuts corners into trunks) and `hills` (a steep mound on
/// the straight line that a gradient cost must steer around).
///
/// Feasibility by construction: every layout first draws a route (a polyline from start to
/// goal), then rejects every obstacle whose footprint comes within `corridor_half_width_m` of it,
/// so a corridor that wide either side of the route stays clear (checked independently in the
/// tests). The corridor depends on the vehicle and has no default (warthog_scenario_params() in
/// presets/warthog_vlp32c/simulator.hpp: two Warthog widths).

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/sim/height_field.hpp"
#include "offroad/sim/obstacle.hpp"
#include "offroad/sim/sim_random.hpp"
#include "offroad/sim/terrain_world.hpp"
#include "offroad/sim/unset_parameter.hpp"

namespace offroad::sim {

/// Options shared by the scenario factories.
struct ScenarioParams {
  std::uint64_t seed = 1;
  /// Spacing of the height samples.
  double terrain_resolution_m = 0.1;
  /// Half-width of the guaranteed clear corridor around the route (e.g. the vehicle's width, for a
  /// corridor two widths wide). No default (kUnset): it depends on the vehicle.
  double corridor_half_width_m = kUnset;
  /// Trees get a canopy (an ellipsoid above 3 m that the lidar sees but the vehicle passes under).
  bool tree_canopy = false;

  /// The fields the ground needs (make_elevation_world() builds no layout, so needs no corridor).
  void validate_terrain() const {
    require(terrain_resolution_m >= 0.02 && terrain_resolution_m <= 2.0, "terrain_resolution_m",
            "must be in [0.02, 2] m");
  }
  /// Every field, as the scenario factories need them.
  void validate() const {
    validate_terrain();
    require_set(corridor_half_width_m, "corridor_half_width_m");
    require(corridor_half_width_m > 0.0 && corridor_half_width_m < 10.0, "corridor_half_width_m",
            "must be in (0, 10) m");
  }
};

/// A world with a task in it.
struct Scenario {
  std::string name;
  std::uint64_t seed = 0;
  TerrainWorld world;
  /// Start pose on the ground (z from world.ground_height()).
  Pose2d start;
  Eigen::Vector2d goal_m = Eigen::Vector2d::Zero();
  /// The route the layout was built around: obstacle footprints keep corridor_half_width_m from it.
  std::vector<Eigen::Vector2d> route;
  double corridor_half_width_m = 0.0;
};

namespace detail {

/// Distance from p to the polyline.
inline double distance_to_polyline(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& line) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    const Eigen::Vector2d ab = line[i + 1] - line[i];
    const double len2 = ab.squaredNorm();
    const double s = len2 > 0.0 ? std::clamp((p - line[i]).dot(ab) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, (p - (line[i] + s * ab)).norm());
  }
  if (line.size() == 1) best = (p - line[0]).norm();
  return best;
}

/// The terrain shared by every scenario: x in [-20, 80] m, y in [-40, 40] m.
inline TerrainWorld make_ground(const ScenarioParams& params, HeightFieldParams field) {
  GridGeometry nodes;
  nodes.resolution_m = params.terrain_resolution_m;
  nodes.origin_gx = floor_to_int<std::int64_t>(-20.0 / nodes.resolution_m);
  nodes.origin_gy = floor_to_int<std::int64_t>(-40.0 / nodes.resolution_m);
  nodes.width = static_cast<int>(std::lround(100.0 / nodes.resolution_m)) + 1;
  nodes.height = static_cast<int>(std::lround(80.0 / nodes.resolution_m)) + 1;
  return TerrainWorld(generate_height_field(field, nodes), nodes);
}

/// Collects obstacles for a layout and enforces the corridor, the start/goal keep-outs and a
/// minimum gap between obstacles.
class LayoutBuilder {
 public:
  LayoutBuilder(const TerrainWorld& world, const std::vector<Eigen::Vector2d>& route, double corridor_half_width_m)
      : world_(world), route_(route), half_width_(corridor_half_width_m) {}

  /// True when an obstacle of footprint radius r fits at (x, y) with `gap_m` to the others.
  bool fits(double x, double y, double r, double gap_m) const {
    const Eigen::Vector2d p(x, y);
    if (!world_.inside(x - r, y - r) || !world_.inside(x + r, y + r)) return false;
    if (distance_to_polyline(p, route_) - r < half_width_) return false;
    if ((p - route_.front()).norm() - r < half_width_ + 1.5) return false;
    if ((p - route_.back()).norm() - r < half_width_ + 1.0) return false;
    for (const auto& o : obstacles_) {
      if (o.collides && std::hypot(o.position_m.x() - x, o.position_m.y() - y) < o.footprint_radius_m() + r + gap_m)
        return false;
    }
    return true;
  }

  // Frustums sink 5 cm into the lowest ground under them so no gap opens on a slope.
  bool cone(double x, double y, double gap_m = 0.3) {
    return frustum(ObstacleKind::kCone, x, y, 0.17, 0.03, 0.71, gap_m);  // a 28-inch traffic cone
  }
  bool brush(double x, double y, double r, double height, double gap_m) {
    return frustum(ObstacleKind::kBrush, x, y, r, 0.85 * r, height, gap_m);
  }
  bool tree(double x, double y, double trunk_r, double height, bool canopy, double gap_m) {
    if (!frustum(ObstacleKind::kTree, x, y, trunk_r, 0.7 * trunk_r, height, gap_m)) return false;
    if (canopy) {
      const double z = world_.ground_height(x, y) + std::max(4.0, 0.75 * height);
      Obstacle c = Obstacle::ellipsoid(ObstacleKind::kCanopy, Eigen::Vector3d(x, y, z),
                                       Eigen::Vector3d(1.8, 1.8, std::max(0.8, 0.25 * height)));
      c.collides = false;
      obstacles_.push_back(c);
    }
    return true;
  }
  bool rock(double x, double y, double r, double height, double gap_m) {
    if (!fits(x, y, r, gap_m)) return false;
    // Half-buried spheroid: the visible part is `height` tall.
    const double semi_z = std::max(height, 0.5 * r);
    const double z = world_.min_ground_around(x, y, r) + height - semi_z;
    obstacles_.push_back(
        Obstacle::ellipsoid(ObstacleKind::kRock, Eigen::Vector3d(x, y, z), Eigen::Vector3d(r, r, semi_z)));
    return true;
  }
  std::vector<Obstacle>& obstacles() { return obstacles_; }

 private:
  bool frustum(ObstacleKind kind, double x, double y, double r0, double r1, double height, double gap_m) {
    if (!fits(x, y, std::max(r0, r1), gap_m)) return false;
    const double z = world_.min_ground_around(x, y, r0) - 0.05;
    obstacles_.push_back(Obstacle::frustum(kind, Eigen::Vector3d(x, y, z), r0, r1, height + 0.05));
    return true;
  }

  const TerrainWorld& world_;
  const std::vector<Eigen::Vector2d>& route_;
  double half_width_;
  std::vector<Obstacle> obstacles_;
};

inline Scenario finish(std::string name, const ScenarioParams& params, TerrainWorld world,
                       std::vector<Eigen::Vector2d> route, std::vector<Obstacle> obstacles) {
  world.add_obstacles(obstacles);
  const Eigen::Vector2d heading = route[1] - route[0];
  Scenario s{std::move(name),
             params.seed,
             std::move(world),
             Pose2d{route.front().x(), route.front().y(), std::atan2(heading.y(), heading.x())},
             route.back(),
             std::move(route),
             params.corridor_half_width_m};
  return s;
}

/// A polyline through the waypoints, resampled every `step_m` (for smooth distance checks).
inline std::vector<Eigen::Vector2d> densify(const std::vector<Eigen::Vector2d>& waypoints, double step_m) {
  std::vector<Eigen::Vector2d> out{waypoints.front()};
  for (std::size_t i = 0; i + 1 < waypoints.size(); ++i) {
    const Eigen::Vector2d ab = waypoints[i + 1] - waypoints[i];
    const int n = std::max(1, static_cast<int>(std::ceil(ab.norm() / step_m)));
    for (int k = 1; k <= n; ++k) out.push_back(waypoints[i] + ab * (static_cast<double>(k) / n));
  }
  return out;
}

}  // namespace detail

/// `cones`: a nearly flat field, start at the origin facing +x, goal 40 m ahead; two or three
/// cones on the straight line and a dozen scattered around it.
inline Scenario make_cones_scenario(const ScenarioParams& params) {
  params.validate();
  SimRandom rng(params.seed * 0x2545f4914f6cdd1dULL + 11);
  HeightFieldParams field;
  field.hill_amplitude_m = 0.05;
  field.hill_wavelength_m = 40.0;
  field.roughness_amplitude_m = 0.02;
  field.seed = rng.next();
  TerrainWorld world = detail::make_ground(params, field);
  const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
  const std::vector<Eigen::Vector2d> route =
      detail::densify({{0.0, 0.0}, {20.0 + rng.uniform(-4.0, 4.0), side * rng.uniform(3.5, 5.0)}, {40.0, 0.0}}, 0.5);
  detail::LayoutBuilder layout(world, route, params.corridor_half_width_m);
  // Cones on the straight line force the deviation the paper's test shows.
  for (int i = 0, placed = 0; i < 40 && placed < 3; ++i)
    placed += layout.cone(rng.uniform(12.0, 28.0), rng.uniform(-0.3, 0.3));
  for (int i = 0, placed = 0; i < 400 && placed < 12; ++i)
    placed += layout.cone(rng.uniform(5.0, 37.0), rng.uniform(-9.0, 9.0));
  return detail::finish("cones", params, std::move(world), route, layout.obstacles());
}

/// `trail`: a winding trail about 50 m long (a sine of 2.5-4 m amplitude, 28-36 m wavelength), its edges lined with
/// two rows of brush and trees, sparse trees beyond, gentle hills.
inline Scenario make_trail_scenario(const ScenarioParams& params) {
  params.validate();
  SimRandom rng(params.seed * 0x2545f4914f6cdd1dULL + 23);
  HeightFieldParams field;
  field.hill_amplitude_m = 0.35;
  field.hill_wavelength_m = 35.0;
  field.roughness_amplitude_m = 0.03;
  field.seed = rng.next();
  TerrainWorld world = detail::make_ground(params, field);
  // Curvature at most 4 (2 pi / 28)^2 = 0.2 / m: a 5 m radius, 0.8 rad/s at 4 m/s.
  const double amplitude = rng.uniform(2.5, 4.0), wavelength = rng.uniform(28.0, 36.0);
  const double phase = rng.uniform(0.0, 2.0 * kPi<double>);
  const auto centre = [&](double x) {
    return amplitude * (std::sin(2.0 * kPi<double> * x / wavelength + phase) - std::sin(phase));
  };
  std::vector<Eigen::Vector2d> route{{0.0, 0.0}};
  double length = 0.0;
  for (double x = 0.25; length < 50.0; x += 0.25) {
    const Eigen::Vector2d p(x, centre(x));
    length += (p - route.back()).norm();
    route.push_back(p);
  }
  // The trail is the corridor plus a little slack.
  const double half = params.corridor_half_width_m + rng.uniform(0.2, 0.5);
  detail::LayoutBuilder layout(world, route, half);
  // Walk both edges placing brush and trees about every metre, in two rows.
  double walked = 0.0;
  for (std::size_t i = 1; i < route.size(); ++i) {
    walked += (route[i] - route[i - 1]).norm();
    if (walked < 0.9) continue;
    walked = 0.0;
    const Eigen::Vector2d t = (route[i] - route[i - 1]).normalized();
    const Eigen::Vector2d n(-t.y(), t.x());
    for (double s : {-1.0, 1.0}) {
      for (int row = 0; row < 2; ++row) {
        const double r = rng.uniform(0.3, 0.7);
        const Eigen::Vector2d p = route[i] + s * n * (half + r + 0.05 + row * 1.4 + rng.uniform(0.0, 0.6));
        if (rng.uniform() < 0.7) {
          layout.brush(p.x(), p.y(), r, rng.uniform(0.6, 1.3), 0.05);
        } else {
          layout.tree(p.x(), p.y(), rng.uniform(0.12, 0.3), rng.uniform(5.0, 9.0), params.tree_canopy, 0.05);
        }
      }
    }
  }
  for (int i = 0, placed = 0; i < 2000 && placed < 150; ++i) {
    placed += layout.tree(rng.uniform(-10.0, 60.0), rng.uniform(-25.0, 25.0), rng.uniform(0.15, 0.35),
                          rng.uniform(5.0, 10.0), params.tree_canopy, 1.0);
  }
  return detail::finish("trail", params, std::move(world), route, layout.obstacles());
}

/// `forest`: dense trunks (about one per 6 m^2 over 40 x 60 m, gaps mostly narrower than the
/// Warthog) between start and goal (40 m). The clear route zig-zags +/- 2-3 m every 10 m in a corridor
/// 2 x (corridor_half_width_m + 0.5..0.7) m wide; trees stand on the straight line wherever the
/// corridor allows and at the inside of every bend, so a controller that cuts corners (pure
/// pursuit with a 13.5 m lookahead) hits them.
inline Scenario make_forest_scenario(const ScenarioParams& params) {
  params.validate();
  SimRandom rng(params.seed * 0x2545f4914f6cdd1dULL + 37);
  HeightFieldParams field;
  field.hill_amplitude_m = 0.25;
  field.hill_wavelength_m = 30.0;
  field.roughness_amplitude_m = 0.03;
  field.seed = rng.next();
  TerrainWorld world = detail::make_ground(params, field);
  // Bends of about 50 deg every 10 m: a vehicle turning at 1 rad/s and 3 m/s (a 3 m radius)
  // stays within 0.35 m of the corner, inside the corridor's slack.
  std::vector<Eigen::Vector2d> waypoints{{0.0, 0.0}};
  double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
  for (double x = 10.0; x < 39.0; x += 10.0) {
    waypoints.emplace_back(x + rng.uniform(-0.5, 0.5), side * rng.uniform(2.0, 3.0));
    side = -side;
  }
  waypoints.emplace_back(40.0, 0.0);
  const std::vector<Eigen::Vector2d> route = detail::densify(waypoints, 0.25);
  const double half = params.corridor_half_width_m + rng.uniform(0.5, 0.7);
  detail::LayoutBuilder layout(world, route, half);
  const auto trunk = [&](double x, double y, double gap) {
    return layout.tree(x, y, rng.uniform(0.15, 0.3), rng.uniform(6.0, 12.0), params.tree_canopy, gap);
  };
  // Inside of each bend, just outside the corridor.
  for (std::size_t i = 1; i + 1 < waypoints.size(); ++i) {
    const Eigen::Vector2d in =
        (waypoints[i - 1] - waypoints[i]).normalized() + (waypoints[i + 1] - waypoints[i]).normalized();
    if (in.norm() < 1e-6) continue;
    // On the bisector, as close as the corridor allows: |in| = 2 cos(theta / 2) for the
    // interior angle theta, and a point at distance D is D sin(theta / 2) from both segments.
    const double r = rng.uniform(0.15, 0.3);
    const double sin_half = std::sqrt(std::max(1e-6, 1.0 - 0.25 * in.squaredNorm()));
    const Eigen::Vector2d p = waypoints[i] + in.normalized() * ((half + r + 0.05) / sin_half);
    layout.tree(p.x(), p.y(), r, rng.uniform(6.0, 12.0), params.tree_canopy, 0.3);
  }
  // The straight line, then the fill.
  for (double x = 3.0; x < 38.0; x += 1.5) trunk(x, rng.uniform(-0.2, 0.2), 0.6);
  // Wide enough (+/- 30 m) that going around the forest is no shortcut: a 51 m local map sees
  // trees in every direction.
  for (int i = 0, placed = 0; i < 20000 && placed < 420; ++i) {
    placed += trunk(rng.uniform(2.0, 42.0), rng.uniform(-30.0, 30.0), 1.3);
  }
  return detail::finish("forest", params, std::move(world), route, layout.obstacles());
}

/// `hills`: rolling ground with a steep mound (3.5 m high, sigma 3.5 m: 31 deg at its flank) on
/// the straight line to the goal (40 m) and a few smaller ones; the route passes 11 m beside it.
/// Scattered rocks and trees keep the lidar busy.
inline Scenario make_hills_scenario(const ScenarioParams& params) {
  params.validate();
  SimRandom rng(params.seed * 0x2545f4914f6cdd1dULL + 53);
  HeightFieldParams field;
  field.hill_amplitude_m = 0.3;
  field.hill_wavelength_m = 40.0;
  field.roughness_amplitude_m = 0.03;
  field.seed = rng.next();
  const double mx = 20.0 + rng.uniform(-2.0, 2.0), my = rng.uniform(-1.0, 1.0);
  field.mounds.push_back({mx, my, 3.5, 3.5});
  const double side = rng.uniform() < 0.5 ? -1.0 : 1.0;
  // Smaller mounds away from both the line and the route side.
  for (int i = 0; i < 3; ++i) {
    field.mounds.push_back(
        {rng.uniform(0.0, 45.0), -side * rng.uniform(14.0, 25.0), rng.uniform(1.0, 2.5), rng.uniform(3.0, 5.0)});
  }
  TerrainWorld world = detail::make_ground(params, field);
  const std::vector<Eigen::Vector2d> route =
      detail::densify({{0.0, 0.0}, {mx - 6.0, my + side * 11.0}, {mx + 6.0, my + side * 11.0}, {40.0, 0.0}}, 0.5);
  detail::LayoutBuilder layout(world, route, params.corridor_half_width_m);
  for (int i = 0, placed = 0; i < 1000 && placed < 25; ++i) {
    placed += layout.rock(rng.uniform(0.0, 45.0), rng.uniform(-20.0, 20.0), rng.uniform(0.3, 0.8),
                          rng.uniform(0.5, 0.9), 1.0);
  }
  for (int i = 0, placed = 0; i < 1000 && placed < 30; ++i) {
    placed += layout.tree(rng.uniform(-5.0, 55.0), rng.uniform(-25.0, 25.0), rng.uniform(0.15, 0.35),
                          rng.uniform(5.0, 10.0), params.tree_canopy, 1.5);
  }
  return detail::finish("hills", params, std::move(world), route, layout.obstacles());
}

/// A world from a real elevation grid (e.g. an ESRI ASCII DEM read by io/): `heights(iy, ix)` is
/// the elevation of sample (ix, iy) with row 0 the SOUTHERNMOST row (flip an ESRI grid, whose
/// first row is the northernmost), samples `cell_size_m` apart, NaN where there is no data.
/// Gaps are filled from their neighbours (repeated 4-neighbour averaging), the grid is resampled
/// bilinearly to `params.terrain_resolution_m`, `params.seed`'s 3 cm roughness is added, and the
/// heights are shifted so the mean valid elevation is 0 (`offset_m` receives the shift). Sample
/// (0, 0) sits at world (0, 0). No obstacles and no task: add_obstacles() and pick a start/goal
/// (so only `params.validate_terrain()` applies: the corridor may stay unset).
/// Throws InvalidParameter when no sample is valid or the result would exceed 16 M nodes.
inline TerrainWorld make_elevation_world(const GridArray<float>& heights, double cell_size_m,
                                         const ScenarioParams& params = {}, double* offset_m = nullptr) {
  params.validate_terrain();
  require(cell_size_m > 0.0 && std::isfinite(cell_size_m), "cell_size_m", "must be > 0");
  require(heights.rows() >= 2 && heights.cols() >= 2, "heights", "need at least 2 x 2 samples");
  const int rows = static_cast<int>(heights.rows()), cols = static_cast<int>(heights.cols());
  GridArray<double> filled = heights.cast<double>();
  double sum = 0.0;
  int valid = 0;
  for (int iy = 0; iy < rows; ++iy) {
    for (int ix = 0; ix < cols; ++ix) {
      if (std::isfinite(filled(iy, ix))) {
        sum += filled(iy, ix);
        ++valid;
      } else {
        filled(iy, ix) = std::numeric_limits<double>::quiet_NaN();
      }
    }
  }
  require(valid > 0, "heights", "has no finite sample");
  const double mean = sum / valid;
  // Fill gaps outward from the data, one ring of cells per pass.
  for (int pass = 0, missing = rows * cols - valid; missing > 0 && pass < rows + cols; ++pass) {
    GridArray<double> next = filled;
    for (int iy = 0; iy < rows; ++iy) {
      for (int ix = 0; ix < cols; ++ix) {
        if (!std::isnan(filled(iy, ix))) continue;
        double acc = 0.0;
        int n = 0;
        const int nx[4] = {ix - 1, ix + 1, ix, ix}, ny[4] = {iy, iy, iy - 1, iy + 1};
        for (int k = 0; k < 4; ++k) {
          if (nx[k] < 0 || ny[k] < 0 || nx[k] >= cols || ny[k] >= rows || std::isnan(filled(ny[k], nx[k]))) continue;
          acc += filled(ny[k], nx[k]);
          ++n;
        }
        if (n > 0) {
          next(iy, ix) = acc / n;
          --missing;
        }
      }
    }
    filled = next;
  }
  GridGeometry nodes;
  nodes.resolution_m = params.terrain_resolution_m;
  nodes.width = static_cast<int>(std::floor((cols - 1) * cell_size_m / nodes.resolution_m + 1e-9)) + 1;
  nodes.height = static_cast<int>(std::floor((rows - 1) * cell_size_m / nodes.resolution_m + 1e-9)) + 1;
  require(static_cast<double>(nodes.width) * nodes.height <= 16.0e6, "terrain_resolution_m",
          "too fine for this grid's extent (more than 16 M nodes)");
  HeightFieldParams roughness;
  roughness.hill_amplitude_m = 0.0;
  roughness.seed = params.seed;
  GridArray<float> out = generate_height_field(roughness, nodes);
  for (int iy = 0; iy < nodes.height; ++iy) {
    const double v = std::min(iy * nodes.resolution_m / cell_size_m, rows - 1.0);
    const int j = std::min(static_cast<int>(v), rows - 2);
    const double fv = v - j;
    for (int ix = 0; ix < nodes.width; ++ix) {
      const double u = std::min(ix * nodes.resolution_m / cell_size_m, cols - 1.0);
      const int i = std::min(static_cast<int>(u), cols - 2);
      const double fu = u - i;
      const double h = (1 - fv) * ((1 - fu) * filled(j, i) + fu * filled(j, i + 1)) +
                       fv * ((1 - fu) * filled(j + 1, i) + fu * filled(j + 1, i + 1));
      out(iy, ix) += static_cast<float>(h - mean);
    }
  }
  if (offset_m != nullptr) *offset_m = mean;
  return TerrainWorld(std::move(out), nodes);
}

/// The scenario names make_scenario() accepts.
inline constexpr std::array<std::string_view, 4> kScenarioNames = {"cones", "trail", "forest", "hills"};

/// The scenario called `name` (one of kScenarioNames); throws InvalidParameter("scenario") otherwise.
inline Scenario make_scenario(std::string_view name, const ScenarioParams& params) {
  if (name == "cones") return make_cones_scenario(params);
  if (name == "trail") return make_trail_scenario(params);
  if (name == "forest") return make_forest_scenario(params);
  if (name == "hills") return make_hills_scenario(params);
  throw InvalidParameter("scenario", "unknown scenario '" + std::string(name) + "' (cones, trail, forest, hills)");
}

}  // namespace offroad::sim
