// offroad_demo: the whole paper in closed loop on a simulated Warthog.
//
//   offroad_demo --scenario cones|trail|forest|hills [--seed N] [--speed 3.0]
//                [--controller sampler|pure_pursuit] [--out DIR] [--time-limit S]
//                [--params FILE] [--print-params] [--threaded]
//
// Drives until arrival, the first collision or the time limit; writes DIR/<scenario>.png in the
// paper's figure style and prints one summary line last. Exit status 0 when it arrived without a
// collision, 1 otherwise, 2 for bad arguments or a bad parameter file (one line naming the file
// and line, before anything is written).
//
// Parameters: the Warthog / VLP-32C preset at --speed, then FILE (docs/params.md; only the keys
// it names change), then --controller when given. --print-params prints the resulting parameters
// in the file format and exits (examples/params/warthog_vlp32c.params is that output, commented).
//
// --threaded: WarthogVlp32cThreadedPipeline (mapping + A* on their own thread). The simulation
// still advances in simulated time, in lockstep: each scan's map is waited for one control period
// (33 ms of simulated time) after the scan was handed over, so the steps in between run while the
// mapping thread works and a run is reproducible (ClosedLoopOptions::threaded_map_latency_steps).
#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "common/closed_loop.hpp"
#include "common/figure.hpp"
#include "offroad/presets/warthog_vlp32c/params_file.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/presets/warthog_vlp32c/threaded_pipeline.hpp"
#include "offroad/sim/scenario.hpp"

namespace {

using offroad::examples::LegendMark;
using offroad::examples::Rgb;

struct Args {
  std::string scenario = "cones";
  std::uint64_t seed = 1;
  double speed_mps = 3.0;
  std::string controller;  // empty: the parameters' controller (the preset's: sampler)
  std::string out_dir = "out";
  double time_limit_s = 0.0;  // 0: from the route length
  std::string params_file;
  bool print_params = false;
  bool threaded = false;
};

int usage(const char* problem) {
  std::fprintf(stderr,
               "offroad_demo: %s\nusage: offroad_demo --scenario cones|trail|forest|hills [--seed N] [--speed 3.0] "
               "[--controller sampler|pure_pursuit] [--out DIR] [--time-limit S] [--params FILE] [--print-params] "
               "[--threaded]\n",
               problem);
  return 2;
}

bool parse(int argc, char** argv, Args& a, std::string& problem) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (k == "--help" || k == "-h") {
      problem = "help";
      return false;
    }
    if (k == "--print-params") {
      a.print_params = true;
      continue;
    }
    if (k == "--threaded") {
      a.threaded = true;
      continue;
    }
    if (i + 1 >= argc) {
      problem = "missing value after " + k;
      return false;
    }
    const std::string v = argv[++i];
    try {
      if (k == "--scenario") {
        a.scenario = v;
      } else if (k == "--seed") {
        a.seed = std::stoull(v);
      } else if (k == "--speed") {
        a.speed_mps = std::stod(v);
      } else if (k == "--controller") {
        a.controller = v;
      } else if (k == "--out") {
        a.out_dir = v;
      } else if (k == "--time-limit") {
        a.time_limit_s = std::stod(v);
      } else if (k == "--params") {
        a.params_file = v;
      } else {
        problem = "unknown option " + k;
        return false;
      }
    } catch (const std::exception&) {
      problem = "bad value '" + v + "' for " + k;
      return false;
    }
  }
  if (!a.controller.empty() && a.controller != "sampler" && a.controller != "pure_pursuit") {
    problem = "--controller must be sampler or pure_pursuit";
    return false;
  }
  if (!(a.speed_mps > 0.0 && a.speed_mps <= offroad::hardware::kWarthog.max_speed_mps)) {
    problem = "--speed must be in (0, 4.5] m/s";
    return false;
  }
  return true;
}

// ---- the figure ---------------------------------------------------------------------------------
constexpr double kFigureResolution = 0.1;  // m per pixel

struct Figure {
  offroad::GridGeometry geometry;
  offroad::GridArray<float> cost;  // last cost seen near the vehicle; NaN = never seen
  std::vector<std::vector<Eigen::Vector2d>> chosen;
  std::vector<std::vector<Eigen::Vector2d>> candidates;
  double next_paint_s = 0.0;
  double next_chosen_s = 0.0;
  int candidate_moments = 0;
  // The pipeline maps and plans in its odometry frame: world_from_local when the first path was
  // planned, to draw it where it was in the world.
  std::optional<offroad::Pose2d> first_path_world_from_local;
};

Figure make_figure(const offroad::sim::Scenario& s) {
  Eigen::Vector2d lo(s.start.x, s.start.y), hi = lo;
  for (const auto& p : s.route) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  lo = lo.cwiseMin(s.goal_m) - Eigen::Vector2d(6.0, 14.0);
  hi = hi.cwiseMax(s.goal_m) + Eigen::Vector2d(6.0, 14.0);
  Figure f;
  f.geometry.resolution_m = kFigureResolution;
  f.geometry.origin_gx = static_cast<std::int64_t>(std::floor(lo.x() / kFigureResolution));
  f.geometry.origin_gy = static_cast<std::int64_t>(std::floor(lo.y() / kFigureResolution));
  f.geometry.width = static_cast<int>(std::ceil((hi.x() - lo.x()) / kFigureResolution));
  f.geometry.height = static_cast<int>(std::ceil((hi.y() - lo.y()) / kFigureResolution));
  f.cost =
      offroad::GridArray<float>::Constant(f.geometry.height, f.geometry.width, std::numeric_limits<float>::quiet_NaN());
  return f;
}

// Copies the mapper's cost around the vehicle into the figure (cells it has evidence for). The
// map is in the pipeline's frame, the figure in the world's: world_from_local maps between them.
template <typename Mapper>
void paint_cost(Figure& f, const Mapper& mapper, const offroad::Pose2d& world_from_local, const Eigen::Vector2d& at,
                double radius_m) {
  const offroad::CostView costs = mapper.cost_view();
  const offroad::GridGeometry& g = costs.geometry();
  const auto& certainty = mapper.certainty_filled();
  const offroad::Pose2d local_from_world = offroad::inverse(world_from_local);
  for (int iy = 0; iy < f.geometry.height; ++iy) {
    for (int ix = 0; ix < f.geometry.width; ++ix) {
      const Eigen::Vector2d w = f.geometry.cell_center(ix, iy);
      if ((w - at).squaredNorm() > radius_m * radius_m) continue;
      const Eigen::Vector2d l = offroad::transform_point(local_from_world, w);
      const Eigen::Vector2i c = g.cell_of(l.x(), l.y());
      if (!g.contains(c.x(), c.y())) continue;
      const float cost = costs(c.x(), c.y());
      if (offroad::is_lethal(cost) || certainty(c.y(), c.x()) > 0.0f) f.cost(iy, ix) = cost;
    }
  }
}

// The figure's colours. Costs are shades of grey (light = cheap) up to kCostShadeTop.
constexpr Rgb kNeverSeen{200, 200, 200};
constexpr Rgb kLethal{90, 20, 20};  // lethal: obstacle + footprint inflation
constexpr Rgb kObstacleOutline{0, 0, 0};
constexpr Rgb kCandidateColour{255, 170, 0};
constexpr Rgb kChosenColour{0, 170, 0};
constexpr Rgb kPlanColour{30, 80, 230};
constexpr Rgb kDrivenColour{220, 0, 0};
constexpr Rgb kGoalColour{220, 0, 220};
constexpr float kCostShadeTop = 8.0f;

/// The grey of a cost at t = cost / kCostShadeTop in [0, 1] (clamped).
Rgb cost_shade(float t) {
  const auto v = static_cast<std::uint8_t>(250.0f - 150.0f * std::clamp(t, 0.0f, 1.0f));
  return {v, v, static_cast<std::uint8_t>(std::min(255.0f, v + 5.0f))};
}

Rgb cost_colour(float c) {
  if (std::isnan(c)) return kNeverSeen;
  if (offroad::is_lethal(c)) return kLethal;
  return cost_shade(c / kCostShadeTop);
}

/// Every colour drawn over the map, named (the trajectories only when there are any).
std::vector<offroad::examples::LegendEntry> figure_legend(const Figure& f) {
  std::vector<offroad::examples::LegendEntry> legend = {{"driven path (truth)", kDrivenColour, LegendMark::kLine},
                                                        {"initial A* plan", kPlanColour, LegendMark::kLine}};
  if (!f.chosen.empty()) legend.push_back({"chosen trajectory, once a second", kChosenColour, LegendMark::kLine});
  if (!f.candidates.empty()) {
    legend.push_back({"candidates at 15/40/65/90 % of the way", kCandidateColour, LegendMark::kLine});
  }
  legend.insert(legend.end(), {{"true obstacle footprint", kObstacleOutline, LegendMark::kLine},
                               {"lethal (obstacle + footprint inflation)", kLethal, LegendMark::kSwatch},
                               {"never seen", kNeverSeen, LegendMark::kSwatch},
                               {"start", kPlanColour, LegendMark::kDot},
                               {"goal", kGoalColour, LegendMark::kDot}});
  return legend;
}

void write_figure(const Figure& f, const offroad::sim::Scenario& s, const std::vector<Eigen::Vector2d>& initial_plan,
                  const std::vector<Eigen::Vector2d>& driven, const std::vector<std::string>& caption,
                  const std::string& path) {
  offroad::examples::Figure figure(f.geometry, 2);
  figure.cells(f.cost, cost_colour);
  for (const auto& o : s.world.obstacles()) {  // the true obstacles' outlines
    if (!o.collides) continue;
    const double rx = o.shape == offroad::sim::ObstacleShape::kFrustum ? o.radius_bottom_m : o.semi_axes_m.x();
    const double ry = o.shape == offroad::sim::ObstacleShape::kFrustum ? o.radius_bottom_m : o.semi_axes_m.y();
    figure.ellipse(o.position_m.x(), o.position_m.y(), rx, ry, kObstacleOutline, false, 1.0);
  }
  for (const auto& c : f.candidates) figure.polyline(c, kCandidateColour, 1.0);
  for (const auto& c : f.chosen) figure.polyline(c, kChosenColour, 1.0);
  figure.polyline(initial_plan, kPlanColour, 2.0);
  figure.polyline(driven, kDrivenColour, 3.0);
  figure.circle(s.start.x, s.start.y, 0.5, kPlanColour, true);
  figure.circle(s.goal_m.x(), s.goal_m.y(), 0.7, kGoalColour, true);
  for (const std::string& line : caption) figure.title(line);
  figure.legend(figure_legend(f));
  figure.colour_bar(cost_shade, 0.0f, kCostShadeTop, "cost (light = cheap; 8 and more: darkest)");
  figure.scale_bar();
  figure.write_png(path);
}

// ---- one drive -----------------------------------------------------------------------------------
/// Fractions of the route (straight from start to goal) at which the candidates are drawn.
constexpr double kCandidateMoments[] = {0.15, 0.4, 0.65, 0.9};
constexpr int kCandidateMomentCount = 4;
/// Radius around the vehicle whose cost is copied into the figure, m.
constexpr double kPaintRadiusM = 12.0;
template <typename PipelineT>
constexpr bool kThreaded = offroad::examples::IsThreadedPipeline<PipelineT>::value;

/// --time-limit, or from the route length: twice the time at --speed, and 20 s to start and stop.
double time_limit_s(const Args& args, const offroad::sim::Scenario& scenario) {
  if (args.time_limit_s > 0.0) return args.time_limit_s;
  double route_m = 0.0;
  for (std::size_t i = 1; i < scenario.route.size(); ++i) route_m += (scenario.route[i] - scenario.route[i - 1]).norm();
  return 2.0 * route_m / args.speed_mps + 20.0;
}

/// OFFROAD_DEMO_TRACE=1: one line per second on stderr; a value below 1 is the period in seconds
/// (0.033: every control period).
class Trace {
 public:
  Trace() {
    const char* env = std::getenv("OFFROAD_DEMO_TRACE");
    on_ = env != nullptr;
    const double value = on_ ? std::atof(env) : 1.0;
    period_s_ = value > 0.0 && value < 1.0 ? value : 1.0;
  }

  template <typename PipelineT>
  void print_when_due(const PipelineT& p, const offroad::sim::VehicleSimulator& car,
                      const offroad::PipelineCommand& cmd, double t) {
    if (!on_ || t < next_s_) return;
    next_s_ = t + period_s_;
    const offroad::PipelineTelemetry tm = p.telemetry();
    const auto& points = p.path().result.points;
    const Eigen::Vector2d end = points.empty() ? Eigen::Vector2d::Zero() : points.back();
    std::fprintf(stderr,
                 "t=%.1f true=(%.2f,%.2f,%.2f) est=(%.2f,%.2f,%.2f) world_from_local=(%.2f,%.2f,%.3f) status=%s "
                 "v=%.2f w=%.2f astar=%s path_end_local=(%.1f,%.1f) clear=%.2f",
                 t, car.state().pose.x, car.state().pose.y, car.state().pose.yaw, tm.world_pose.x, tm.world_pose.y,
                 tm.world_pose.yaw, tm.world_from_local.x, tm.world_from_local.y, tm.world_from_local.yaw,
                 offroad::to_string(cmd.status), cmd.speed_mps, cmd.yaw_rate_radps,
                 offroad::to_string(tm.last_search.status), end.x(), end.y(), car.clearance_m());
    if (tm.sampler_result != nullptr) {
      const auto& r = *tm.sampler_result;
      std::fprintf(stderr, " target=(%.1f,%.1f) best=%d map=%.1f dist=%.1f head=%.1f curv=%.1f lethal=%zu",
                   r.target.point.x(), r.target.point.y(), r.best.index, r.best.cost.map, r.best.cost.distance,
                   r.best.cost.heading, r.best.cost.curvature, r.lethal);
    }
    std::fprintf(stderr, "\n");
  }

 private:
  bool on_ = false;
  double period_s_ = 1.0;
  double next_s_ = 0.0;
};

/// The chosen trajectory (the tracker's reference), in the world frame.
template <typename PipelineT>
std::vector<Eigen::Vector2d> chosen_in_world(const PipelineT& p) {
  const offroad::PipelineTelemetry tm = p.telemetry();
  std::vector<Eigen::Vector2d> line;
  for (const auto& q : tm.reference) line.push_back(offroad::transform_point(tm.world_from_local, {q.x, q.y}));
  return line;
}

/// Every feasible candidate of the last sampling, over the sampler's horizon, in the world frame.
template <typename PipelineT>
void add_candidates(Figure& fig, const PipelineT& p) {
  const auto& r = *p.telemetry().sampler_result;
  for (const auto& c : r.candidates) {
    if (c.index < 0) continue;
    std::vector<Eigen::Vector2d> line;
    const double horizon = p.sampler().params().horizon_s;
    for (double s = 0.0; s <= horizon + 1e-9; s += 0.1) {
      const offroad::Pose2d q = p.sampler().pose_at(c.index, r.pose, s);
      line.push_back(offroad::transform_point(p.telemetry().world_from_local, Eigen::Vector2d(q.x, q.y)));
    }
    fig.candidates.push_back(line);
  }
}

/// After every control period: what the figure draws (the map near the vehicle every 0.5 s, the
/// chosen trajectory every second, the candidates at kCandidateMoments).
template <typename PipelineT>
void record_for_figure(Figure& fig, PipelineT& p, const offroad::sim::Scenario& scenario,
                       const offroad::sim::VehicleSimulator& car, const offroad::PipelineCommand& cmd, double t) {
  const Eigen::Vector2d at(car.state().pose.x, car.state().pose.y);
  if (cmd.planned && !fig.first_path_world_from_local && p.path().valid) {
    fig.first_path_world_from_local = p.telemetry().world_from_local;
  }
  if (t >= fig.next_paint_s && p.path().valid) {
    // The mapper belongs to the mapping thread: read it only once that thread is idle. In the
    // lockstep loop (latency 1 control period) this wait changes nothing: the next step() would
    // have waited for the same map.
    if constexpr (kThreaded<PipelineT>) p.wait_for_mapping();
    paint_cost(fig, p.mapper(), p.telemetry().world_from_local, at, kPaintRadiusM);
    fig.next_paint_s = t + 0.5;
  }
  if (cmd.sampled && p.telemetry().reference_valid && t >= fig.next_chosen_s) {
    fig.chosen.push_back(chosen_in_world(p));
    fig.next_chosen_s = t + 1.0;
  }
  const Eigen::Vector2d start(scenario.start.x, scenario.start.y);
  const double progress = (at - start).norm() / std::max(1.0, (scenario.goal_m - start).norm());
  if (cmd.sampled && p.telemetry().sampler_result != nullptr && fig.candidate_moments < kCandidateMomentCount &&
      progress >= kCandidateMoments[fig.candidate_moments]) {
    ++fig.candidate_moments;
    add_candidates(fig, p);
  }
}

/// The map around the final position, then DIR/<scenario>.png; returns its path.
template <typename PipelineT>
std::string finish_figure(Figure& fig, PipelineT& pipeline, const Args& args, const std::string& controller,
                          const offroad::sim::Scenario& scenario, const offroad::examples::ClosedLoopResult& r) {
  if constexpr (kThreaded<PipelineT>) pipeline.wait_for_mapping();
  paint_cost(fig, pipeline.mapper(), pipeline.telemetry().world_from_local,
             r.driven.empty() ? Eigen::Vector2d(scenario.start.x, scenario.start.y) : r.driven.back(), kPaintRadiusM);

  std::filesystem::create_directories(args.out_dir);
  const std::string png = (std::filesystem::path(args.out_dir) / (args.scenario + ".png")).string();
  std::vector<Eigen::Vector2d> first_path;
  for (const Eigen::Vector2d& q : pipeline.telemetry().first_path) {
    first_path.push_back(offroad::transform_point(fig.first_path_world_from_local.value_or(offroad::Pose2d{}), q));
  }
  char run[128], outcome[128];
  std::snprintf(run, sizeof run, "seed %llu, %s, %.1f m/s%s", static_cast<unsigned long long>(args.seed),
                controller.c_str(), args.speed_mps, args.threaded ? ", threaded" : "");
  std::snprintf(outcome, sizeof outcome, "%s after %.1f s, %d collision%s", r.arrived ? "arrived" : "did not arrive",
                r.time_s, r.collisions, r.collisions == 1 ? "" : "s");
  write_figure(fig, scenario, first_path, r.driven, {"offroad_demo: " + args.scenario, run, outcome}, png);
  return png;
}

/// The lines on stderr: the figure's path, the pipeline's counters and (threaded) the hand-overs.
template <typename PipelineT>
void print_counters(const PipelineT& pipeline, const std::string& png, const offroad::examples::ClosedLoopResult& r) {
  const offroad::PipelineCounters c = pipeline.telemetry().counters;
  std::fprintf(
      stderr,
      "offroad_demo: figure %s; plans=%llu (on demand %llu, budget hit %llu, kept %llu) samples=%llu (slowed %llu, "
      "infeasible %llu) tracker_fallbacks=%llu stopped_cycles=%ld max_pose_error_m=%.2f final_goal_distance_m=%.2f\n",
      png.c_str(), static_cast<unsigned long long>(c.plans), static_cast<unsigned long long>(c.replans_on_demand),
      static_cast<unsigned long long>(c.plans_budget_exhausted), static_cast<unsigned long long>(c.plans_kept),
      static_cast<unsigned long long>(c.samples), static_cast<unsigned long long>(c.samples_slowed),
      static_cast<unsigned long long>(c.samples_infeasible), static_cast<unsigned long long>(c.tracker_fallbacks),
      r.stopped_cycles, r.max_position_error_m, r.final_goal_distance_m);
  if constexpr (kThreaded<PipelineT>) {
    const auto& st = pipeline.stats();
    std::fprintf(
        stderr, "offroad_demo: threaded: scans handed over %llu (dropped %llu), snapshots used %llu (skipped %llu)\n",
        static_cast<unsigned long long>(st.scans_submitted), static_cast<unsigned long long>(st.scans_dropped),
        static_cast<unsigned long long>(st.snapshots_taken), static_cast<unsigned long long>(st.snapshots_skipped));
  }
}

/// The summary line on stdout (a contract: printed last).
void print_summary(const Args& args, const std::string& controller, const offroad::examples::ClosedLoopResult& r) {
  const double cycle_max = r.cycle_ms.empty() ? 0.0 : *std::max_element(r.cycle_ms.begin(), r.cycle_ms.end());
  using offroad::examples::percentile;
  std::printf(
      "scenario=%s controller=%s reached_goal=%d collisions=%d min_clearance_m=%.3f time_s=%.2f path_m=%.2f "
      "cycles=%ld "
      "map_ms_p50=%.3f plan_ms_p50=%.3f sample_ms_p50=%.3f control_ms_p50=%.3f cycle_ms_max=%.3f\n",
      args.scenario.c_str(), controller.c_str(), r.arrived ? 1 : 0, r.collisions, r.min_clearance_m, r.time_s, r.path_m,
      r.cycles, percentile(r.map_ms, 0.5), percentile(r.plan_ms, 0.5), percentile(r.sample_ms, 0.5),
      percentile(r.control_ms, 0.5), cycle_max);
}

// One drive with either pipeline (the same components and parameters; see --threaded).
template <typename PipelineT>
int drive(const Args& args, const std::string& controller, const offroad::sim::Scenario& scenario,
          const offroad::WarthogVlp32cPipelineParams& params) {
  PipelineT pipeline(params);
  offroad::examples::ClosedLoopOptions options;
  options.vehicle.seed = args.seed;
  options.lidar.seed = args.seed + 1000;
  options.time_limit_s = time_limit_s(args, scenario);

  Figure fig = make_figure(scenario);
  Trace trace;
  auto observe = [&](PipelineT& p, const offroad::sim::VehicleSimulator& car, const offroad::PipelineCommand& cmd,
                     double t) {
    trace.print_when_due(p, car, cmd, t);
    record_for_figure(fig, p, scenario, car, cmd, t);
  };
  const offroad::examples::ClosedLoopResult r =
      offroad::examples::run_closed_loop(scenario, pipeline, options, observe);
  const std::string png = finish_figure(fig, pipeline, args, controller, scenario, r);
  print_counters(pipeline, png, r);
  print_summary(args, controller, r);
  return r.arrived && r.collisions == 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  Args args;
  std::string problem;
  if (!parse(argc, argv, args, problem)) return usage(problem.c_str());
  offroad::WarthogVlp32cPipelineParams params = offroad::warthog_vlp32c_pipeline_params(args.speed_mps);
  try {
    if (!args.params_file.empty()) params = offroad::read_warthog_vlp32c_params(args.params_file, params);
  } catch (const offroad::Error& e) {  // one line: "offroad_demo: FILE:LINE: problem"
    std::fprintf(stderr, "offroad_demo: %s\n", e.what());
    return 2;
  }
  if (!args.controller.empty()) {
    params.pipeline.controller = args.controller == "pure_pursuit" ? offroad::PipelineController::kPurePursuit
                                                                   : offroad::PipelineController::kSampler;
  }
  const std::string controller =
      params.pipeline.controller == offroad::PipelineController::kPurePursuit ? "pure_pursuit" : "sampler";
  if (args.print_params) {
    std::fputs(offroad::warthog_vlp32c_params_text(params).c_str(), stdout);
    return 0;
  }
  try {
    offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
    sp.seed = args.seed;
    const offroad::sim::Scenario scenario = offroad::sim::make_scenario(args.scenario, sp);

    return args.threaded ? drive<offroad::WarthogVlp32cThreadedPipeline>(args, controller, scenario, params)
                         : drive<offroad::WarthogVlp32cPipeline>(args, controller, scenario, params);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_demo: %s\n", e.what());
    return 2;
  }
}
