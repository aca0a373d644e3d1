// AStarGrid: the 100 longest Berlin_0_512 MovingAI problems (against Boost.Graph's astar_search on a
// compressed_sparse_row_graph), and the paper's setting, a graded 512 x 512 cost map at 0.2 m.
// Note: benchmark::DoNotOptimize is applied to pointers only: Google Benchmark 1.7.1's lvalue
// overload corrupted a double result here (its "+m,r" constraint), seen as a wrong path cost.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <random>
#include <string>
#include <vector>

#include "offroad/core/grid_view.hpp"
#include "offroad/io/movingai.hpp"
#include "offroad/planning/astar_grid.hpp"

#ifdef OFFROAD_HAVE_BOOST_GRAPH
#include <boost/graph/astar_search.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/property_map/property_map.hpp>
#endif

namespace {

std::string data_dir() {
  if (const char* env = std::getenv("OFFROAD_DATA_DIR"); env != nullptr && *env != '\0') return env;
  return OFFROAD_DATA_DIR_DEFAULT;
}

/// The Berlin map and its 100 longest problems, loaded once.
struct BerlinSet {
  bool ok = false;
  std::string error;
  offroad::MovingAiMap map;
  offroad::GridArray<float> costs;
  std::vector<offroad::MovingAiProblem> problems;

  BerlinSet() {
    try {
      const std::string base = data_dir() + "/movingai/Berlin_0_512.map";
      map = offroad::read_movingai_map(base);
      problems = offroad::read_movingai_scenarios(base + ".scen");
      std::stable_sort(problems.begin(), problems.end(),
                       [](const auto& a, const auto& b) { return a.optimal_length > b.optimal_length; });
      problems.resize(std::min<std::size_t>(100, problems.size()));
      costs = map.cost_grid();
      ok = !problems.empty();
    } catch (const std::exception& e) {
      error = std::string("MovingAI data not available: ") + e.what();
    }
  }
  offroad::CostView view() const { return offroad::CostView(costs, map.geometry()); }
};

const BerlinSet& berlin() {
  static const BerlinSet set;
  return set;
}

/// Thread CPU time in microseconds: per-search medians that other processes on a shared machine
/// do not inflate (wall time is what Google Benchmark reports beside it).
double cpu_now_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) * 1e6 + static_cast<double>(t.tv_nsec) * 1e-3;
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

/// One search per iteration, cycling through the 100 problems; counters give the per-search median.
void run_offroad_berlin(benchmark::State& state) {
  const BerlinSet& set = berlin();
  if (!set.ok) {
    state.SkipWithError(set.error.c_str());
    return;
  }
  offroad::AStarGridParams params;
  params.heuristic = offroad::AStarHeuristic::kOctile;
  params.corner_cutting = offroad::CornerCutting::kForbidden;
  offroad::AStarGrid astar(params);
  offroad::AStarResult result;
  const offroad::CostView view = set.view();
  std::vector<double> times_us;
  times_us.reserve(1 << 16);
  std::size_t k = 0;
  std::size_t expansions = 0;
  double mismatch = 0.0;
  for (auto _ : state) {
    const auto& p = set.problems[k];
    const double begin = cpu_now_us();
    astar.plan(view, Eigen::Vector2i(p.start_x, p.start_y), Eigen::Vector2i(p.goal_x, p.goal_y), result);
    const double end = cpu_now_us();
    if (times_us.size() < times_us.capacity()) {
      times_us.push_back(end - begin);
    }
    benchmark::DoNotOptimize(result.cells.data());
    expansions += result.expansions;
    mismatch = std::max(mismatch, std::abs(result.cost - p.optimal_length));
    k = (k + 1) % set.problems.size();
  }
  if (mismatch > 1e-5 * 1000) state.SkipWithError("offroad found a wrong length");
  double total_us = 0.0;
  for (const double t : times_us) total_us += t;
  state.counters["median_cpu_ms"] = median(times_us) / 1000.0;
  state.counters["expansions"] = static_cast<double>(expansions) / static_cast<double>(state.iterations());
  state.counters["expansions_per_ms"] = static_cast<double>(expansions) * 1000.0 / std::max(1.0, total_us);
}
BENCHMARK(run_offroad_berlin)->Name("AStar/movingai/Berlin_0_512")->Unit(benchmark::kMillisecond);
BENCHMARK(run_offroad_berlin)->Name("AStar/offroad")->Unit(benchmark::kMillisecond);

#ifdef OFFROAD_HAVE_BOOST_GRAPH

using EdgeWeight = double;
using CsrGraph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property,
                                                    boost::property<boost::edge_weight_t, EdgeWeight>>;
using Vertex = boost::graph_traits<CsrGraph>::vertex_descriptor;

struct FoundGoal {};

class OctileHeuristic : public boost::astar_heuristic<CsrGraph, double> {
 public:
  OctileHeuristic(int width, int gx, int gy) : width_(width), gx_(gx), gy_(gy) {}
  double operator()(Vertex v) const {
    const double dx = std::abs(static_cast<int>(v % static_cast<Vertex>(width_)) - gx_);
    const double dy = std::abs(static_cast<int>(v / static_cast<Vertex>(width_)) - gy_);
    return std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy);
  }

 private:
  int width_;
  int gx_;
  int gy_;
};

class GoalVisitor : public boost::default_astar_visitor {
 public:
  explicit GoalVisitor(Vertex goal) : goal_(goal) {}
  void examine_vertex(Vertex u, const CsrGraph&) const {
    if (u == goal_) throw FoundGoal{};
  }

 private:
  Vertex goal_;
};

void run_boost_berlin(benchmark::State& state) {
  const BerlinSet& set = berlin();
  if (!set.ok) {
    state.SkipWithError(set.error.c_str());
    return;
  }
  // The grid as a CSR graph under the MovingAI rules (no corner cutting), edges sorted by source.
  const int w = set.map.width;
  const int h = set.map.height;
  std::vector<std::pair<std::size_t, std::size_t>> edges;
  std::vector<EdgeWeight> weights;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (!set.map.passable(x, y)) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if ((dx == 0 && dy == 0) || !set.map.passable(x + dx, y + dy)) continue;
          if (dx != 0 && dy != 0 && (!set.map.passable(x + dx, y) || !set.map.passable(x, y + dy))) continue;
          edges.emplace_back(static_cast<std::size_t>(y * w + x), static_cast<std::size_t>((y + dy) * w + x + dx));
          weights.push_back(dx != 0 && dy != 0 ? std::sqrt(2.0) : 1.0);
        }
      }
    }
  }
  const std::size_t n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
  const CsrGraph graph(boost::edges_are_sorted, edges.begin(), edges.end(), weights.begin(), n);
  // Property maps allocated once and reused by every search.
  std::vector<Vertex> predecessor(n);
  std::vector<double> distance(n);
  std::vector<double> rank(n);
  std::vector<boost::default_color_type> color(n);
  const auto index = get(boost::vertex_index, graph);
  auto predecessor_map = boost::make_iterator_property_map(predecessor.begin(), index);
  auto distance_map = boost::make_iterator_property_map(distance.begin(), index);
  auto rank_map = boost::make_iterator_property_map(rank.begin(), index);
  auto color_map = boost::make_iterator_property_map(color.begin(), index);

  std::vector<double> times_us;
  times_us.reserve(1 << 16);
  std::size_t k = 0;
  double mismatch = 0.0;
  for (auto _ : state) {
    const auto& p = set.problems[k];
    const Vertex start = static_cast<Vertex>(p.start_y * w + p.start_x);
    const Vertex goal = static_cast<Vertex>(p.goal_y * w + p.goal_x);
    const double begin = cpu_now_us();
    try {
      boost::astar_search(graph, start, OctileHeuristic(w, p.goal_x, p.goal_y),
                          boost::predecessor_map(predecessor_map)
                              .distance_map(distance_map)
                              .rank_map(rank_map)
                              .color_map(color_map)
                              .weight_map(get(boost::edge_weight, graph))
                              .visitor(GoalVisitor(goal)));
    } catch (const FoundGoal&) {
    }
    const double end = cpu_now_us();
    if (times_us.size() < times_us.capacity()) {
      times_us.push_back(end - begin);
    }
    benchmark::DoNotOptimize(distance.data());
    mismatch = std::max(mismatch, std::abs(distance[goal] - p.optimal_length));
    k = (k + 1) % set.problems.size();
  }
  if (mismatch > 1e-5 * 1000) state.SkipWithError("Boost.Graph found a wrong length");
  state.counters["median_cpu_ms"] = median(times_us) / 1000.0;
}
BENCHMARK(run_boost_berlin)->Name("AStar/boost_graph")->Unit(benchmark::kMillisecond);

#endif  // OFFROAD_HAVE_BOOST_GRAPH

/// A graded 512 x 512 cost map at 0.2 m: smooth costs in [0, 1] (slopes) and about 5 % lethal
/// cells in random blobs of radius 1-4 cells (rocks, trees after inflation).
struct GradedCostMap {
  static constexpr int kSize = 512;
  offroad::GridArray<float> costs;
  offroad::GridGeometry geometry;

  GradedCostMap() : costs(kSize, kSize) {
    geometry = offroad::GridGeometry::centred_on(0.0, 0.0, kSize, 0.2);
    for (int y = 0; y < kSize; ++y) {
      for (int x = 0; x < kSize; ++x) {
        costs(y, x) = static_cast<float>(0.5 + 0.25 * std::sin(x / 37.0) + 0.25 * std::cos(y / 23.0 + x / 61.0));
      }
    }
    std::mt19937 rng(2024);
    std::uniform_int_distribution<int> cell(0, kSize - 1);
    std::uniform_int_distribution<int> radius(1, 4);
    long lethal = 0;
    while (lethal < kSize * kSize / 20) {
      const int cx = cell(rng);
      const int cy = cell(rng);
      const int r = radius(rng);
      for (int y = std::max(0, cy - r); y <= std::min(kSize - 1, cy + r); ++y) {
        for (int x = std::max(0, cx - r); x <= std::min(kSize - 1, cx + r); ++x) {
          if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r && !offroad::is_lethal(costs(y, x))) {
            costs(y, x) = offroad::kLethalCost;
            ++lethal;
          }
        }
      }
    }
    // Keep the centre (the robot) free.
    for (int y = 250; y <= 262; ++y) {
      for (int x = 250; x <= 262; ++x) costs(y, x) = 0.3f;
    }
  }
  offroad::CostView view() const { return offroad::CostView(costs, geometry); }
};

void run_costmap(benchmark::State& state, const offroad::CostView& view, const Eigen::Vector2i& start,
                 const Eigen::Vector2i& goal, const offroad::AStarGridParams& params) {
  offroad::AStarGrid astar(params);
  offroad::AStarResult result;
  astar.plan(view, start, goal, result);
  const std::size_t expansions = result.expansions;
  const offroad::AStarStatus status = result.status;
  for (auto _ : state) {
    astar.plan(view, start, goal, result);
    benchmark::DoNotOptimize(result.cells.data());
  }
  state.counters["expansions"] = static_cast<double>(expansions);
  state.counters["path_cells"] = static_cast<double>(result.cells.size());
  state.SetLabel(offroad::to_string(status));
}

/// The goal sits inside a closed lethal ring, so it is unreachable. `probe` = 0 disables the
/// unreachable-goal probe: the search then expands every reachable cell (the raw throughput case).
void costmap_unreachable(benchmark::State& state, std::size_t probe) {
  GradedCostMap map;
  // The goal sits inside a closed lethal ring: unreachable, so every reachable cell is expanded.
  const int gx = 450;
  const int gy = 60;
  for (int y = gy - 6; y <= gy + 6; ++y) {
    for (int x = gx - 6; x <= gx + 6; ++x) {
      if (std::max(std::abs(x - gx), std::abs(y - gy)) >= 5) map.costs(y, x) = offroad::kLethalCost;
    }
  }
  map.costs(gy, gx) = 0.0f;
  offroad::AStarGridParams params;  // the paper's settings: Euclidean heuristic
  params.unreachable_probe_cells = probe;
  run_costmap(state, map.view(), {256, 256}, {gx, gy}, params);
}
void BM_CostMapFullExpansion(benchmark::State& state) { costmap_unreachable(state, 0); }
BENCHMARK(BM_CostMapFullExpansion)->Name("AStar/costmap512/full_expansion")->Unit(benchmark::kMillisecond);
void BM_CostMapUnreachablePocket(benchmark::State& state) { costmap_unreachable(state, 4096); }
BENCHMARK(BM_CostMapUnreachablePocket)->Name("AStar/costmap512/unreachable_probe")->Unit(benchmark::kMillisecond);

/// The goal 25 m (125 cells) ahead, behind a 12 m wall across the straight line.
void costmap_typical(benchmark::State& state, bool shortcut) {
  GradedCostMap map;
  for (int y = 226; y <= 286; ++y) {
    for (int x = 318; x <= 320; ++x) map.costs(y, x) = offroad::kLethalCost;
  }
  const Eigen::Vector2i goal(256 + 125, 256);
  map.costs(goal.y(), goal.x()) = 0.2f;
  offroad::AStarGridParams params;
  params.shortcut = shortcut;
  run_costmap(state, map.view(), {256, 256}, goal, params);
}
void BM_CostMapTypical(benchmark::State& state) { costmap_typical(state, false); }
BENCHMARK(BM_CostMapTypical)->Name("AStar/costmap512/typical")->Unit(benchmark::kMillisecond);
/// The same search with the line-of-sight shortcut (farthest later path cell in sight).
void BM_CostMapTypicalShortcut(benchmark::State& state) { costmap_typical(state, true); }
BENCHMARK(BM_CostMapTypicalShortcut)->Name("AStar/costmap512/typical/shortcut")->Unit(benchmark::kMillisecond);

}  // namespace
