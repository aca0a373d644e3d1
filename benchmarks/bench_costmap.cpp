// Cost-map inflation on a 512 x 512 map at 0.2 m: the time must not depend on how many obstacle
// cells there are.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "offroad/costmap/cost_map.hpp"
#include "offroad/costmap/inflation.hpp"
#include "offroad/costmap/ros_export.hpp"

namespace {

constexpr int kN = 512;
constexpr double kRes = 0.2;

// Terrain costs in [0, 5); `fraction` of the cells are obstacles (cost 100), a quarter of them
// lethal (a step above the lethal height), so both the obstacle and the lethal transform run.
offroad::GridArray<float> random_costs(double fraction) {
  offroad::GridArray<float> c(kN, kN);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (Eigen::Index i = 0; i < c.size(); ++i) {
    const double u = uni(rng);
    c.data()[i] = u < fraction * 0.25 ? offroad::kLethalCost
                  : u < fraction      ? 100.0f
                                      : static_cast<float>(5.0 * uni(rng));
  }
  return c;
}

void BM_Inflate(benchmark::State& state, double radius_m, double fraction) {
  const auto base = random_costs(fraction);
  offroad::InflationParams p;
  p.resolution_m = kRes;
  p.robot_radius_m = radius_m;
  offroad::Inflation inflation(p, kN, kN);
  offroad::GridArray<float> costs = base;
  for (auto _ : state) {
    // Inflation works in place: restore the input (a 1 MB copy, about 0.03 ms, included).
    std::memcpy(costs.data(), base.data(), sizeof(float) * static_cast<std::size_t>(base.size()));
    auto stats = inflation.apply(costs);
    benchmark::DoNotOptimize(stats);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kN * kN);
}
BENCHMARK_CAPTURE(BM_Inflate, r1_5, 1.0, 0.05)->Name("Inflate/512/r:1m/obstacles:5%")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Inflate, r3_5, 3.0, 0.05)->Name("Inflate/512/r:3m/obstacles:5%")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Inflate, r3_20, 3.0, 0.20)->Name("Inflate/512/r:3m/obstacles:20%")->Unit(benchmark::kMillisecond);

void BM_InflateDecay(benchmark::State& state) {
  const auto base = random_costs(0.05);
  offroad::InflationParams p;
  p.resolution_m = kRes;
  p.robot_radius_m = 1.0;
  p.decay_distance_m = 2.0;
  offroad::Inflation inflation(p, kN, kN);
  offroad::GridArray<float> costs = base;
  for (auto _ : state) {
    std::memcpy(costs.data(), base.data(), sizeof(float) * static_cast<std::size_t>(base.size()));
    auto stats = inflation.apply(costs);
    benchmark::DoNotOptimize(stats);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_InflateDecay)->Name("Inflate/512/r:1m+decay:2m/obstacles:5%")->Unit(benchmark::kMillisecond);

// The whole composition: default cost function over height, certainty, slope, step height, then
// inflation by 1 m.
void BM_CostMapUpdate(benchmark::State& state) {
  offroad::GridArray<float> h(kN, kN), c(kN, kN), s(kN, kN), step(kN, kN);
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  for (Eigen::Index i = 0; i < h.size(); ++i) {
    h.data()[i] = uni(rng);
    c.data()[i] = uni(rng);
    s.data()[i] = 0.3f * uni(rng);
    step.data()[i] = uni(rng) < 0.05f ? 0.5f + uni(rng) : 0.1f * uni(rng);
  }
  const auto g = offroad::GridGeometry::centred_on(0.0, 0.0, kN, kRes);
  offroad::CostMapParams p;
  p.inflation.resolution_m = kRes;
  p.inflation.robot_radius_m = 1.0;
  offroad::CostMap<> map(p, kN, kN);
  offroad::CostLayers layers;
  layers.height = offroad::GridView<const float>(h, g);
  layers.certainty = offroad::GridView<const float>(c, g);
  layers.slope = offroad::GridView<const float>(s, g);
  layers.step_height = offroad::GridView<const float>(step, g);
  for (auto _ : state) {
    auto stats = map.update(layers);
    benchmark::DoNotOptimize(stats);
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_CostMapUpdate)->Name("CostMap/update/512/r:1m")->Unit(benchmark::kMillisecond);

// The ROS export of a published 512 x 512 cost map with its layers (docs/costmap.md, "Export to
// Nav2 and nav_msgs/OccupancyGrid"), laid out like TerrainMapper's: a disk of 25 m radius of known
// terrain (2 % steps above the lethal height, so 254 and 253 both occur) in unknown cells.
struct ExportScene {
  offroad::GridArray<float> h, c, s, step;
  offroad::GridArray<std::uint8_t> obstacle;
  offroad::GridGeometry g = offroad::GridGeometry::centred_on(10.3, -4.1, kN, kRes);
  offroad::CostMap<> map;
  offroad::CostLayers layers;

  ExportScene() : map(params(), kN, kN) {
    const float nan = std::numeric_limits<float>::quiet_NaN();
    h.setConstant(kN, kN, nan);
    s.setConstant(kN, kN, nan);
    step.setConstant(kN, kN, nan);
    c.setZero(kN, kN);
    obstacle.setZero(kN, kN);
    std::mt19937 rng(13);
    std::uniform_real_distribution<float> uni(0.0f, 1.0f);
    for (int iy = 0; iy < kN; ++iy) {
      for (int ix = 0; ix < kN; ++ix) {
        if ((ix - kN / 2) * (ix - kN / 2) + (iy - kN / 2) * (iy - kN / 2) > 125 * 125) continue;
        h(iy, ix) = uni(rng);
        c(iy, ix) = uni(rng);
        s(iy, ix) = 0.3f * uni(rng);
        step(iy, ix) = uni(rng) < 0.02f ? 1.5f : 0.1f * uni(rng);
      }
    }
    layers.height = offroad::GridView<const float>(h, g);
    layers.certainty = offroad::GridView<const float>(c, g);
    layers.slope = offroad::GridView<const float>(s, g);
    layers.step_height = offroad::GridView<const float>(step, g);
    layers.obstacle = offroad::GridView<const std::uint8_t>(obstacle, g);
    map.update(layers);
  }
  static offroad::CostMapParams params() {
    offroad::CostMapParams p;
    p.inflation.resolution_m = kRes;
    p.inflation.robot_radius_m = 0.6;
    return p;
  }
};

void BM_ExportNav2(benchmark::State& state) {
  const ExportScene scene;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(kN) * kN);
  const offroad::Nav2CostMapping mapping;
  for (auto _ : state) {
    auto g = offroad::export_nav2_costmap(scene.map.view(), scene.layers, scene.map.cost_function(), mapping,
                                          out.data(), out.size());
    benchmark::DoNotOptimize(g);
    benchmark::ClobberMemory();
  }
  state.counters["lethal"] = static_cast<double>(std::count(out.begin(), out.end(), std::uint8_t{254}));
  state.counters["inscribed"] = static_cast<double>(std::count(out.begin(), out.end(), std::uint8_t{253}));
  state.counters["unknown"] = static_cast<double>(std::count(out.begin(), out.end(), std::uint8_t{255}));
  state.SetItemsProcessed(state.iterations() * kN * kN);
}
BENCHMARK(BM_ExportNav2)->Name("Export/nav2_costmap/512")->Unit(benchmark::kMillisecond);

void BM_ExportOccupancy(benchmark::State& state) {
  const ExportScene scene;
  std::vector<std::int8_t> out(static_cast<std::size_t>(kN) * kN);
  const offroad::Nav2CostMapping mapping;
  for (auto _ : state) {
    auto g = offroad::export_occupancy_grid(scene.map.view(), scene.layers, scene.map.cost_function(), mapping,
                                            out.data(), out.size());
    benchmark::DoNotOptimize(g);
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kN * kN);
}
BENCHMARK(BM_ExportOccupancy)->Name("Export/occupancy_grid/512")->Unit(benchmark::kMillisecond);

}  // namespace
