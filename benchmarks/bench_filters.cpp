// Map processing on a 512 x 512 map at 0.2 m: hole filling, gradient, distance transforms.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "offroad/filters/distance_transform.hpp"
#include "offroad/filters/gradient.hpp"
#include "offroad/filters/normalized_convolution.hpp"

namespace {

constexpr int kN = 512;
constexpr double kRes = 0.2;

// Rolling terrain with about 30 % of the cells unknown (random holes), certainty 1 elsewhere.
void terrain(offroad::GridArray<float>& h, offroad::GridArray<float>& c) {
  h.resize(kN, kN);
  c.resize(kN, kN);
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> uni(0.0f, 1.0f);
  for (int y = 0; y < kN; ++y) {
    for (int x = 0; x < kN; ++x) {
      const bool known = uni(rng) > 0.3f;
      h(y, x) = known ? 0.5f * std::sin(0.05f * static_cast<float>(x)) + 0.02f * static_cast<float>(y) * 0.2f
                      : std::numeric_limits<float>::quiet_NaN();
      c(y, x) = known ? 1.0f : 0.0f;
    }
  }
}

void BM_NormalizedConvolution(benchmark::State& state) {
  offroad::GridArray<float> h, c, hf, cf;
  terrain(h, c);
  offroad::NormalizedConvolutionParams p;  // 7 x 7 Gaussian, sigma 1.5 cells
  offroad::NormalizedConvolution<float> nc(p, kN, kN);
  nc.apply(h, c, hf, cf);
  for (auto _ : state) {
    auto stats = nc.apply(h, c, hf, cf);
    benchmark::DoNotOptimize(stats);
    benchmark::DoNotOptimize(hf.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kN * kN);
}
BENCHMARK(BM_NormalizedConvolution)->Name("NormalizedConvolution/512")->Unit(benchmark::kMillisecond);

void BM_Gradient(benchmark::State& state) {
  offroad::GridArray<float> h, c, hf, cf, s, gx, gy;
  terrain(h, c);
  offroad::NormalizedConvolution<float> nc(offroad::NormalizedConvolutionParams{}, kN, kN);
  nc.apply(h, c, hf, cf);
  offroad::Gradient<float> grad(offroad::GradientParams{kRes}, kN, kN);
  grad.compute(hf, s, gx, gy);
  for (auto _ : state) {
    benchmark::DoNotOptimize(grad.compute(hf, s, gx, gy));
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * kN * kN);
}
BENCHMARK(BM_Gradient)->Name("Gradient/512")->Unit(benchmark::kMillisecond);

offroad::SourceMask random_sources(double density) {
  offroad::SourceMask m(kN, kN);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  for (Eigen::Index i = 0; i < m.size(); ++i) m.data()[i] = uni(rng) < density ? 1 : 0;
  return m;
}

void BM_TruncatedEdtSquared(benchmark::State& state) {
  const auto m = random_sources(0.05);
  const int r = static_cast<int>(state.range(0));
  offroad::TruncatedDistanceTransform edt(kN, kN, r);
  offroad::GridArray<std::int16_t> out;
  edt.squared_distance(m, out);
  for (auto _ : state) {
    edt.squared_distance(m, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_TruncatedEdtSquared)
    ->Name("TruncatedEDT/squared/512/obstacles:5%")
    ->ArgName("r")
    ->Arg(5)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond);

void BM_TruncatedEdtWithin(benchmark::State& state) {
  const auto m = random_sources(0.05);
  const int r = static_cast<int>(state.range(0));
  offroad::TruncatedDistanceTransform edt(kN, kN, r);
  offroad::SourceMask out;
  edt.within(m, r, out);
  for (auto _ : state) {
    benchmark::DoNotOptimize(edt.within(m, r, out));
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_TruncatedEdtWithin)
    ->Name("TruncatedEDT/within/512/obstacles:5%")
    ->ArgName("r")
    ->Arg(5)
    ->Arg(15)
    ->Unit(benchmark::kMillisecond);

void BM_FullEdt(benchmark::State& state) {
  const auto m = random_sources(static_cast<double>(state.range(0)) / 100.0);
  offroad::EuclideanDistanceTransform edt(kN, kN);
  offroad::GridArray<float> out;
  edt.squared_distance(m, out);
  for (auto _ : state) {
    edt.squared_distance(m, out);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_FullEdt)
    ->Name("FelzenszwalbEDT/512")
    ->ArgName("obstacles%")
    ->Arg(5)
    ->Arg(20)
    ->Unit(benchmark::kMillisecond);

}  // namespace
