// offroad_scan2map as a user runs it: real and synthetic scans in, .npy files and the summary
// line out, and the documented failures (exit status 2, one line naming the file, no output).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"
#include "offroad_test_data.hpp"
#include "offroad_tool_test.hpp"

namespace {

namespace fs = std::filesystem;

using offroad::test::ToolRun;

class Scan2MapTool : public offroad::test::ToolTest {
 protected:
  Scan2MapTool() : ToolTest(OFFROAD_SCAN2MAP_EXE, "offroad_scan2map_test_") {}

  fs::path write_kitti(const std::string& name, const std::vector<float>& xyzi) const {
    const fs::path path = dir_ / name;
    std::ofstream f(path, std::ios::binary);
    f.write(reinterpret_cast<const char*>(xyzi.data()), static_cast<std::streamsize>(xyzi.size() * sizeof(float)));
    return path;
  }
};

/// The last line's key=value pairs.
std::string summary_field(const std::string& out, const std::string& key) {
  const auto last = out.rfind("points_in=");
  const auto at = out.find(key + "=", last);
  if (last == std::string::npos || at == std::string::npos) return "";
  const auto begin = at + key.size() + 1;
  return out.substr(begin, out.find_first_of(" \n", begin) - begin);
}

TEST_F(Scan2MapTool, SyntheticScanLandsInTheExpectedCells) {
  // Sensor at (10, -5, 2) yawed by 90 degrees: sensor +x is world +y.
  const std::vector<float> pts = {
      1.0f,  0.0f,  -2.0f, 5.0f,  // world (10, -4, 0)
      1.0f,  0.0f,  -1.2f, 5.0f,  // same cell, 0.8 m higher -> obstacle
      0.0f,  0.0f,  0.0f,  7.0f,  // "no return": dropped
      0.0f,  -3.0f, -1.5f, 1.0f,  // world (13, -5, 0.5)
      50.0f, 0.0f,  0.0f,  1.0f,  // beyond the 25 m ROI radius
  };
  const fs::path scan = write_kitti("scan.bin", pts);
  const ToolRun r =
      run("--kitti " + scan.string() + " --pose 10,-5,2,0,0,1.5707963267948966 --size 64 --resolution 0.5 " + "--out " +
          (dir_ / "out").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(summary_field(r.out, "points_in"), "5");
  EXPECT_EQ(summary_field(r.out, "points_used"), "3");
  EXPECT_EQ(summary_field(r.out, "points_rejected"), "2");
  EXPECT_EQ(summary_field(r.out, "cells_observed"), "2");
  EXPECT_EQ(summary_field(r.out, "obstacles"), "1");

  const auto max_h = offroad::read_npy_float32((dir_ / "out" / "max_height.npy").string());
  const auto min_h = offroad::read_npy_float32((dir_ / "out" / "min_height.npy").string());
  const auto cert = offroad::read_npy_float32((dir_ / "out" / "certainty.npy").string());
  const auto obst = offroad::read_npy_float32((dir_ / "out" / "obstacle.npy").string());
  ASSERT_EQ(max_h.rows(), 64);
  ASSERT_EQ(max_h.cols(), 64);
  // Map centred on (10, -5): view cell = floor(p / 0.5) - floor(c / 0.5) + 32.
  auto cell = [](double x, double y) {
    return Eigen::Vector2i(static_cast<int>(std::floor(x / 0.5) - 20 + 32),
                           static_cast<int>(std::floor(y / 0.5) + 10 + 32));
  };
  const Eigen::Vector2i a = cell(10.0, -4.0);
  const Eigen::Vector2i b = cell(13.0, -5.0);
  EXPECT_NEAR(max_h(a.y(), a.x()), 0.8f, 1e-5f);
  EXPECT_NEAR(min_h(a.y(), a.x()), 0.0f, 1e-5f);
  EXPECT_EQ(obst(a.y(), a.x()), 1.0f);
  EXPECT_NEAR(max_h(b.y(), b.x()), 0.5f, 1e-5f);
  EXPECT_EQ(obst(b.y(), b.x()), 0.0f);
  EXPECT_EQ(cert.sum(), 2.0f);
  EXPECT_EQ(max_h.isNaN().count(), 64 * 64 - 2);
  for (const char* stem :
       {"max_height", "min_height", "certainty", "obstacle", "height_filled", "certainty_filled", "gradient", "cost"}) {
    EXPECT_TRUE(fs::exists(dir_ / "out" / (std::string(stem) + ".png"))) << stem;
    const auto layer = offroad::read_npy_float32((dir_ / "out" / (std::string(stem) + ".npy")).string());
    EXPECT_EQ(layer.rows(), 64) << stem;
    EXPECT_EQ(layer.cols(), 64) << stem;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out" / ".offroad_scan2map.partial"));  // the staging folder is gone
  // The composed layers: the obstacle cell keeps its height and costs at least the obstacle cost;
  // with the default 0.6 m robot radius at 0.5 m cells its 4-neighbours are inflated, the cells
  // two away are not.
  const auto filled = offroad::read_npy_float32((dir_ / "out" / "height_filled.npy").string());
  const auto cost = offroad::read_npy_float32((dir_ / "out" / "cost.npy").string());
  EXPECT_EQ(filled(a.y(), a.x()), max_h(a.y(), a.x()));
  EXPECT_EQ(cost(a.y(), a.x()), 100.0f);  // step 0.8 m: an obstacle, not lethal (> 1 m)
  EXPECT_EQ(cost(a.y(), a.x() + 1), 100.0f);
  EXPECT_LT(cost(a.y(), a.x() + 2), 100.0f);
  EXPECT_LT(cost(b.y(), b.x()), 100.0f);

  // --robot-radius: 1.0 m = 2 cells reaches two cells away.
  const ToolRun wide =
      run("--kitti " + scan.string() +
          " --pose 10,-5,2,0,0,1.5707963267948966 --size 64 --resolution 0.5 --robot-radius 1.0 --out " +
          (dir_ / "wide").string());
  ASSERT_EQ(wide.status, 0) << wide.err;
  const auto wide_cost = offroad::read_npy_float32((dir_ / "wide" / "cost.npy").string());
  EXPECT_EQ(wide_cost(a.y(), a.x() + 2), 100.0f);
  EXPECT_LT(wide_cost(a.y(), a.x() + 3), 100.0f);
  EXPECT_EQ(run("--kitti " + scan.string() + " --robot-radius -1 --out " + (dir_ / "bad").string()).status, 2);
  EXPECT_TRUE(!fs::exists(dir_ / "bad") || fs::is_empty(dir_ / "bad"));
}

TEST_F(Scan2MapTool, PcdInputGivesTheSameLayersAsKitti) {
  const fs::path kitti = write_kitti("scan.bin", {1.0f, 2.0f, 0.5f, 0.0f, -3.0f, 1.0f, 0.25f, 0.0f});
  const fs::path pcd = dir_ / "scan.pcd";
  std::ofstream(pcd) << "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
                        "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\nDATA ascii\n1 2 0.5\n-3 1 0.25\n";
  ASSERT_EQ(run("--kitti " + kitti.string() + " --size 32 --out " + (dir_ / "k").string()).status, 0);
  const ToolRun r = run("--pcd " + pcd.string() + " --size 32 --out " + (dir_ / "p").string());
  ASSERT_EQ(r.status, 0) << r.err;
  const auto k = offroad::read_npy_float32((dir_ / "k" / "max_height.npy").string());
  const auto p = offroad::read_npy_float32((dir_ / "p" / "max_height.npy").string());
  ASSERT_EQ(k.rows(), p.rows());
  EXPECT_TRUE((k.isNaN() == p.isNaN()).all());
  EXPECT_TRUE((k.isNaN() || k == p).all());
}

TEST_F(Scan2MapTool, RealRellisScanMatchesTheLibraryCellByCell) {
  OFFROAD_REQUIRE_DATA(scan, "lidar/rellis3d_vlp32c_000104.bin");
  const ToolRun r =
      run("--kitti " + scan.string() + " --pose 3,-2,1.1,0.02,-0.03,0.7 --out " + (dir_ / "out").string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(summary_field(r.out, "points_in"), "37334");

  // The same scan through the library in-process.
  const auto cloud = offroad::read_kitti_scan(scan.string());
  offroad::ScanLayers layers(offroad::WrappingGridParams{});
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(-0.03, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(0.02, Eigen::Vector3d::UnitX()))
          .toRotationMatrix()
          .cast<float>();
  pose.translation() = Eigen::Vector3f(3.0f, -2.0f, 1.1f);
  const auto stats = offroad::ScanRasterizer().rasterize(cloud.cloud.points(), pose, layers);
  EXPECT_EQ(summary_field(r.out, "points_used"), std::to_string(stats.points_used));
  EXPECT_EQ(summary_field(r.out, "obstacles"), std::to_string(stats.obstacle_cells));
  offroad::GridArray<float> expected;
  layers.extract(offroad::ScanLayer::kMinHeight, expected);
  const auto got = offroad::read_npy_float32((dir_ / "out" / "min_height.npy").string());
  ASSERT_EQ(got.rows(), 512);
  EXPECT_TRUE((got.isNaN() == expected.isNaN()).all());
  EXPECT_TRUE((got.isNaN() || got == expected).all());

  // The composed layers equal TerrainMapper's (n = 1, defaults) in-process, bit for bit.
  offroad::TerrainMapperParams params;
  params.scans = 1;
  offroad::TerrainMapper<> mapper(params);
  mapper.update(cloud.cloud.points(), pose);
  const std::pair<const char*, const offroad::GridArray<float>*> composed[] = {
      {"height_filled", &mapper.height_filled()},
      {"certainty_filled", &mapper.certainty_filled()},
      {"gradient", &mapper.slope()},
      {"cost", &mapper.cost()}};
  for (const auto& [stem, want] : composed) {
    const auto file = offroad::read_npy_float32((dir_ / "out" / (std::string(stem) + ".npy")).string());
    ASSERT_EQ(file.rows(), 512) << stem;
    ASSERT_EQ(file.cols(), 512) << stem;
    EXPECT_TRUE((file.isNaN() == want->isNaN()).all()) << stem;
    EXPECT_TRUE((file.isNaN() || file == *want).all()) << stem;
    EXPECT_TRUE(fs::exists(dir_ / "out" / (std::string(stem) + ".png"))) << stem;
  }
  EXPECT_GT(mapper.stats().fill.filled, 1000);
  EXPECT_GT((mapper.cost() == offroad::kLethalCost).count(), 0);
  EXPECT_EQ(mapper.stats().scan.obstacle_cells, stats.obstacle_cells);
}

TEST_F(Scan2MapTool, MissingFileFailsWithOneLineAndNoOutput) {
  const ToolRun r = run("--kitti " + (dir_ / "nope.bin").string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("nope.bin"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_TRUE(!fs::exists(dir_ / "out") || fs::is_empty(dir_ / "out"));
}

TEST_F(Scan2MapTool, TruncatedFileFailsWithNoPartialOutput) {
  const fs::path scan = dir_ / "short.bin";
  std::ofstream(scan, std::ios::binary) << std::string(17, 'x');
  const ToolRun r = run("--kitti " + scan.string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("short.bin"), std::string::npos) << r.err;
  EXPECT_TRUE(!fs::exists(dir_ / "out") || fs::is_empty(dir_ / "out"));
}

TEST_F(Scan2MapTool, MalformedPcdAndKittiNameFileAndPositionWithNoPartialOutput) {
  // Each malformed kind through the tool: exit status 2, exactly one line "offroad_scan2map:
  // FILE:POSITION: problem" on stderr, nothing on stdout, nothing in the output folder.
  const std::string header =
      "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nCOUNT 1 1 1\nWIDTH 2\nHEIGHT 1\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 2\n";
  struct Case {
    std::string name, flag, bytes, where;
  };
  const Case cases[] = {
      {"bad_header.pcd", "--pcd", "VERSION .7\nFIELDS x y z\nSIZE 4 4 four\n", ":3: "},
      {"bad_value.pcd", "--pcd", header + "DATA ascii\n1 2 0.5\n-3 x 0.25\n", ":12: "},
      {"short_ascii.pcd", "--pcd", header + "DATA ascii\n1 2 0.5\n", ""},
      {"short_binary.pcd", "--pcd", header + "DATA binary\n" + std::string(20, '\0'), "offset"},
      {"crlf_bad.pcd", "--pcd", "VERSION .7\r\nFIELDS x y z\r\nSIZE 4 4\r\n", ":3: "},
      {"empty.bin", "--kitti", "", ""},
      {"truncated.bin", "--kitti", std::string(16 * 3 + 5, '\1'), "offset"},
  };
  for (const Case& c : cases) {
    const fs::path file = dir_ / c.name;
    std::ofstream(file, std::ios::binary) << c.bytes;
    const fs::path out = dir_ / ("out_" + c.name);
    const ToolRun r = run(c.flag + " " + file.string() + " --out " + out.string());
    EXPECT_EQ(r.status, 2) << c.name;
    EXPECT_EQ(r.err.rfind("offroad_scan2map: " + file.string(), 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.where), std::string::npos) << c.name << ": " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << c.name << ": " << r.out;
    EXPECT_TRUE(!fs::exists(out) || fs::is_empty(out)) << c.name;
  }
}

TEST_F(Scan2MapTool, BadArgumentsExitWithStatusTwo) {
  const fs::path scan = write_kitti("scan.bin", {1.0f, 1.0f, 1.0f, 0.0f});
  for (const std::string& args : {"--kitti " + scan.string(), "--kitti " + scan.string() + " --out x --size abc",
                                  "--kitti " + scan.string() + " --out x --pose 1,2,3",
                                  "--kitti " + scan.string() + " --out x --resolution -1", std::string("--out x")}) {
    const ToolRun r = run(args);
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_FALSE(r.err.empty()) << args;
  }
}

}  // namespace
