#pragma once
/// \file
/// Readers for the MovingAI grid pathfinding benchmarks (https://movingai.com/benchmarks/grids.html):
/// the `.map` grid and the `.scen` problem list. Both parse from a file or from a memory buffer (the
/// buffer form is what a fuzzer drives); bad input throws offroad::ParseError naming the file and the
/// 1-based line.
///
/// `.map`: `type octile`, `height H`, `width W`, `map`, then H rows of W characters, LF or CRLF.
/// `.` `G` `S` are passable; `@` `O` `T` `W` are blocked (the MovingAI octile rules: water is not
/// passable from land). Row y is the y-th row after `map`, column x the x-th character: cell (x, y).
///
/// `.scen`: `version 1` (or `version 1.0`), then one problem per line, tab-separated:
/// `bucket map width height start_x start_y goal_x goal_y optimal_length`. The map column may be a
/// path (the older hog2 exports write `maps/dao/den520d.map`). Blank lines are skipped.

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"

namespace offroad {

/// A MovingAI map: passability per cell, (x, y) with y the row index in the file.
struct MovingAiMap {
  int width = 0;
  int height = 0;
  /// The map characters row by row (size width * height): the character of cell (x, y) is
  /// `cells[y * width + x]`.
  std::string cells;

  /// True when cell (x, y) is inside the map and passable (`.`, `G` or `S`).
  bool passable(int x, int y) const {
    if (x < 0 || y < 0 || x >= width || y >= height) return false;
    const char c = cells[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
    return c == '.' || c == 'G' || c == 'S';
  }

  /// The map as a cost grid for AStarGrid: 0 for passable cells, kLethalCost for blocked ones;
  /// element (y, x), i.e. GridArray's (iy, ix).
  GridArray<float> cost_grid() const {
    GridArray<float> grid(height, width);
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) grid(y, x) = passable(x, y) ? 0.0f : kLethalCost;
    }
    return grid;
  }

  /// Unit cells with the origin at cell (0, 0): MovingAI lengths are in cells.
  GridGeometry geometry() const {
    GridGeometry g;
    g.width = width;
    g.height = height;
    g.resolution_m = 1.0;
    return g;
  }
};

/// One `.scen` problem.
struct MovingAiProblem {
  int bucket = 0;
  /// The map column as written (a name or a path).
  std::string map;
  int map_width = 0;
  int map_height = 0;
  int start_x = 0;
  int start_y = 0;
  int goal_x = 0;
  int goal_y = 0;
  /// Optimal octile length in cells (no corner cutting, diagonal sqrt(2)).
  double optimal_length = 0.0;
  /// 1-based line of the problem in its file, for messages.
  long line = 0;
};

namespace detail {

/// Splits a buffer into lines (LF or CRLF; a final line without newline counts).
class MovingAiLines {
 public:
  explicit MovingAiLines(std::string_view text) : text_(text) {}
  /// Next line without its terminator; false at the end of the buffer.
  bool next(std::string_view& line) {
    if (pos_ >= text_.size()) return false;
    std::size_t end = text_.find('\n', pos_);
    if (end == std::string_view::npos) end = text_.size();
    line = text_.substr(pos_, end - pos_);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos_ = end + 1;
    ++number_;
    return true;
  }
  long number() const { return number_; }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  long number_ = 0;
};

inline bool movingai_is_space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

inline std::string_view movingai_trim(std::string_view s) {
  while (!s.empty() && movingai_is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && movingai_is_space(s.back())) s.remove_suffix(1);
  return s;
}

/// Parses a whole field as a decimal integer in [lo, hi]; false when it is anything else.
inline bool movingai_parse_int(std::string_view field, long lo, long hi, long& out) {
  if (field.empty() || field.size() > 18) return false;
  std::size_t i = 0;
  bool negative = false;
  if (field[0] == '-' || field[0] == '+') {
    negative = field[0] == '-';
    i = 1;
    if (field.size() == 1) return false;
  }
  long value = 0;
  for (; i < field.size(); ++i) {
    if (field[i] < '0' || field[i] > '9') return false;
    value = value * 10 + (field[i] - '0');
  }
  if (negative) value = -value;
  if (value < lo || value > hi) return false;
  out = value;
  return true;
}

/// Parses a whole field as a finite non-negative decimal number.
inline bool movingai_parse_length(std::string_view field, double& out) {
  if (field.empty() || field.size() > 64) return false;
  for (const char c : field) {
    // strtod also accepts hex, inf and nan; a scenario length is a plain decimal.
    if (!((c >= '0' && c <= '9') || c == '.' || c == 'e' || c == 'E' || c == '+' || c == '-')) return false;
  }
  const std::string copy(field);
  char* end = nullptr;
  errno = 0;
  const double value = std::strtod(copy.c_str(), &end);
  if (end != copy.c_str() + copy.size() || errno == ERANGE || !(value >= 0.0) || !(value < 1e300)) return false;
  out = value;
  return true;
}

/// Reads `key <int>` from a header line.
inline int movingai_header_int(std::string_view line, std::string_view key, const std::string& name, long number) {
  line = movingai_trim(line);
  if (line.substr(0, key.size()) != key || line.size() == key.size() || !movingai_is_space(line[key.size()])) {
    throw ParseError(name, number, "expected '" + std::string(key) + " <n>'");
  }
  long value = 0;
  if (!movingai_parse_int(movingai_trim(line.substr(key.size())), 1, 1 << 15, value)) {
    throw ParseError(name, number, "'" + std::string(key) + "' must be an integer in [1, 32768]");
  }
  return static_cast<int>(value);
}

inline std::string movingai_read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ParseError(path, 0, "cannot open file");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw ParseError(path, 0, "read error");
  return buffer.str();
}

}  // namespace detail

/// Parses a `.map` held in memory; `name` is used in error messages.
inline MovingAiMap parse_movingai_map(std::string_view text, const std::string& name) {
  detail::MovingAiLines lines(text);
  std::string_view line;
  MovingAiMap map;
  if (!lines.next(line) || detail::movingai_trim(line) != "type octile") {
    throw ParseError(name, lines.number() > 0 ? lines.number() : 1, "expected 'type octile'");
  }
  // The header order is fixed in every published map, but height/width are keyed, so accept both.
  for (int k = 0; k < 2; ++k) {
    if (!lines.next(line)) throw ParseError(name, lines.number() + 1, "unexpected end of file in the header");
    const std::string_view t = detail::movingai_trim(line);
    if (t.substr(0, 6) == "height") {
      map.height = detail::movingai_header_int(t, "height", name, lines.number());
    } else {
      map.width = detail::movingai_header_int(t, "width", name, lines.number());
    }
  }
  if (map.width == 0 || map.height == 0)
    throw ParseError(name, lines.number(), "the header needs both width and height");
  if (!lines.next(line) || detail::movingai_trim(line) != "map") {
    throw ParseError(name, lines.number(), "expected 'map'");
  }
  // Reserve no more than the text can hold: a header claiming 32768 x 32768 over a few bytes of
  // rows must fail on the rows, not allocate 1 GiB first.
  map.cells.reserve(std::min(static_cast<std::size_t>(map.width) * static_cast<std::size_t>(map.height), text.size()));
  for (int y = 0; y < map.height; ++y) {
    if (!lines.next(line)) {
      throw ParseError(name, lines.number() + 1,
                       "expected " + std::to_string(map.height) + " map rows, found " + std::to_string(y));
    }
    if (line.size() != static_cast<std::size_t>(map.width)) {
      throw ParseError(name, lines.number(),
                       "row has " + std::to_string(line.size()) + " characters, expected " + std::to_string(map.width));
    }
    for (const char c : line) {
      if (c != '.' && c != 'G' && c != 'S' && c != '@' && c != 'O' && c != 'T' && c != 'W') {
        throw ParseError(name, lines.number(), "unknown map character (expected one of . G S @ O T W)");
      }
    }
    map.cells.append(line.data(), line.size());
  }
  while (lines.next(line)) {
    if (!detail::movingai_trim(line).empty()) throw ParseError(name, lines.number(), "text after the last map row");
  }
  return map;
}

/// Reads a `.map` file.
inline MovingAiMap read_movingai_map(const std::string& path) {
  return parse_movingai_map(detail::movingai_read_file(path), path);
}

/// Parses a `.scen` held in memory; `name` is used in error messages. Start and goal are checked
/// against the width and height columns of their own line.
inline std::vector<MovingAiProblem> parse_movingai_scenarios(std::string_view text, const std::string& name) {
  detail::MovingAiLines lines(text);
  std::string_view line;
  if (!lines.next(line)) throw ParseError(name, 1, "empty file, expected 'version 1'");
  {
    const std::string_view t = detail::movingai_trim(line);
    if (t != "version 1" && t != "version 1.0") throw ParseError(name, 1, "expected 'version 1'");
  }
  std::vector<MovingAiProblem> problems;
  std::string_view fields[9];
  while (lines.next(line)) {
    if (detail::movingai_trim(line).empty()) continue;
    // Columns are tab-separated (the map column may then hold spaces); fall back to any whitespace.
    const bool tabs = line.find('\t') != std::string_view::npos;
    std::size_t count = 0;
    std::size_t pos = 0;
    while (pos <= line.size()) {
      if (!tabs) {
        while (pos < line.size() && detail::movingai_is_space(line[pos])) ++pos;
        if (pos == line.size()) break;
      }
      std::size_t end = pos;
      while (end < line.size() && (tabs ? line[end] != '\t' : !detail::movingai_is_space(line[end]))) ++end;
      if (count == 9) throw ParseError(name, lines.number(), "more than 9 columns");
      fields[count++] = detail::movingai_trim(line.substr(pos, end - pos));
      pos = end + 1;
    }
    if (count != 9) {
      throw ParseError(name, lines.number(), "expected 9 columns, found " + std::to_string(count));
    }
    MovingAiProblem p;
    p.line = lines.number();
    long v[8] = {};
    const char* names[8] = {"bucket", "", "width", "height", "start_x", "start_y", "goal_x", "goal_y"};
    for (int k : {0, 2, 3}) {
      if (!detail::movingai_parse_int(fields[k], k == 0 ? 0 : 1, k == 0 ? (1L << 30) : (1L << 15), v[k])) {
        throw ParseError(name, p.line, std::string("bad ") + names[k] + " column");
      }
    }
    for (int k = 4; k < 8; ++k) {
      const long limit = (k % 2 == 0 ? v[2] : v[3]) - 1;
      if (!detail::movingai_parse_int(fields[k], 0, limit, v[k])) {
        throw ParseError(name, p.line, std::string("bad ") + names[k] + " column (must be a cell of the map)");
      }
    }
    if (fields[1].empty()) throw ParseError(name, p.line, "empty map column");
    if (!detail::movingai_parse_length(fields[8], p.optimal_length)) {
      throw ParseError(name, p.line, "bad optimal_length column");
    }
    p.bucket = static_cast<int>(v[0]);
    p.map = std::string(fields[1]);
    p.map_width = static_cast<int>(v[2]);
    p.map_height = static_cast<int>(v[3]);
    p.start_x = static_cast<int>(v[4]);
    p.start_y = static_cast<int>(v[5]);
    p.goal_x = static_cast<int>(v[6]);
    p.goal_y = static_cast<int>(v[7]);
    problems.push_back(std::move(p));
  }
  return problems;
}

/// Reads a `.scen` file.
inline std::vector<MovingAiProblem> read_movingai_scenarios(const std::string& path) {
  return parse_movingai_scenarios(detail::movingai_read_file(path), path);
}

}  // namespace offroad
