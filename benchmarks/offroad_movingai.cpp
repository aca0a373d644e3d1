// offroad_movingai MAP SCEN [--heuristic octile|euclidean|zero] [--corner-cutting]
//
// Solves every problem of a MovingAI scenario with AStarGrid under the MovingAI rules (8-connected,
// diagonal sqrt(2), no corner cutting unless --corner-cutting) and prints one line per problem
//   <index> <bucket> <expected> <found> <expansions> <microseconds>
// (index 0-based in file order; found is -1 when no path reaches the goal) and a summary line
//   scenarios=<N> mismatches=<M> max_rel_err=<e> median_us=<t> p99_us=<t> total_ms=<t>
// A mismatch is |found - expected| > 1e-5 * max(1, expected). Exit status: 0 without mismatch,
// 1 with any, 2 for bad arguments or unreadable input (one line on stderr naming file and line).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/io/movingai.hpp"
#include "offroad/planning/astar_grid.hpp"

namespace {

int usage(const char* message) {
  std::fprintf(
      stderr,
      "offroad_movingai: %s\nusage: offroad_movingai MAP SCEN [--heuristic octile|euclidean|zero] [--corner-cutting]\n",
      message);
  return 2;
}

double percentile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const std::size_t rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> positional;
  offroad::AStarGridParams params;
  params.heuristic = offroad::AStarHeuristic::kOctile;
  params.corner_cutting = offroad::CornerCutting::kForbidden;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--heuristic") {
      if (i + 1 >= argc) return usage("--heuristic needs a value");
      const std::string value = argv[++i];
      if (value == "octile") {
        params.heuristic = offroad::AStarHeuristic::kOctile;
      } else if (value == "euclidean") {
        params.heuristic = offroad::AStarHeuristic::kEuclidean;
      } else if (value == "zero") {
        params.heuristic = offroad::AStarHeuristic::kZero;
      } else {
        return usage(("unknown heuristic '" + value + "'").c_str());
      }
    } else if (arg == "--corner-cutting") {
      params.corner_cutting = offroad::CornerCutting::kAllowed;
    } else if (arg.size() > 1 && arg[0] == '-') {
      return usage(("unknown option '" + arg + "'").c_str());
    } else {
      positional.push_back(arg);
    }
  }
  if (positional.size() != 2) return usage("expected MAP and SCEN");

  offroad::MovingAiMap map;
  std::vector<offroad::MovingAiProblem> problems;
  try {
    map = offroad::read_movingai_map(positional[0]);
    problems = offroad::read_movingai_scenarios(positional[1]);
    for (const auto& p : problems) {
      if (p.map_width != map.width || p.map_height != map.height) {
        throw offroad::ParseError(positional[1], p.line,
                                  "scenario map size " + std::to_string(p.map_width) + "x" +
                                      std::to_string(p.map_height) + " differs from the map's " +
                                      std::to_string(map.width) + "x" + std::to_string(map.height));
      }
    }
  } catch (const offroad::Error& e) {
    std::fprintf(stderr, "offroad_movingai: %s\n", e.what());
    return 2;
  }

  const offroad::GridArray<float> costs = map.cost_grid();
  const offroad::CostView view(costs, map.geometry());
  offroad::AStarGrid astar(params);
  offroad::AStarResult result;
  std::vector<double> micros;
  micros.reserve(problems.size());
  std::size_t mismatches = 0;
  double max_rel_err = 0.0;
  const auto all_begin = std::chrono::steady_clock::now();
  for (std::size_t i = 0; i < problems.size(); ++i) {
    const auto& p = problems[i];
    const auto begin = std::chrono::steady_clock::now();
    astar.plan(view, Eigen::Vector2i(p.start_x, p.start_y), Eigen::Vector2i(p.goal_x, p.goal_y), result);
    const auto end = std::chrono::steady_clock::now();
    const double us = std::chrono::duration<double, std::micro>(end - begin).count();
    micros.push_back(us);
    // A path must start where the problem starts: an escaped start or a closest-cell fallback is no answer.
    const bool solved = result.status == offroad::AStarStatus::kReached && !result.start_escaped;
    const double found = solved ? result.cost : -1.0;
    const double error = solved ? std::abs(found - p.optimal_length) : std::numeric_limits<double>::infinity();
    const double scale = std::max(1.0, p.optimal_length);
    if (!(error <= 1e-5 * scale)) ++mismatches;
    max_rel_err = std::max(max_rel_err, error / scale);
    std::printf("%zu %d %.8f %.8f %zu %.1f\n", i, p.bucket, p.optimal_length, found, result.expansions, us);
  }
  const double total_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - all_begin).count();
  std::printf("scenarios=%zu mismatches=%zu max_rel_err=%.3g median_us=%.1f p99_us=%.1f total_ms=%.1f\n",
              problems.size(), mismatches, max_rel_err, percentile(micros, 0.5), percentile(micros, 0.99), total_ms);
  return mismatches == 0 ? 0 : 1;
}
