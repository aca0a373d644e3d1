// The control side's step() time, the thing that must keep its rate (30 Hz) on the robot.
//
// Pipeline/threaded/control_step: WarthogVlp32cThreadedPipeline; a scan is handed over every third
// control period (as 10 Hz against 30 Hz) and the mapping thread maps it and runs A* meanwhile;
// only step() is timed (the sampler and the iLQR tracker on the newest snapshot). The benchmark
// runs far faster than real time, so the mapping thread is busy all the time and most scans are
// replaced before it takes them (counter scans_dropped_fraction): step() is measured while the
// other thread works, on its own core when there is one.
//
// Pipeline/sync/control_step: the same with the synchronous Pipeline, whose step() also runs A*
// when due (every 6th step); the scan's mapping (add_scan) is untimed there too.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <type_traits>
#include <vector>

#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/presets/warthog_vlp32c/threaded_pipeline.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"

namespace {

template <typename PipelineT>
void BM_ControlStep(benchmark::State& state) {
  using Clock = std::chrono::steady_clock;
  const offroad::sim::Scenario scenario = offroad::sim::make_scenario("cones", offroad::warthog_scenario_params());
  const offroad::sim::VehicleSimulator vehicle(scenario.world, scenario.start,
                                               offroad::warthog_vehicle_simulator_params());
  offroad::sim::LidarSimulator lidar(offroad::vlp32c_lidar_simulator_params());
  std::vector<std::vector<Eigen::Vector3f>> scans(10);
  const Eigen::Isometry3d sensor = vehicle.world_from_sensor(offroad::hardware::kWarthogLidarMount);
  for (auto& s : scans) lidar.scan(scenario.world, sensor, s);

  PipelineT pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
  offroad::PlanarModel::State x0;
  x0 << scenario.start.x, scenario.start.y, scenario.start.yaw, 0.0, 0.0;
  pipeline.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  pipeline.set_goal(scenario.goal_m);
  const Eigen::Matrix2d odo = Eigen::Matrix2d::Identity() * 0.01;
  constexpr bool kThreaded = std::is_same_v<PipelineT, offroad::WarthogVlp32cThreadedPipeline>;

  double t = 0.0;
  std::size_t k = 0;
  double handoff_ms = 0.0, max_ms = 0.0;
  std::size_t scans_offered = 0;
  const auto period = [&] {  // one control period; returns step()'s time
    t += 1.0 / 30.0;
    pipeline.fusion().add_odometry(t, 0.0, 0.0, odo);
    if (k % 3 == 0) {
      const auto a = Clock::now();
      pipeline.add_scan(t, scans[(k / 3) % scans.size()], vehicle.state().z_m);
      handoff_ms += std::chrono::duration<double, std::milli>(Clock::now() - a).count();
      ++scans_offered;
    }
    ++k;
    const auto a = Clock::now();
    const offroad::PipelineCommand cmd = pipeline.step(t);
    const double s = std::chrono::duration<double>(Clock::now() - a).count();
    benchmark::DoNotOptimize(cmd.speed_mps);
    return s;
  };
  // Warm-up: the first map and plan (and, threaded, a snapshot in use).
  for (int i = 0; i < 6; ++i) {
    period();
    if constexpr (kThreaded) pipeline.wait_for_mapping();
  }
  handoff_ms = 0.0;
  scans_offered = 0;
  for (auto _ : state) {
    const double s = period();
    max_ms = std::max(max_ms, 1e3 * s);
    state.SetIterationTime(s);
  }
  state.counters["step_max_ms"] = max_ms;
  state.counters["add_scan_ms"] = scans_offered > 0 ? handoff_ms / static_cast<double>(scans_offered) : 0.0;
  state.counters["map_ms"] = pipeline.telemetry().times.map_ms;
  state.counters["plan_ms"] = pipeline.telemetry().times.plan_ms;
  if constexpr (kThreaded) {
    const auto& st = pipeline.stats();
    state.counters["scans_dropped_fraction"] =
        st.scans_submitted > 0 ? static_cast<double>(st.scans_dropped) / static_cast<double>(st.scans_submitted) : 0.0;
    state.counters["snapshots_taken"] = static_cast<double>(st.snapshots_taken);
  }
}

BENCHMARK_TEMPLATE(BM_ControlStep, offroad::WarthogVlp32cThreadedPipeline)
    ->Name("Pipeline/threaded/control_step")
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_TEMPLATE(BM_ControlStep, offroad::WarthogVlp32cPipeline)
    ->Name("Pipeline/sync/control_step")
    ->UseManualTime()
    ->Unit(benchmark::kMicrosecond);

}  // namespace
