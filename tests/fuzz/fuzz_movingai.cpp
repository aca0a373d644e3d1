/// \file
/// libFuzzer target: offroad::parse_movingai_map and offroad::parse_movingai_scenarios, both on the
/// same arbitrary bytes. ParseError (naming the file and a line that exists) is the only allowed
/// failure. On success, against an independent split of the text into lines: a map has width x
/// height cells in [1, 32768]², only the seven map characters, row y equal to the y-th line after
/// `map` (CR removed), only blank lines after the last row, and cost_grid() lethal exactly where
/// passable() is false; a scenario list has one problem per non-blank line after the first, in
/// line order, each start and goal a cell of its own width x height and a finite length >= 0.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "offroad/core/error.hpp"
#include "offroad/io/movingai.hpp"

namespace {

/// Lines split at '\n' (a final line without newline counts; no line after a final '\n').
std::vector<std::string_view> split_lines(std::string_view text) {
  std::vector<std::string_view> lines;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    if (end == std::string_view::npos) end = text.size();
    lines.push_back(text.substr(pos, end - pos));
    pos = end + 1;
  }
  return lines;
}

std::string_view strip_cr(std::string_view s) {
  if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
  return s;
}

bool blank(std::string_view s) {
  for (const char c : s) {
    if (!offroad_fuzz::is_blank(c)) return false;
  }
  return true;
}

bool map_char(char c) { return c == '.' || c == 'G' || c == 'S' || c == '@' || c == 'O' || c == 'T' || c == 'W'; }

void check_map(std::string_view text, const std::vector<std::string_view>& lines) {
  offroad::MovingAiMap map;
  try {
    map = offroad::parse_movingai_map(text, "fuzz.map");
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(e.file() == "fuzz.map", "map ParseError does not name the file");
    OFFROAD_FUZZ_CHECK(e.line() >= 1 && e.line() <= static_cast<long>(lines.size()) + 1,
                       "map ParseError line outside the file");
    return;
  }
  OFFROAD_FUZZ_CHECK(map.width >= 1 && map.width <= 32768 && map.height >= 1 && map.height <= 32768,
                     "map size outside [1, 32768]");
  const std::size_t w = static_cast<std::size_t>(map.width);
  const std::size_t h = static_cast<std::size_t>(map.height);
  OFFROAD_FUZZ_CHECK(map.cells.size() == w * h, "cells != width * height");
  // Header: type, two size lines, `map`, then the rows.
  OFFROAD_FUZZ_CHECK(lines.size() >= 4 + h, "a map with fewer lines than its header and rows");
  for (std::size_t y = 0; y < h; ++y) {
    const std::string_view row = strip_cr(lines[4 + y]);
    OFFROAD_FUZZ_CHECK(row.size() == w, "row length != width");
    OFFROAD_FUZZ_CHECK(std::string_view(map.cells).substr(y * w, w) == row, "row differs from the file");
  }
  for (std::size_t i = 4 + h; i < lines.size(); ++i) {
    OFFROAD_FUZZ_CHECK(blank(lines[i]), "text after the last row was accepted");
  }
  for (const char c : map.cells) OFFROAD_FUZZ_CHECK(map_char(c), "unknown map character accepted");
  OFFROAD_FUZZ_CHECK(
      !map.passable(-1, 0) && !map.passable(0, -1) && !map.passable(map.width, 0) && !map.passable(0, map.height),
      "a cell outside the map is passable");
  if (w * h <= 4096) {
    const offroad::GridArray<float> grid = map.cost_grid();
    OFFROAD_FUZZ_CHECK(grid.rows() == map.height && grid.cols() == map.width, "cost grid size");
    for (int y = 0; y < map.height; ++y) {
      for (int x = 0; x < map.width; ++x) {
        const char c = map.cells[static_cast<std::size_t>(y) * w + static_cast<std::size_t>(x)];
        const bool free = c == '.' || c == 'G' || c == 'S';
        OFFROAD_FUZZ_CHECK(map.passable(x, y) == free, "passable() disagrees with the character");
        OFFROAD_FUZZ_CHECK(free ? grid(y, x) == 0.0f : offroad::is_lethal(grid(y, x)), "cost grid value");
      }
    }
  }
}

void check_scenarios(std::string_view text, const std::vector<std::string_view>& lines) {
  std::vector<offroad::MovingAiProblem> problems;
  try {
    problems = offroad::parse_movingai_scenarios(text, "fuzz.scen");
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(e.file() == "fuzz.scen", "scen ParseError does not name the file");
    OFFROAD_FUZZ_CHECK(e.line() >= 1 && e.line() <= static_cast<long>(lines.size()) + 1,
                       "scen ParseError line outside the file");
    return;
  }
  OFFROAD_FUZZ_CHECK(!lines.empty(), "an empty scenario file was accepted");
  std::size_t expected = 0;
  std::size_t k = 0;
  for (std::size_t i = 1; i < lines.size(); ++i) {
    if (blank(lines[i])) continue;
    ++expected;
    OFFROAD_FUZZ_CHECK(k < problems.size() && problems[k].line == static_cast<long>(i + 1),
                       "problem line numbers do not follow the non-blank lines");
    ++k;
  }
  OFFROAD_FUZZ_CHECK(problems.size() == expected, "problems != non-blank lines after the version line");
  for (const offroad::MovingAiProblem& p : problems) {
    OFFROAD_FUZZ_CHECK(p.bucket >= 0, "negative bucket");
    OFFROAD_FUZZ_CHECK(!p.map.empty(), "empty map column accepted");
    OFFROAD_FUZZ_CHECK(p.map_width >= 1 && p.map_width <= 32768 && p.map_height >= 1 && p.map_height <= 32768,
                       "scenario map size outside [1, 32768]");
    OFFROAD_FUZZ_CHECK(p.start_x >= 0 && p.start_x < p.map_width && p.goal_x >= 0 && p.goal_x < p.map_width,
                       "x outside the scenario's map");
    OFFROAD_FUZZ_CHECK(p.start_y >= 0 && p.start_y < p.map_height && p.goal_y >= 0 && p.goal_y < p.map_height,
                       "y outside the scenario's map");
    OFFROAD_FUZZ_CHECK(std::isfinite(p.optimal_length) && p.optimal_length >= 0.0, "bad optimal length accepted");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const std::vector<std::string_view> lines = split_lines(text);
  check_map(text, lines);
  check_scenarios(text, lines);
  return 0;
}
