#pragma once
/// \file
/// A spinning multi-beam lidar ray-cast into a TerrainWorld: any number of beams at given
/// elevations and azimuth offsets, fired every azimuth step, with Gaussian range noise and a range
/// quantum. The sensor is a parameter without defaults (vlp32c_lidar_simulator_params() in
/// presets/warthog_vlp32c/simulator.hpp is the Velodyne VLP-32C).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <optional>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/math.hpp"
#include "offroad/sim/sim_random.hpp"
#include "offroad/sim/terrain_world.hpp"
#include "offroad/sim/unset_parameter.hpp"

namespace offroad::sim {

/// Parameters of LidarSimulator. The sensor's fields have no default (empty beams, kUnset
/// numbers): validate() names the first one left unset. vlp32c_lidar_simulator_params() fills them
/// for the VLP-32C.
struct LidarSimulatorParams {
  /// Vertical angle of each beam (radians, up positive), in firing order.
  std::vector<double> elevation_rad;
  /// Azimuth offset of each beam, added to the sweep angle (radians, counter-clockwise).
  std::vector<double> azimuth_offset_rad;
  /// Sweep step between firings; 360 / azimuth_step_deg firings per revolution.
  double azimuth_step_deg = kUnset;
  double rotation_rate_hz = kUnset;
  double min_range_m = kUnset;
  double max_range_m = kUnset;
  /// Standard deviation of the Gaussian range noise (0: noiseless).
  double range_noise_stddev_m = kUnset;
  /// Ranges are rounded to multiples of this (0: no quantisation).
  double range_resolution_m = kUnset;
  std::uint64_t seed = 1;

  void validate() const {
    require(!elevation_rad.empty(), "elevation_rad", "is unset: needs at least one beam");
    require(azimuth_offset_rad.size() == elevation_rad.size(), "azimuth_offset_rad",
            "needs one offset per beam (same size as elevation_rad)");
    for (double e : elevation_rad) {
      require(std::isfinite(e) && std::abs(e) < 0.5 * kPi<double>, "elevation_rad", "must be in (-pi/2, pi/2)");
    }
    for (double a : azimuth_offset_rad) require(std::isfinite(a), "azimuth_offset_rad", "must be finite");
    require_set(azimuth_step_deg, "azimuth_step_deg");
    require(azimuth_step_deg > 0.0 && azimuth_step_deg <= 90.0, "azimuth_step_deg", "must be in (0, 90]");
    require_set(rotation_rate_hz, "rotation_rate_hz");
    require(rotation_rate_hz > 0.0 && std::isfinite(rotation_rate_hz), "rotation_rate_hz", "must be > 0");
    require_set(min_range_m, "min_range_m");
    require(min_range_m >= 0.0, "min_range_m", "must be >= 0");
    require_set(max_range_m, "max_range_m");
    require(max_range_m > min_range_m && std::isfinite(max_range_m), "max_range_m", "must be finite and > min_range_m");
    require_set(range_noise_stddev_m, "range_noise_stddev_m");
    require(range_noise_stddev_m >= 0.0 && std::isfinite(range_noise_stddev_m), "range_noise_stddev_m", "must be >= 0");
    require_set(range_resolution_m, "range_resolution_m");
    require(range_resolution_m >= 0.0 && std::isfinite(range_resolution_m), "range_resolution_m", "must be >= 0");
  }
};

/// What one revolution produced.
struct LidarScanStats {
  int rays = 0;
  /// Points written.
  int returns = 0;
  /// Rays with nothing within max_range_m (or leaving the world).
  int misses = 0;
  /// Hits nearer than min_range_m after noise, dropped as the sensor drops them.
  int too_close = 0;
};

/// Ray-casting lidar. Not thread-safe (it owns its noise generator); use one per thread.
class LidarSimulator {
 public:
  explicit LidarSimulator(const LidarSimulatorParams& params) : params_(params), rng_(params.seed) {
    params_.validate();
    columns_ = static_cast<int>(std::lround(360.0 / params_.azimuth_step_deg));
    require(columns_ >= 1, "azimuth_step_deg", "gives no firing per revolution");
    beams_.reserve(params_.elevation_rad.size());
    for (std::size_t b = 0; b < params_.elevation_rad.size(); ++b) {
      const double e = params_.elevation_rad[b], a = params_.azimuth_offset_rad[b];
      beams_.emplace_back(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
    }
  }

  const LidarSimulatorParams& params() const { return params_; }
  int beams() const { return static_cast<int>(beams_.size()); }
  int columns() const { return columns_; }
  int rays_per_revolution() const { return columns_ * beams(); }
  double revolution_time_s() const { return 1.0 / params_.rotation_rate_hz; }
  /// Restarts the noise sequence.
  void reseed(std::uint64_t seed) { rng_.reseed(seed); }

  /// One revolution from a fixed pose. `points` is cleared and receives the returns in the sensor
  /// frame, firing by firing (beams in firing order); it allocates only while its capacity grows.
  LidarScanStats scan(const TerrainWorld& world, const Eigen::Isometry3d& world_from_sensor,
                      std::vector<Eigen::Vector3f>& points) {
    return sweep(world, world_from_sensor, world_from_sensor, false, points);
  }

  /// One revolution while the sensor moves from `start` (first firing) to `end` (one revolution
  /// later): firing k uses the pose interpolated at k / columns (linear position, slerped
  /// rotation) and its points are in the sensor frame of that moment, as a driver that does not
  /// de-skew delivers them.
  LidarScanStats scan(const TerrainWorld& world, const Eigen::Isometry3d& start, const Eigen::Isometry3d& end,
                      std::vector<Eigen::Vector3f>& points) {
    return sweep(world, start, end, true, points);
  }

  /// The noiseless range of one ray (world frame, unit direction) within max_range_m, nullopt
  /// for no return: TerrainWorld::intersect().
  std::optional<double> cast(const TerrainWorld& world, const Eigen::Vector3d& origin,
                             const Eigen::Vector3d& direction) const {
    return world.intersect(origin, direction, params_.max_range_m);
  }

  /// Direction of beam `beam` at firing `column`, in the sensor frame (unit vector).
  Eigen::Vector3d beam_direction(int beam, int column) const {
    const double a = sweep_angle(column);
    const Eigen::Vector3d& d = beams_[static_cast<std::size_t>(beam)];
    return {std::cos(a) * d.x() - std::sin(a) * d.y(), std::sin(a) * d.x() + std::cos(a) * d.y(), d.z()};
  }

 private:
  double sweep_angle(int column) const { return deg_to_rad(params_.azimuth_step_deg) * column; }

  // Obstacles seen from the sweep's origin, by azimuth bin: each bin lists the obstacles whose
  // footprint (grown by the sensor's travel during the sweep) overlaps its wedge, nearest first.
  // A ray then tests only its wedge's obstacles and stops once they lie beyond its best hit:
  // one or two exact tests per ray instead of a walk through a spatial grid.
  static constexpr int kBins = 720;
  struct BinItem {
    double near_m;  // the obstacle's horizontal distance lower bound from any origin of the sweep
    std::uint32_t index;
  };

  void build_bins(const TerrainWorld& world, const Eigen::Vector3d& origin, double margin_m) {
    const auto& obstacles = world.obstacles();
    const double bin_width = 2.0 * kPi<double> / kBins;
    bin_start_.assign(kBins + 1, 0);
    // Visits the bins of obstacle i; returns false when it is out of range.
    const auto span = [&](std::size_t i, auto&& visit) {
      const Obstacle& o = obstacles[i];
      const double dx = o.position_m.x() - origin.x(), dy = o.position_m.y() - origin.y();
      const double d = std::hypot(dx, dy), r = o.footprint_radius_m() + margin_m;
      const double near = std::max(0.0, d - r);
      if (near > params_.max_range_m) return;
      if (d <= r) {
        for (int b = 0; b < kBins; ++b) visit(b, near);
        return;
      }
      const double centre = std::atan2(dy, dx), half = std::asin(r / d) + 1e-9;  // margin for rounding
      const int first = floor_to_int((centre - half) / bin_width), last = floor_to_int((centre + half) / bin_width);
      for (int b = first; b <= last; ++b) visit(positive_mod(b, kBins), near);
    };
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      span(i, [&](int b, double) { ++bin_start_[static_cast<std::size_t>(b) + 1]; });
    }
    for (std::size_t b = 0; b < kBins; ++b) bin_start_[b + 1] += bin_start_[b];
    bin_items_.resize(bin_start_[kBins]);
    bin_fill_.assign(bin_start_.begin(), bin_start_.end() - 1);
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
      span(i, [&](int b, double near) {
        bin_items_[bin_fill_[static_cast<std::size_t>(b)]++] = BinItem{near, static_cast<std::uint32_t>(i)};
      });
    }
    for (std::size_t b = 0; b < kBins; ++b) {
      std::sort(bin_items_.begin() + bin_start_[b], bin_items_.begin() + bin_start_[b + 1],
                [](const BinItem& x, const BinItem& y) { return x.near_m < y.near_m; });
    }
  }

  // Nearest surface along one ray (terrain through the world's height-field march, obstacles
  // through the bins).
  std::optional<double> trace(const TerrainWorld& world, const Eigen::Vector3d& origin,
                              const Eigen::Vector3d& direction) const {
    const auto terrain = world.intersect_terrain(origin, direction, params_.max_range_m);
    double best = terrain ? *terrain : params_.max_range_m;
    bool hit = terrain.has_value();
    if (!bin_items_.empty()) {
      const double bin_width = 2.0 * kPi<double> / kBins;
      const int bin = positive_mod(floor_to_int(std::atan2(direction.y(), direction.x()) / bin_width), kBins);
      const auto& obstacles = world.obstacles();
      for (std::uint32_t k = bin_start_[static_cast<std::size_t>(bin)];
           k < bin_start_[static_cast<std::size_t>(bin) + 1]; ++k) {
        const BinItem& item = bin_items_[k];
        if (item.near_m >= best) break;  // a ray's length is at least its horizontal distance
        if (const auto t = obstacles[item.index].intersect(origin, direction, 0.0, best)) {
          best = *t;
          hit = true;
        }
      }
    }
    if (hit) return best;
    return std::nullopt;
  }

  LidarScanStats sweep(const TerrainWorld& world, const Eigen::Isometry3d& start, const Eigen::Isometry3d& end,
                       bool moving, std::vector<Eigen::Vector3f>& points) {
    points.clear();
    if (points.capacity() < static_cast<std::size_t>(rays_per_revolution())) {
      points.reserve(static_cast<std::size_t>(rays_per_revolution()));
    }
    build_bins(world, start.translation(), moving ? (end.translation() - start.translation()).norm() : 0.0);
    LidarScanStats stats;
    const Eigen::Quaterniond q_start(start.rotation()), q_end(end.rotation());
    Eigen::Matrix3d rotation = start.rotation();
    Eigen::Vector3d origin = start.translation();
    const double sigma = params_.range_noise_stddev_m, quantum = params_.range_resolution_m;
    for (int c = 0; c < columns_; ++c) {
      if (moving) {
        const double f = static_cast<double>(c) / columns_;
        rotation = q_start.slerp(f, q_end).toRotationMatrix();
        origin = (1.0 - f) * start.translation() + f * end.translation();
      }
      const double a = sweep_angle(c), ca = std::cos(a), sa = std::sin(a);
      for (const Eigen::Vector3d& beam : beams_) {
        const Eigen::Vector3d d_sensor(ca * beam.x() - sa * beam.y(), sa * beam.x() + ca * beam.y(), beam.z());
        const Eigen::Vector3d d_world = rotation * d_sensor;
        ++stats.rays;
        const auto hit = trace(world, origin, d_world);
        if (!hit) {
          ++stats.misses;
          continue;
        }
        double range = *hit + rng_.gaussian(sigma);
        if (quantum > 0.0) range = quantum * std::round(range / quantum);
        if (range < params_.min_range_m) {
          ++stats.too_close;
          continue;
        }
        if (range > params_.max_range_m) {
          ++stats.misses;
          continue;
        }
        points.emplace_back((d_sensor * range).cast<float>());
        ++stats.returns;
      }
    }
    return stats;
  }

  LidarSimulatorParams params_;
  SimRandom rng_;
  int columns_ = 0;
  std::vector<Eigen::Vector3d> beams_;
  std::vector<std::uint32_t> bin_start_, bin_fill_;
  std::vector<BinItem> bin_items_;
};

}  // namespace offroad::sim
