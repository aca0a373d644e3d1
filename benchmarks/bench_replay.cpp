// Replay/kitti00_frame: one real frame of the KITTI 00 sequence (about 124 k points, HDL-64E)
// through the Warthog preset on its recorded pose, as offroad_replay runs it: the scan into the
// map (rasterize, ring, fuse, fill, gradient, cost + inflation), then A* to the trajectory's end
// and the sampler toward the path. The files are read into memory before the timing; frames run
// in order and the map is cleared (outside the timing) when the sequence starts again, so every
// lap is the same work. Goal (issue 17): median <= 1.5 x Pipeline/cycle of the same run.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "offroad/io/pose_file_reader.hpp"
#include "offroad/io/scan_sequence.hpp"
#include "offroad/presets/warthog_vlp32c/open_loop_pipeline.hpp"

namespace {

std::filesystem::path replay_data_dir() {
  if (const char* env = std::getenv("OFFROAD_DATA_DIR"); env != nullptr && *env != '\0') return env;
  return OFFROAD_DATA_DIR_DEFAULT;
}

void BM_ReplayKittiFrame(benchmark::State& state) {
  const std::filesystem::path dir = replay_data_dir() / "sequences" / "kitti00_000000-000015";
  if (replay_data_dir().empty() || !std::filesystem::exists(dir / "poses.txt")) {
    state.SkipWithError("shared data sequences/kitti00_000000-000015 not found");
    return;
  }
  const offroad::ScanSequence sequence = offroad::list_scan_sequence(dir.string());
  const Eigen::Isometry3d tr = offroad::read_kitti_calib_tr(*sequence.calib);
  const offroad::PoseTrack poses = offroad::read_pose_file(*sequence.poses, offroad::PoseFormat::kKitti, tr);
  std::vector<offroad::PointCloudRead> scans;
  for (const std::string& path : sequence.scans) scans.push_back(offroad::read_scan(path, sequence.format));

  offroad::WarthogVlp32cOpenLoopPipeline pipeline;
  const Eigen::Isometry3d& base_from_sensor = pipeline.params().base_from_sensor;
  const Eigen::Vector2d goal = (poses.lidar_to_world.back() * base_from_sensor.inverse()).translation().head<2>();
  std::size_t k = 0;
  std::size_t points = 0;
  for (auto _ : state) {
    if (k == scans.size()) {
      state.PauseTiming();
      pipeline.clear();
      k = 0;
      state.ResumeTiming();
    }
    const Eigen::Isometry3d& pose = poses.lidar_to_world[k];
    pipeline.add_scan(scans[k].cloud.points(), pose);
    const offroad::PipelineCommand cmd = pipeline.step(0.1 * static_cast<double>(k), pipeline.base_pose(pose), goal);
    benchmark::DoNotOptimize(cmd);
    points += scans[k].cloud.size();
    ++k;
  }
  state.counters["points_per_frame"] =
      benchmark::Counter(static_cast<double>(points) / static_cast<double>(state.iterations()));
}

}  // namespace

BENCHMARK(BM_ReplayKittiFrame)->Name("Replay/kitti00_frame")->Unit(benchmark::kMillisecond);
