// offroad_demo --params FILE as a user runs it: a valid file changes exactly what it names (seen
// through --print-params), and every malformed file ends with exit status 2, one line on stderr
// naming the file and the line, nothing on stdout and no output folder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

#include "offroad_tool_test.hpp"

namespace {

namespace fs = std::filesystem;

using offroad::test::ToolRun;

class DemoParamsTool : public offroad::test::ToolTest {
 protected:
  DemoParamsTool() : ToolTest(OFFROAD_DEMO_EXE, "offroad_demo_params_test_") {}
};

TEST_F(DemoParamsTool, TheExampleFileIsTheDefaultAndAFileChangesWhatItNames) {
  const ToolRun defaults = run("--print-params");
  ASSERT_EQ(defaults.status, 0) << defaults.err;
  const ToolRun example =
      run("--params \"" + std::string(OFFROAD_SOURCE_DIR) + "/examples/params/warthog_vlp32c.params\" --print-params");
  ASSERT_EQ(example.status, 0) << example.err;
  EXPECT_EQ(example.out, defaults.out);
  EXPECT_NE(defaults.out.find("\ncontroller = sampler\n"), std::string::npos);

  const fs::path mine = write("mine.params",
                              "# a robot with a smaller map\r\n[mapper]\r\ngrid.size_cells = 256\r\n"
                              "[pipeline]\r\ncontroller = pure_pursuit\r\n");
  const ToolRun r = run("--params " + mine.string() + " --print-params");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("\ngrid.size_cells = 256\n"), std::string::npos);
  EXPECT_NE(r.out.find("\ncontroller = pure_pursuit\n"), std::string::npos);
  EXPECT_NE(r.out.find("\ngrid.resolution_m = 0.2\n"), std::string::npos);  // not named: the preset's
  // --controller on the command line wins over the file.
  const ToolRun flag = run("--params " + mine.string() + " --controller sampler --print-params");
  ASSERT_EQ(flag.status, 0) << flag.err;
  EXPECT_NE(flag.out.find("\ncontroller = sampler\n"), std::string::npos);
}

TEST_F(DemoParamsTool, MalformedFilesFailWithOneLineNamingFileAndLineAndNoOutput) {
  const std::pair<std::string, std::string> cases[] = {
      {"[astar]\ncost_weight = heavy\n", ":2: 'cost_weight' in [astar]: expected a number"},
      {"[astar]\n# ok\ncost_weight = 1 # fine\ncost_weight 2\n", ":4: expected 'key = value'"},
      {"[astar]\nheuristik = octile\n", ":2: unknown key 'heuristik' in [astar]"},
      {"[mapper]\nscans = 3\n[planner]\n", ":3: unknown section [planner]"},
      {"[sampler]\nkeep_best = 3\nkeep_best = 4\n", ":3: duplicate key 'keep_best'"},
      {"[pipeline]\nspeed_mps = 3 m/s\n", ":2: 'speed_mps' in [pipeline]: expected a number"},
      {"[pipeline]\nspeed_mps = inf\n", ":2: 'speed_mps' in [pipeline]: 'inf' must be finite"},
      {"[mapper]\r\ngrid.resolution_m = -0.2\r\n", ":2: [mapper] invalid parameter 'resolution_m'"},
      {"[sampler]\nomega_samples = 0\n", ":2: [sampler] invalid parameter 'omega_samples'"},
      {"scans = 3\n", ":1: key 'scans' before the first [section]"},
  };
  int i = 0;
  for (const auto& [text, want] : cases) {
    const fs::path file = write("bad" + std::to_string(i++) + ".params", text);
    const fs::path out = dir_ / ("out" + std::to_string(i));
    const ToolRun r = run("--scenario cones --params " + file.string() + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << text;
    EXPECT_EQ(r.err.rfind("offroad_demo: " + file.string() + want, 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST_F(DemoParamsTool, MissingFileFailsWithOneLine) {
  const ToolRun r = run("--params " + (dir_ / "nope.params").string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("nope.params"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(r.out.empty());
  EXPECT_FALSE(fs::exists(dir_ / "out"));
}

}  // namespace
