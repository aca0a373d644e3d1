// ArcSegmentSampler: scoring the ~1000 trajectories on a 512 x 512, 0.2 m cost map (exact cell
// traversal at the current pose) and rebuilding the set after a speed change.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"

namespace {

constexpr int kMapSize = 512;
constexpr double kResolution = 0.2;

// A field: smooth finite costs in [0, 1] (a stand-in for the gradient/certainty terms) and about
// 1.5 % of the area in lethal discs of 0.3-0.9 m (inflated obstacles), none on the vehicle.
struct Field {
  offroad::GridGeometry geometry = offroad::GridGeometry::centred_on(0.0, 0.0, kMapSize, kResolution);
  offroad::GridArray<float> cost{kMapSize, kMapSize};
  std::vector<Eigen::Vector2d> path;

  Field() {
    for (int iy = 0; iy < kMapSize; ++iy) {
      for (int ix = 0; ix < kMapSize; ++ix) {
        const Eigen::Vector2d c = geometry.cell_center(ix, iy);
        cost(iy, ix) = static_cast<float>(0.25 * (2.0 + std::sin(0.7 * c.x()) + std::cos(0.45 * c.y() + 0.3 * c.x())));
      }
    }
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> pos(-25.0, 25.0);
    std::uniform_real_distribution<double> rad(0.3, 0.9);
    for (int k = 0; k < 40; ++k) {
      const double ox = pos(rng);
      const double oy = pos(rng);
      const double r = rad(rng);
      if (std::hypot(ox, oy) < 2.0) continue;
      for (int iy = 0; iy < kMapSize; ++iy) {
        for (int ix = 0; ix < kMapSize; ++ix) {
          const Eigen::Vector2d c = geometry.cell_center(ix, iy);
          if (std::hypot(c.x() - ox, c.y() - oy) < r) cost(iy, ix) = offroad::kLethalCost;
        }
      }
    }
    for (double s = 0.0; s <= 25.0; s += 0.2) path.emplace_back(s, 3.0 * std::sin(s / 8.0));
  }
  offroad::CostView view() const { return offroad::CostView(cost.data(), cost.cols(), geometry); }
};

const Field& field() {
  static const Field f;
  return f;
}

// 16 poses near the map centre with sub-cell offsets and varied yaw, cycled through.
std::vector<offroad::Pose2d> poses() {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> off(-0.5, 0.5);
  std::uniform_real_distribution<double> yaw(-0.4, 0.4);
  std::vector<offroad::Pose2d> out;
  for (int i = 0; i < 16; ++i) out.push_back({off(rng), off(rng), yaw(rng)});
  return out;
}

void run_evaluate(benchmark::State& state, int keep_best) {
  const Field& f = field();
  offroad::ArcSegmentSamplerParams params;
  params.speed_mps = 3.0;
  params.keep_best = keep_best;
  offroad::ArcSegmentSampler sampler(params);
  const auto ps = poses();
  const offroad::CostView view = f.view();
  std::size_t i = 0;
  std::size_t lethal = 0;
  std::size_t pruned = 0;
  for (auto _ : state) {
    const auto& r = sampler.evaluate(view, ps[i++ % ps.size()], f.path);
    benchmark::DoNotOptimize(r.best.cost.total);
    lethal += r.lethal;
    pruned += r.pruned;
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(sampler.size()));
  state.counters["trajectories"] = static_cast<double>(sampler.size());
  state.counters["lethal"] = static_cast<double>(lethal) / static_cast<double>(state.iterations());
  state.counters["pruned"] = static_cast<double>(pruned) / static_cast<double>(state.iterations());
}

void BM_SamplerEvaluate(benchmark::State& state) { run_evaluate(state, 10); }
BENCHMARK(BM_SamplerEvaluate)->Name("Sampler/evaluate/1000")->Unit(benchmark::kMicrosecond);

// The same without branch and bound (every candidate kept, so every free trajectory is walked to
// its end): the raw cost of exact traversal.
void BM_SamplerEvaluateAll(benchmark::State& state) { run_evaluate(state, 100000); }
BENCHMARK(BM_SamplerEvaluateAll)->Name("Sampler/evaluate_unpruned/1000")->Unit(benchmark::kMicrosecond);

void BM_SamplerGenerate(benchmark::State& state) {
  offroad::ArcSegmentSampler sampler;
  double v = 3.0;
  for (auto _ : state) {
    v = v == 3.0 ? 2.9 : 3.0;
    sampler.set_speed(v);
    benchmark::DoNotOptimize(sampler.trajectories().data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(sampler.size()));
}
BENCHMARK(BM_SamplerGenerate)->Name("Sampler/generate/1000")->Unit(benchmark::kMicrosecond);

}  // namespace
