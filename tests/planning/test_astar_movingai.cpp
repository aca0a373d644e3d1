// AStarGrid on the real MovingAI benchmarks (every problem in Release) and the MovingAI parser.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <random>
#include <string>

#include "astar_reference.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/io/movingai.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad_test_data.hpp"

namespace {

// Release builds solve every problem. Unoptimized (and sanitized) builds are ~30x slower, so they
// solve every 8th problem plus the last (longest) one of each file, unless OFFROAD_FULL_MOVINGAI=1.
std::size_t problem_stride() {
  if (const char* env = std::getenv("OFFROAD_FULL_MOVINGAI"); env != nullptr && std::string(env) == "1") return 1;
#ifdef NDEBUG
  return 1;
#else
  return 8;
#endif
}

offroad::test::RefGrid reference_of(const offroad::MovingAiMap& map) {
  offroad::test::RefGrid grid;
  grid.width = map.width;
  grid.height = map.height;
  grid.cost.resize(static_cast<std::size_t>(map.width) * static_cast<std::size_t>(map.height));
  for (int y = 0; y < map.height; ++y) {
    for (int x = 0; x < map.width; ++x) {
      grid.cost[static_cast<std::size_t>(y * map.width + x)] =
          map.passable(x, y) ? 0.0 : std::numeric_limits<double>::infinity();
    }
  }
  return grid;
}

void solve_all(const std::filesystem::path& map_path, const std::filesystem::path& scen_path,
               offroad::AStarHeuristic heuristic, std::size_t extra_stride) {
  const offroad::MovingAiMap map = offroad::read_movingai_map(map_path.string());
  const auto problems = offroad::read_movingai_scenarios(scen_path.string());
  ASSERT_FALSE(problems.empty());
  const offroad::GridArray<float> costs = map.cost_grid();
  const offroad::CostView view(costs, map.geometry());
  const offroad::test::RefGrid reference = reference_of(map);

  offroad::AStarGridParams params;
  params.heuristic = heuristic;
  params.corner_cutting = offroad::CornerCutting::kForbidden;
  offroad::AStarGrid astar(params);
  offroad::AStarResult result;
  const std::size_t stride = problem_stride() * extra_stride;
  std::size_t solved = 0;
  for (std::size_t i = 0; i < problems.size(); ++i) {
    if (i % stride != 0 && i + 1 != problems.size()) continue;
    const auto& p = problems[i];
    ASSERT_EQ(p.map_width, map.width);
    ASSERT_EQ(p.map_height, map.height);
    const Eigen::Vector2i start(p.start_x, p.start_y);
    const Eigen::Vector2i goal(p.goal_x, p.goal_y);
    astar.plan(view, start, goal, result);
    ASSERT_EQ(result.status, offroad::AStarStatus::kReached) << scen_path << ":" << p.line;
    ASSERT_FALSE(result.start_escaped);
    // The published lengths have 8 decimals (Berlin, random) or 6 significant digits (den520d):
    // a relative tolerance of 1e-5 covers both, and is far below one diagonal-vs-straight change.
    EXPECT_NEAR(result.cost, p.optimal_length, 1e-5 * std::max(1.0, p.optimal_length)) << scen_path << ":" << p.line;
    // Every 16th path is also checked cell by cell: legal moves only, and its cost is what was reported.
    if (i % (16 * stride) == 0) {
      EXPECT_NEAR(reference.check_path(result.cells, start, goal), result.cost, 1e-9 * std::max(1.0, result.cost));
    }
    ++solved;
  }
  std::printf("[ solved   ] %zu of %zu problems of %s\n", solved, problems.size(), map_path.filename().c_str());
}

class MovingAiData : public ::testing::TestWithParam<std::string> {};

TEST_P(MovingAiData, OctileSolvesEveryProblemOptimally) {
  OFFROAD_REQUIRE_DATA(map, "movingai/" + GetParam() + ".map");
  OFFROAD_REQUIRE_DATA(scen, "movingai/" + GetParam() + ".map.scen");
  solve_all(map, scen, offroad::AStarHeuristic::kOctile, 1);
}

// The paper's heuristic expands about twice as many cells: every 4th problem (and the last) is enough.
TEST_P(MovingAiData, EuclideanSolvesEveryFourthProblemOptimally) {
  OFFROAD_REQUIRE_DATA(map, "movingai/" + GetParam() + ".map");
  OFFROAD_REQUIRE_DATA(scen, "movingai/" + GetParam() + ".map.scen");
  solve_all(map, scen, offroad::AStarHeuristic::kEuclidean, 4);
}

std::string map_name(const ::testing::TestParamInfo<std::string>& param_info) {
  std::string name = param_info.param;
  for (char& c : name) {
    if (c == '-') c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Maps, MovingAiData, ::testing::Values("Berlin_0_512", "random512-10-0", "den520d"), map_name);

TEST(MovingAiParser, ReadsMapWithLfAndCrlf) {
  const std::string lf = "type octile\nheight 2\nwidth 3\nmap\n.@T\nGSW\n";
  std::string crlf;
  for (const char c : lf) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  for (const std::string& text : {lf, crlf}) {
    const offroad::MovingAiMap map = offroad::parse_movingai_map(text, "mem.map");
    EXPECT_EQ(map.width, 3);
    EXPECT_EQ(map.height, 2);
    EXPECT_TRUE(map.passable(0, 0));
    EXPECT_FALSE(map.passable(1, 0));
    EXPECT_FALSE(map.passable(2, 0));
    EXPECT_TRUE(map.passable(0, 1));
    EXPECT_TRUE(map.passable(1, 1));
    EXPECT_FALSE(map.passable(2, 1));
    EXPECT_FALSE(map.passable(3, 1));
    const auto grid = map.cost_grid();
    EXPECT_EQ(grid(0, 0), 0.0f);
    EXPECT_TRUE(offroad::is_lethal(grid(0, 1)));
  }
  // A last row without a newline is fine.
  EXPECT_EQ(offroad::parse_movingai_map("type octile\nheight 1\nwidth 2\nmap\n..", "m").width, 2);
}

void expect_parse_error(const std::function<void()>& parse, long line, const std::string& fragment) {
  try {
    parse();
    ADD_FAILURE() << "no ParseError (expected line " << line << ")";
  } catch (const offroad::ParseError& e) {
    EXPECT_EQ(e.file(), "bad.txt");
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    EXPECT_EQ(std::string(e.what()).rfind("bad.txt:" + std::to_string(line) + ":", 0), 0u) << e.what();
  }
}

// Found while writing fuzz_movingai: a 32768 x 32768 header reserved 1 GiB before the rows were
// read; now the reservation is bounded by the text and the short file fails on its rows.
TEST(MovingAiParser, HugeHeaderWithOneRowIsAParseErrorNotAnAllocation) {
  try {
    offroad::parse_movingai_map("type octile\nheight 32768\nwidth 32768\nmap\n..\n", "huge.map");
    ADD_FAILURE() << "expected ParseError";
  } catch (const offroad::ParseError& e) {
    EXPECT_EQ(e.file(), "huge.map");
    EXPECT_EQ(e.line(), 5);
  }
}

TEST(MovingAiParser, MapErrorsNameFileAndLine) {
  auto map = [](const std::string& text) { return [text] { offroad::parse_movingai_map(text, "bad.txt"); }; };
  expect_parse_error(map("type tile\n"), 1, "type octile");
  expect_parse_error(map("type octile\nheight x\n"), 2, "height");
  expect_parse_error(map("type octile\nheight 2\nwidth 0\nmap\n"), 3, "width");
  expect_parse_error(map("type octile\nheight 2\nwidth 2\nmop\n"), 4, "map");
  expect_parse_error(map("type octile\nheight 2\nwidth 2\nmap\n..\n.\n"), 6, "characters");
  expect_parse_error(map("type octile\nheight 2\nwidth 2\nmap\n..\n.x\n"), 6, "character");
  expect_parse_error(map("type octile\nheight 2\nwidth 2\nmap\n..\n"), 6, "rows");
  expect_parse_error(map("type octile\nheight 1\nwidth 2\nmap\n..\n@@\n"), 6, "after");
  EXPECT_THROW(offroad::read_movingai_map("/nonexistent/file.map"), offroad::ParseError);
}

TEST(MovingAiParser, ReadsScenariosWithPathsAndBlankLines) {
  const std::string text =
      "version 1\r\n0\tmaps/dao/den520d.map\t256\t257\t10\t139\t10\t141\t2\r\n"
      "3\tmy map.map\t256\t257\t0\t0\t255\t256\t355.362\r\n\r\n\n";
  const auto problems = offroad::parse_movingai_scenarios(text, "mem.scen");
  ASSERT_EQ(problems.size(), 2u);
  EXPECT_EQ(problems[0].map, "maps/dao/den520d.map");
  EXPECT_EQ(problems[0].start_y, 139);
  EXPECT_EQ(problems[0].goal_y, 141);
  EXPECT_EQ(problems[0].optimal_length, 2.0);
  EXPECT_EQ(problems[0].line, 2);
  EXPECT_EQ(problems[1].bucket, 3);
  EXPECT_EQ(problems[1].map, "my map.map");
  EXPECT_EQ(problems[1].goal_x, 255);
  EXPECT_DOUBLE_EQ(problems[1].optimal_length, 355.362);
  EXPECT_EQ(problems[1].line, 3);
}

TEST(MovingAiParser, ScenarioErrorsNameFileAndLine) {
  auto scen = [](const std::string& text) { return [text] { offroad::parse_movingai_scenarios(text, "bad.txt"); }; };
  const std::string ok = "0\tm.map\t4\t4\t0\t0\t3\t3\t4.24264069\n";
  expect_parse_error(scen(""), 1, "version");
  expect_parse_error(scen("version 2\n" + ok), 1, "version");
  expect_parse_error(scen("version 1\n" + ok + "0\tm.map\t4\t4\t0\t0\t3\n"), 3, "9 columns");
  expect_parse_error(scen("version 1\n" + ok + "0\tm.map\t4\t4\t0\t0\t3\t4\t1\n"), 3, "goal_y");
  expect_parse_error(scen("version 1\n0\tm.map\t4\t4\t-1\t0\t3\t3\t1\n"), 2, "start_x");
  expect_parse_error(scen("version 1\n0\tm.map\t4\t4\t0\t0\t3\t3\tnan\n"), 2, "optimal_length");
  expect_parse_error(scen("version 1\n0\tm.map\t4\t4\t0\t0\t3\t3\t-2\n"), 2, "optimal_length");
  expect_parse_error(scen("version 1\nx\tm.map\t4\t4\t0\t0\t3\t3\t1\n"), 2, "bucket");
  EXPECT_THROW(offroad::read_movingai_scenarios("/nonexistent/file.scen"), offroad::ParseError);
}

}  // namespace

namespace {

// A poor man's fuzzer for the buffer parsers: random byte edits of valid files must either parse
// or throw ParseError, never crash or throw anything else (run under ASan/UBSan in CI).
TEST(MovingAiParser, RandomEditsParseOrThrowParseError) {
  const std::uint64_t seed = 99;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  const std::string map = "type octile\r\nheight 3\r\nwidth 4\r\nmap\r\n.@T.\r\n....\r\nGSW@\r\n";
  const std::string scen = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t2\t3.41421356\n1\tm.map\t4\t3\t1\t1\t2\t1\t1\n";
  const char alphabet[] = ".@TGSW \t\r\n0123456789-+eE.version typemapheightwidth";
  int parsed = 0;
  for (int i = 0; i < 4000; ++i) {
    std::string text = i % 2 == 0 ? map : scen;
    const int edits = 1 + static_cast<int>(rng() % 4);
    for (int e = 0; e < edits; ++e) {
      const std::size_t pos = text.empty() ? 0 : static_cast<std::size_t>(rng() % text.size());
      const char c = alphabet[rng() % (sizeof(alphabet) - 1)];
      switch (rng() % 3) {
        case 0:
          if (!text.empty()) text[pos] = c;
          break;
        case 1:
          text.insert(text.begin() + static_cast<std::ptrdiff_t>(pos), c);
          break;
        default:
          if (!text.empty()) text.erase(pos, 1 + rng() % 3);
          break;
      }
    }
    try {
      if (i % 2 == 0) {
        const auto m = offroad::parse_movingai_map(text, "fuzz.map");
        EXPECT_EQ(m.cells.size(), static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height));
      } else {
        for (const auto& p : offroad::parse_movingai_scenarios(text, "fuzz.scen")) {
          EXPECT_TRUE(p.start_x >= 0 && p.start_x < p.map_width && p.goal_y >= 0 && p.goal_y < p.map_height);
        }
      }
      ++parsed;
    } catch (const offroad::ParseError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("fuzz.", 0), 0u) << e.what();
    }
  }
  // Some edits are harmless (a changed map character): both outcomes occur.
  EXPECT_GT(parsed, 0);
  EXPECT_LT(parsed, 4000);
}

}  // namespace
