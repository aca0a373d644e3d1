// Cost-map inflation on a 512 x 512 map at 0.2 m: the time must not depend on how many obstacle
// cells there are.
#include <benchmark/benchmark.h>

#include <cstring>
#include <random>

#include "offroad/costmap/cost_map.hpp"
#include "offroad/costmap/inflation.hpp"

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

}  // namespace
