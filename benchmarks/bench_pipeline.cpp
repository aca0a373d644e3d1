// The whole cycle of the Warthog/VLP-32C pipeline: one scan through the map (rasterize, ring,
// fuse, fill, gradient, cost + inflation), A*, the sampler, one iLQR tracker step and the EKF
// inputs of one period. The paper runs mapping + A* at 5 Hz and sampling at 30 Hz; this is all of
// it in one go, back to back. Goal: <= 5 ms on one core.
//
// Pipeline/cycle/unreachable: a wall of posts across the whole map seals the goal off. A* then
// expands everything it can reach until its budget (max_expansions = 60 k) stops it: the bound
// that keeps the cycle bounded. Pipeline/cycle/unreachable_unbounded is the same without budget.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <vector>

#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/obstacle.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"

namespace {

enum class Variant { kCones, kUnreachable, kUnreachableUnbounded };

void BM_PipelineCycle(benchmark::State& state, Variant variant) {
  offroad::sim::Scenario scenario = offroad::sim::make_scenario("cones", offroad::warthog_scenario_params());
  if (variant != Variant::kCones) {
    std::vector<offroad::sim::Obstacle> wall;
    for (double y = -40.0; y <= 40.0; y += 0.5) {
      wall.push_back(offroad::sim::Obstacle::frustum(offroad::sim::ObstacleKind::kPost,
                                                     Eigen::Vector3d(12.0, y, scenario.world.ground_height(12.0, y)),
                                                     0.3, 0.3, 1.5));
    }
    scenario.world.add_obstacles(wall);
  }
  // Ten scans from the start pose (different range noise), prepared outside the timing.
  const offroad::sim::VehicleSimulator vehicle(scenario.world, scenario.start,
                                               offroad::warthog_vehicle_simulator_params());
  offroad::sim::LidarSimulator lidar(offroad::vlp32c_lidar_simulator_params());
  std::vector<std::vector<Eigen::Vector3f>> scans(10);
  const Eigen::Isometry3d sensor = vehicle.world_from_sensor(offroad::hardware::kWarthogLidarMount);
  for (auto& s : scans) lidar.scan(scenario.world, sensor, s);

  offroad::WarthogVlp32cPipelineParams params = offroad::warthog_vlp32c_pipeline_params(3.0);
  if (variant == Variant::kUnreachableUnbounded) params.pipeline.astar.max_expansions = 0;
  params.pipeline.replan_hysteresis = 0.0;  // every cycle takes its own A* result
  offroad::WarthogVlp32cPipeline pipeline(params);
  offroad::PlanarModel::State x0;
  x0 << scenario.start.x, scenario.start.y, scenario.start.yaw, 0.0, 0.0;
  pipeline.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  pipeline.set_goal(scenario.goal_m);
  const Eigen::Matrix2d odo = Eigen::Matrix2d::Identity() * 0.01;
  const Eigen::Matrix2d gps = Eigen::Matrix2d::Identity() * 0.09;

  // Each iteration is 0.2 s of robot time, so the scan, A* (5 Hz) and the sampler are all due.
  double t = 0.0;
  std::size_t k = 0;
  std::size_t planned = 0;
  for (auto _ : state) {
    t += 0.2;
    pipeline.fusion().add_odometry(t - 0.1, 0.0, 0.0, odo);
    pipeline.fusion().add_yaw_rate(t - 0.1, 0.0, 1e-4);
    pipeline.fusion().add_gps(t, Eigen::Vector2d(scenario.start.x, scenario.start.y), gps);
    pipeline.add_scan(t, scans[k++ % scans.size()], vehicle.state().z_m);
    const offroad::PipelineCommand cmd = pipeline.step(t);
    planned += cmd.planned ? 1 : 0;
    benchmark::DoNotOptimize(cmd.speed_mps);
  }
  state.counters["astar_expansions"] = static_cast<double>(pipeline.telemetry().last_search.expansions);
  state.counters["budget_hit"] =
      pipeline.telemetry().last_search.status == offroad::AStarStatus::kBudgetExhausted ? 1.0 : 0.0;
  state.counters["map_ms"] = pipeline.telemetry().times.map_ms;
  state.counters["plan_ms"] = pipeline.telemetry().times.plan_ms;
  state.counters["sample_ms"] = pipeline.telemetry().times.sample_ms;
  state.counters["control_ms"] = pipeline.telemetry().times.control_ms;
  state.counters["planned_fraction"] = static_cast<double>(planned) / static_cast<double>(state.iterations());
}

BENCHMARK_CAPTURE(BM_PipelineCycle, cones, Variant::kCones)->Name("Pipeline/cycle")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineCycle, unreachable, Variant::kUnreachable)
    ->Name("Pipeline/cycle/unreachable")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_PipelineCycle, unreachable_unbounded, Variant::kUnreachableUnbounded)
    ->Name("Pipeline/cycle/unreachable_unbounded")
    ->Unit(benchmark::kMillisecond);

}  // namespace
