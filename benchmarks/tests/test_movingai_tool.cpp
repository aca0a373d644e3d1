// offroad_movingai MAP SCEN as a user runs it: a tiny valid benchmark solves, and every malformed
// map or scenario file ends with exit status 2, one line on stderr naming the file and the line,
// and nothing on stdout (no problem line is printed before the whole input has been read).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "offroad_tool_test.hpp"

namespace {

namespace fs = std::filesystem;

using offroad::test::ToolRun;

class MovingAiTool : public offroad::test::ToolTest {
 protected:
  MovingAiTool() : ToolTest(OFFROAD_MOVINGAI_EXE, "offroad_movingai_test_") {}
};

// 4 x 3 with a wall in column 2 open only in the bottom row (y = 2). Without corner cutting,
// (0,0) -> (3,0) goes (1,1) (1,2) (2,2) (3,2) (3,1) (3,0): one diagonal and five straight steps.
const std::string kMap = "type octile\nheight 3\nwidth 4\nmap\n..@.\n..@.\n....\n";
const std::string kScen = "version 1\n0\tm.map\t4\t3\t0\t0\t3\t0\t6.41421356\n0\tm.map\t4\t3\t0\t0\t1\t1\t1.41421356\n";

TEST_F(MovingAiTool, ATinyBenchmarkSolves) {
  const fs::path map = write("m.map", kMap);
  const fs::path scen = write("m.scen", kScen);
  const ToolRun r = run(map.string() + " " + scen.string());
  ASSERT_EQ(r.status, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("scenarios=2 mismatches=0"), std::string::npos) << r.out;
}

TEST_F(MovingAiTool, MalformedMapOrScenarioFailsWithOneLineAndNoOutput) {
  struct Case {
    std::string map, scen, bad_file, where;
  };
  const Case cases[] = {
      {"type hex\nheight 3\nwidth 4\nmap\n", kScen, "m.map", ":1: "},
      {"type octile\nheight three\nwidth 4\nmap\n", kScen, "m.map", ":2: "},
      {"type octile\nheight 3\nwidth 4\nmap\n..@.\n..@\n....\n", kScen, "m.map", ":6: "},   // short row
      {"type octile\nheight 3\nwidth 4\nmap\n..@.\n..#.\n....\n", kScen, "m.map", ":6: "},  // unknown character
      {"type octile\nheight 3\nwidth 4\nmap\n..@.\n..@.\n", kScen, "m.map", ":"},           // a row missing
      {"type octile\r\nheight 3\r\nwidth 4\r\nmap\r\n..@.\r\n..@.\r\n....\r\nextra\r\n", kScen, "m.map", ":8: "},
      {kMap, "version 2\n", "m.scen", ":1: "},
      {kMap, "", "m.scen", ":1: "},
      {kMap, "version 1\n0\tm.map\t4\t3\t0\t0\t3\t0\n", "m.scen", ":2: "},  // 8 columns
      {kMap, "version 1\n0\tm.map\t4\t3\t0\t0\t3\t0\t6.4\n0\tm.map\t4\t3\t0\t9\t1\t1\t1.4\n", "m.scen",
       ":3: "},                                                                   // start off the map
      {kMap, "version 1\n0\tm.map\t4\t3\t0\t0\t3\t0\tlong\n", "m.scen", ":2: "},  // bad length
      {kMap, "version 1\n0\tm.map\t8\t8\t0\t0\t3\t0\t6.4\n", "m.scen", ":2: "},   // other map size
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string tag = std::to_string(i++);
    const fs::path map = write(tag + "m.map", c.map);
    const fs::path scen = write(tag + "m.scen", c.scen);
    const ToolRun r = run(map.string() + " " + scen.string());
    const std::string bad = (dir_ / (tag + c.bad_file)).string();
    EXPECT_EQ(r.status, 2) << tag << ": " << r.err;
    EXPECT_EQ(r.err.rfind("offroad_movingai: " + bad + c.where, 0), 0u) << tag << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << tag << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << tag << ": " << r.out;
  }
  const ToolRun missing = run((dir_ / "none.map").string() + " " + (dir_ / "none.scen").string());
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.err.find("none.map"), std::string::npos) << missing.err;
  EXPECT_TRUE(missing.out.empty());
}

}  // namespace
