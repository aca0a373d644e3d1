#pragma once
/// \file
/// The paper's hardware as plain data: a Clearpath Warthog carrying a Velodyne VLP-32C, and the
/// paper's parameters (docs/tuning.md). Data only: the one offroad header included is
/// core/sensor_mount.hpp (the type of the lidar mount), so a preset (or a user composing their own
/// robot) can take numbers from here without a dependency. Sources are given per constant; where
/// no source publishes a value, the comment says it is our choice and why.

#include <array>

#include "offroad/core/sensor_mount.hpp"

namespace offroad::hardware {

/// Clearpath Warthog UGV geometry and limits.
struct WarthogVehicle {
  /// Outer dimensions (Clearpath Warthog datasheet: 1520 x 1380 x 830 mm).
  double length_m = 1.52;
  double width_m = 1.38;
  double height_m = 0.83;
  /// Radius of the circle that covers the whole body: half the diagonal of 1.52 x 1.38 m. The
  /// simulator's collision check and the cost-map inflation use this circle.
  double footprint_radius_m = 1.03;
  /// Distance between the left and right wheel centres: `wheel_separation: 1.08` in Clearpath's
  /// warthog_control/config/control.yaml (the URDF auto-read is wrong because of the suspension).
  double track_width_m = 1.08;
  /// Wheel radius (warthog_description/urdf/warthog_params.xacro: wheel_radius 0.3).
  double wheel_radius_m = 0.3;
  /// Front-to-rear axle distance (URDF: axle_x_offset 0.46 either side of the rocker pivot).
  double wheelbase_m = 0.92;
  /// Top speed used by the paper ("a top speed of 4.5 m/s").
  double max_speed_mps = 4.5;
  /// Yaw-rate limit of Clearpath's velocity controller (control.yaml: angular.z max_velocity 4.0).
  double max_yaw_rate_radps = 4.0;
  /// Yaw-rate limit for trajectory sampling. The paper does not publish its omega_max; 4 rad/s
  /// over a 3 s horizon would mostly sample loops, so we use 1.0 rad/s (a 3 m turning radius at
  /// 3 m/s, what a skid-steered 280 kg vehicle can hold at speed). Our choice, not published.
  double planning_max_yaw_rate_radps = 1.0;
  /// Speeds of the paper's field tests.
  double test_speed_mps = 3.0;
};

/// The VLP-32C on the Warthog's top plate. Height: the RELLIS-3D VLP-32C scan (recorded from a
/// Warthog, data/lidar/README.md) sees level ground at z = -1.08 m in the sensor frame, so the
/// optical centre is 1.08 m above the ground (top plate at ~0.56 m plus a mast). Forward offset
/// 0.30 m and level mounting are our choice (the paper's photo shows it ahead of the centre).
inline constexpr SensorMount kWarthogLidarMount{0.30, 0.0, 1.08, 0.0, 0.0, 0.0};

/// Velodyne VLP-32C (Ultra Puck) as the VeloView calibration and the datasheet describe it.
struct Vlp32cLidar {
  static constexpr int kNumBeams = 32;
  /// Vertical angle of each laser, in laser_id order (`vert_correction`, radians), copied from
  /// data/lidar/VeloView-VLP-32C.yaml (ros-drivers/velodyne). Not sorted: the firing order.
  std::array<double, kNumBeams> elevation_rad = {-0.4363323129985824,   -0.017453292519943295, -0.029094638630745476,
                                                 -0.2729520417193932,   -0.19739673840055869,  0.0,
                                                 -0.011641346110802179, -0.15433946575385857,  -0.12660618393966866,
                                                 0.005811946409141118,  -0.005811946409141118, -0.10730284241261137,
                                                 -0.0930784090088576,   0.02326523892908441,   0.011641346110802179,
                                                 -0.06981317007977318,  -0.08145451619057535,  0.029094638630745476,
                                                 0.017453292519943295,  -0.06400122367063206,  -0.058171823968971005,
                                                 0.058171823968971005,  0.04071853144902771,   -0.04654793115068877,
                                                 -0.05235987755982989,  0.12217304763960307,   0.08145451619057535,
                                                 -0.04071853144902771,  -0.03490658503988659,  0.2617993877991494,
                                                 0.18034487160857407,   -0.02326523892908441};
  /// Azimuth offset of each laser (`rot_correction`, radians), laser_id order, same file.
  std::array<double, kNumBeams> azimuth_offset_rad = {
      -0.024434609527920613, 0.07330382858376185,   -0.024434609527920613, 0.024434609527920613,  -0.024434609527920613,
      0.024434609527920613,  -0.07330382858376185,  0.024434609527920613,  -0.024434609527920613, 0.07330382858376185,
      -0.024434609527920613, 0.024434609527920613,  -0.07330382858376185,  0.024434609527920613,  -0.07330382858376185,
      0.024434609527920613,  -0.024434609527920613, 0.07330382858376185,   -0.024434609527920613, 0.07330382858376185,
      -0.07330382858376185,  0.024434609527920613,  -0.024434609527920613, 0.024434609527920613,  -0.024434609527920613,
      0.024434609527920613,  -0.024434609527920613, 0.07330382858376185,   -0.07330382858376185,  0.024434609527920613,
      -0.024434609527920613, 0.024434609527920613};
  /// Rotation rate used by the paper (10 Hz; the sensor allows 5-20 Hz).
  double rotation_rate_hz = 10.0;
  /// Horizontal angular resolution at 10 Hz (datasheet: 0.1-0.4 deg for 5-20 Hz): 1800 firings
  /// per revolution, 57,600 rays.
  double azimuth_step_deg = 0.2;
  /// Measurement range (datasheet: "up to 200 m").
  double max_range_m = 200.0;
  /// Closest return. The datasheet gives none; the RELLIS-3D VLP-32C scan's closest point is
  /// 0.50 m, so returns nearer than that are dropped.
  double min_range_m = 0.5;
  /// Range accuracy (datasheet: +/- 3 cm typical); the simulator treats it as 2 sigma.
  double range_accuracy_m = 0.03;
  /// Range quantum of the raw packets (`distance_resolution: 0.004` in the calibration file).
  double distance_resolution_m = 0.004;
};
inline constexpr Vlp32cLidar kVlp32c{};
inline constexpr WarthogVehicle kWarthog{};

/// The paper's parameters (docs/tuning.md) as the defaults of the Warthog preset.
struct PaperParameters {
  /// Map: 512 x 512 cells of 0.2 m (about +/- 25.6 m around the vehicle).
  int map_size_cells = 512;
  double map_resolution_m = 0.2;
  /// A cell is an obstacle when max - min height exceeds this.
  double obstacle_threshold_m = 0.5;
  /// Scans fused in the ring buffer, weights f(i) = (n - i) / n. The paper leaves n open; we use
  /// 10 (one second of scans at 10 Hz).
  int ring_buffer_scans = 10;
  /// Rates.
  double mapping_rate_hz = 10.0;
  double astar_rate_hz = 5.0;
  double sampler_rate_hz = 30.0;
  double control_rate_hz = 30.0;
  /// Trajectory sampler: horizon T, samples per dimension (omega, T1, T2).
  double sampler_horizon_s = 3.0;
  int samples_per_dimension = 10;
  /// Speed of the field tests.
  double speed_mps = 3.0;
  /// Pure-pursuit lookahead on the A* path: T * V_max.
  double max_speed_mps = 4.5;
  constexpr double lookahead_m() const { return sampler_horizon_s * max_speed_mps; }
};
inline constexpr PaperParameters kPaper{};

}  // namespace offroad::hardware
