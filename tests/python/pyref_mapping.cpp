// offroad_pyref_mapping: the C++ side of tests/python/test_mapping.py. Runs the same library calls
// as the Python test on the same files and writes what they returned (.npy, float32) or prints
// it, for the pytest to compare bit for bit:
//
//   offroad_pyref_mapping mapper POSES.npy OUTDIR DUMPS SCAN.pcd...
//       TerrainMapper<> with kitti_mapper_params(): one update per scan at pose k (rows 4k..4k+3
//       of POSES.npy), printing "stats <k> <numbers>" per update; after the updates listed in
//       DUMPS (comma-separated indices) every layer is written as OUTDIR/<k>_<layer>.npy and
//       "geometry <k> <w> <h> <res> <ogx> <ogy>" printed; then clear(), dumped as "cleared".
//   offroad_pyref_mapping rasterize POSES.npy OUTDIR INDEX SCAN.pcd
//       ScanRasterizer with rasterizer_params() into ScanLayers(rasterizer_grid()) at pose INDEX:
//       the four extracted layers and the four storage fields, and "scan <numbers>".
//   offroad_pyref_mapping body SCAN.pcd OUT.npy
//       BodyFilter with body_params(): the kept points (K, 3), and "dropped <n>".
// The parameter values below are those test_mapping.py sets: change both together.

#include <Eigen/Geometry>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad/mapping/body_filter.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"

namespace {

using offroad::GridArray;

offroad::TerrainMapperParams kitti_mapper_params() {
  offroad::TerrainMapperParams p;
  p.grid.size_cells = 400;
  p.grid.resolution_m = 0.25;
  p.grid.roi_size_cells = 300;
  p.scans = 6;
  p.rasterizer.roi_radius_m = 30.0;
  p.rasterizer.obstacle_threshold_m = 0.3f;
  p.fill.sigma_cells = 2.0;
  p.fill.radius_cells = 4;
  p.fill.min_support = 0.05;
  p.cost.slope_weight = 8.0f;
  p.cost_map.inflation.robot_radius_m = 0.8;
  p.cost_map.inflation.decay_distance_m = 0.5;
  p.rise_edge_m = 0.25f;
  p.min_push_distance_m = 1.0;
  p.max_replacements = 2;
  p.lethal_memory_radius_m = 3.0;
  return p;
}

offroad::WrappingGridParams rasterizer_grid() {
  offroad::WrappingGridParams g;
  g.size_cells = 300;
  g.resolution_m = 0.2;
  g.roi_size_cells = 250;
  return g;
}

offroad::ScanRasterizerParams rasterizer_params() {
  offroad::ScanRasterizerParams p;
  p.roi_radius_m = 22.0;
  p.obstacle_threshold_m = 0.3f;
  return p;
}

offroad::BodyFilterParams body_params() {
  offroad::BodyFilterParams p;
  p.min_m = Eigen::Vector3f(-3.0f, -2.0f, -3.0f);
  p.max_m = Eigen::Vector3f(3.0f, 2.0f, 1.0f);
  return p;
}

Eigen::Isometry3f pose_at(const GridArray<float>& poses, int k) {
  Eigen::Isometry3f t;
  t.matrix() = poses.block(4 * k, 0, 4, 4).matrix();
  return t;
}

void print_scan_stats(const offroad::ScanStats& s) {
  std::printf(" %zu %zu %zu %zu %zu %zu %zu %d", s.points_in, s.points_used, s.points_rejected, s.points_invalid,
              s.points_outside_roi, s.cells_observed, s.obstacle_cells, s.pose_valid ? 1 : 0);
}

void print_mapper_stats(const std::string& k, const offroad::TerrainMapperStats& s) {
  std::printf("stats %s", k.c_str());
  print_scan_stats(s.scan);
  std::printf(" %d %zu %zu %zu %d", s.push.accepted ? 1 : 0, s.push.cells_added, s.push.cells_outside_roi,
              s.push.cells_expired, s.replaced_newest ? 1 : 0);
  std::printf(" %ld %ld %ld %ld", s.fill.observed, s.fill.filled, s.fill.unknown, s.fill.invalid);
  std::printf(" %ld %ld %ld %ld", s.cost.inflation.obstacle_sources, s.cost.inflation.lethal_sources,
              s.cost.inflation.lethal, s.cost.lethal);
  std::printf(" %ld %ld %d %d\n", s.rise_edges, s.lethal_remembered, s.pose_valid ? 1 : 0, s.updated ? 1 : 0);
}

void dump_mapper(const offroad::TerrainMapper<>& mapper, const std::string& dir, const std::string& k) {
  const auto write = [&](const char* name, const GridArray<float>& a) {
    offroad::write_npy(dir + "/" + k + "_" + name + ".npy", a);
  };
  write("max_height_m", mapper.fused().max_height_m);
  write("min_height_m", mapper.fused().min_height_m);
  write("certainty", mapper.fused().certainty);
  write("obstacle", mapper.fused().obstacle);
  write("height_filled", mapper.height_filled());
  write("certainty_filled", mapper.certainty_filled());
  write("slope", mapper.slope());
  write("gradient_x", mapper.gradient_x());
  write("gradient_y", mapper.gradient_y());
  write("step_height", mapper.step_height());
  write("obstacle_mask", mapper.obstacle_mask().cast<float>());
  write("cost", mapper.cost());
  const offroad::GridGeometry& g = mapper.geometry();
  std::printf("geometry %s %d %d %.17g %lld %lld\n", k.c_str(), g.width, g.height, g.resolution_m,
              static_cast<long long>(g.origin_gx), static_cast<long long>(g.origin_gy));
}

int run_mapper(int argc, char** argv) {
  const GridArray<float> poses = offroad::read_npy_float32(argv[2]);
  const std::string dir = argv[3];
  std::set<int> dumps;
  for (const char* p = argv[4]; *p != '\0';) {
    char* end = nullptr;
    dumps.insert(static_cast<int>(std::strtol(p, &end, 10)));
    p = *end == ',' ? end + 1 : end;
  }
  offroad::TerrainMapper<> mapper(kitti_mapper_params());
  for (int k = 0; k + 5 < argc; ++k) {
    const offroad::PointCloudRead scan = offroad::read_pcd(argv[k + 5]);
    print_mapper_stats(std::to_string(k), mapper.update(scan.cloud.points(), pose_at(poses, k)));
    if (dumps.count(k) != 0) dump_mapper(mapper, dir, std::to_string(k));
  }
  mapper.clear();
  print_mapper_stats("cleared", mapper.stats());
  dump_mapper(mapper, dir, "cleared");
  return 0;
}

int run_rasterize(char** argv) {
  const GridArray<float> poses = offroad::read_npy_float32(argv[2]);
  const std::string dir = argv[3];
  const offroad::PointCloudRead scan = offroad::read_pcd(argv[5]);
  offroad::ScanLayers layers(rasterizer_grid());
  offroad::ScanRasterizer rasterizer(rasterizer_params());
  const offroad::ScanStats stats =
      rasterizer.rasterize(scan.cloud.points(), pose_at(poses, std::atoi(argv[4])), layers);
  const char* names[] = {"max_height", "min_height", "certainty", "obstacle"};
  const offroad::ScanLayer which[] = {offroad::ScanLayer::kMaxHeight, offroad::ScanLayer::kMinHeight,
                                      offroad::ScanLayer::kCertainty, offroad::ScanLayer::kObstacle};
  const int n = layers.size();
  GridArray<float> storage(n, n);
  for (int l = 0; l < 4; ++l) {
    GridArray<float> out;
    layers.extract(which[l], out);
    offroad::write_npy(dir + "/extract_" + names[l] + ".npy", out);
    for (int i = 0; i < n * n; ++i) {
      const offroad::ScanCell& c = layers.at_storage(i);
      const float fields[] = {c.max_height_m, c.min_height_m, c.certainty, c.obstacle};
      storage(i / n, i % n) = fields[l];
    }
    offroad::write_npy(dir + "/storage_" + names[l] + ".npy", storage);
  }
  std::printf("scan");
  print_scan_stats(stats);
  std::printf(" %zu %zu\n", layers.observed_cells().size(), layers.obstacle_cells());
  return 0;
}

int run_body(char** argv) {
  const offroad::PointCloudRead scan = offroad::read_pcd(argv[2]);
  offroad::BodyFilter filter(body_params());
  const offroad::BodyFilter::Points kept = filter.apply(scan.cloud.points());
  offroad::write_npy(argv[3], kept.data(), static_cast<std::size_t>(kept.rows()), 3);
  std::printf("dropped %zu\n", filter.dropped());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (mode == "mapper" && argc >= 6) return run_mapper(argc, argv);
  if (mode == "rasterize" && argc == 6) return run_rasterize(argv);
  if (mode == "body" && argc == 4) return run_body(argv);
  std::fprintf(stderr,
               "usage: offroad_pyref_mapping mapper POSES.npy OUTDIR DUMPS SCAN...\n"
               "       offroad_pyref_mapping rasterize POSES.npy OUTDIR INDEX SCAN\n"
               "       offroad_pyref_mapping body SCAN OUT.npy\n");
  return 2;
}
