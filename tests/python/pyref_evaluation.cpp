// offroad_pyref_evaluation: the C++ side of tests/python/test_evaluation.py. Each command runs
// the library's evaluation and reader calls on the inputs named on the command line and prints
// the results (doubles as C99 hex floats, "%a", so Python reads them back bit for bit) or writes
// them as .npy / raw little-endian files into an output folder.
//
//   height SEQ OUT             KITTI-layout sequence through a TerrainMapper: per scan k >= 1 the
//                              scan's and the fused max-height layers (.npy) and
//                              NextScanHeightError::add; per scan the cost map, obstacle mask and
//                              count_driven_cells along trajectory_ahead(30 m)
//   labels BIN LABEL CLASSES MIN_H MAX_H GROUND_R RADIUS MIN_PTS OUT T00 .. T33
//                              a scan and its labels mapped at pose T and scored by LabelScorer
//   poses FILE FORMAT [CALIB]  read_pose_file (kitti with CALIB's Tr)
//   sequence PATH              list_scan_sequence
//   natural FILE               the lines of FILE sorted by natural_less
//   driven COST W H RES GX GY POLY K P     count_driven_cells on K polylines of P points (raw f64)
//   ahead POS M AHEAD_M        trajectory_ahead for every k of M positions (raw f64)
//   percentile VALUES N P...   percentile of N raw f64 values

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/error.hpp"
#include "offroad/evaluation/driven_cells.hpp"
#include "offroad/evaluation/height_error.hpp"
#include "offroad/evaluation/label_scoring.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/label_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/io/pose_file_reader.hpp"
#include "offroad/io/scan_sequence.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"

namespace {

using offroad::GridArray;
using offroad::GridGeometry;

/// .npy of a 2-D grid of bytes or uint16: the float32 header with its 3-character dtype replaced.
template <typename T>
void write_npy_as(const std::string& path, const T* data, std::size_t rows, std::size_t cols, const char* descr) {
  std::string header = offroad::npy_header_float32(rows, cols);
  header.replace(header.find("<f4"), 3, descr);
  std::ofstream out(path, std::ios::binary);
  out.write(header.data(), static_cast<std::streamsize>(header.size()));
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(rows * cols * sizeof(T)));
  if (!out) throw offroad::Error(path + ": cannot write");
}

template <typename T>
std::vector<T> read_raw(const std::string& path, std::size_t count) {
  const std::vector<unsigned char> bytes = offroad::detail::read_file_bytes(path);
  if (bytes.size() != count * sizeof(T)) throw offroad::Error(path + ": unexpected size");
  std::vector<T> values(count);
  std::memcpy(values.data(), bytes.data(), bytes.size());
  return values;
}

std::vector<Eigen::Vector2d> raw_xy(const std::vector<double>& values, std::size_t first, std::size_t count) {
  std::vector<Eigen::Vector2d> points;
  for (std::size_t i = 0; i < count; ++i) points.emplace_back(values[2 * (first + i)], values[2 * (first + i) + 1]);
  return points;
}

void print_geometry(const char* tag, const GridGeometry& g) {
  std::printf("%s %d %d %a %lld %lld\n", tag, g.width, g.height, g.resolution_m, static_cast<long long>(g.origin_gx),
              static_cast<long long>(g.origin_gy));
}

void print_driven(const offroad::CostView& costs, const std::vector<Eigen::Vector2d>& polyline) {
  std::vector<Eigen::Vector2i> cells;
  const offroad::DrivenCells d = offroad::count_driven_cells(costs, polyline, &cells);
  std::printf("driven %ld %ld", d.cells, d.lethal);
  for (const Eigen::Vector2i& c : cells) std::printf(" %d %d", c.x(), c.y());
  std::printf("\n");
}

/// Scan k >= 1 against the fused map before it, as offroad_replay measures it, with both layers
/// written for the Python side.
void height_frame(std::size_t k, const offroad::PointCloudRead& scan, const Eigen::Isometry3d& pose,
                  const offroad::TerrainMapper<>& mapper, offroad::ScanRasterizer& rasterizer,
                  offroad::ScanLayers& layers, offroad::NextScanHeightError& height, const std::string& out) {
  rasterizer.rasterize(scan.cloud.points(), pose.cast<float>(), layers);
  GridArray<float> scan_max;
  const GridGeometry sg = layers.extract(offroad::ScanLayer::kMaxHeight, scan_max);
  offroad::write_npy(out + "/scan_" + std::to_string(k) + ".npy", scan_max);
  offroad::write_npy(out + "/fused_" + std::to_string(k) + ".npy", mapper.fused().max_height_m);
  const Eigen::Vector2d xy = pose.translation().head<2>();
  const std::size_t before = height.count();
  const double radius = mapper.params().rasterizer.roi_radius_m;
  const std::size_t added = height.add(layers, mapper.fused(), xy, radius);
  const std::vector<double> mine(height.errors().begin() + static_cast<std::ptrdiff_t>(before), height.errors().end());
  std::printf("frame %zu %zu %a %a %a %a %a\n", k, added, xy.x(), xy.y(), radius, offroad::percentile(mine, 50.0),
              offroad::percentile(mine, 90.0));
  print_geometry("scan_geometry", sg);
  print_geometry("fused_geometry", mapper.fused().geometry);
}

int run_height(const std::string& sequence_dir, const std::string& out) {
  const offroad::ScanSequence seq = offroad::list_scan_sequence(sequence_dir);
  const Eigen::Isometry3d tr = offroad::read_kitti_calib_tr(seq.calib.value());
  const offroad::PoseTrack track = offroad::read_pose_file(seq.poses.value(), offroad::PoseFormat::kKitti, tr);
  offroad::TerrainMapper<> mapper;
  offroad::ScanRasterizer rasterizer(mapper.params().rasterizer);
  offroad::ScanLayers layers(mapper.params().grid);
  offroad::NextScanHeightError height;
  std::vector<Eigen::Vector2d> base_xy;
  for (const Eigen::Isometry3d& p : track.lidar_to_world) base_xy.emplace_back(p.translation().head<2>());
  std::vector<Eigen::Vector2d> ahead;
  for (std::size_t k = 0; k < seq.scans.size(); ++k) {
    const offroad::PointCloudRead scan = offroad::read_scan(seq.scans[k], seq.format);
    const Eigen::Isometry3d& pose = track.lidar_to_world[k];
    if (k >= 1) height_frame(k, scan, pose, mapper, rasterizer, layers, height, out);
    mapper.update(scan.cloud.points(), pose.cast<float>());
    const std::string tag = std::to_string(k);
    offroad::write_npy(out + "/cost_" + tag + ".npy", mapper.cost());
    const GridArray<std::uint8_t>& mask = mapper.obstacle_mask();
    write_npy_as(out + "/obstacle_" + tag + ".npy", mask.data(), static_cast<std::size_t>(mask.rows()),
                 static_cast<std::size_t>(mask.cols()), "|u1");
    print_geometry("map_geometry", mapper.geometry());
    offroad::trajectory_ahead(base_xy, k, 30.0, ahead);
    print_driven(mapper.cost_view(), ahead);
  }
  std::printf("total %zu", height.count());
  for (const double p : {0.0, 10.0, 50.0, 90.0, 99.0, 100.0}) std::printf(" %a", height.percentile(p));
  std::printf("\n");
  std::ofstream(out + "/errors.f32", std::ios::binary)
      .write(reinterpret_cast<const char*>(height.errors().data()),
             static_cast<std::streamsize>(height.errors().size() * sizeof(float)));
  return 0;
}

void print_counts(const offroad::LabelCounts& c) {
  std::printf("counts %ld %ld %ld %ld %ld %ld %ld %a %a %a %a\n", c.cells_obstacle, c.cells_free, c.lethal_true,
              c.lethal_false, c.obstacle_true, c.obstacle_false, c.cells_no_ground, c.lethal_recall(),
              c.lethal_precision(), c.obstacle_recall(), c.obstacle_precision());
}

int run_labels(char** argv) {
  const offroad::PointCloudRead scan = offroad::read_kitti_scan(argv[0]);
  const std::vector<std::uint16_t> labels = offroad::read_semantic_labels(argv[1], scan);
  const std::string classes_name = argv[2];
  offroad::LabelScoringParams params;
  params.min_height_m = std::strtod(argv[3], nullptr);
  params.max_height_m = std::strtod(argv[4], nullptr);
  params.ground_radius_m = std::strtod(argv[5], nullptr);
  params.radius_m = std::strtod(argv[6], nullptr);
  params.min_obstacle_points = std::atoi(argv[7]);
  const std::string out = argv[8];
  Eigen::Isometry3d pose;
  for (int i = 0; i < 16; ++i) pose.matrix()(i / 4, i % 4) = std::strtod(argv[9 + i], nullptr);

  offroad::TerrainMapper<> mapper;
  mapper.update(scan.cloud.points(), pose.cast<float>());
  offroad::write_npy(out + "/points.npy", scan.cloud.points());
  write_npy_as(out + "/labels.npy", labels.data(), 1, labels.size(), "<u2");
  offroad::write_npy(out + "/cost.npy", mapper.cost());
  const GridArray<std::uint8_t>& mask = mapper.obstacle_mask();
  write_npy_as(out + "/obstacle.npy", mask.data(), static_cast<std::size_t>(mask.rows()),
               static_cast<std::size_t>(mask.cols()), "|u1");
  print_geometry("map_geometry", mapper.geometry());
  std::printf("records %zu dropped %zu\n", scan.stats.records, scan.stats.dropped_records.size());

  offroad::LabelScorer scorer(
      params, classes_name == "rellis3d" ? offroad::LabelClasses::rellis3d() : offroad::LabelClasses::semantic_kitti());
  const offroad::CostView costs = mapper.cost_view();
  print_counts(scorer.score(scan.cloud.points(), labels, pose.cast<float>(), costs,
                            offroad::GridView<const std::uint8_t>(mask, costs.geometry()),
                            pose.translation().head<2>()));
  return 0;
}

int run_poses(int argc, char** argv) {
  const auto format = offroad::parse_pose_format(argv[1]);
  if (!format) throw offroad::Error(std::string("unknown pose format ") + argv[1]);
  const Eigen::Isometry3d tr = argc > 2 ? offroad::read_kitti_calib_tr(argv[2]) : Eigen::Isometry3d::Identity();
  const offroad::PoseTrack track = offroad::read_pose_file(argv[0], *format, tr);
  std::printf("poses %zu stamps %zu\n", track.lidar_to_world.size(), track.stamps_s.size());
  for (const Eigen::Isometry3d& t : track.lidar_to_world) {
    for (int i = 0; i < 16; ++i) std::printf("%s%a", i ? " " : "", t.matrix()(i / 4, i % 4));
    std::printf("\n");
  }
  for (const double s : track.stamps_s) std::printf("%a\n", s);
  if (argc > 2) {
    for (int i = 0; i < 16; ++i) std::printf("%s%a", i ? " " : "", tr.matrix()(i / 4, i % 4));
    std::printf("\n");
  }
  return 0;
}

int run_sequence(const std::string& path) {
  const offroad::ScanSequence s = offroad::list_scan_sequence(path);
  std::printf("folder %s\nformat %s\nposes %s\ncalib %s\n", s.folder.c_str(), offroad::to_string(s.format).c_str(),
              s.poses.value_or("-").c_str(), s.calib.value_or("-").c_str());
  for (const std::string& scan : s.scans) std::printf("scan %s\n", scan.c_str());
  return 0;
}

int run_natural(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);) names.push_back(line);
  std::sort(names.begin(), names.end(),
            [](const std::string& a, const std::string& b) { return offroad::natural_less(a, b); });
  for (const std::string& name : names) std::printf("%s\n", name.c_str());
  return 0;
}

int run_driven(char** argv) {
  const GridArray<float> costs = offroad::read_npy_float32(argv[0]);
  GridGeometry g;
  g.width = std::atoi(argv[1]);
  g.height = std::atoi(argv[2]);
  g.resolution_m = std::strtod(argv[3], nullptr);
  g.origin_gx = std::atoll(argv[4]);
  g.origin_gy = std::atoll(argv[5]);
  const auto k = static_cast<std::size_t>(std::atol(argv[7]));
  const auto p = static_cast<std::size_t>(std::atol(argv[8]));
  const std::vector<double> values = read_raw<double>(argv[6], 2 * k * p);
  const offroad::CostView view(costs, g);
  for (std::size_t i = 0; i < k; ++i) print_driven(view, raw_xy(values, i * p, p));
  return 0;
}

int run_ahead(char** argv) {
  const auto m = static_cast<std::size_t>(std::atol(argv[1]));
  const std::vector<Eigen::Vector2d> positions = raw_xy(read_raw<double>(argv[0], 2 * m), 0, m);
  const double ahead_m = std::strtod(argv[2], nullptr);
  std::vector<Eigen::Vector2d> out;
  for (std::size_t k = 0; k <= m; ++k) {
    offroad::trajectory_ahead(positions, k, ahead_m, out);
    std::printf("ahead %zu", out.size());
    for (const Eigen::Vector2d& q : out) std::printf(" %a %a", q.x(), q.y());
    std::printf("\n");
  }
  return 0;
}

int run_percentile(int argc, char** argv) {
  const std::vector<double> values = read_raw<double>(argv[0], static_cast<std::size_t>(std::atol(argv[1])));
  for (int i = 2; i < argc; ++i) std::printf("%a\n", offroad::percentile(values, std::strtod(argv[i], nullptr)));
  return 0;
}

int dispatch(const std::string& command, int argc, char** argv) {
  if (command == "height" && argc == 2) return run_height(argv[0], argv[1]);
  if (command == "labels" && argc == 25) return run_labels(argv);
  if (command == "poses" && (argc == 2 || argc == 3)) return run_poses(argc, argv);
  if (command == "sequence" && argc == 1) return run_sequence(argv[0]);
  if (command == "natural" && argc == 1) return run_natural(argv[0]);
  if (command == "driven" && argc == 9) return run_driven(argv);
  if (command == "ahead" && argc == 3) return run_ahead(argv);
  if (command == "percentile" && argc >= 3) return run_percentile(argc, argv);
  std::fprintf(stderr, "offroad_pyref_evaluation: bad command line (see the file comment)\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return dispatch("", 0, nullptr);
  try {
    return dispatch(argv[1], argc - 2, argv + 2);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_pyref_evaluation: %s\n", e.what());
    return 1;
  }
}
