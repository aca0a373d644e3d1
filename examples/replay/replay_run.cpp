// offroad_replay: every selected frame through the Warthog preset on its recorded pose, measured
// (evaluation/) and drawn. The recorded poses drive: the pipeline's commands are never applied.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/evaluation/height_error.hpp"
#include "offroad/io/label_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"
#include "offroad/presets/warthog_vlp32c/open_loop_pipeline.hpp"
#include "replay/replay.hpp"

namespace offroad::replay {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

/// The recording's clock: KITTI and RELLIS-3D scan at 10 Hz. Only the follower's sampling rate
/// (30 Hz, so it samples at every frame) and the plans' time stamps read it.
constexpr double kScanPeriodS = 0.1;

double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

std::vector<double> as_doubles(const std::vector<float>& values, std::size_t from) {
  return std::vector<double>(values.begin() + static_cast<std::ptrdiff_t>(from), values.end());
}

/// The trajectory the sampler would follow from `pose`, as points.
std::vector<Eigen::Vector2d> trajectory_points(const ArcSegmentSampler& sampler, int index, const Pose2d& pose) {
  std::vector<TimedPose> timed;
  sampler.sample(index, pose, 0.1, timed);
  std::vector<Eigen::Vector2d> points;
  for (const TimedPose& tp : timed) points.emplace_back(tp.pose.x, tp.pose.y);
  return points;
}

/// The replay of one sequence: the pipeline, the measurements and the figures, frame by frame.
class FrameLoop {
 public:
  FrameLoop(const Input& input, const std::string& out_dir)
      : in_(input),
        out_dir_(out_dir),
        pipeline_(input.params),
        rasterizer_(input.params.mapper.rasterizer),
        scan_layers_(input.params.mapper.grid),
        body_(input.body),
        overview_(input.base_xy, std::max(input.params.mapper.grid.resolution_m, 0.2), roi_m()) {
    if (in_.classes) scorer_.emplace(LabelScoringParams(), *in_.classes);
    fs::create_directories(fs::path(out_dir_) / "frames");
  }

  RunRecord run(bool progress) {
    RunRecord run;
    for (std::size_t j = 0; j < in_.frames.size(); ++j) {
      run.frames.push_back(replay_frame(in_.frames[j], j));
      if (progress) {
        std::fprintf(stderr, "\roffroad_replay: frame %zu/%zu (%s)", j + 1, in_.frames.size(),
                     run.frames.back().scan.c_str());
      }
    }
    if (progress) std::fprintf(stderr, "\n");
    summarise(run);
    write_layers();
    overview_.write(
        (fs::path(out_dir_) / "overview.png").string(), obstacle_cost(),
        {"drive: " + std::to_string(run.frames.size()) + " frames", fs::path(in_.sequence.folder).filename().string()});
    return run;
  }

 private:
  double roi_m() const { return in_.params.mapper.rasterizer.roi_radius_m; }
  float obstacle_cost() const { return in_.params.mapper.cost.obstacle_cost; }

  FrameRecord replay_frame(std::size_t i, std::size_t j) {
    FrameRecord r;
    r.frame = i;
    r.scan = fs::path(in_.sequence.scans[i]).filename().string();
    const PointCloudRead scan = read_scan(in_.sequence.scans[i], in_.sequence.format);
    r.points = scan.cloud.size();
    const BodyFilter::Points points = body_.apply(scan.cloud.points());
    r.points_body = body_.dropped();
    const Eigen::Isometry3d& world_from_sensor = in_.lidar_to_world[i];
    measure_height_error(points, world_from_sensor, j, r);

    const auto t0 = Clock::now();
    pipeline_.add_scan(points, world_from_sensor);
    r.map_ms = ms_since(t0);
    r.points_used = pipeline_.mapper().stats().scan.points_used;

    trajectory_ahead(in_.base_xy, i, kAheadM, ahead_);
    const Pose2d base = pipeline_.base_pose(world_from_sensor);
    const auto t1 = Clock::now();
    const PipelineCommand cmd = pipeline_.step(static_cast<double>(i) * kScanPeriodS, base, ahead_.back());
    r.plan_ms = ms_since(t1);
    r.planned = cmd.planned;
    r.status = cmd.status;
    if (cmd.planned) r.astar = pipeline_.telemetry().last_search.status;
    if (const ArcSamplerResult* s = pipeline_.telemetry().sampler_result; s != nullptr && cmd.planned) {
      r.sampler = s->status;
    }

    const CostView costs = pipeline_.mapper().cost_view();
    std::vector<Eigen::Vector2i> cells;
    r.driven = count_driven_cells(costs, ahead_, &cells);
    for (const Eigen::Vector2i& c : cells) {
      if (is_lethal(costs(c.x(), c.y()))) overview_.add_driven_lethal(costs.geometry().cell_center(c.x(), c.y()));
    }
    if (scorer_) score_labels(scan, world_from_sensor, i, r);
    overview_.add(pipeline_.mapper().cost(), pipeline_.mapper().height_filled(), costs.geometry(),
                  world_from_sensor.translation().head<2>(), roi_m());
    draw(r, base);
    return r;
  }

  /// Scan k >= 1 against the fused map of the scans before it (evaluation/height_error.hpp).
  void measure_height_error(const BodyFilter::Points& points, const Eigen::Isometry3d& world_from_sensor, std::size_t j,
                            FrameRecord& r) {
    r.height_err_p50 = r.height_err_p90 = std::numeric_limits<double>::quiet_NaN();
    if (j == 0) return;
    rasterizer_.rasterize(points, world_from_sensor.cast<float>(), scan_layers_);
    const std::size_t before = height_.count();
    r.height_cells =
        height_.add(scan_layers_, pipeline_.mapper().fused(), world_from_sensor.translation().head<2>(), roi_m());
    if (r.height_cells == 0) return;
    r.height_err_p50 = percentile(as_doubles(height_.errors(), before), 50.0);
    r.height_err_p90 = percentile(as_doubles(height_.errors(), before), 90.0);
  }

  void score_labels(const PointCloudRead& scan, const Eigen::Isometry3d& world_from_sensor, std::size_t i,
                    FrameRecord& r) {
    const std::vector<std::uint16_t> classes =
        read_semantic_labels(label_file_of(in_.labels_dir, in_.sequence.scans[i]), scan);
    const auto& mapper = pipeline_.mapper();
    const CostView costs = mapper.cost_view();
    r.labels = scorer_->score(scan.cloud.points(), classes, world_from_sensor.cast<float>(), costs,
                              GridView<const std::uint8_t>(mapper.obstacle_mask(), costs.geometry()),
                              world_from_sensor.translation().head<2>());
  }

  void draw(const FrameRecord& r, const Pose2d& base) {
    FrameView v;
    v.cost = &pipeline_.mapper().cost();
    v.height = &pipeline_.mapper().height_filled();
    v.window_m = roi_m() + 5.0;
    v.geometry = pipeline_.mapper().cost_view().geometry();
    v.obstacle_cost = obstacle_cost();
    v.ahead = ahead_;
    v.base = Eigen::Vector2d(base.x, base.y);
    v.goal = ahead_.back();
    if (r.planned && pipeline_.path().valid) v.path = pipeline_.path().result.points;
    const ArcSamplerResult* s = pipeline_.telemetry().sampler_result;
    if (r.planned && s != nullptr && s->best.index >= 0) {
      v.chosen = trajectory_points(pipeline_.sampler(), s->best.index, base);
      for (const ArcCandidate& c : s->candidates) {
        if (c.index != s->best.index) v.candidates.push_back(trajectory_points(pipeline_.sampler(), c.index, base));
      }
    }
    char line[160];
    std::snprintf(line, sizeof line, "frame %zu  %s", r.frame, r.scan.c_str());
    v.caption.emplace_back(line);
    if (r.planned) {
      std::snprintf(line, sizeof line, "plan: %s  A*: %s  sampler: %s", to_string(r.status), to_string(r.astar),
                    to_string(r.sampler));
    } else {
      std::snprintf(line, sizeof line, "plan: %s (A* and sampler not run)", to_string(r.status));
    }
    v.caption.emplace_back(line);
    std::snprintf(line, sizeof line, "driven cells %ld, lethal %ld", r.driven.cells, r.driven.lethal);
    v.caption.emplace_back(line);
    char name[64];
    std::snprintf(name, sizeof name, "frame_%06zu.png", r.frame);
    write_frame_figure(v, (fs::path(out_dir_) / "frames" / name).string());
  }

  void summarise(RunRecord& run) const {
    for (const FrameRecord& f : run.frames) {
      run.points += f.points;
      run.driven += f.driven;
      if (f.labels) {
        if (!run.labels) run.labels = LabelCounts();
        *run.labels += *f.labels;
      }
    }
    run.ring = static_cast<std::size_t>(pipeline_.mapper().ring().scans_held());
    run.roi_m = roi_m();
    run.height_cells = height_.count();
    run.height_err_p50 = height_.percentile(50.0);
    run.height_err_p90 = height_.percentile(90.0);
  }

  /// The final map's layers, named and laid out as offroad_scan2map writes them.
  void write_layers() const {
    const auto& m = pipeline_.mapper();
    const fs::path dir(out_dir_);
    write_npy((dir / "max_height.npy").string(), m.fused().max_height_m);
    write_npy((dir / "min_height.npy").string(), m.fused().min_height_m);
    write_npy((dir / "certainty.npy").string(), m.fused().certainty);
    write_npy((dir / "obstacle.npy").string(), m.fused().obstacle);
    write_npy((dir / "height_filled.npy").string(), m.height_filled());
    write_npy((dir / "certainty_filled.npy").string(), m.certainty_filled());
    write_npy((dir / "gradient.npy").string(), m.slope());
    write_npy((dir / "cost.npy").string(), m.cost());
  }

  const Input& in_;
  std::string out_dir_;
  WarthogVlp32cOpenLoopPipeline pipeline_;
  ScanRasterizer rasterizer_;
  ScanLayers scan_layers_;
  BodyFilter body_;
  NextScanHeightError height_;
  std::optional<LabelScorer> scorer_;
  std::vector<Eigen::Vector2d> ahead_;
  Overview overview_;
};

}  // namespace

RunRecord run_replay(const Input& input, const std::string& out_dir, bool progress) {
  FrameLoop loop(input, out_dir);
  return loop.run(progress);
}

}  // namespace offroad::replay
