// offroad_soak: drives the simulated Warthog for a long simulated time with ONE pipeline, world
// after world, and checks that nothing degrades.
//
//   offroad_soak [--minutes 10] [--seed 1] [--speed 3.0] [--azimuth-step-deg 0.2]
//                [--warmup-minutes 1] [--leg-time-limit-s 120] [--params FILE] [--gps on|off]
//
// Worlds: the four scenarios (cones, trail, forest, hills) for two seeds, built once; the vehicle
// drives to each world's goal, stops, and drives on into the next world, which is placed so that
// its start is where the vehicle stands (examples/common/closed_loop_driver.hpp): the pipeline,
// its EKF, its map and its clock are never re-created or reset, and after an hour the vehicle is
// kilometres from where it started. Checks, over the whole run:
//   - no collision (true footprint against true obstacles);
//   - no NaN in any output: commands, the pose estimate, the cost map (every published cell);
//   - no heap allocation inside the pipeline's calls after the warm-up;
//   - resident memory (/proc/self/statm) flat after the warm-up (within kRssToleranceKb: the
//     pipeline allocates its worst-case buffers up front and touches some of their pages only
//     later, e.g. A* nodes in a direction not searched before, so RSS creeps up by a few hundred kB
//     and saturates; a leak grows without bound), and virtual size flat (kVmToleranceKb);
//   - cycle time flat: the last minute's p50 at most 1.5 x the median minute's p50 (+ 0.1 ms).
// One line per simulated minute (allocs: inside pipeline calls; allocs_process: the whole program,
// simulator included), a detail line, then the summary line (a contract):
//   soak minutes=<m> cycles=<N> collisions=<N> nan=<N> rss_kb_start=<k> rss_kb_end=<k>
//        cycle_ms_p50_first=<t> cycle_ms_p50_last=<t> ok=<0|1>
// Exit status 0 when ok, 1 otherwise, 2 for bad arguments. The detail line carries a digest
// (FNV-1a over every command, every A* path, the true trajectory and the final cost map): two
// runs with the same arguments print the same digest.
#include <Eigen/Core>

#include <algorithm>
#include <chrono>
#include <cinttypes>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include <unistd.h>

#include "common/closed_loop_driver.hpp"
#include "offroad/presets/warthog_vlp32c/params_file.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad_alloc_counter.hpp"

namespace {

using offroad::PipelineStatus;
using offroad::WarthogVlp32cPipeline;
using Driver = offroad::examples::ClosedLoopDriver<WarthogVlp32cPipeline>;

/// Resident memory may move by a few pages (stack, libc); a leak of one buffer per cycle would
/// grow it by megabytes within minutes.
constexpr long kRssToleranceKb = 2048;
/// Virtual size (mapped memory) after warm-up: a leak maps new memory; first touches do not.
constexpr long kVmToleranceKb = 1024;

struct Args {
  double minutes = 10.0;
  std::uint64_t seed = 1;
  double speed_mps = 3.0;
  double azimuth_step_deg = offroad::hardware::kVlp32c.azimuth_step_deg;
  double warmup_minutes = 1.0;
  double leg_time_limit_s = 120.0;
  std::string params_file;  ///< a Warthog parameter file (docs/params.md) on top of the preset
  bool gps = true;          ///< --gps off: no GPS fed to the EKF (a smooth, drifting estimate)
};

int usage(const std::string& problem) {
  std::fprintf(
      stderr,
      "offroad_soak: %s\nusage: offroad_soak [--minutes 10] [--seed 1] [--speed 3.0] "
      "[--azimuth-step-deg 0.2] [--warmup-minutes 1] [--leg-time-limit-s 120] [--params FILE] [--gps on|off]\n",
      problem.c_str());
  return 2;
}

bool parse(int argc, char** argv, Args& a, std::string& problem) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) {
      problem = k == "--help" || k == "-h" ? "help" : "missing value after " + k;
      return false;
    }
    const std::string v = argv[++i];
    try {
      std::size_t used = 0;
      if (k == "--minutes") {
        a.minutes = std::stod(v, &used);
      } else if (k == "--seed") {
        a.seed = std::stoull(v, &used);
      } else if (k == "--speed") {
        a.speed_mps = std::stod(v, &used);
      } else if (k == "--azimuth-step-deg") {
        a.azimuth_step_deg = std::stod(v, &used);
      } else if (k == "--warmup-minutes") {
        a.warmup_minutes = std::stod(v, &used);
      } else if (k == "--leg-time-limit-s") {
        a.leg_time_limit_s = std::stod(v, &used);
      } else if (k == "--params") {
        a.params_file = v;
        used = v.size();
      } else if (k == "--gps") {
        if (v != "on" && v != "off") throw std::invalid_argument(v);
        a.gps = v == "on";
        used = v.size();
      } else {
        problem = "unknown option " + k;
        return false;
      }
      if (used != v.size()) throw std::invalid_argument(v);
    } catch (const std::exception&) {
      problem = "bad value '" + v + "' for " + k;
      return false;
    }
  }
  if (!(a.minutes > 0.0 && a.minutes <= 24.0 * 60.0)) problem = "--minutes must be in (0, 1440]";
  if (!(a.speed_mps > 0.0 && a.speed_mps <= offroad::hardware::kWarthog.max_speed_mps))
    problem = "--speed must be in (0, 4.5] m/s";
  if (!(a.azimuth_step_deg >= 0.05 && a.azimuth_step_deg <= 5.0)) problem = "--azimuth-step-deg must be in [0.05, 5]";
  if (!(a.warmup_minutes >= 0.0)) problem = "--warmup-minutes must be >= 0";
  if (!(a.leg_time_limit_s >= 10.0)) problem = "--leg-time-limit-s must be >= 10";
  return problem.empty();
}

/// Virtual size and resident set size from /proc/self/statm, kB (0 where /proc is absent).
struct Memory {
  long vm_kb = 0;
  long rss_kb = 0;
};
Memory memory() {
  Memory m;
  std::FILE* f = std::fopen("/proc/self/statm", "r");
  if (f == nullptr) return m;
  long size = 0, resident = 0;
  const int n = std::fscanf(f, "%ld %ld", &size, &resident);
  std::fclose(f);
  if (n != 2) return m;
  const long page_kb = sysconf(_SC_PAGESIZE) / 1024;
  m.vm_kb = size * page_kb;
  m.rss_kb = resident * page_kb;
  return m;
}

/// FNV-1a, 64 bit, over the bytes of values (doubles compared bit for bit).
struct Digest {
  std::uint64_t h = 1469598103934665603ULL;
  void bytes(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ULL;
  }
  template <typename T>
  void value(const T& v) {
    bytes(&v, sizeof(v));
  }
};

/// The median of `v` (the upper one of an even count), reordering `v` in place.
double p50(std::vector<double>& v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

template <typename Mapper>
bool cost_map_has_nan(const Mapper& mapper) {
  const auto& c = mapper.cost();
  const float* d = c.data();
  const Eigen::Index n = c.size();
  bool nan = false;
  for (Eigen::Index i = 0; i < n; ++i) nan |= std::isnan(d[i]);
  return nan;
}

/// The obstacle the vehicle touches (for the collision line): its kind, its place in the scenario's
/// frame and how far its top stands above the ground under its centre.
struct Touched {
  const char* kind = "none";
  double x = 0.0, y = 0.0, height_m = 0.0;
};
Touched touched(const offroad::sim::TerrainWorld& world, const offroad::sim::VehicleSimulator& car) {
  static constexpr const char* kKinds[] = {"cone", "tree", "canopy", "rock", "brush", "post"};
  Touched t;
  double best = 1e9;
  const offroad::Pose2d& p = car.state().pose;
  for (const auto& o : world.obstacles()) {
    if (!o.collides) continue;
    const double d = std::hypot(o.position_m.x() - p.x, o.position_m.y() - p.y) - o.footprint_radius_m();
    if (d >= best) continue;
    best = d;
    t.kind = kKinds[static_cast<int>(o.kind)];
    t.x = o.position_m.x();
    t.y = o.position_m.y();
    t.height_m = o.top_z_m() - world.ground_height(t.x, t.y);
  }
  return t;
}

/// What the map says at and around an obstacle's centre (given in the scenario's frame): the
/// cell in the map's frame (the pipeline's world moved by world_from_local), its fused certainty
/// and cost, and within 1.5 m the largest fused certainty and obstacle fraction and the lethal
/// cells (for the collision and trace lines).
struct MapAtObstacle {
  bool inside = false;
  float certainty = 0.0f, cost = 0.0f;
  float near_certainty = 0.0f, near_obstacle = 0.0f;
  int near_lethal = 0;
};
MapAtObstacle map_at(const WarthogVlp32cPipeline& pipeline, const Driver& driver, const Touched& t) {
  const Eigen::Vector2d at = offroad::transform_point(offroad::inverse(pipeline.telemetry().world_from_local),
                                                      driver.placement().point(Eigen::Vector2d(t.x, t.y)));
  const auto& mapper = pipeline.mapper();
  const offroad::GridGeometry& g = mapper.geometry();
  const Eigen::Vector2i cell = g.cell_of(at.x(), at.y());
  MapAtObstacle m;
  m.inside = g.contains(cell.x(), cell.y());
  if (m.inside) {
    m.certainty = mapper.fused().certainty(cell.y(), cell.x());
    m.cost = mapper.cost()(cell.y(), cell.x());
  }
  const int reach = static_cast<int>(std::ceil(1.5 / g.resolution_m));
  for (int dy = -reach; dy <= reach; ++dy) {
    for (int dx = -reach; dx <= reach; ++dx) {
      const int qx = cell.x() + dx, qy = cell.y() + dy;
      if (!g.contains(qx, qy) || (dx * dx + dy * dy) * g.resolution_m * g.resolution_m > 2.25) continue;
      m.near_certainty = std::max(m.near_certainty, mapper.fused().certainty(qy, qx));
      m.near_obstacle = std::max(m.near_obstacle, mapper.fused().obstacle(qy, qx));
      m.near_lethal += offroad::is_lethal(mapper.cost()(qy, qx)) ? 1 : 0;
    }
  }
  return m;
}

/// The task: drive to the goal, stop, go on into the next world.
enum class Phase { kDriving, kSettling, kFlushing };

/// The worlds, built once (the simulator's allocations stay out of the run): the four scenarios
/// for two seeds.
std::vector<offroad::sim::Scenario> build_worlds(std::uint64_t seed) {
  std::vector<offroad::sim::Scenario> worlds;
  for (std::uint64_t s = 0; s < 2; ++s) {
    for (const auto name : offroad::sim::kScenarioNames) {
      offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
      sp.seed = seed + s;
      worlds.push_back(offroad::sim::make_scenario(name, sp));
    }
  }
  return worlds;
}

void print_config(const Args& args, std::size_t worlds, double warmup_s) {
  std::printf("soak_config minutes=%g seed=%" PRIu64
              " speed_mps=%g azimuth_step_deg=%g worlds=%zu warmup_s=%g gps=%s params=%s\n",
              args.minutes, args.seed, args.speed_mps, args.azimuth_step_deg, worlds, warmup_s, args.gps ? "on" : "off",
              args.params_file.empty() ? "preset" : args.params_file.c_str());
  std::fflush(stdout);
}

/// The preset at --speed, then the --params file on top.
offroad::WarthogVlp32cPipelineParams pipeline_params(const Args& args) {
  offroad::WarthogVlp32cPipelineParams params = offroad::warthog_vlp32c_pipeline_params(args.speed_mps);
  if (!args.params_file.empty()) params = offroad::read_warthog_vlp32c_params(args.params_file, params);
  return params;
}

offroad::examples::ClosedLoopDriverOptions driver_options(const Args& args) {
  offroad::examples::ClosedLoopDriverOptions options;
  options.lidar.azimuth_step_deg = args.azimuth_step_deg;
  options.lidar.seed = args.seed + 1000;
  options.allocation_count = &offroad::test::allocations;
  options.feed_gps = args.gps;
  return options;
}

/// Counts over the whole run.
struct Totals {
  long cycles = 0, nan_cycles = 0, legs = 0, arrivals = 0, timeouts = 0;
  long allocs_warmup = 0, allocs_after = 0;
  long status_counts[6] = {0, 0, 0, 0, 0, 0};
  double cycle_ms_max = 0.0;
  Digest digest;  ///< commands, trajectory, A* paths, then the final cost map
};

/// Memory, measured from the end of the warm-up on.
struct MemoryWatch {
  bool warm = false;
  long rss_start = 0, rss_end = 0, rss_max_after = 0, vm_start = 0, vm_max_after = 0;
};

/// What the current simulated minute has seen (cleared by its line), and each minute's cycle p50.
struct MinuteWindow {
  std::vector<double> cycle_ms, map_ms;
  long nan = 0, allocs = 0;
  int minute = 0;
  double next_report_s = 60.0;
  int collisions_before = 0;
  long process_allocs_seen = 0;
  std::vector<double> cycle_ms_p50s;
};

/// Where the task stands: the current world, the phase and when it began.
struct Leg {
  std::size_t world = 0;
  Phase phase = Phase::kDriving;
  double phase_t0 = 0.0;
  std::int64_t last_old_world_scan = -1;  ///< newest scan index when the vehicle entered the current world
};

/// One pipeline driving world after world; one control_period() per tick of the driver.
class Soak {
 public:
  Soak(const Args& args, const std::vector<offroad::sim::Scenario>& worlds,
       const offroad::WarthogVlp32cPipelineParams& params, WarthogVlp32cPipeline& pipeline, Driver& driver,
       double warmup_s)
      : args_(args), worlds_(worlds), params_(params), pipeline_(pipeline), driver_(driver), warmup_s_(warmup_s) {
    // Reserved before the run: the bookkeeping allocates nothing per cycle.
    minute_.cycle_ms.reserve(static_cast<std::size_t>(70.0 * pipeline_.params().control_rate_hz));
    minute_.map_ms.reserve(static_cast<std::size_t>(70.0 * pipeline_.params().mapping_rate_hz));
    minute_.cycle_ms_p50s.reserve(static_cast<std::size_t>(args_.minutes) + 2);
  }

  /// The first world and its goal.
  void start() {
    driver_.enter(worlds_[leg_.world], args_.seed);
    driver_.set_goal_in_scenario(worlds_[leg_.world].goal_m);
    totals_.allocs_warmup += driver_.call_allocations();
    ++totals_.legs;
    call_allocs_seen_ = driver_.call_allocations();
    minute_.process_allocs_seen = offroad::test::allocations();
    // OFFROAD_SOAK_TRACE_FROM=T: from simulated time T on, one line per control period on stderr
    // (true and estimated poses, command, clearance, the nearest obstacle and what the map says
    // at its centre) for diagnosing a collision line.
    const char* trace_env = std::getenv("OFFROAD_SOAK_TRACE_FROM");
    trace_from_s_ = trace_env != nullptr ? std::atof(trace_env) : std::numeric_limits<double>::infinity();
  }

  void run_until(double end_s) {
    while (driver_.time_s() < end_s - 1e-9) control_period(end_s);
  }

  /// The final cost map closes the digest; then the detail and summary lines. Returns ok.
  bool finish(std::chrono::steady_clock::time_point wall0);

 private:
  void control_period(double end_s);
  bool outputs_have_nan(const offroad::examples::DriverCycle& c) const;
  void count(const offroad::examples::DriverCycle& c, bool nan);
  void print_collision(const offroad::examples::DriverCycle& c) const;
  void print_trace(const offroad::examples::DriverCycle& c) const;
  void add_to_digest(const offroad::PipelineCommand& cmd);
  void advance_task(const offroad::PipelineCommand& cmd, double t);
  void start_memory_watch_after_warmup(double t);
  void report_minute(double t);

  const Args& args_;
  const std::vector<offroad::sim::Scenario>& worlds_;
  const offroad::WarthogVlp32cPipelineParams& params_;
  WarthogVlp32cPipeline& pipeline_;
  Driver& driver_;
  const double warmup_s_;
  double trace_from_s_ = std::numeric_limits<double>::infinity();
  long call_allocs_seen_ = 0;
  Totals totals_;
  MemoryWatch memory_;
  MinuteWindow minute_;
  Leg leg_;
};

void Soak::control_period(double end_s) {
  const offroad::examples::DriverCycle& c = driver_.tick();
  ++totals_.cycles;
  count(c, outputs_have_nan(c));
  if (c.collided) print_collision(c);
  if (c.t_s >= trace_from_s_) print_trace(c);
  ++totals_.status_counts[static_cast<int>(c.command.status)];
  add_to_digest(c.command);
  const double t = driver_.time_s();
  advance_task(c.command, t);
  start_memory_watch_after_warmup(t);
  // One line per simulated minute, and the last, partial one.
  if (t >= minute_.next_report_s - 1e-9 || t >= end_s - 1e-9) report_minute(t);
}

/// NaN in a command, the pose estimate, the pose the pipeline used, or the cost map when it mapped.
bool Soak::outputs_have_nan(const offroad::examples::DriverCycle& c) const {
  const offroad::PipelineCommand& cmd = c.command;
  bool nan = !std::isfinite(cmd.speed_mps) || !std::isfinite(cmd.yaw_rate_radps);
  const offroad::Pose2d est = pipeline_.fusion().pose();
  nan |= !std::isfinite(est.x) || !std::isfinite(est.y) || !std::isfinite(est.yaw);
  if (cmd.status != PipelineStatus::kWaitingForMap && cmd.status != PipelineStatus::kNoGoal) {
    const offroad::Pose2d used = pipeline_.telemetry().pose;
    nan |= !std::isfinite(used.x) || !std::isfinite(used.y) || !std::isfinite(used.yaw);
  }
  if (c.mapped) nan |= cost_map_has_nan(pipeline_.mapper());
  return nan;
}

/// The period's NaN, its allocations (inside tick() and in the calls between ticks) and timings.
void Soak::count(const offroad::examples::DriverCycle& c, bool nan) {
  totals_.nan_cycles += nan ? 1 : 0;
  minute_.nan += nan ? 1 : 0;
  const long allocs = c.allocations + (driver_.call_allocations() - call_allocs_seen_);
  call_allocs_seen_ = driver_.call_allocations();
  (memory_.warm ? totals_.allocs_after : totals_.allocs_warmup) += allocs;
  minute_.allocs += allocs;
  minute_.cycle_ms.push_back(c.cycle_ms);
  if (c.mapped) minute_.map_ms.push_back(pipeline_.telemetry().times.map_ms);
  totals_.cycle_ms_max = std::max(totals_.cycle_ms_max, c.cycle_ms);
}

void Soak::print_collision(const offroad::examples::DriverCycle& c) const {
  const offroad::sim::Scenario& world = worlds_[leg_.world];
  const offroad::Pose2d p = driver_.true_pose();
  const offroad::Pose2d e = pipeline_.fusion().pose();
  const Touched t = touched(world.world, driver_.vehicle());
  const MapAtObstacle m = map_at(pipeline_, driver_, t);  // what the map said there
  std::printf("collision t_s=%.2f leg=%ld world=%s seed=%" PRIu64
              " leg_time_s=%.2f x=%.2f y=%.2f speed_mps=%.2f "
              "status=%s obstacle=%s obstacle_x=%.2f obstacle_y=%.2f obstacle_height_m=%.2f clearance_m=%.3f "
              "estimate_error_m=%.2f map_certainty=%.2f map_cost=%g\n",
              c.t_s, totals_.legs, world.name.c_str(), world.seed, driver_.leg_time_s(), p.x, p.y,
              driver_.true_speed_mps(), offroad::to_string(c.command.status), t.kind, t.x, t.y, t.height_m,
              driver_.vehicle().clearance_m(), std::hypot(e.x - p.x, e.y - p.y), static_cast<double>(m.certainty),
              static_cast<double>(m.cost));
}

void Soak::print_trace(const offroad::examples::DriverCycle& c) const {
  const offroad::PipelineCommand& cmd = c.command;
  const offroad::Pose2d p = driver_.true_pose();
  const offroad::Pose2d l = pipeline_.telemetry().pose;
  const offroad::Pose2d w = pipeline_.telemetry().world_pose;
  const Touched t = touched(worlds_[leg_.world].world, driver_.vehicle());
  const MapAtObstacle m = map_at(pipeline_, driver_, t);
  std::fprintf(stderr,
               "trace t=%.3f leg_t=%.2f true=(%.2f,%.2f,%.3f) world=(%.2f,%.2f,%.3f) local=(%.2f,%.2f,%.3f) "
               "status=%s cmd=(%.2f,%.2f) v=%.2f clear=%.3f obstacle=%s(%.2f,%.2f) map_cert=%.2f map_cost=%g "
               "near_cert=%.2f near_obst=%.2f near_lethal=%d scans=%d lethal_traj=%zu\n",
               c.t_s, driver_.leg_time_s(), p.x, p.y, p.yaw, w.x, w.y, w.yaw, l.x, l.y, l.yaw,
               offroad::to_string(cmd.status), cmd.speed_mps, cmd.yaw_rate_radps, driver_.true_speed_mps(),
               driver_.vehicle().clearance_m(), t.kind, t.x, t.y, m.inside ? static_cast<double>(m.certainty) : -1.0,
               m.inside ? static_cast<double>(m.cost) : -1.0, static_cast<double>(m.near_certainty),
               static_cast<double>(m.near_obstacle), m.near_lethal,
               static_cast<int>(pipeline_.mapper().ring().scans_held()),
               pipeline_.telemetry().sampler_result != nullptr ? pipeline_.telemetry().sampler_result->lethal : 0);
}

/// The command, the true pose and, when it planned, the A* path.
void Soak::add_to_digest(const offroad::PipelineCommand& cmd) {
  Digest& digest = totals_.digest;
  digest.value(cmd.speed_mps);
  digest.value(cmd.yaw_rate_radps);
  digest.value(static_cast<int>(cmd.status));
  const offroad::Pose2d truth = driver_.true_pose();
  digest.value(truth.x);
  digest.value(truth.y);
  digest.value(truth.yaw);
  if (cmd.planned) {
    for (const Eigen::Vector2d& p : pipeline_.path().result.points) digest.bytes(p.data(), sizeof(double) * 2);
  }
}

void Soak::advance_task(const offroad::PipelineCommand& cmd, double t) {
  switch (leg_.phase) {
    case Phase::kDriving:
      if (cmd.status == PipelineStatus::kArrived || driver_.leg_time_s() > args_.leg_time_limit_s) {
        (cmd.status == PipelineStatus::kArrived ? totals_.arrivals : totals_.timeouts) += 1;
        leg_.phase = Phase::kSettling;
        leg_.phase_t0 = t;
      }
      break;
    case Phase::kSettling:  // until the wheels stand still (or 3 s)
      if ((std::abs(driver_.true_speed_mps()) < 0.02 && std::abs(driver_.vehicle().state().yaw_rate_radps) < 0.02) ||
          t - leg_.phase_t0 > 3.0) {
        leg_.world = (leg_.world + 1) % worlds_.size();
        driver_.enter(worlds_[leg_.world], args_.seed + static_cast<std::uint64_t>(totals_.legs));
        leg_.phase = Phase::kFlushing;
        leg_.phase_t0 = t;
        leg_.last_old_world_scan = pipeline_.mapper().ring().newest_scan();
      }
      break;
    case Phase::kFlushing: {  // the old goal (arrived) while the old world leaves the ring of scans
      // A standing vehicle pushes a scan only every max_replacements + 1 scans (the others
      // replace the newest), so the ring is flushed when its oldest scan is newer than the
      // last one of the old world, not after a fixed time (20 s at most).
      const offroad::CircularMapBuffer& ring = pipeline_.mapper().ring();
      const bool flushed = ring.newest_scan() - ring.scans_held() + 1 > leg_.last_old_world_scan;
      if ((flushed && t - leg_.phase_t0 >= 1.2) || t - leg_.phase_t0 >= 20.0) {
        // A world swapped under a standing vehicle is this harness's artefact: the lethal
        // memory (lethal_memory_radius_m) would keep the old world's obstacles in the blind
        // zone, where no new scan observes them. Forget the map; the next scan rebuilds it.
        if (params_.mapper.lethal_memory_radius_m > 0.0) driver_.clear_map();
        driver_.set_goal_in_scenario(worlds_[leg_.world].goal_m);
        ++totals_.legs;
        leg_.phase = Phase::kDriving;
      }
      break;
    }
  }
}

void Soak::start_memory_watch_after_warmup(double t) {
  if (memory_.warm || t < warmup_s_ - 1e-9) return;
  memory_.warm = true;
  const Memory m = memory();
  memory_.rss_start = m.rss_kb;
  memory_.vm_start = m.vm_kb;
}

void Soak::report_minute(double t) {
  ++minute_.minute;
  const Memory mem = memory();
  const long rss = mem.rss_kb;
  const long all_allocs = offroad::test::allocations() - minute_.process_allocs_seen;
  minute_.process_allocs_seen = offroad::test::allocations();
  if (memory_.warm) memory_.rss_max_after = std::max(memory_.rss_max_after, rss);
  if (memory_.warm) memory_.vm_max_after = std::max(memory_.vm_max_after, mem.vm_kb);
  memory_.rss_end = rss;
  const long minute_collisions = driver_.collisions() - minute_.collisions_before;
  minute_.collisions_before = driver_.collisions();
  double cycle_max = 0.0;
  for (double v : minute_.cycle_ms) cycle_max = std::max(cycle_max, v);
  const double cp50 = p50(minute_.cycle_ms);
  const double mp50 = p50(minute_.map_ms);
  minute_.cycle_ms_p50s.push_back(cp50);
  std::printf(
      "minute=%d t_s=%.1f cycles=%ld legs=%ld arrived=%ld collisions=%ld nan=%ld allocs=%ld allocs_process=%ld "
      "rss_kb=%ld vm_kb=%ld cycle_ms_p50=%.3f cycle_ms_max=%.3f map_ms_p50=%.3f distance_m=%.0f\n",
      minute_.minute, t, totals_.cycles, totals_.legs, totals_.arrivals, minute_collisions, minute_.nan, minute_.allocs,
      all_allocs, rss, mem.vm_kb, cp50, cycle_max, mp50, driver_.distance_m());
  std::fflush(stdout);
  minute_.cycle_ms.clear();
  minute_.map_ms.clear();
  minute_.nan = minute_.allocs = 0;
  minute_.next_report_s += 60.0;
}

bool Soak::finish(std::chrono::steady_clock::time_point wall0) {
  if (memory_.rss_start == 0) memory_.rss_start = memory_.rss_end;
  const auto& cost = pipeline_.mapper().cost();
  totals_.digest.bytes(cost.data(), sizeof(float) * static_cast<std::size_t>(cost.size()));

  const std::vector<double>& p50s = minute_.cycle_ms_p50s;
  const int collisions = driver_.collisions();
  const double first = p50s.empty() ? 0.0 : p50s.front();
  const double last = p50s.empty() ? 0.0 : p50s.back();
  const bool rss_flat = memory_.rss_max_after - memory_.rss_start <= kRssToleranceKb &&
                        memory_.vm_max_after - memory_.vm_start <= kVmToleranceKb;
  // Against the median minute, not the first alone: a minute's p50 moves by +-30 % with the mix of
  // worlds driven in it (forest plans differ from cones plans), while a cost that grows with the run
  // time keeps growing. The 0.1 ms absorbs timer and scheduler noise at sub-millisecond p50s.
  std::vector<double> sorted_p50 = p50s;
  const double median_p50 = p50(sorted_p50);
  const bool time_flat = last <= 1.5 * median_p50 + 0.1;
  const bool ok = collisions == 0 && totals_.nan_cycles == 0 && totals_.allocs_after == 0 && rss_flat && time_flat;
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const offroad::PipelineCounters k = pipeline_.telemetry().counters;
  const long* statuses = totals_.status_counts;
  std::printf(
      "soak_detail legs=%ld arrived=%ld timeouts=%ld distance_m=%.0f allocs_warmup=%ld allocs_after_warmup=%ld "
      "rss_kb_max_after_warmup=%ld cycle_ms_max=%.3f driving=%ld slowed=%ld stopped=%ld arrived_cycles=%ld "
      "plans=%" PRIu64 " replans_on_demand=%" PRIu64 " plans_kept=%" PRIu64 " budget_hits=%" PRIu64
      " samples_slowed=%" PRIu64 " samples_infeasible=%" PRIu64 " tracker_fallbacks=%" PRIu64
      " cycle_ms_p50_median=%.3f rss_flat=%d time_flat=%d wall_s=%.1f digest=%016" PRIx64 "\n",
      totals_.legs, totals_.arrivals, totals_.timeouts, driver_.distance_m(), totals_.allocs_warmup,
      totals_.allocs_after, memory_.rss_max_after, totals_.cycle_ms_max,
      statuses[static_cast<int>(PipelineStatus::kDriving)], statuses[static_cast<int>(PipelineStatus::kSlowed)],
      statuses[static_cast<int>(PipelineStatus::kStopped)], statuses[static_cast<int>(PipelineStatus::kArrived)],
      k.plans, k.replans_on_demand, k.plans_kept, k.plans_budget_exhausted, k.samples_slowed, k.samples_infeasible,
      k.tracker_fallbacks, median_p50, rss_flat ? 1 : 0, time_flat ? 1 : 0, wall_s, totals_.digest.h);
  std::printf(
      "soak minutes=%g cycles=%ld collisions=%d nan=%ld rss_kb_start=%ld rss_kb_end=%ld cycle_ms_p50_first=%.3f "
      "cycle_ms_p50_last=%.3f ok=%d\n",
      args_.minutes, totals_.cycles, collisions, totals_.nan_cycles, memory_.rss_start, memory_.rss_end, first, last,
      ok ? 1 : 0);
  return ok;
}

/// The whole run after the arguments; throws on a bad parameter file.
int soak(const Args& args, std::chrono::steady_clock::time_point wall0) {
  const std::vector<offroad::sim::Scenario> worlds = build_worlds(args.seed);
  const double warmup_s = std::min(60.0 * args.warmup_minutes, 30.0 * args.minutes);
  print_config(args, worlds.size(), warmup_s);
  const offroad::WarthogVlp32cPipelineParams params = pipeline_params(args);
  WarthogVlp32cPipeline pipeline(params);
  Driver driver(pipeline, driver_options(args));
  Soak run(args, worlds, params, pipeline, driver, warmup_s);
  run.start();
  run.run_until(60.0 * args.minutes);
  return run.finish(wall0) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  std::string problem;
  if (!parse(argc, argv, args, problem)) return usage(problem);
  const auto wall0 = std::chrono::steady_clock::now();
  try {
    return soak(args, wall0);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_soak: %s\n", e.what());
    return 2;
  }
}
