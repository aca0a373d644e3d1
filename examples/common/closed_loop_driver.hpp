#pragma once
// A closed-loop driver for long runs (the soak tool and the allocation / determinism tests): like
// run_closed_loop() (closed_loop.hpp) one control period at a time, but the caller decides what
// happens between periods (new goals, new worlds), and it can count heap allocations inside the
// pipeline's own calls only (add_scan, step, set_goal and every EKF feed), so that the simulator
// and the bookkeeping around it may allocate freely.
//
// One pipeline drives through many worlds without being re-created and without a pose jump: a
// scenario's (simulator) frame is placed into the pipeline's world frame by a rigid transform
// (x, y, yaw, z) chosen so that the new world's start pose is exactly where the vehicle stands,
// in the pipeline's frame. The EKF, the map and the clock simply carry on, as on a robot driving
// from one field into the next; the lidar sees only the new world, so the old one fades out of
// the ring of scans within n scans.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "offroad/compose/pipeline.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"

#include "common/fusion_feed.hpp"

namespace offroad::examples {

/// Places a scenario frame into the pipeline's world frame: p_world = R(yaw) p_sim + (x, y),
/// z_world = z_sim + z.
struct PlanarPlacement {
  double x = 0.0, y = 0.0, yaw = 0.0, z = 0.0;

  Eigen::Vector2d point(const Eigen::Vector2d& p) const {
    const double c = std::cos(yaw), s = std::sin(yaw);
    return {c * p.x() - s * p.y() + x, s * p.x() + c * p.y() + y};
  }
  Pose2d pose(const Pose2d& p) const {
    const Eigen::Vector2d q = point(Eigen::Vector2d(p.x, p.y));
    return {q.x(), q.y(), wrap_angle(p.yaw + yaw)};
  }
};

struct ClosedLoopDriverOptions {
  /// Vehicle simulation steps per control period.
  int substeps = 3;
  sim::VehicleSimulatorParams vehicle = warthog_vehicle_simulator_params();
  sim::LidarSimulatorParams lidar = vlp32c_lidar_simulator_params();
  SensorMount mount = hardware::kWarthogLidarMount;
  /// Sensor standard deviations the EKF is told (as in ClosedLoopOptions).
  double odometry_speed_stddev_mps = 0.05;
  double odometry_speed_stddev_fraction = 0.05;
  double odometry_yaw_rate_stddev_radps = 0.2;
  /// Heap allocation count of the program (e.g. offroad::test::allocations), read before and after
  /// every pipeline call; nullptr: not counted.
  long (*allocation_count)() = nullptr;
  /// false: GPS fixes are not fed to the EKF (odometry, IMU and heading only), so the estimate is
  /// smooth dead reckoning: what a map kept in an odometry frame would see (offroad_soak --gps off).
  bool feed_gps = true;
};

/// What one control period did.
struct DriverCycle {
  double t_s = 0.0;
  PipelineCommand command;
  bool mapped = false;
  /// Wall time of add_scan() + step(), ms.
  double cycle_ms = 0.0;
  /// Heap allocations inside the pipeline's calls in this period (add_scan, step, EKF feeds).
  long allocations = 0;
  /// The true footprint started touching an obstacle in this period.
  bool collided = false;
};

/// Drives `PipelineT` (a Pipeline or WarthogVlp32cPipeline) one control period per tick().
template <typename PipelineT>
class ClosedLoopDriver {
 public:
  ClosedLoopDriver(PipelineT& pipeline, const ClosedLoopDriverOptions& options)
      : pipeline_(pipeline), options_(options), lidar_(options.lidar) {
    points_.reserve(static_cast<std::size_t>(lidar_.rays_per_revolution()) + 16);
  }

  /// Enters `scenario` (kept by reference: it must outlive the leg) with the vehicle at its start.
  /// The first call initialises the EKF there (identity placement); later calls keep the EKF, the
  /// map and the clock, and place the scenario so that its start is the vehicle's current true
  /// pose in the pipeline's frame. `seed` seeds the vehicle's noise and slip for this leg. The goal
  /// is not changed: call set_goal().
  void enter(const sim::Scenario& scenario, std::uint64_t seed) {
    sim::VehicleSimulatorParams vp = options_.vehicle;
    vp.seed = seed;
    if (!car_) {
      start_first_leg(scenario, vp);
    } else {
      place_next_leg(scenario, vp);
    }
    scenario_ = &scenario;
    leg_t0_ = time_s();
  }

  /// Forgets the pipeline's map (Pipeline::clear(); the EKF and the goal stay). For a world swapped
  /// under the vehicle by enter(): a map that remembers lethal cells nobody observes
  /// (TerrainMapperParams::lethal_memory_radius_m) would keep the old world's obstacles there.
  void clear_map() {
    counted([&] { pipeline_.clear(); });
  }

  /// Sets the pipeline's goal to a point of the current scenario's frame.
  void set_goal_in_scenario(const Eigen::Vector2d& goal_sim) {
    goal_ = placement_.point(goal_sim);
    counted([&] { pipeline_.set_goal(goal_); });
  }

  /// One control period: a scan when due (the true world from the true sensor pose; the pipeline
  /// places it with its estimate), step(), then the vehicle and the EKF feeds.
  const DriverCycle& tick() {
    using Clock = std::chrono::steady_clock;
    const auto& params = pipeline_.params();
    const double control_dt = 1.0 / params.control_rate_hz;
    const double scan_dt = 1.0 / params.mapping_rate_hz;
    cycle_ = DriverCycle{};
    const double t = time_s();
    cycle_.t_s = t;
    double ms = 0.0;
    // Times come from integer counters: no drift over an hour of 1/30 s additions.
    if (t + 1e-9 >= static_cast<double>(scans_) * scan_dt) {
      ++scans_;
      lidar_.scan(scenario_->world, car_->world_from_sensor(options_.mount), points_);
      const long a = allocations();
      const auto c0 = Clock::now();
      cycle_.mapped = pipeline_.add_scan(t, points_, true_z());
      ms += std::chrono::duration<double, std::milli>(Clock::now() - c0).count();
      cycle_.allocations += allocations() - a;
    }
    {
      const long a = allocations();
      const auto c0 = Clock::now();
      cycle_.command = pipeline_.step(t);
      ms += std::chrono::duration<double, std::milli>(Clock::now() - c0).count();
      cycle_.allocations += allocations() - a;
    }
    cycle_.cycle_ms = ms;
    const int collisions = car_->collisions();
    const double sim_dt = control_dt / options_.substeps;
    for (int k = 0; k < options_.substeps; ++k) {
      const sim::VehicleMeasurements& m = car_->step(cycle_.command.speed_mps, cycle_.command.yaw_rate_radps, sim_dt);
      const long a = allocations();
      feed(m);
      cycle_.allocations += allocations() - a;
    }
    cycle_.collided = car_->collisions() > collisions;
    ++cycles_;
    return cycle_;
  }

  /// Pipeline time of the next tick.
  double time_s() const { return static_cast<double>(cycles_) / pipeline_.params().control_rate_hz; }
  long cycles() const { return cycles_; }
  /// The true pose of the vehicle in the pipeline's world frame, and its true base height there.
  Pose2d true_pose() const { return placement_.pose(car_->state().pose); }
  double true_z() const { return car_->state().z_m + placement_.z; }
  double true_speed_mps() const { return car_->state().speed_mps; }
  /// The goal in the pipeline's frame (the last set_goal_in_scenario()).
  const Eigen::Vector2d& goal() const { return goal_; }
  const PlanarPlacement& placement() const { return placement_; }
  const sim::VehicleSimulator& vehicle() const { return *car_; }
  /// Collisions over every leg so far, and the true distance driven.
  int collisions() const { return collisions_before_ + (car_ ? car_->collisions() : 0); }
  double distance_m() const { return distance_before_ + (car_ ? car_->distance_travelled_m() : 0.0); }
  /// Time since enter(), s.
  double leg_time_s() const { return time_s() - leg_t0_; }
  /// Heap allocations inside the pipeline calls made outside tick() (fusion reset, set_goal).
  long call_allocations() const { return call_allocations_; }
  /// The last scan, in the sensor frame.
  const std::vector<Eigen::Vector3f>& points() const { return points_; }

 private:
  long allocations() const { return options_.allocation_count ? options_.allocation_count() : 0; }
  template <typename F>
  void counted(F&& f) {
    const long a = allocations();
    f();
    call_allocations_ += allocations() - a;
  }

  /// The first leg: the scenario's frame is the pipeline's, and the EKF starts at its start.
  void start_first_leg(const sim::Scenario& scenario, const sim::VehicleSimulatorParams& vp) {
    placement_ = PlanarPlacement{};
    car_.emplace(scenario.world, scenario.start, vp);
    counted([&] { detail::reset_fusion_at_start(pipeline_.fusion(), time_s(), *car_, scenario, vp); });
  }

  /// A later leg: the scenario placed so that its start is where the vehicle stands.
  void place_next_leg(const sim::Scenario& scenario, const sim::VehicleSimulatorParams& vp) {
    const Pose2d here = true_pose();
    const double here_z = true_z();
    collisions_before_ += car_->collisions();
    distance_before_ += car_->distance_travelled_m();
    // The receiver's bias in the pipeline's frame carries over: a new world under the vehicle
    // does not make its GPS jump.
    const Eigen::Vector2d bias = Eigen::Rotation2Dd(placement_.yaw) * car_->gps_bias();
    car_.emplace(scenario.world, scenario.start, vp);
    placement_.yaw = wrap_angle(here.yaw - scenario.start.yaw);
    car_->set_gps_bias(Eigen::Rotation2Dd(-placement_.yaw) * bias);
    const double c = std::cos(placement_.yaw), s = std::sin(placement_.yaw);
    placement_.x = here.x - (c * scenario.start.x - s * scenario.start.y);
    placement_.y = here.y - (s * scenario.start.x + c * scenario.start.y);
    placement_.z = here_z - car_->state().z_m;
  }

  /// The current leg's frame and clock: the scenario's placement and the leg's start time.
  struct LegFrame {
    const PlanarPlacement& placement;
    double t0_s;
    double time(double t_s) const { return t0_s + t_s; }
    Eigen::Vector2d point(const Eigen::Vector2d& p) const { return placement.point(p); }
    double yaw(double yaw_rad) const { return wrap_angle(yaw_rad + placement.yaw); }
  };

  /// The readings, moved into the pipeline's frame and clock.
  void feed(const sim::VehicleMeasurements& m) {
    detail::feed_fusion(pipeline_.fusion(), m, options_, LegFrame{placement_, leg_t0_}, options_.feed_gps);
  }

  PipelineT& pipeline_;
  ClosedLoopDriverOptions options_;
  sim::LidarSimulator lidar_;
  std::optional<sim::VehicleSimulator> car_;
  const sim::Scenario* scenario_ = nullptr;
  PlanarPlacement placement_;
  Eigen::Vector2d goal_ = Eigen::Vector2d::Zero();
  std::vector<Eigen::Vector3f> points_;
  DriverCycle cycle_;
  long cycles_ = 0;
  long scans_ = 0;
  double leg_t0_ = 0.0;
  int collisions_before_ = 0;
  double distance_before_ = 0.0;
  long call_allocations_ = 0;
};

}  // namespace offroad::examples
