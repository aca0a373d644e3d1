// Core helpers on the per-point hot path: floor to a cell index and angle wrapping.
#include <benchmark/benchmark.h>

#include <cmath>
#include <random>
#include <vector>

#include "offroad/core/math.hpp"

namespace {

std::vector<float> random_coordinates(std::size_t count) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> value(-300.0f, 300.0f);
  std::vector<float> out(count);
  for (auto& v : out) v = value(rng);
  return out;
}

void BM_FloorToInt(benchmark::State& state) {
  const auto values = random_coordinates(60000);
  std::vector<int> cells(values.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < values.size(); ++i) cells[i] = offroad::floor_to_int(values[i] * 5.0f);
    benchmark::DoNotOptimize(cells.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(values.size()));
}
BENCHMARK(BM_FloorToInt)->Name("Core/floor_to_int/60k");

void BM_StdFloor(benchmark::State& state) {
  const auto values = random_coordinates(60000);
  std::vector<int> cells(values.size());
  for (auto _ : state) {
    for (std::size_t i = 0; i < values.size(); ++i) cells[i] = static_cast<int>(std::floor(values[i] * 5.0f));
    benchmark::DoNotOptimize(cells.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(values.size()));
}
BENCHMARK(BM_StdFloor)->Name("Core/std_floor/60k");

void BM_WrapAngle(benchmark::State& state) {
  const auto values = random_coordinates(4096);
  double sum = 0;
  for (auto _ : state) {
    for (float v : values) sum += offroad::wrap_angle(static_cast<double>(v));
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(values.size()));
}
BENCHMARK(BM_WrapAngle)->Name("Core/wrap_angle/4096");

}  // namespace
