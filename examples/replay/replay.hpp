#pragma once
// offroad_replay's parts (examples/replay/): the options, the checked input, one record per
// frame, and the functions main() chains. See replay_main.cpp for the command line.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "offroad/compose/pipeline_params.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/evaluation/driven_cells.hpp"
#include "offroad/evaluation/label_scoring.hpp"
#include "offroad/io/pose_file_reader.hpp"
#include "offroad/io/scan_sequence.hpp"
#include "offroad/mapping/body_filter.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"

namespace offroad::replay {

/// The recorded trajectory ahead of each frame that A* plans toward and that the driven-cell
/// count follows (issue 17: 30 m, or the trajectory's end).
inline constexpr double kAheadM = 30.0;

/// The recording car's own returns in KITTI's scans, in the Velodyne frame: the hood and the roof
/// edges show at the same sensor-frame places (x from -1.5 to 2.6 m, |y| up to 1.5 m, 0.5 to
/// 0.9 m below the sensor) in every scan. The default body of a sequence in the KITTI odometry
/// layout; nothing of the ground lies in it (the HDL-64E's lowest beam meets the road 3.7 m out).
inline BodyFilterParams kitti_car_body() {
  BodyFilterParams b;
  b.min_m = Eigen::Vector3f(-2.7f, -1.7f, -1.6f);
  b.max_m = Eigen::Vector3f(2.8f, 1.7f, 0.3f);
  return b;
}

struct Options {
  std::string sequence;
  std::string poses;                      ///< empty: the sequence's poses.txt, or identity poses
  std::optional<PoseFormat> pose_format;  ///< default kitti
  std::string calib;                      ///< empty: the sequence's calib.txt (kitti poses only)
  int every = 1;
  long first = 0;
  long count = -1;                         ///< -1: every scan from `first`
  std::string params;                      ///< a preset params file (docs/params.md)
  std::string labels;                      ///< a folder of .label files named as the scans
  std::string label_classes = "rellis3d";  ///< rellis3d | semantic_kitti
  /// --obstacle-classes / --ground-classes: replace the built-in list's obstacle / ground ids.
  std::optional<std::vector<std::uint16_t>> obstacle_classes;
  std::optional<std::vector<std::uint16_t>> ground_classes;
  std::optional<BodyFilterParams> body;  ///< --body; default: see kKittiCarBody
  std::string out;
};

/// Everything checked before the first scan is mapped: a bad pose file fails before any output.
struct Input {
  ScanSequence sequence;
  std::vector<Eigen::Isometry3d> lidar_to_world;  ///< one per scan of the sequence
  std::vector<Eigen::Vector2d> base_xy;           ///< the vehicle's recorded positions, one per scan
  std::vector<std::size_t> frames;                ///< the scans replayed (--first / --every / --count)
  bool identity_poses = false;                    ///< no pose file: every scan at the identity
  BodyFilterParams body;                          ///< the vehicle's own returns, dropped before mapping
  WarthogVlp32cPipelineParams params;
  std::optional<LabelClasses> classes;  ///< with --labels
  std::string labels_dir;
};

/// What one replayed frame did and measured (metrics.json's per-frame entries).
struct FrameRecord {
  std::size_t frame = 0;  ///< index of the scan in the sequence
  std::string scan;       ///< its file name
  std::size_t points = 0;
  std::size_t points_used = 0;
  std::size_t points_body = 0;  ///< dropped as the vehicle's own returns
  double map_ms = 0.0;
  double plan_ms = 0.0;
  bool planned = false;
  PipelineStatus status = PipelineStatus::kWaitingForMap;
  AStarStatus astar = AStarStatus::kNoPath;
  ArcSamplerStatus sampler = ArcSamplerStatus::kNoTarget;
  std::size_t height_cells = 0;  ///< cells of the next-scan height error this frame added
  double height_err_p50 = 0.0;   ///< over this frame's cells (NaN without any)
  double height_err_p90 = 0.0;
  DrivenCells driven;
  std::optional<LabelCounts> labels;
};

/// The whole run: the frames and the sums metrics.json and the summary line report.
struct RunRecord {
  std::vector<FrameRecord> frames;
  std::size_t points = 0;
  std::size_t ring = 0;  ///< scans fused in the final map
  double roi_m = 0.0;
  double height_err_p50 = 0.0;  ///< over every cell of the run
  double height_err_p90 = 0.0;
  std::size_t height_cells = 0;
  DrivenCells driven;
  std::optional<LabelCounts> labels;
};

/// What one frame's figure shows (world coordinates of the map's frame).
struct FrameView {
  const GridArray<float>* cost = nullptr;    ///< the cost map after the frame
  const GridArray<float>* height = nullptr;  ///< the filled height (NaN: unknown)
  GridGeometry geometry;
  double window_m = 30.0;                                ///< the figure shows this far around the vehicle
  float obstacle_cost = 100.0f;                          ///< the top of the cost colour range
  std::vector<Eigen::Vector2d> ahead;                    ///< the recorded trajectory ahead
  std::vector<Eigen::Vector2d> path;                     ///< A*'s path (empty: none)
  std::vector<Eigen::Vector2d> chosen;                   ///< the sampler's trajectory (empty: none)
  std::vector<std::vector<Eigen::Vector2d>> candidates;  ///< the other kept trajectories
  Eigen::Vector2d base = Eigen::Vector2d::Zero();
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  std::vector<std::string> caption;  ///< lines under the title
};

/// The drive's overview: the newest cost of every cell any frame's map covered, on a grid over the
/// whole recorded trajectory, with the trajectory and the driven cells found lethal.
class Overview {
 public:
  Overview(const std::vector<Eigen::Vector2d>& trajectory, double resolution_m, double margin_m);
  /// Copies the cells of `costs` (the frame's cost map) within `radius_m` of `centre` whose `height` is known.
  void add(const GridArray<float>& costs, const GridArray<float>& height, const GridGeometry& geometry,
           const Eigen::Vector2d& centre, double radius_m);
  /// Marks a driven cell the frame's cost map called lethal (world centre of the cell).
  void add_driven_lethal(const Eigen::Vector2d& xy) { driven_lethal_.push_back(xy); }
  void write(const std::string& path, float obstacle_cost, const std::vector<std::string>& caption) const;

 private:
  std::vector<Eigen::Vector2d> trajectory_;
  std::vector<Eigen::Vector2d> driven_lethal_;
  GridGeometry geometry_;
  GridArray<float> cost_;
};

/// The .label file of `scan` in `labels_dir`: the scan's name with the extension .label.
inline std::string label_file_of(const std::string& labels_dir, const std::string& scan) {
  return (std::filesystem::path(labels_dir) / (std::filesystem::path(scan).stem().string() + ".label")).string();
}

// replay_main.cpp / replay_input.cpp
[[noreturn]] void fail(const std::string& message);
Options parse_options(int argc, char** argv);
Input load_input(const Options& options);

// replay_figures.cpp
void write_frame_figure(const FrameView& view, const std::string& path);

// replay_run.cpp: replays every selected frame, writing its figure into `out_dir`/frames/, then
// the final layers (.npy) and the overview into `out_dir`. Throws offroad::Error on a bad scan.
RunRecord run_replay(const Input& input, const std::string& out_dir, bool progress);

// replay_main.cpp
void write_metrics_json(const RunRecord& run, const Input& input, const std::string& path);

}  // namespace offroad::replay
