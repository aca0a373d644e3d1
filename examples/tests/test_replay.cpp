// offroad_replay as a user runs it: synthetic sequences whose answers are known (a flat plane:
// height error 0, nothing lethal where the vehicle drove; a wall across the trajectory: driven
// cells lethal), the real KITTI 00 sequence and the labelled RELLIS-3D frame end to end, two runs
// byte-identical, the class lists overridden, and the documented failures (exit 2, one line naming
// the file or the option, DIR untouched).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "offroad_test_data.hpp"
#include "offroad_tool_test.hpp"

namespace {

namespace fs = std::filesystem;
using offroad::test::ToolRun;

/// The value of `key` in the last printed line starting with `line_start` (key=value pairs).
std::string replay_field(const std::string& out, const std::string& key, const std::string& line_start = "frames=") {
  std::istringstream lines(out);
  std::string line, found;
  while (std::getline(lines, line)) {
    if (line.rfind(line_start, 0) == 0) found = line;
  }
  std::istringstream words(found);
  std::string word;
  while (words >> word) {
    if (word.rfind(key + "=", 0) == 0) return word.substr(key.size() + 1);
  }
  return "";
}

/// metrics.json without its timing fields (the only thing two runs may differ in).
std::string without_timings(const std::string& json) {
  return std::regex_replace(json, std::regex("\"(map_ms|plan_ms|map_ms_p50|map_ms_max|plan_ms_p50)\": [^,}]+"), "T");
}

class ReplayTool : public offroad::test::ToolTest {
 protected:
  ReplayTool() : ToolTest(OFFROAD_REPLAY_EXE, "offroad_replay_test_") {}

  /// A KITTI .bin scan in the sequence folder `seq`.
  void write_scan(const fs::path& seq, const std::string& name, const std::vector<float>& xyzi) const {
    fs::create_directories(seq);
    std::ofstream f(seq / name, std::ios::binary);
    f.write(reinterpret_cast<const char*>(xyzi.data()), static_cast<std::streamsize>(xyzi.size() * sizeof(float)));
  }

  /// `frames` scans of flat ground at world z = 0 (and a wall at x = wall_x when > 0), seen from
  /// a sensor 1.5 m up driving +x by 1 m a scan; poses as 4 x 4 row-major matrices.
  fs::path flat_sequence(int frames, double wall_x) const {
    const fs::path seq = dir_ / "seq";
    std::string poses;
    for (int k = 0; k < frames; ++k) {
      std::vector<float> pts;
      for (float x = -20.0f; x <= 20.0f; x += 0.1f) {
        for (float y = -20.0f; y <= 20.0f; y += 0.1f) {
          pts.insert(pts.end(), {x, y, -1.5f, 1.0f});
          const float world_x = x + static_cast<float>(k);
          if (wall_x > 0.0 && std::abs(world_x - static_cast<float>(wall_x)) < 0.05f && std::abs(y) < 6.0f) {
            for (float z = -1.4f; z <= 0.5f; z += 0.1f) pts.insert(pts.end(), {x, y, z, 1.0f});
          }
        }
      }
      write_scan(seq, "scan_" + std::to_string(k) + ".bin", pts);
      poses += "1 0 0 " + std::to_string(k) + " 0 1 0 0 0 0 1 1.5 0 0 0 1\n";
    }
    write("poses.txt", poses);
    return seq;
  }

  ToolRun replay(const fs::path& seq, const std::string& args, const std::string& out = "out") const {
    return run(seq.string() + " " + args + " --out " + (dir_ / out).string());
  }

  /// dir_/out as an earlier run left it: one file that a failed run must not touch.
  void keep_previous_output() const {
    fs::create_directories(dir_ / "out");
    write("out/keep.txt", "previous run");
  }

  /// The documented failure: exit 2, nothing on stdout, one stderr line holding every `needle`,
  /// and dir_/out exactly as keep_previous_output() left it.
  void expect_refused(const ToolRun& r, const std::vector<std::string>& needles) const {
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(r.out, "");
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
    EXPECT_EQ(r.err.rfind("offroad_replay: ", 0), 0u) << r.err;
    for (const std::string& n : needles) EXPECT_NE(r.err.find(n), std::string::npos) << n << " not in: " << r.err;
    EXPECT_EQ(offroad::test::slurp(dir_ / "out" / "keep.txt"), "previous run");
    EXPECT_EQ(std::distance(fs::directory_iterator(dir_ / "out"), fs::directory_iterator()), 1) << "out/ changed";
  }

  /// `--poses FILE --pose-format matrix` for the poses flat_sequence() wrote.
  std::string matrix_poses() const { return "--poses " + (dir_ / "poses.txt").string() + " --pose-format matrix"; }

  /// A .label file for `scan` (every point class 0) with `delta` records more or fewer.
  void write_labels(const fs::path& scan, const fs::path& label, long delta) const {
    const long records = static_cast<long>(fs::file_size(scan) / 16) + delta;
    fs::create_directories(label.parent_path());
    write(fs::relative(label, dir_).string(), std::string(static_cast<std::size_t>(4 * records), '\0'));
  }
};

TEST_F(ReplayTool, FlatGroundHasNoHeightErrorAndNothingLethalWhereTheVehicleDrove) {
  const fs::path seq = flat_sequence(6, 0.0);
  const ToolRun r = replay(seq, "--poses " + (dir_ / "poses.txt").string() + " --pose-format matrix");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(replay_field(r.out, "frames"), "6");
  EXPECT_EQ(replay_field(r.out, "height_err_p50"), "0.0000");
  EXPECT_EQ(replay_field(r.out, "height_err_p90"), "0.0000");
  EXPECT_EQ(replay_field(r.out, "driven_lethal"), "0");
  EXPECT_GT(std::stol(replay_field(r.out, "driven_cells")), 0);
  for (const char* f : {"metrics.json", "overview.png", "frames/frame_000000.png", "frames/frame_000005.png",
                        "max_height.npy", "height_filled.npy", "cost.npy", "gradient.npy"}) {
    EXPECT_TRUE(fs::exists(dir_ / "out" / f)) << f;
  }
  EXPECT_FALSE(fs::exists(dir_ / "out" / ".offroad_replay.partial"));
}

TEST_F(ReplayTool, AWallAcrossTheTrajectoryIsDrivenLethal) {
  // The recorded trajectory runs from x = 0 to x = 9 through the wall at x = 8: every frame from
  // which the wall is in the trajectory ahead counts it.
  const fs::path seq = flat_sequence(10, 8.0);
  const ToolRun r = replay(seq, "--poses " + (dir_ / "poses.txt").string() + " --pose-format matrix");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_GT(std::stol(replay_field(r.out, "driven_lethal")), 0) << r.out;
}

TEST_F(ReplayTool, ScansGoInNaturalNumberOrderAndSelectionPicksFrames) {
  const fs::path seq = flat_sequence(12, 0.0);  // scan_0 ... scan_11: bytewise, scan_10 < scan_2
  const ToolRun r =
      replay(seq, "--poses " + (dir_ / "poses.txt").string() + " --pose-format matrix --first 1 --every 5");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(replay_field(r.out, "frames"), "3");  // scans 1, 6, 11
  const std::string json = offroad::test::slurp(dir_ / "out" / "metrics.json");
  const auto s1 = json.find("\"scan_1.bin\""), s6 = json.find("\"scan_6.bin\""), s11 = json.find("\"scan_11.bin\"");
  ASSERT_NE(s1, std::string::npos);
  EXPECT_LT(s1, s6);
  EXPECT_LT(s6, s11);
  EXPECT_EQ(replay_field(r.out, "height_err_p50"), "0.0000");  // the recorded poses place each scan exactly
}

TEST_F(ReplayTool, KittiSequenceEndToEndAndTwoRunsAgree) {
  OFFROAD_REQUIRE_DATA(seq, "sequences/kitti00_000000-000015/poses.txt");
  const fs::path folder = seq.parent_path();
  const ToolRun a = replay(folder, "", "a");
  ASSERT_EQ(a.status, 0) << a.err;
  EXPECT_EQ(replay_field(a.out, "frames"), "16");
  EXPECT_EQ(replay_field(a.out, "driven_lethal"), "0") << a.out;   // the car drove there
  EXPECT_GT(std::stol(replay_field(a.out, "driven_cells")), 200);  // 12.9 m of driving, 0.2 m cells
  EXPECT_LT(std::stod(replay_field(a.out, "height_err_p50")), 0.1) << a.out;
  const ToolRun b = replay(folder, "", "b");
  ASSERT_EQ(b.status, 0) << b.err;
  for (const char* f : {"frames/frame_000007.png", "overview.png", "cost.npy", "max_height.npy"}) {
    EXPECT_EQ(offroad::test::slurp(dir_ / "a" / f), offroad::test::slurp(dir_ / "b" / f)) << f;
  }
  EXPECT_EQ(without_timings(offroad::test::slurp(dir_ / "a" / "metrics.json")),
            without_timings(offroad::test::slurp(dir_ / "b" / "metrics.json")));
}

TEST_F(ReplayTool, LabelledRellisFrameIsScored) {
  OFFROAD_REQUIRE_DATA(scan, "lidar/rellis3d_os1_000104.bin");
  const ToolRun r = replay(scan, "--labels " + scan.parent_path().string());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(replay_field(r.out, "frames"), "1");
  const std::string obstacle_cells = replay_field(r.out, "cells_obstacle", "labels:");
  ASSERT_FALSE(obstacle_cells.empty()) << r.out;
  EXPECT_GT(std::stol(obstacle_cells), 100);
  const double recall = std::stod(replay_field(r.out, "lethal_recall", "labels:"));
  EXPECT_GT(recall, 0.2);
  EXPECT_LE(recall, 1.0);
}

TEST_F(ReplayTool, AWrongCountOfPosesFailsNamingTheFileAndWritesNothing) {
  const fs::path seq = flat_sequence(3, 0.0);
  write("short.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  keep_previous_output();
  const ToolRun r = replay(seq, "--poses " + (dir_ / "short.txt").string() + " --pose-format matrix");
  expect_refused(r, {"short.txt: ", "1 poses for 3 scans"});
}

TEST_F(ReplayTool, ANonRigidPoseFailsNamingTheLine) {
  const fs::path seq = flat_sequence(2, 0.0);
  write("scaled.txt", "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1\n");
  keep_previous_output();
  const ToolRun r = replay(seq, "--poses " + (dir_ / "scaled.txt").string() + " --pose-format matrix");
  expect_refused(r, {"scaled.txt:2: not a rigid transform"});
}

TEST_F(ReplayTool, ATruncatedScanFailsNamingTheFileAndLeavesNoPartialOutput) {
  const fs::path seq = flat_sequence(3, 0.0);
  fs::resize_file(seq / "scan_2.bin", fs::file_size(seq / "scan_2.bin") - 6);
  keep_previous_output();
  const ToolRun r = replay(seq, matrix_poses());
  expect_refused(r, {"scan_2.bin"});  // scans 0 and 1 were mapped and drawn: their figures are gone too
}

TEST_F(ReplayTool, AReplayTimeErrorRemovesAnOutputFolderItCreated) {
  const fs::path seq = flat_sequence(2, 0.0);
  fs::resize_file(seq / "scan_1.bin", fs::file_size(seq / "scan_1.bin") - 6);
  const ToolRun r = replay(seq, matrix_poses(), "new_out");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("scan_1.bin"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "new_out"));
}

TEST_F(ReplayTool, AMissingScanFailsNamingItBeforeThePoseCount) {
  // scan_1.bin is a dangling link: the folder lister passes over it, so without the check the
  // error would blame the pose file (3 poses for 2 scans) instead of the hole in the drive.
  const fs::path seq = flat_sequence(3, 0.0);
  fs::remove(seq / "scan_1.bin");
  fs::create_symlink(dir_ / "nothing_here.bin", seq / "scan_1.bin");
  keep_previous_output();
  const ToolRun r = replay(seq, matrix_poses());
  expect_refused(r, {"scan_1.bin: missing scan", "nothing_here.bin"});
}

TEST_F(ReplayTool, ALabelFileOfTheWrongSizeFailsNamingIt) {
  const fs::path seq = flat_sequence(2, 0.0);
  write_labels(seq / "scan_0.bin", dir_ / "labels" / "scan_0.label", 0);
  write_labels(seq / "scan_1.bin", dir_ / "labels" / "scan_1.label", -1);
  keep_previous_output();
  const ToolRun r = replay(seq, matrix_poses() + " --labels " + (dir_ / "labels").string());
  expect_refused(r, {"scan_1.label: label file of", "does not match its scan"});
}

TEST_F(ReplayTool, AMissingLabelFileFailsNamingItBeforeAnythingIsMapped) {
  const fs::path seq = flat_sequence(2, 0.0);
  write_labels(seq / "scan_0.bin", dir_ / "labels" / "scan_0.label", 0);
  keep_previous_output();
  const ToolRun r = replay(seq, matrix_poses() + " --labels " + (dir_ / "labels").string());
  expect_refused(r, {(dir_ / "labels" / "scan_1.label").string() + ": missing .label file", "scan_1.bin"});
}

TEST_F(ReplayTool, ATumQuaternionThatIsNotUnitFailsNamingTheLine) {
  const fs::path seq = flat_sequence(2, 0.0);
  write("tum.txt", "0.0 0 0 1.5 0 0 0 1\n0.1 1 0 1.5 0 0 0.5 0.5\n");  // norm 0.707
  keep_previous_output();
  const ToolRun r = replay(seq, "--poses " + (dir_ / "tum.txt").string() + " --pose-format tum");
  expect_refused(r, {"tum.txt:2: quaternion"});
}

TEST_F(ReplayTool, AKittiPoseFileWithoutTrInTheCalibFailsNamingTheCalib) {
  const fs::path seq = flat_sequence(2, 0.0);
  write("kitti.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n1 0 0 1 0 1 0 0 0 0 1 0\n");
  write("calib.txt", "P0: 1 0 0 0 0 1 0 0 0 0 1 0\nP1: 1 0 0 0 0 1 0 0 0 0 1 0\n");
  keep_previous_output();
  const ToolRun r = replay(seq, "--poses " + (dir_ / "kitti.txt").string() + " --pose-format kitti --calib " +
                                    (dir_ / "calib.txt").string());
  expect_refused(r, {"calib.txt:3: no Tr: line"});
}

TEST_F(ReplayTool, AnUnknownOptionFailsNamingIt) {
  const fs::path seq = flat_sequence(1, 0.0);
  keep_previous_output();
  expect_refused(replay(seq, "--frobnicate 3"), {"unknown option '--frobnicate'", "(usage: offroad_replay"});
  // Last on the line, it is still unknown rather than missing a value.
  expect_refused(run(seq.string() + " --out " + (dir_ / "out").string() + " --frobnicate"),
                 {"unknown option '--frobnicate'"});
}

TEST_F(ReplayTool, FirstPastTheEndFailsNamingTheOption) {
  const fs::path seq = flat_sequence(3, 0.0);
  keep_previous_output();
  expect_refused(replay(seq, matrix_poses() + " --first 3"), {"--first 3 is past the last scan", "3 scans"});
}

TEST_F(ReplayTool, ObstacleClassesReplaceTheBuiltInList) {
  OFFROAD_REQUIRE_DATA(scan, "lidar/rellis3d_os1_000104.bin");
  const std::string labels = " --labels " + scan.parent_path().string();
  const ToolRun all = replay(scan, labels, "all");
  ASSERT_EQ(all.status, 0) << all.err;
  const ToolRun trees = replay(scan, labels + " --obstacle-classes 4", "trees");  // RELLIS-3D tree only
  ASSERT_EQ(trees.status, 0) << trees.err;
  const long n_all = std::stol(replay_field(all.out, "cells_obstacle", "labels:"));
  const long n_trees = std::stol(replay_field(trees.out, "cells_obstacle", "labels:"));
  std::printf("obstacle cells: built-in list %ld, trees only %ld\n", n_all, n_trees);
  EXPECT_LT(n_trees, n_all);
  EXPECT_GT(n_trees, 0);
}

TEST_F(ReplayTool, AClassInBothListsOrClassesWithoutLabelsAreRefused) {
  const fs::path scan = flat_sequence(1, 0.0) / "scan_0.bin";  // refused before any file is read
  const std::string labels = " --labels " + dir_.string();
  keep_previous_output();
  // 3 (grass) is one of RELLIS-3D's built-in ground classes.
  expect_refused(replay(scan, labels + " --obstacle-classes 4,3"), {"--obstacle-classes: class 3"});
  expect_refused(replay(scan, labels + " --ground-classes 1,4"), {"--ground-classes: class 4"});
  expect_refused(replay(scan, labels + " --obstacle-classes 4 --ground-classes 1,4"),
                 {"--obstacle-classes and --ground-classes: class 4"});
  expect_refused(replay(scan, labels + " --obstacle-classes 4,x"), {"--obstacle-classes expects class ids"});
  expect_refused(replay(scan, labels + " --ground-classes 70000"), {"--ground-classes expects class ids"});
  expect_refused(replay(scan, "--obstacle-classes 4"), {"--obstacle-classes needs --labels"});
}

TEST_F(ReplayTool, UsageErrorsNameTheArgument) {
  EXPECT_EQ(run("").status, 2);
  const ToolRun r = run((dir_ / "nowhere").string() + " --out " + (dir_ / "out").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("nowhere"), std::string::npos) << r.err;
  const ToolRun f = run((dir_).string() + " --pose-format quaternion --out x");
  EXPECT_EQ(f.status, 2);
  EXPECT_NE(f.err.find("--pose-format"), std::string::npos) << f.err;
}

}  // namespace
