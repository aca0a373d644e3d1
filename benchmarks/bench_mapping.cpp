// Mapping half of the pipeline at the paper's sizes (512 x 512 at 0.2 m, 25 m ROI radius, one
// VLP-32C revolution): scan rasterization, ring push + fusion + vehicle-centred extraction, the
// ROI move, and the whole composed cycle (TerrainMapper: + filling, gradient, cost, inflation).
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/point_cloud2_view.hpp"
#include "offroad/grid/circular_map_buffer.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"

namespace {

using Cloud = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;

// VLP-32C vertical beam angles in degrees (data/lidar/README.md).
constexpr double kBeamsDeg[32] = {-25,    -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667,
                                  -4,     -3.667,  -3.333, -3,     -2.667, -2.333, -2,     -1.667,
                                  -1.333, -1,      -0.667, -0.333, 0,      0.333,  0.667,  1,
                                  1.333,  1.667,   2.333,  3.333,  4.667,  7,      10.333, 15};

/// One synthetic revolution: 32 beams x 1875 azimuths = 60,000 points in KITTI layout. Downward
/// beams hit rolling ground 1.1 m below the sensor, the others hit trees / walls 5-60 m away.
Cloud synthetic_vlp32c() {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> wall(5.0, 60.0);
  std::normal_distribution<double> noise(0.0, 0.02);
  constexpr int kAzimuths = 1875;
  Cloud cloud(32 * kAzimuths, 4);
  Eigen::Index row = 0;
  for (int a = 0; a < kAzimuths; ++a) {
    const double az = 2.0 * M_PI * a / kAzimuths;
    for (double beam_deg : kBeamsDeg) {
      const double el = beam_deg * M_PI / 180.0;
      double range = el < -0.01 ? (1.1 + 0.2 * std::sin(3.0 * az)) / std::sin(-el) : wall(rng);
      range = std::min(range, 120.0) + noise(rng);
      cloud.row(row++) << static_cast<float>(range * std::cos(el) * std::cos(az)),
          static_cast<float>(range * std::cos(el) * std::sin(az)), static_cast<float>(range * std::sin(el)), 10.0f;
    }
  }
  return cloud;
}

std::string data_file(const char* relative) {
  const char* env = std::getenv("OFFROAD_DATA_DIR");
  const std::string dir = env != nullptr && *env != '\0' ? env : OFFROAD_DATA_DIR_DEFAULT;
  return dir.empty() ? std::string() : dir + "/" + relative;
}

bool read_kitti(const std::string& path, Cloud& cloud) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (bytes.empty() || bytes.size() % 16 != 0) return false;
  cloud.resize(static_cast<Eigen::Index>(bytes.size() / 16), 4);
  std::memcpy(cloud.data(), bytes.data(), bytes.size());
  return true;
}

Eigen::Isometry3f vehicle_pose(float x, float y) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() =
      (Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(0.04f, Eigen::Vector3f::UnitY()) *
       Eigen::AngleAxisf(-0.03f, Eigen::Vector3f::UnitX()))
          .toRotationMatrix();
  pose.translation() = Eigen::Vector3f(x, y, 1.2f);
  return pose;
}

/// Which build of the rasterizer's per-point loops runs (ScanRasterizerParams): the widest the CPU
/// has (the default, what the goals are measured with), AVX2 at most, or the SSE2 baseline.
enum class LoopBuild { kWidest, kAvx2, kSse2 };

void run_insert(benchmark::State& state, const Cloud& cloud, LoopBuild build = LoopBuild::kWidest) {
  const offroad::WrappingGridParams grid;  // 512 x 512, 0.2 m
  offroad::ScanLayers layers(grid);
  offroad::ScanRasterizerParams params;  // 25 m radius, 0.5 m threshold
  params.use_avx512_if_available = build == LoopBuild::kWidest;
  params.use_avx2_if_available = build != LoopBuild::kSse2;
  offroad::ScanRasterizer rasterizer(params);
  const Eigen::Map<const Cloud> points(cloud.data(), cloud.rows(), 4);
  const Eigen::Isometry3f pose = vehicle_pose(10.3f, -5.2f);
  offroad::ScanStats stats;
  for (auto _ : state) {
    stats = rasterizer.rasterize(points, pose, layers);
    benchmark::DoNotOptimize(stats);
  }
  state.SetLabel(rasterizer.uses_avx512() ? "AVX-512 build" : rasterizer.uses_avx2() ? "AVX2 build" : "SSE2 build");
  state.counters["points_used"] = static_cast<double>(stats.points_used);
  state.counters["cells"] = static_cast<double>(stats.cells_observed);
  state.SetItemsProcessed(state.iterations() * cloud.rows());
}

void BM_ScanInsertSynthetic(benchmark::State& state) { run_insert(state, synthetic_vlp32c()); }
BENCHMARK(BM_ScanInsertSynthetic)->Name("ScanInsert/vlp32c_60k")->Unit(benchmark::kMicrosecond);
// The same scan through the narrower builds, for the A/B in docs/performance.md.
void BM_ScanInsertSyntheticAvx2(benchmark::State& state) { run_insert(state, synthetic_vlp32c(), LoopBuild::kAvx2); }
BENCHMARK(BM_ScanInsertSyntheticAvx2)->Name("ScanInsert/vlp32c_60k/avx2_build")->Unit(benchmark::kMicrosecond);
void BM_ScanInsertSyntheticSse2(benchmark::State& state) { run_insert(state, synthetic_vlp32c(), LoopBuild::kSse2); }
BENCHMARK(BM_ScanInsertSyntheticSse2)->Name("ScanInsert/vlp32c_60k/sse2_build")->Unit(benchmark::kMicrosecond);

/// The synthetic revolution as a sensor_msgs/PointCloud2 carries it: x, y, z, intensity FLOAT32 at
/// 0, 4, 8, `intensity_at`, ring UINT16 and time FLOAT32 after it, `point_step` bytes a point.
/// The Velodyne driver (velodyne_pointcloud PointcloudXYZIRT) packs them: 12, 16, 18, step 22; PCL's
/// PointXYZIRT struct pads them: 16, 20, 24, step 32.
struct Pc2Bytes {
  std::vector<std::uint8_t> data;
  offroad::PointCloud2Layout layout;
};

Pc2Bytes as_pointcloud2(const Cloud& cloud, std::uint32_t intensity_at, std::uint32_t point_step) {
  Pc2Bytes m;
  const auto n = static_cast<std::uint32_t>(cloud.rows());
  m.layout.width = n;
  m.layout.point_step = point_step;
  m.layout.row_step = n * point_step;
  m.layout.is_dense = false;
  m.layout.fields = {{"x", 0, 7, 1},
                     {"y", 4, 7, 1},
                     {"z", 8, 7, 1},
                     {"intensity", intensity_at, 7, 1},
                     {"ring", intensity_at + 4, 4, 1},
                     {"time", intensity_at + (point_step == 22 ? 6 : 8), 7, 1}};
  m.data.assign(static_cast<std::size_t>(n) * point_step, 0);
  for (std::uint32_t i = 0; i < n; ++i) {
    std::uint8_t* p = m.data.data() + static_cast<std::size_t>(i) * point_step;
    std::memcpy(p, cloud.row(i).data(), 3 * sizeof(float));
    std::memcpy(p + intensity_at, &cloud(i, 3), sizeof(float));
    const auto ring = static_cast<std::uint16_t>(i % 32);
    std::memcpy(p + intensity_at + 4, &ring, sizeof ring);
  }
  return m;
}

void run_insert_view(benchmark::State& state, const Pc2Bytes& msg) {
  const offroad::WrappingGridParams grid;
  offroad::ScanLayers layers(grid);
  offroad::ScanRasterizer rasterizer;
  const Eigen::Isometry3f pose = vehicle_pose(10.3f, -5.2f);
  offroad::ScanStats stats;
  for (auto _ : state) {
    // Built per message, as a subscriber callback does: validation is part of the cost.
    const offroad::PointCloud2View view(msg.data.data(), msg.data.size(), msg.layout);
    stats = rasterizer.rasterize(view, pose, layers);
    benchmark::DoNotOptimize(stats);
  }
  state.SetLabel(rasterizer.uses_avx512() ? "AVX-512 build" : rasterizer.uses_avx2() ? "AVX2 build" : "SSE2 build");
  state.counters["points_used"] = static_cast<double>(stats.points_used);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(msg.layout.width));
}

void BM_ScanInsertPointCloud2View(benchmark::State& state) {
  run_insert_view(state, as_pointcloud2(synthetic_vlp32c(), 12, 22));
}
BENCHMARK(BM_ScanInsertPointCloud2View)->Name("ScanInsert/pointcloud2_view/vlp32c_60k")->Unit(benchmark::kMicrosecond);
void BM_ScanInsertPointCloud2ViewPcl(benchmark::State& state) {
  run_insert_view(state, as_pointcloud2(synthetic_vlp32c(), 16, 32));
}
BENCHMARK(BM_ScanInsertPointCloud2ViewPcl)
    ->Name("ScanInsert/pointcloud2_view/vlp32c_60k/pcl_xyzirt32")
    ->Unit(benchmark::kMicrosecond);

void BM_ScanInsertRellis(benchmark::State& state) {
  Cloud cloud;
  if (!read_kitti(data_file("lidar/rellis3d_vlp32c_000104.bin"), cloud)) {
    state.SkipWithError("lidar/rellis3d_vlp32c_000104.bin not found (set OFFROAD_DATA_DIR)");
    return;
  }
  run_insert(state, cloud);
}
BENCHMARK(BM_ScanInsertRellis)->Name("ScanInsert/rellis_vlp32c")->Unit(benchmark::kMicrosecond);

/// Push one rasterized 60k-point scan into a full ring of n and produce the fused, vehicle-centred
/// max / min height, certainty and obstacle layers at 512 x 512 (rasterization is ScanInsert).
void ring_fuse(benchmark::State& state, int scans) {
  offroad::CircularMapBufferParams params;  // 512 x 512, 0.2 m
  params.scans = scans;
  offroad::CircularMapBuffer buffer(params);
  const Cloud cloud = synthetic_vlp32c();
  const Eigen::Map<const Cloud> points(cloud.data(), cloud.rows(), 4);
  offroad::ScanRasterizer rasterizer;
  // Two scans a few decimetres apart, so that consecutive pushes observe different cells.
  offroad::ScanLayers scan_a(params.grid), scan_b(params.grid);
  rasterizer.rasterize(points, vehicle_pose(10.3f, -5.2f), scan_a);
  rasterizer.rasterize(points, vehicle_pose(10.6f, -5.0f), scan_b);
  buffer.move_roi_to(10.3, -5.2);
  for (int i = 0; i < params.scans + 1; ++i) buffer.push(i % 2 == 0 ? scan_a : scan_b);
  offroad::FusedLayers fused;
  buffer.fuse_centred(fused);  // allocate the output once
  bool flip = false;
  for (auto _ : state) {
    buffer.push(flip ? scan_a : scan_b);
    flip = !flip;
    buffer.fuse_centred(fused);
    benchmark::DoNotOptimize(fused.max_height_m.data());
    benchmark::ClobberMemory();
  }
  state.counters["cells_per_scan"] = static_cast<double>(scan_a.observed_cells().size());
}
void BM_RingFuse1(benchmark::State& state) { ring_fuse(state, 1); }
void BM_RingFuse10(benchmark::State& state) { ring_fuse(state, 10); }
BENCHMARK(BM_RingFuse1)->Name("RingFuse/n:1")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RingFuse10)->Name("RingFuse/n:10")->Unit(benchmark::kMicrosecond);

/// The vehicle moves 1 m: the ROI of a full n = 10 ring follows, clearing the leaving cells in
/// every scan of the ring.
void BM_Recenter(benchmark::State& state) {
  offroad::CircularMapBufferParams params;
  params.scans = 10;
  offroad::CircularMapBuffer buffer(params);
  const Cloud cloud = synthetic_vlp32c();
  const Eigen::Map<const Cloud> points(cloud.data(), cloud.rows(), 4);
  offroad::ScanRasterizer rasterizer;
  offroad::ScanLayers scan(params.grid);
  rasterizer.rasterize(points, vehicle_pose(0.0f, 0.0f), scan);
  for (int i = 0; i < params.scans; ++i) buffer.push(scan);
  // 1 m steps at 17 degrees to +x (0.96 m in x, 0.29 m in y): ~5 columns and ~1-2 rows of 512
  // cells leave the ROI per step; the heading reverses every 20 m to stay near the data.
  const double step_x = std::cos(0.3), step_y = std::sin(0.3);
  double x = 0.0, y = 0.0, direction = 1.0;
  int steps = 0;
  for (auto _ : state) {
    x += direction * step_x;
    y += direction * step_y;
    if (++steps == 20) {
      steps = 0;
      direction = -direction;
    }
    benchmark::DoNotOptimize(buffer.move_roi_to(x, y));
  }
}
BENCHMARK(BM_Recenter)->Name("Recenter/1m")->Unit(benchmark::kMicrosecond);

/// One TerrainMapper cycle at the paper's sizes (512 x 512, 0.2 m, n = 10, robot radius 0.6 m):
/// rasterize a 60k-point revolution, move the ROI, push, fuse centred, fill holes, gradient, cost
/// and inflation. The vehicle drives 0.3 m per scan around a 50 m circle (heading tangent), so
/// every cycle moves the ROI and the ring is full throughout.
void run_cycle(benchmark::State& state, const Cloud& cloud) {
  offroad::TerrainMapperParams params;  // 512 x 512, 0.2 m, n = 10
  offroad::TerrainMapper<> mapper(params);
  const Eigen::Map<const Cloud> points(cloud.data(), cloud.rows(), 4);
  constexpr double kRadius = 50.0;
  constexpr double kStep = 0.3 / kRadius;  // rad per scan
  double angle = 0.0;
  auto pose = [&]() {
    Eigen::Isometry3f p = Eigen::Isometry3f::Identity();
    p.linear() =
        (Eigen::AngleAxisf(static_cast<float>(angle + M_PI / 2), Eigen::Vector3f::UnitZ()) *
         Eigen::AngleAxisf(0.04f, Eigen::Vector3f::UnitY()) * Eigen::AngleAxisf(-0.03f, Eigen::Vector3f::UnitX()))
            .toRotationMatrix();
    p.translation() = Eigen::Vector3f(static_cast<float>(kRadius * std::cos(angle)),
                                      static_cast<float>(kRadius * std::sin(angle)), 1.2f);
    angle += kStep;
    return p;
  };
  for (int i = 0; i < params.scans; ++i) mapper.update(points, pose());  // fill the ring
  long lethal = 0;
  for (auto _ : state) {
    const offroad::TerrainMapperStats& stats = mapper.update(points, pose());
    lethal = stats.cost.lethal;
    benchmark::DoNotOptimize(mapper.cost().data());
    benchmark::ClobberMemory();
  }
  state.counters["points_used"] = static_cast<double>(mapper.stats().scan.points_used);
  state.counters["cells_per_scan"] = static_cast<double>(mapper.stats().scan.cells_observed);
  state.counters["filled"] = static_cast<double>(mapper.stats().fill.filled);
  state.counters["lethal"] = static_cast<double>(lethal);
}

void BM_TerrainMapperCycle(benchmark::State& state) { run_cycle(state, synthetic_vlp32c()); }
BENCHMARK(BM_TerrainMapperCycle)->Name("TerrainMapper/cycle")->Unit(benchmark::kMillisecond);

void BM_TerrainMapperCycleRellis(benchmark::State& state) {
  Cloud cloud;
  if (!read_kitti(data_file("lidar/rellis3d_vlp32c_000104.bin"), cloud)) {
    state.SkipWithError("lidar/rellis3d_vlp32c_000104.bin not found (set OFFROAD_DATA_DIR)");
    return;
  }
  run_cycle(state, cloud);
}
BENCHMARK(BM_TerrainMapperCycleRellis)->Name("TerrainMapper/cycle/rellis_vlp32c")->Unit(benchmark::kMillisecond);

/// TerrainMapper/cycle on the KITTI-layout scan file named by the environment's OFFROAD_BENCH_SCAN:
/// the C++ side of benchmarks/python/bench_update.py, which times the same updates (same scan,
/// same poses, same parameters) through the Python module and prints both.
void BM_TerrainMapperCycleScanFile(benchmark::State& state) {
  const char* path = std::getenv("OFFROAD_BENCH_SCAN");
  Cloud cloud;
  if (path == nullptr || !read_kitti(path, cloud)) {
    state.SkipWithError("set OFFROAD_BENCH_SCAN to a KITTI .bin scan (benchmarks/python/bench_update.py does)");
    return;
  }
  run_cycle(state, cloud);
}
BENCHMARK(BM_TerrainMapperCycleScanFile)->Name("TerrainMapper/cycle/scan_file")->Unit(benchmark::kMillisecond);

}  // namespace
