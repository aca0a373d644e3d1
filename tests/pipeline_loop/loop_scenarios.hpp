#pragma once
// Worlds for the closed-loop allocation and determinism tests, and the drive through them.
#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

#include "common/closed_loop_driver.hpp"
#include "offroad/core/math.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/scenario.hpp"

namespace offroad::test {

/// `trap`: flat ground, start at the origin facing +x, the goal 30 m ahead inside a closed ring of
/// posts (radius 3 m, gaps of 0.2 m: far narrower than the vehicle). A* can only reach the closest
/// cell outside the ring (ReachedClosest, or its budget runs out on the way); there the sampler finds
/// every trajectory lethal: slowed, then stopped. The vehicle must never touch a post.
inline sim::Scenario make_trap_scenario(std::uint64_t seed) {
  sim::ScenarioParams params = warthog_scenario_params();
  params.seed = seed;
  sim::HeightFieldParams field;
  field.hill_amplitude_m = 0.02;
  field.roughness_amplitude_m = 0.01;
  field.seed = seed;
  sim::TerrainWorld world = sim::detail::make_ground(params, field);
  const Eigen::Vector2d goal(30.0, 0.0);
  std::vector<sim::Obstacle> posts;
  const double ring_m = 3.0, post_r = 0.25;
  const int n = static_cast<int>(std::ceil(2.0 * kPi<double> * ring_m / (2.0 * post_r + 0.2)));
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi<double> * i / n;
    const double x = goal.x() + ring_m * std::cos(a), y = goal.y() + ring_m * std::sin(a);
    posts.push_back(sim::Obstacle::frustum(sim::ObstacleKind::kPost,
                                           Eigen::Vector3d(x, y, world.min_ground_around(x, y, post_r) - 0.05), post_r,
                                           post_r, 1.25));
  }
  return sim::detail::finish("trap", params, std::move(world), {Eigen::Vector2d(0.0, 0.0), goal}, posts);
}

/// `pen`: flat ground, the start fenced in by a closed ring of posts. With a radius of 2 m the free
/// disc left by the footprint inflation is smaller than the slowest, tightest turn, so every
/// trajectory is lethal and the pipeline must stop (and stay stopped, without touching a post);
/// with 3.5 m only slow turns fit: slowed. Goal 20 m ahead, outside.
inline sim::Scenario make_pen_scenario(std::uint64_t seed, double ring_m) {
  sim::ScenarioParams params = warthog_scenario_params();
  params.seed = seed;
  sim::HeightFieldParams field;
  field.hill_amplitude_m = 0.02;
  field.roughness_amplitude_m = 0.01;
  field.seed = seed;
  sim::TerrainWorld world = sim::detail::make_ground(params, field);
  std::vector<sim::Obstacle> posts;
  const double post_r = 0.2;
  const int n = static_cast<int>(std::ceil(2.0 * kPi<double> * ring_m / (2.0 * post_r + 0.15)));
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * kPi<double> * i / n;
    const double x = ring_m * std::cos(a), y = ring_m * std::sin(a);
    posts.push_back(sim::Obstacle::frustum(sim::ObstacleKind::kPost,
                                           Eigen::Vector3d(x, y, world.min_ground_around(x, y, post_r) - 0.05), post_r,
                                           post_r, 1.25));
  }
  return sim::detail::finish("pen", params, std::move(world), {Eigen::Vector2d(0.0, 0.0), Eigen::Vector2d(20.0, 0.0)},
                             posts);
}

/// A world and how long to stay in it at most.
struct Leg {
  const sim::Scenario* world;
  double limit_s;
};

/// One closed-loop drive through `legs` in order, one pipeline throughout: each leg ends on
/// arrival (plus 1 s standing) or after its limit, then the next world is entered where the
/// vehicle stands (ClosedLoopDriver), the map cleared after 1.2 s and the goal set. `on_cycle(driver, cycle, leg)`
/// is called after every control period.
template <typename OnCycle>
void drive_legs(examples::ClosedLoopDriver<WarthogVlp32cPipeline>& driver, const std::vector<Leg>& legs,
                std::uint64_t seed, OnCycle&& on_cycle) {
  for (std::size_t leg = 0; leg < legs.size(); ++leg) {
    driver.enter(*legs[leg].world, seed + leg);
    const double entered = driver.time_s();
    if (leg > 0) {
      while (driver.time_s() < entered + 1.2) on_cycle(driver, driver.tick(), leg);
      // The old world's obstacles in the blind zone would stay in the lethal memory.
      driver.clear_map();
    }
    driver.set_goal_in_scenario(legs[leg].world->goal_m);
    const double t0 = driver.time_s();
    double arrived_at = -1.0;
    while (driver.time_s() < t0 + legs[leg].limit_s) {
      const examples::DriverCycle& c = driver.tick();
      on_cycle(driver, c, leg);
      if (arrived_at < 0.0 && c.command.status == PipelineStatus::kArrived) arrived_at = driver.time_s();
      if (arrived_at >= 0.0 && driver.time_s() >= arrived_at + 1.0) break;
    }
  }
}

}  // namespace offroad::test
