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

/// Runs `pipeline` (goal set here to the scenario's) in the scenario's world; Pipeline or
/// ThreadedPipeline (lockstep, see ClosedLoopOptions::threaded_map_latency_steps). `observe(pipeline,
/// vehicle, command, t)` is called after every control period (for figures); may be a no-op.
template <typename PipelineT, typename Observer>
ClosedLoopResult run_closed_loop(const sim::Scenario& scenario, PipelineT& pipeline, const ClosedLoopOptions& options,
                                 Observer&& observe) {
  using Clock = std::chrono::steady_clock;
  const auto ms = [](Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double, std::milli>(b - a).count();
  };
  ClosedLoopResult out;
  sim::VehicleSimulator car(scenario.world, scenario.start, options.vehicle);
  sim::LidarSimulator lidar(options.lidar);
  std::vector<Eigen::Vector3f> points;
  points.reserve(70000);

  const auto& params = pipeline.params();
  const double control_dt = 1.0 / params.control_rate_hz;
  const double scan_dt = 1.0 / params.mapping_rate_hz;
  const double sim_dt = control_dt / options.substeps;
  const auto& vp = options.vehicle;

  PlanarFusion& fusion = pipeline.fusion();
  // With a GPS bias modelled, the position starts from the first fix (true start + bias), as on a
  // robot: starting from the true position would make the estimate drift by the bias in the first
  // seconds, against the map it is building. With white GPS noise, from the true start.
  const Eigen::Vector2d first_fix = vp.gps_bias_stddev_m > 0.0 ? car.measurements().gps.position_m
                                                               : Eigen::Vector2d(scenario.start.x, scenario.start.y);
  PlanarModel::State x0;
  x0 << first_fix.x(), first_fix.y(), scenario.start.yaw, 0.0, 0.0;
  PlanarModel::Covariance p0 = PlanarModel::Covariance::Zero();
  p0.diagonal() << 0.3 * 0.3, 0.3 * 0.3, 0.02 * 0.02, 0.01, 0.01;
  fusion.reset(0.0, x0, p0);
  pipeline.set_goal(scenario.goal_m);
  constexpr bool kThreaded = IsThreadedPipeline<PipelineT>::value;
  if constexpr (kThreaded) pipeline.set_snapshot_policy(SnapshotPolicy::kOnWait);
  int steps_to_wait = -1;            // threaded: control periods until step() must see the last scan's map
  std::uint64_t timed_snapshot = 0;  // threaded: last snapshot whose map time was recorded

  const auto feed = [&](const sim::VehicleMeasurements& m) {
    const double sv =
        options.odometry_speed_stddev_mps + options.odometry_speed_stddev_fraction * std::abs(m.odometry.speed_mps);
    Eigen::Matrix2d odo = Eigen::Matrix2d::Zero();
    odo(0, 0) = sv * sv;
    odo(1, 1) = options.odometry_yaw_rate_stddev_radps * options.odometry_yaw_rate_stddev_radps;
    fusion.add_odometry(m.odometry.time_s, m.odometry.speed_mps, m.odometry.yaw_rate_radps, odo);
    fusion.add_yaw_rate(m.imu.time_s, m.imu.yaw_rate_radps,
                        vp.imu_yaw_rate_stddev_radps * vp.imu_yaw_rate_stddev_radps + 1e-6);
    fusion.add_attitude(m.imu.time_s, m.imu.roll_rad, m.imu.pitch_rad);
    fusion.add_heading(m.heading.time_s, m.heading.yaw_rad, vp.heading_stddev_rad * vp.heading_stddev_rad + 1e-8);
    if (m.has_gps) {
      const double g = vp.gps_error_variance_m2() + 1e-6;
      fusion.add_gps(m.gps.time_s, m.gps.position_m, Eigen::Matrix2d::Identity() * g);
    }
  };

  double t = 0.0;
  double next_scan = 0.0;
  PipelineCommand cmd;
  while (t < options.time_limit_s) {
    double cycle = 0.0;
    // Scan due: the true world from the true sensor pose, placed by the pipeline with the estimate.
    if (t + 1e-9 >= next_scan) {
      next_scan += scan_dt;
      lidar.scan(scenario.world, car.world_from_sensor(options.mount), points);
      const auto a = Clock::now();
      const bool mapped = pipeline.add_scan(t, points, car.state().z_m);
      const auto b = Clock::now();
      if (mapped) {
        if constexpr (kThreaded) {
          steps_to_wait = options.threaded_map_latency_steps;
        } else {
          out.map_ms.push_back(pipeline.telemetry().times.map_ms);
        }
        cycle += ms(a, b);
      }
    }
    if constexpr (kThreaded) {
      // Not counted in the cycle: the wait stands for the time the mapping thread has on a robot.
      if (steps_to_wait == 0) {
        pipeline.wait_for_mapping();
        const auto& snapshot = pipeline.snapshot();
        if (snapshot.mapped && snapshot.sequence != timed_snapshot)
          out.map_ms.push_back(pipeline.telemetry().times.map_ms);
        timed_snapshot = snapshot.sequence;
      }
      if (steps_to_wait >= 0) --steps_to_wait;
    }
    const auto a = Clock::now();
    cmd = pipeline.step(t);
    const auto b = Clock::now();
    cycle += ms(a, b);
    if (cmd.planned) out.plan_ms.push_back(pipeline.telemetry().times.plan_ms);
    if (cmd.sampled) out.sample_ms.push_back(pipeline.telemetry().times.sample_ms);
    if (cmd.status == PipelineStatus::kDriving || cmd.status == PipelineStatus::kSlowed) {
      out.control_ms.push_back(pipeline.telemetry().times.control_ms);
    }
    out.cycle_ms.push_back(cycle);
    if (cmd.status == PipelineStatus::kStopped) ++out.stopped_cycles;
    if (cmd.status == PipelineStatus::kSlowed) ++out.slowed_cycles;
    ++out.cycles;
    observe(pipeline, car, cmd, t);
    if (cmd.status == PipelineStatus::kArrived) {
      out.arrived = true;
      break;
    }
    for (int k = 0; k < options.substeps; ++k) feed(car.step(cmd.speed_mps, cmd.yaw_rate_radps, sim_dt));
    t += control_dt;
    const Eigen::Vector2d truth(car.state().pose.x, car.state().pose.y);
    const Pose2d est = fusion.pose();
    out.driven.push_back(truth);
    out.estimated.emplace_back(est.x, est.y);
    out.max_position_error_m = std::max(out.max_position_error_m, (truth - out.estimated.back()).norm());
    if (options.stop_on_collision && car.collisions() > 0) break;
  }
  out.collisions = car.collisions();
  out.min_clearance_m = car.min_clearance_m();
  out.time_s = t;
  out.path_m = car.distance_travelled_m();
  out.final_goal_distance_m = (Eigen::Vector2d(car.state().pose.x, car.state().pose.y) - scenario.goal_m).norm();
  return out;
}

}  // namespace offroad::examples
