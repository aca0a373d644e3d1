#pragma once
/// \file
/// The simulator's Warthog and VLP-32C: the parameters of sim/'s LidarSimulator, VehicleSimulator
/// and scenarios filled from hardware.hpp. sim/ has no defaults for a robot or a sensor; the
/// examples, tests and benchmarks take these. The mount of the lidar is hardware::kWarthogLidarMount
/// (pass it to VehicleSimulator::world_from_sensor()).

#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"

namespace offroad {

/// The Velodyne VLP-32C: its 32 calibrated beam angles and azimuth offsets in firing order, 0.2 deg
/// steps at 10 Hz (1800 firings x 32 = 57,600 rays per revolution), 0.5-200 m, Gaussian range
/// noise of half the datasheet's +/- 3 cm (read as 2 sigma) and the 4 mm range quantum.
inline sim::LidarSimulatorParams vlp32c_lidar_simulator_params() {
  using hardware::kVlp32c;
  sim::LidarSimulatorParams p;
  p.elevation_rad.assign(kVlp32c.elevation_rad.begin(), kVlp32c.elevation_rad.end());
  p.azimuth_offset_rad.assign(kVlp32c.azimuth_offset_rad.begin(), kVlp32c.azimuth_offset_rad.end());
  p.azimuth_step_deg = kVlp32c.azimuth_step_deg;
  p.rotation_rate_hz = kVlp32c.rotation_rate_hz;
  p.min_range_m = kVlp32c.min_range_m;
  p.max_range_m = kVlp32c.max_range_m;
  p.range_noise_stddev_m = 0.5 * kVlp32c.range_accuracy_m;
  p.range_resolution_m = kVlp32c.distance_resolution_m;
  return p;
}

/// The Clearpath Warthog: track width, wheelbase, the footprint circle and the velocity
/// controller's limits; the lag, slip and sensor noise keep VehicleSimulatorParams' defaults.
inline sim::VehicleSimulatorParams warthog_vehicle_simulator_params() {
  using hardware::kWarthog;
  sim::VehicleSimulatorParams p;
  p.track_width_m = kWarthog.track_width_m;
  p.wheelbase_m = kWarthog.wheelbase_m;
  p.footprint_radius_m = kWarthog.footprint_radius_m;
  p.max_speed_mps = kWarthog.max_speed_mps;
  p.max_yaw_rate_radps = kWarthog.max_yaw_rate_radps;
  return p;
}

/// The scenarios for the Warthog: a clear corridor of one vehicle width either side of the route,
/// two widths in all.
inline sim::ScenarioParams warthog_scenario_params() {
  sim::ScenarioParams p;
  p.corridor_half_width_m = hardware::kWarthog.width_m;
  return p;
}

}  // namespace offroad
