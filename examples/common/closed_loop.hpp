#pragma once
// Closed-loop drive of a Pipeline in a simulated world (examples and tests only): the simulated
// vehicle (actuator lag, slip, noisy odometry/IMU/heading/GPS) feeds the pipeline's EKF; the lidar
// scans the TRUE world from the TRUE sensor pose, and the pipeline places the scan with its
// ESTIMATED pose, as on the robot. Drives until arrival, the first collision or a time limit.
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <type_traits>
#include <utility>
#include <vector>

#include "offroad/compose/pipeline.hpp"
#include "offroad/compose/threaded_pipeline.hpp"
#include "offroad/core/math.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"

#include "common/fusion_feed.hpp"

namespace offroad::examples {

struct ClosedLoopOptions {
  double time_limit_s = 60.0;
  /// Vehicle simulation steps per control period.
  int substeps = 3;
  bool stop_on_collision = true;
  sim::VehicleSimulatorParams vehicle = warthog_vehicle_simulator_params();
  sim::LidarSimulatorParams lidar = vlp32c_lidar_simulator_params();
  SensorMount mount = hardware::kWarthogLidarMount;
  /// Sensor standard deviations the EKF is told (slip is not in the odometry's noise model, so the
  /// odometry speed gets extra variance proportional to speed).
  double odometry_speed_stddev_mps = 0.05;
  double odometry_speed_stddev_fraction = 0.05;
  double odometry_yaw_rate_stddev_radps = 0.2;
  /// Threaded pipelines only (ThreadedPipeline): control periods between handing a scan to the
  /// mapping thread and the first step() that must use its map. The loop then runs in lockstep
  /// (SnapshotPolicy::kOnWait): the steps before see the previous map while the mapping thread
  /// works, that step waits for the new one. 1 = the map is one control period (33 ms) late,
  /// whatever the threads' scheduling, so a run is reproducible; 0 = no overlap (as synchronous).
  /// Keep it below the control periods per scan (3): a later wait would let a slow mapping thread
  /// drop a scan, and the run would depend on the machine again.
  int threaded_map_latency_steps = 1;
};

/// True for pipelines with a mapping thread (ThreadedPipeline and its presets).
template <typename P, typename = void>
struct IsThreadedPipeline : std::false_type {};
template <typename P>
struct IsThreadedPipeline<P, std::void_t<decltype(std::declval<P&>().wait_for_mapping())>> : std::true_type {};

struct ClosedLoopResult {
  bool arrived = false;  ///< the pipeline reported arrival
  int collisions = 0;    ///< true footprint touching a true obstacle
  double min_clearance_m = 0.0;
  double time_s = 0.0;
  double path_m = 0.0;                 ///< true distance driven
  double final_goal_distance_m = 0.0;  ///< true position to goal at the end
  long cycles = 0;                     ///< control periods
  std::vector<double> map_ms, plan_ms, sample_ms, control_ms, cycle_ms;
  std::vector<Eigen::Vector2d> driven;     ///< true positions, every control period
  std::vector<Eigen::Vector2d> estimated;  ///< EKF positions, every control period
  double max_position_error_m = 0.0;
  long stopped_cycles = 0;
  long slowed_cycles = 0;
};

inline double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::lround(q * static_cast<double>(v.size() - 1)));
  return v[i];
}

namespace detail {

/// One closed-loop run's state between control periods: the simulated vehicle and lidar, the
/// clock, and (threaded pipelines) the lockstep with the mapping thread.
template <typename PipelineT>
class ClosedLoopRun {
 public:
  static constexpr bool kThreaded = IsThreadedPipeline<PipelineT>::value;

  ClosedLoopRun(const sim::Scenario& scenario, PipelineT& pipeline, const ClosedLoopOptions& options)
      : scenario_(scenario),
        pipeline_(pipeline),
        options_(options),
        car_(scenario.world, scenario.start, options.vehicle),
        lidar_(options.lidar),
        control_dt_(1.0 / pipeline.params().control_rate_hz),
        scan_dt_(1.0 / pipeline.params().mapping_rate_hz) {
    points_.reserve(70000);
    reset_fusion_at_start(pipeline_.fusion(), 0.0, car_, scenario_, options_.vehicle);
    pipeline_.set_goal(scenario_.goal_m);
    if constexpr (kThreaded) pipeline_.set_snapshot_policy(SnapshotPolicy::kOnWait);
  }

  double time_s() const { return t_; }
  const sim::VehicleSimulator& vehicle() const { return car_; }
  ClosedLoopResult& result() { return out_; }

  /// A scan when due: the true world from the true sensor pose, placed by the pipeline with the
  /// estimate. Returns the wall time of add_scan() when it mapped, ms (else 0).
  double scan_if_due() {
    if (t_ + 1e-9 < next_scan_) return 0.0;
    next_scan_ += scan_dt_;
    lidar_.scan(scenario_.world, car_.world_from_sensor(options_.mount), points_);
    const auto a = Clock::now();
    const bool mapped = pipeline_.add_scan(t_, points_, car_.state().z_m);
    const auto b = Clock::now();
    if (!mapped) return 0.0;
    if constexpr (kThreaded) {
      steps_to_wait_ = options_.threaded_map_latency_steps;
    } else {
      out_.map_ms.push_back(pipeline_.telemetry().times.map_ms);
    }
    return ms(a, b);
  }

  /// Threaded pipelines: waits for the last scan's map once its latency has passed. Not counted in
  /// the cycle: the wait stands for the time the mapping thread has on a robot.
  void wait_for_map_when_due() {
    if constexpr (kThreaded) {
      if (steps_to_wait_ == 0) {
        pipeline_.wait_for_mapping();
        const auto& snapshot = pipeline_.snapshot();
        if (snapshot.mapped && snapshot.sequence != timed_snapshot_)
          out_.map_ms.push_back(pipeline_.telemetry().times.map_ms);
        timed_snapshot_ = snapshot.sequence;
      }
      if (steps_to_wait_ >= 0) --steps_to_wait_;
    }
  }

  /// step() and its timings; `scan_ms` is this period's add_scan() time.
  const PipelineCommand& step(double scan_ms) {
    const auto a = Clock::now();
    cmd_ = pipeline_.step(t_);
    const auto b = Clock::now();
    const auto times = pipeline_.telemetry().times;
    if (cmd_.planned) out_.plan_ms.push_back(times.plan_ms);
    if (cmd_.sampled) out_.sample_ms.push_back(times.sample_ms);
    if (cmd_.status == PipelineStatus::kDriving || cmd_.status == PipelineStatus::kSlowed) {
      out_.control_ms.push_back(times.control_ms);
    }
    out_.cycle_ms.push_back(scan_ms + ms(a, b));
    if (cmd_.status == PipelineStatus::kStopped) ++out_.stopped_cycles;
    if (cmd_.status == PipelineStatus::kSlowed) ++out_.slowed_cycles;
    ++out_.cycles;
    return cmd_;
  }

  /// The vehicle through one control period under the last command, the EKF fed at every substep.
  void drive() {
    const double sim_dt = control_dt_ / options_.substeps;
    for (int k = 0; k < options_.substeps; ++k) {
      feed_fusion(pipeline_.fusion(), car_.step(cmd_.speed_mps, cmd_.yaw_rate_radps, sim_dt), options_,
                  SimulatorFrame{}, true);
    }
    t_ += control_dt_;
    const Eigen::Vector2d truth(car_.state().pose.x, car_.state().pose.y);
    const Pose2d est = pipeline_.fusion().pose();
    out_.driven.push_back(truth);
    out_.estimated.emplace_back(est.x, est.y);
    out_.max_position_error_m = std::max(out_.max_position_error_m, (truth - out_.estimated.back()).norm());
  }

  ClosedLoopResult finish() {
    out_.collisions = car_.collisions();
    out_.min_clearance_m = car_.min_clearance_m();
    out_.time_s = t_;
    out_.path_m = car_.distance_travelled_m();
    out_.final_goal_distance_m = (Eigen::Vector2d(car_.state().pose.x, car_.state().pose.y) - scenario_.goal_m).norm();
    return std::move(out_);
  }

 private:
  using Clock = std::chrono::steady_clock;
  static double ms(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  }

  const sim::Scenario& scenario_;
  PipelineT& pipeline_;
  const ClosedLoopOptions& options_;
  ClosedLoopResult out_;
  sim::VehicleSimulator car_;
  sim::LidarSimulator lidar_;
  std::vector<Eigen::Vector3f> points_;
  const double control_dt_;
  const double scan_dt_;
  double t_ = 0.0;
  double next_scan_ = 0.0;
  PipelineCommand cmd_;
  int steps_to_wait_ = -1;            // threaded: control periods until step() must see the last scan's map
  std::uint64_t timed_snapshot_ = 0;  // threaded: last snapshot whose map time was recorded
};

}  // namespace detail

/// Runs `pipeline` (goal set here to the scenario's) in the scenario's world; Pipeline or
/// ThreadedPipeline (lockstep, see ClosedLoopOptions::threaded_map_latency_steps). `observe(pipeline,
/// vehicle, command, t)` is called after every control period (for figures); may be a no-op.
template <typename PipelineT, typename Observer>
ClosedLoopResult run_closed_loop(const sim::Scenario& scenario, PipelineT& pipeline, const ClosedLoopOptions& options,
                                 Observer&& observe) {
  detail::ClosedLoopRun<PipelineT> run(scenario, pipeline, options);
  while (run.time_s() < options.time_limit_s) {
    const double scan_ms = run.scan_if_due();
    run.wait_for_map_when_due();
    const PipelineCommand& cmd = run.step(scan_ms);
    observe(pipeline, run.vehicle(), cmd, run.time_s());
    if (cmd.status == PipelineStatus::kArrived) {
      run.result().arrived = true;
      break;
    }
    run.drive();
    if (options.stop_on_collision && run.vehicle().collisions() > 0) break;
  }
  return run.finish();
}

}  // namespace offroad::examples
