// The simulator: one VLP-32C revolution (57,600 rays) in each scenario, and one vehicle step.
#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"

namespace {

// One revolution from a pose a third of the way along the scenario's route, the lidar at its
// Warthog mounting (1.08 m). Goal: far below the 100 ms of real time.
void BM_LidarRevolution(benchmark::State& state, const char* name) {
  const auto scenario = offroad::sim::make_scenario(name, offroad::warthog_scenario_params());
  const auto& at = scenario.route[scenario.route.size() / 3];
  const auto& next = scenario.route[scenario.route.size() / 3 + 1];
  const offroad::Pose2d pose{at.x(), at.y(), std::atan2(next.y() - at.y(), next.x() - at.x())};
  const offroad::sim::VehicleSimulator vehicle(scenario.world, pose, offroad::warthog_vehicle_simulator_params());
  const Eigen::Isometry3d sensor = vehicle.world_from_sensor(offroad::hardware::kWarthogLidarMount);
  offroad::sim::LidarSimulator lidar(offroad::vlp32c_lidar_simulator_params());
  std::vector<Eigen::Vector3f> points;
  offroad::sim::LidarScanStats stats;
  for (auto _ : state) {
    stats = lidar.scan(scenario.world, sensor, points);
    benchmark::DoNotOptimize(points.data());
  }
  state.counters["returns"] = stats.returns;
  state.counters["rays_per_s"] = benchmark::Counter(
      static_cast<double>(stats.rays) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK_CAPTURE(BM_LidarRevolution, cones, "cones")
    ->Name("Sim/lidar_revolution/cones")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LidarRevolution, trail, "trail")
    ->Name("Sim/lidar_revolution/trail")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LidarRevolution, forest, "forest")
    ->Name("Sim/lidar_revolution/forest")
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_LidarRevolution, hills, "hills")
    ->Name("Sim/lidar_revolution/hills")
    ->Unit(benchmark::kMillisecond);

// One 10 ms step of the Warthog on the hills scenario, noise and slip on.
void BM_VehicleStep(benchmark::State& state) {
  const auto scenario = offroad::sim::make_scenario("hills", offroad::warthog_scenario_params());
  offroad::sim::VehicleSimulator vehicle(scenario.world, scenario.start, offroad::warthog_vehicle_simulator_params());
  double t = 0.0;
  for (auto _ : state) {
    t += 0.01;
    const auto& m = vehicle.step(3.0, 0.3 * std::sin(t), 0.01);
    benchmark::DoNotOptimize(&m);
  }
}
BENCHMARK(BM_VehicleStep)->Name("Sim/vehicle_step");

}  // namespace
