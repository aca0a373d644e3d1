// offroad_replay: a recorded lidar drive through the Warthog preset, open loop, and the map
// scored against what really happened (docs/real_data.md).
//
//   offroad_replay SEQUENCE_DIR [--poses FILE] [--pose-format kitti|matrix|tum] [--calib FILE]
//                  [--every K] [--first I] [--count M] [--params FILE] [--labels DIR]
//                  [--label-classes rellis3d|semantic_kitti] [--body x0,y0,z0,x1,y1,z1|none] [--out DIR]
//                  [--obstacle-classes N,N,...] [--ground-classes N,N,...]  (replace the built-in list's ids)
//
// SEQUENCE_DIR: the KITTI odometry layout (velodyne/, poses.txt, calib.txt), a folder of .bin or
// .pcd scans, or one scan file. Each scan is mapped at its recorded 3D pose (no poses: the
// identity), after the points inside --body (the vehicle's own returns: a box in the sensor frame;
// default for the KITTI odometry layout: the recording car, kitti_car_body()) are dropped; A* plans from the recorded
// pose to the trajectory's pose 30 m ahead (or its end) and the sampler picks a trajectory toward it, as in the closed
// loop. Written into DIR:
//   frames/frame_NNNNNN.png   cost map, recorded trajectory ahead, A* path, chosen and candidate
//                             trajectories, legend and scale (NNNNNN: the scan's index)
//   overview.png              the whole drive
//   LAYER.npy                 the final map's layers, as offroad_scan2map names them
//   metrics.json              every measurement per frame and summed (evaluation/)
// Everything is written into DIR/.offroad_replay.partial and moved into place only at the end:
// an error leaves DIR as it was. With --labels, the line before the last is
//   labels: cells_obstacle= cells_free= lethal_recall= lethal_precision= obstacle_recall= obstacle_precision=
// and the last line printed is
//   frames= points= ring= roi_m= map_ms_p50= map_ms_max= plan_ms_p50= height_err_p50= height_err_p90=
//   driven_lethal= driven_cells=
// Exit status: 0 success, 2 bad arguments or bad input (one line naming the file and line).

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/evaluation/height_error.hpp"
#include "replay/replay.hpp"

namespace offroad::replay {
namespace {

namespace fs = std::filesystem;

/// A number as JSON: NaN (no sample) as null; 6 significant digits so that two runs agree.
std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", v);
  return text;
}

/// "text" when `present`, else null (a stage that did not run).
std::string quoted_if(bool present, const char* text) { return present ? "\"" + std::string(text) + "\"" : "null"; }

std::string json_labels(const LabelCounts& c) {
  std::ostringstream o;
  o << "{\"cells_obstacle\": " << c.cells_obstacle << ", \"cells_free\": " << c.cells_free
    << ", \"lethal_true\": " << c.lethal_true << ", \"lethal_false\": " << c.lethal_false
    << ", \"obstacle_true\": " << c.obstacle_true << ", \"obstacle_false\": " << c.obstacle_false
    << ", \"lethal_recall\": " << json_number(c.lethal_recall())
    << ", \"lethal_precision\": " << json_number(c.lethal_precision())
    << ", \"obstacle_recall\": " << json_number(c.obstacle_recall())
    << ", \"obstacle_precision\": " << json_number(c.obstacle_precision()) << "}";
  return o.str();
}

std::string json_frame(const FrameRecord& f) {
  std::ostringstream o;
  o << "    {\"frame\": " << f.frame << ", \"scan\": \"" << f.scan << "\", \"points\": " << f.points
    << ", \"points_body\": " << f.points_body << ", \"points_used\": " << f.points_used
    << ", \"map_ms\": " << json_number(f.map_ms) << ", \"plan_ms\": " << json_number(f.plan_ms)
    << ", \"planned\": " << (f.planned ? "true" : "false") << ", \"status\": \"" << to_string(f.status)
    << "\", \"astar\": " << quoted_if(f.planned, to_string(f.astar))
    << ", \"sampler\": " << quoted_if(f.planned, to_string(f.sampler)) << ", \"height_err_cells\": " << f.height_cells
    << ", \"height_err_p50\": " << json_number(f.height_err_p50)
    << ", \"height_err_p90\": " << json_number(f.height_err_p90) << ", \"driven_cells\": " << f.driven.cells
    << ", \"driven_lethal\": " << f.driven.lethal;
  if (f.labels) o << ", \"labels\": " << json_labels(*f.labels);
  o << "}";
  return o.str();
}

struct Timings {
  double map_p50 = 0.0, map_max = 0.0, plan_p50 = 0.0;
};

Timings timings_of(const RunRecord& run) {
  std::vector<double> map, plan;
  for (const FrameRecord& f : run.frames) {
    map.push_back(f.map_ms);
    if (f.planned) plan.push_back(f.plan_ms);
  }
  Timings t;
  t.map_p50 = percentile(map, 50.0);
  t.map_max = map.empty() ? 0.0 : *std::max_element(map.begin(), map.end());
  t.plan_p50 = percentile(plan, 50.0);
  return t;
}

/// The output folder's staging area: files are written there and moved into DIR only when all
/// of them are complete, so that an error leaves DIR as it was.
class Staging {
 public:
  explicit Staging(const std::string& out) : out_(out), dir_(fs::path(out) / ".offroad_replay.partial") {
    std::error_code ec;
    created_out_ = !fs::exists(out_, ec);
    fs::create_directories(out_, ec);
    if (ec) fail(out + ": cannot create the output folder: " + ec.message());
    fs::remove_all(dir_, ec);
    fs::create_directories(dir_, ec);
    if (ec) fail(dir_.string() + ": cannot create the staging folder: " + ec.message());
  }
  std::string dir() const { return dir_.string(); }
  /// Replaces DIR's entries of the same names with the staged ones.
  void commit() {
    for (const fs::directory_entry& e : fs::directory_iterator(dir_)) {
      const fs::path target = out_ / e.path().filename();
      fs::remove_all(target);
      fs::rename(e.path(), target);
    }
    fs::remove_all(dir_);
  }
  /// Removes the staged files (and DIR itself when this run created it), then fails.
  [[noreturn]] void abandon(const std::string& message) {
    std::error_code ec;
    fs::remove_all(dir_, ec);
    if (created_out_) fs::remove(out_, ec);  // only an empty folder is removed
    fail(message);
  }

 private:
  fs::path out_;
  fs::path dir_;
  bool created_out_ = false;
};

void print_summary(const RunRecord& run) {
  const Timings t = timings_of(run);
  if (run.labels) {
    const LabelCounts& c = *run.labels;
    std::printf(
        "labels: cells_obstacle=%ld cells_free=%ld lethal_recall=%.4f lethal_precision=%.4f obstacle_recall=%.4f "
        "obstacle_precision=%.4f\n",
        c.cells_obstacle, c.cells_free, c.lethal_recall(), c.lethal_precision(), c.obstacle_recall(),
        c.obstacle_precision());
  }
  std::printf(
      "frames=%zu points=%zu ring=%zu roi_m=%.1f map_ms_p50=%.3f map_ms_max=%.3f plan_ms_p50=%.3f "
      "height_err_p50=%.4f height_err_p90=%.4f driven_lethal=%ld driven_cells=%ld\n",
      run.frames.size(), run.points, run.ring, run.roi_m, t.map_p50, t.map_max, t.plan_p50, run.height_err_p50,
      run.height_err_p90, run.driven.lethal, run.driven.cells);
}

}  // namespace

void write_metrics_json(const RunRecord& run, const Input& input, const std::string& path) {
  const Timings t = timings_of(run);
  std::ostringstream o;
  o << "{\n  \"sequence\": \"" << input.sequence.folder << "\",\n  \"format\": \"" << to_string(input.sequence.format)
    << "\",\n  \"identity_poses\": " << (input.identity_poses ? "true" : "false")
    << ",\n  \"summary\": {\"frames\": " << run.frames.size() << ", \"points\": " << run.points
    << ", \"ring\": " << run.ring << ", \"roi_m\": " << json_number(run.roi_m)
    << ", \"map_ms_p50\": " << json_number(t.map_p50) << ", \"map_ms_max\": " << json_number(t.map_max)
    << ", \"plan_ms_p50\": " << json_number(t.plan_p50) << ", \"height_err_cells\": " << run.height_cells
    << ", \"height_err_p50\": " << json_number(run.height_err_p50)
    << ", \"height_err_p90\": " << json_number(run.height_err_p90) << ", \"driven_cells\": " << run.driven.cells
    << ", \"driven_lethal\": " << run.driven.lethal;
  if (run.labels) o << ", \"labels\": " << json_labels(*run.labels);
  o << "},\n  \"frames\": [\n";
  for (std::size_t k = 0; k < run.frames.size(); ++k)
    o << json_frame(run.frames[k]) << (k + 1 < run.frames.size() ? ",\n" : "\n");
  o << "  ]\n}\n";
  std::ofstream file(path, std::ios::binary);
  file << o.str();
  if (!file) throw Error(path + ": cannot write");
}

}  // namespace offroad::replay

int main(int argc, char** argv) {
  using namespace offroad::replay;
  const Options options = parse_options(argc, argv);
  const Input input = load_input(options);
  Staging staging(options.out);
  RunRecord run;
  try {
    run = run_replay(input, staging.dir(), isatty(fileno(stderr)) != 0);
    write_metrics_json(run, input, (std::filesystem::path(staging.dir()) / "metrics.json").string());
    staging.commit();
  } catch (const offroad::Error& e) {
    staging.abandon(e.what());
  } catch (const std::exception& e) {
    staging.abandon(std::string("output: ") + e.what());
  }
  print_summary(run);
  return 0;
}
