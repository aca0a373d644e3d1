// The C++ side of tests/python/test_pipeline.py: the Warthog preset's two pipelines run in C++ on
// inputs the Python test replays through the bound module, bit for bit.
//
//   offroad_pyref_pipeline closed SCENARIO SECONDS SEED OUT_DIR
//     A closed loop on the simulator (world + VLP-32C + Warthog): every input the pipeline took
//     (EKF reset, goal, scans, odometry, IMU, heading, GPS, steps) is logged in call order to
//     OUT_DIR/events.npy (float64, one row a call, see Event) with the scans' points in
//     points.npy (float32 (M, 3)) and offsets.npy; what the pipeline returned goes to
//     commands.npy, mapped.npy, and the final cost.npy, height_filled.npy, path.npy.
//   offroad_pyref_pipeline openloop SEQUENCE_DIR OUT_DIR
//     The real-drive replay's open loop on a KITTI sequence (body filter, recorded poses): the
//     points mapped (points_<i>.npy), the poses (poses.npy), per frame the command and search
//     (frames.npy), the A* path (path_<i>.npy), the chosen trajectory (chosen_<i>.npy), and the
//     final cost.npy.
//   offroad_pyref_pipeline params FILE
//     Prints the preset read from FILE as a parameter file (warthog_vlp32c_params_text).
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <string>
#include <vector>

#include "offroad/io/npy_writer.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad/io/pose_file_reader.hpp"
#include "offroad/mapping/body_filter.hpp"
#include "offroad/presets/warthog_vlp32c/open_loop_pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/params_file.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "pyref_npy.hpp"

namespace {

/// Writes `values` (rows x cols, row-major) as a float64 .npy.
void write_npy_f64(const std::string& path, const std::vector<double>& values, std::size_t cols) {
  offroad::pyref::write_npy_float64(path, values.data(), cols == 0 ? 0 : values.size() / cols, cols);
}

/// One logged call into the pipeline, 12 numbers: kind, time, then the call's arguments.
enum class Event : int { kReset, kGoal, kScan, kStep, kOdometry, kYawRate, kAttitude, kHeading, kGps };
constexpr std::size_t kEventWidth = 12;

/// The closed loop's inputs as they were given, and what the pipeline answered.
struct ClosedLoopLog {
  std::vector<double> events;
  std::vector<Eigen::Vector3f> points;
  std::vector<double> offsets{0.0};
  std::vector<double> commands;  // speed, yaw rate, status, planned, sampled per step
  std::vector<double> mapped;    // add_scan's result per scan

  void add(Event kind, double t_s, std::initializer_list<double> args) {
    std::vector<double> row(kEventWidth, 0.0);
    row[0] = static_cast<double>(kind);
    row[1] = t_s;
    std::size_t i = 2;
    for (double a : args) row[i++] = a;
    events.insert(events.end(), row.begin(), row.end());
  }
};

/// The simulated readings into the EKF (the noise model of examples/common/fusion_feed.hpp),
/// each call logged.
void feed(offroad::PlanarFusion& fusion, const offroad::sim::VehicleMeasurements& m,
          const offroad::sim::VehicleSimulatorParams& vp, ClosedLoopLog& log) {
  const double sv = 0.05 + 0.05 * std::abs(m.odometry.speed_mps);
  Eigen::Matrix2d odo = Eigen::Matrix2d::Zero();
  odo(0, 0) = sv * sv;
  odo(1, 1) = 0.2 * 0.2;
  fusion.add_odometry(m.odometry.time_s, m.odometry.speed_mps, m.odometry.yaw_rate_radps, odo);
  log.add(Event::kOdometry, m.odometry.time_s,
          {m.odometry.speed_mps, m.odometry.yaw_rate_radps, odo(0, 0), odo(0, 1), odo(1, 0), odo(1, 1)});
  const double yaw_rate_var = vp.imu_yaw_rate_stddev_radps * vp.imu_yaw_rate_stddev_radps + 1e-6;
  fusion.add_yaw_rate(m.imu.time_s, m.imu.yaw_rate_radps, yaw_rate_var);
  log.add(Event::kYawRate, m.imu.time_s, {m.imu.yaw_rate_radps, yaw_rate_var});
  fusion.add_attitude(m.imu.time_s, m.imu.roll_rad, m.imu.pitch_rad);
  log.add(Event::kAttitude, m.imu.time_s, {m.imu.roll_rad, m.imu.pitch_rad});
  const double heading_var = vp.heading_stddev_rad * vp.heading_stddev_rad + 1e-8;
  fusion.add_heading(m.heading.time_s, m.heading.yaw_rad, heading_var);
  log.add(Event::kHeading, m.heading.time_s, {m.heading.yaw_rad, heading_var});
  if (m.has_gps) {
    const Eigen::Matrix2d gps = Eigen::Matrix2d::Identity() * (vp.gps_error_variance_m2() + 1e-6);
    fusion.add_gps(m.gps.time_s, m.gps.position_m, gps);
    log.add(Event::kGps, m.gps.time_s,
            {m.gps.position_m.x(), m.gps.position_m.y(), gps(0, 0), gps(0, 1), gps(1, 0), gps(1, 1)});
  }
}

/// Resets the EKF at the scenario's start (logged), as the closed-loop tools do.
void reset_at_start(offroad::PlanarFusion& fusion, const offroad::Pose2d& start, ClosedLoopLog& log) {
  offroad::PlanarModel::State x0;
  x0 << start.x, start.y, start.yaw, 0.0, 0.0;
  offroad::PlanarModel::Covariance p0 = offroad::PlanarModel::Covariance::Zero();
  p0.diagonal() << 0.3 * 0.3, 0.3 * 0.3, 0.02 * 0.02, 0.01, 0.01;
  fusion.reset(0.0, x0, p0);
  log.add(Event::kReset, 0.0, {x0[0], x0[1], x0[2], x0[3], x0[4], p0(0, 0), p0(1, 1), p0(2, 2), p0(3, 3), p0(4, 4)});
}

void write_closed_loop(const std::string& dir, const ClosedLoopLog& log, const offroad::WarthogVlp32cPipeline& p) {
  write_npy_f64(dir + "/events.npy", log.events, kEventWidth);
  offroad::write_npy(dir + "/points.npy", log.points.empty() ? nullptr : log.points.front().data(), log.points.size(),
                     3);
  write_npy_f64(dir + "/offsets.npy", log.offsets, 1);
  write_npy_f64(dir + "/commands.npy", log.commands, 5);
  write_npy_f64(dir + "/mapped.npy", log.mapped, 1);
  offroad::write_npy(dir + "/cost.npy", p.mapper().cost());
  offroad::write_npy(dir + "/height_filled.npy", p.mapper().height_filled());
  std::vector<double> path;
  for (const Eigen::Vector2d& q : p.path().result.points) path.insert(path.end(), {q.x(), q.y()});
  write_npy_f64(dir + "/path.npy", path, 2);
  const offroad::PipelineTelemetry t = p.telemetry();
  write_npy_f64(dir + "/pose.npy", {t.pose.x, t.pose.y, t.pose.yaw, t.world_pose.x, t.world_pose.y, t.world_pose.yaw},
                6);
}

/// The closed loop: a scan every 1 / mapping_rate_hz of the true world from the true sensor
/// pose, step() at control_rate_hz, the vehicle simulated in three substeps per period.
int closed_loop(const std::string& scenario_name, double seconds, std::uint64_t seed, const std::string& dir) {
  offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
  sp.seed = seed;
  const offroad::sim::Scenario scenario = offroad::sim::make_scenario(scenario_name, sp);
  offroad::WarthogVlp32cPipeline pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
  offroad::sim::LidarSimulatorParams lp = offroad::vlp32c_lidar_simulator_params();
  lp.seed = seed + 1000;
  lp.azimuth_step_deg = 0.4;  // half the rays: the test replays every point through Python
  offroad::sim::LidarSimulator lidar(lp);
  offroad::sim::VehicleSimulatorParams vp = offroad::warthog_vehicle_simulator_params();
  vp.seed = seed;
  offroad::sim::VehicleSimulator car(scenario.world, scenario.start, vp);
  ClosedLoopLog log;
  const auto step = [&](double t) {
    const offroad::PipelineCommand cmd = pipeline.step(t);
    log.add(Event::kStep, t, {});
    log.commands.insert(log.commands.end(), {cmd.speed_mps, cmd.yaw_rate_radps, static_cast<double>(cmd.status),
                                             cmd.planned ? 1.0 : 0.0, cmd.sampled ? 1.0 : 0.0});
    return cmd;
  };
  reset_at_start(pipeline.fusion(), scenario.start, log);
  step(0.0);  // kNoGoal
  pipeline.set_goal(scenario.goal_m);
  log.add(Event::kGoal, 0.0, {scenario.goal_m.x(), scenario.goal_m.y()});
  step(0.0);  // kWaitingForMap
  const double control_dt = 1.0 / pipeline.params().control_rate_hz;
  const long cycles = static_cast<long>(seconds * pipeline.params().control_rate_hz);
  std::vector<Eigen::Vector3f> scan;
  long scans = 0;
  for (long k = 0; k < cycles; ++k) {
    const double t = static_cast<double>(k) * control_dt;
    if (t + 1e-9 >= static_cast<double>(scans) / pipeline.params().mapping_rate_hz) {
      ++scans;
      lidar.scan(scenario.world, car.world_from_sensor(offroad::hardware::kWarthogLidarMount), scan);
      const double z = car.state().z_m;
      log.add(Event::kScan, t, {z});
      log.points.insert(log.points.end(), scan.begin(), scan.end());
      log.offsets.push_back(static_cast<double>(log.points.size()));
      log.mapped.push_back(pipeline.add_scan(t, scan, z) ? 1.0 : 0.0);
    }
    const offroad::PipelineCommand cmd = step(t);
    for (int s = 0; s < 3; ++s) {
      feed(pipeline.fusion(), car.step(cmd.speed_mps, cmd.yaw_rate_radps, control_dt / 3), vp, log);
    }
  }
  write_closed_loop(dir, log, pipeline);
  std::printf("steps %ld scans %ld events %zu\n", cycles, scans, log.events.size() / kEventWidth);
  return 0;
}

/// The vehicle's own returns in KITTI's scans (examples/replay/replay.hpp: kitti_car_body()).
offroad::BodyFilterParams kitti_car_body() {
  offroad::BodyFilterParams b;
  b.min_m = Eigen::Vector3f(-2.7f, -1.7f, -1.6f);
  b.max_m = Eigen::Vector3f(2.8f, 1.7f, 0.3f);
  return b;
}

/// One replayed frame's record: status, planned, sampled, speed, yaw rate, the base pose, the
/// newest search's status and expansions, the sampler's status, best index and best total cost.
void record_frame(const offroad::WarthogVlp32cOpenLoopPipeline& p, const offroad::PipelineCommand& cmd,
                  const offroad::Pose2d& base, std::vector<double>& frames) {
  const offroad::PipelineTelemetry t = p.telemetry();
  const offroad::ArcSamplerResult* s = t.sampler_result;
  frames.insert(frames.end(),
                {static_cast<double>(cmd.status), cmd.planned ? 1.0 : 0.0, cmd.sampled ? 1.0 : 0.0, cmd.speed_mps,
                 cmd.yaw_rate_radps, base.x, base.y, base.yaw, static_cast<double>(t.last_search.status),
                 static_cast<double>(t.last_search.expansions), s ? static_cast<double>(s->status) : -1.0,
                 s ? static_cast<double>(s->best.index) : -2.0, s ? s->best.cost.total : 0.0});
}

/// The sampler's chosen trajectory from `base` every 0.1 s: t, x, y, yaw, v, omega.
std::vector<double> chosen_trajectory(const offroad::WarthogVlp32cOpenLoopPipeline& p, const offroad::Pose2d& base) {
  std::vector<double> out;
  const offroad::ArcSamplerResult* s = p.telemetry().sampler_result;
  if (s == nullptr || s->best.index < 0) return out;
  std::vector<offroad::TimedPose> timed;
  p.sampler().sample(s->best.index, base, 0.1, timed);
  for (const offroad::TimedPose& q : timed)
    out.insert(out.end(), {q.t_s, q.pose.x, q.pose.y, q.pose.yaw, q.v_mps, q.omega_rps});
  return out;
}

int open_loop(const std::string& seq, const std::string& dir) {
  const Eigen::Isometry3d tr = offroad::read_kitti_calib_tr(seq + "/calib.txt");
  const std::vector<Eigen::Isometry3d> poses =
      offroad::read_pose_file(seq + "/poses.txt", offroad::PoseFormat::kKitti, tr).lidar_to_world;
  offroad::WarthogVlp32cOpenLoopPipeline pipeline(offroad::warthog_vlp32c_pipeline_params());
  offroad::BodyFilter body(kitti_car_body());
  const Eigen::Vector2d first = poses.front().translation().head<2>();
  const Eigen::Vector2d last = poses.back().translation().head<2>();
  const Eigen::Vector2d goal(last.x() + (last.x() - first.x()), last.y() + (last.y() - first.y()));
  std::vector<double> pose_rows, frames;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%06zu", i);
    const offroad::PointCloudRead scan = offroad::read_pcd(seq + "/velodyne/" + name + ".pcd");
    const offroad::BodyFilter::Points points = body.apply(scan.cloud.points());
    offroad::write_npy(dir + "/points_" + name + ".npy", points.data(), static_cast<std::size_t>(points.rows()), 3);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) pose_rows.push_back(poses[i].matrix()(r, c));
    }
    pipeline.add_scan(points, poses[i]);
    const offroad::Pose2d base = pipeline.base_pose(poses[i]);
    const offroad::PipelineCommand cmd = pipeline.step(static_cast<double>(i) * 0.1, base, goal);
    record_frame(pipeline, cmd, base, frames);
    std::vector<double> path;
    for (const Eigen::Vector2d& q : pipeline.path().result.points) path.insert(path.end(), {q.x(), q.y()});
    write_npy_f64(dir + "/path_" + name + ".npy", path, 2);
    write_npy_f64(dir + "/chosen_" + name + ".npy", chosen_trajectory(pipeline, base), 6);
  }
  write_npy_f64(dir + "/poses.npy", pose_rows, 4);
  write_npy_f64(dir + "/frames.npy", frames, 13);
  write_npy_f64(dir + "/goal.npy", {goal.x(), goal.y()}, 2);
  offroad::write_npy(dir + "/cost.npy", pipeline.mapper().cost());
  std::printf("frames %zu\n", poses.size());
  return 0;
}

/// The hardware numbers, one `name value` line each, %.17g (exact for a double).
int print_hardware() {
  using namespace offroad::hardware;
  const auto put = [](const char* name, double v) { std::printf("%s %.17g\n", name, v); };
  put("kWarthog.length_m", kWarthog.length_m);
  put("kWarthog.width_m", kWarthog.width_m);
  put("kWarthog.height_m", kWarthog.height_m);
  put("kWarthog.footprint_radius_m", kWarthog.footprint_radius_m);
  put("kWarthog.track_width_m", kWarthog.track_width_m);
  put("kWarthog.wheel_radius_m", kWarthog.wheel_radius_m);
  put("kWarthog.wheelbase_m", kWarthog.wheelbase_m);
  put("kWarthog.max_speed_mps", kWarthog.max_speed_mps);
  put("kWarthog.max_yaw_rate_radps", kWarthog.max_yaw_rate_radps);
  put("kWarthog.planning_max_yaw_rate_radps", kWarthog.planning_max_yaw_rate_radps);
  put("kWarthog.test_speed_mps", kWarthog.test_speed_mps);
  for (std::size_t i = 0; i < kVlp32c.elevation_rad.size(); ++i) {
    std::printf("kVlp32c.elevation_rad[%zu] %.17g\n", i, kVlp32c.elevation_rad[i]);
    std::printf("kVlp32c.azimuth_offset_rad[%zu] %.17g\n", i, kVlp32c.azimuth_offset_rad[i]);
  }
  put("kVlp32c.rotation_rate_hz", kVlp32c.rotation_rate_hz);
  put("kVlp32c.azimuth_step_deg", kVlp32c.azimuth_step_deg);
  put("kVlp32c.max_range_m", kVlp32c.max_range_m);
  put("kVlp32c.min_range_m", kVlp32c.min_range_m);
  put("kVlp32c.range_accuracy_m", kVlp32c.range_accuracy_m);
  put("kVlp32c.distance_resolution_m", kVlp32c.distance_resolution_m);
  put("kPaper.map_size_cells", kPaper.map_size_cells);
  put("kPaper.map_resolution_m", kPaper.map_resolution_m);
  put("kPaper.obstacle_threshold_m", kPaper.obstacle_threshold_m);
  put("kPaper.ring_buffer_scans", kPaper.ring_buffer_scans);
  put("kPaper.mapping_rate_hz", kPaper.mapping_rate_hz);
  put("kPaper.astar_rate_hz", kPaper.astar_rate_hz);
  put("kPaper.sampler_rate_hz", kPaper.sampler_rate_hz);
  put("kPaper.control_rate_hz", kPaper.control_rate_hz);
  put("kPaper.sampler_horizon_s", kPaper.sampler_horizon_s);
  put("kPaper.samples_per_dimension", kPaper.samples_per_dimension);
  put("kPaper.speed_mps", kPaper.speed_mps);
  put("kPaper.max_speed_mps", kPaper.max_speed_mps);
  put("kWarthogLidarMount.x_m", kWarthogLidarMount.x_m);
  put("kWarthogLidarMount.z_m", kWarthogLidarMount.z_m);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string mode = argc > 1 ? argv[1] : "";
    if (mode == "closed" && argc == 6) {
      return closed_loop(argv[2], std::atof(argv[3]), std::strtoull(argv[4], nullptr, 10), argv[5]);
    }
    if (mode == "openloop" && argc == 4) return open_loop(argv[2], argv[3]);
    if (mode == "preset" && argc == 3) {
      std::fputs(
          offroad::warthog_vlp32c_params_text(offroad::warthog_vlp32c_pipeline_params(std::atof(argv[2]))).c_str(),
          stdout);
      return 0;
    }
    if (mode == "hardware" && argc == 2) return print_hardware();
    if (mode == "params" && argc == 3) {
      std::fputs(offroad::warthog_vlp32c_params_text(offroad::read_warthog_vlp32c_params(argv[2])).c_str(), stdout);
      return 0;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_pyref_pipeline: %s\n", e.what());
    return 1;
  }
  std::fprintf(stderr,
               "usage: offroad_pyref_pipeline closed SCENARIO SECONDS SEED OUT_DIR | openloop SEQUENCE_DIR OUT_DIR | "
               "params FILE | preset SPEED | hardware\n");
  return 2;
}
