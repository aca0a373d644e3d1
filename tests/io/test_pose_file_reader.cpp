// Pose files: the real KITTI 00 poses with their calibration against the README's facts and an
// independent 4x4 computation, the same poses through the matrix and tum formats, and every
// refusal with its file:line.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "io_test_helpers.hpp"
#include "offroad/io/pose_file_reader.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::PoseFormat;
using offroad::test::expect_parse_error;

/// Largest entry of R^T R - I.
double orthonormal_error(const Eigen::Matrix3d& r) {
  return (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

/// The rows of a text file of numbers, read with iostreams (independently of the reader).
std::vector<std::vector<double>> number_rows(const std::string& path, std::size_t skip_tokens = 0) {
  std::ifstream in(path);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream words(line);
    std::string word;
    for (std::size_t k = 0; k < skip_tokens; ++k) words >> word;
    std::vector<double> row;
    double v = 0;
    while (words >> v) row.push_back(v);
    if (!row.empty()) rows.push_back(row);
  }
  return rows;
}

Eigen::Matrix4d matrix_of_3x4(const std::vector<double>& v) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = v[static_cast<std::size_t>(4 * r + c)];
  }
  return m;
}

TEST(PoseFormat, NamesRoundTrip) {
  for (PoseFormat f : {PoseFormat::kKitti, PoseFormat::kMatrix, PoseFormat::kTum}) {
    EXPECT_EQ(offroad::parse_pose_format(offroad::to_string(f)), f);
  }
  EXPECT_EQ(offroad::to_string(PoseFormat::kKitti), "kitti");
  EXPECT_EQ(offroad::to_string(PoseFormat::kMatrix), "matrix");
  EXPECT_EQ(offroad::to_string(PoseFormat::kTum), "tum");
  EXPECT_FALSE(offroad::parse_pose_format("KITTI").has_value());
  EXPECT_FALSE(offroad::parse_pose_format("").has_value());
}

TEST(PoseFileReader, RealKitti00PosesWithCalibAreTheLidarTrack) {
  OFFROAD_REQUIRE_DATA(poses, "sequences/kitti00_000000-000015/poses.txt");
  OFFROAD_REQUIRE_DATA(calib, "sequences/kitti00_000000-000015/calib.txt");
  const Eigen::Isometry3d tr = offroad::read_kitti_calib_tr(calib.string());
  const offroad::PoseTrack track = offroad::read_pose_file(poses.string(), PoseFormat::kKitti, tr);
  ASSERT_EQ(track.lidar_to_world.size(), 16u);
  EXPECT_TRUE(track.stamps_s.empty());

  // Independently: Tr from the Tr: line and each P as plain 4x4 matrices, general inverse.
  std::vector<double> tr_numbers;
  for (const auto& row : number_rows(calib.string(), 1)) {
    if (row.size() == 12) tr_numbers = row;  // the last 12-number line is Tr:
  }
  const Eigen::Matrix4d tr_matrix = matrix_of_3x4(tr_numbers);
  EXPECT_LT((tr.matrix() - tr_matrix).cwiseAbs().maxCoeff(), 1e-15);
  const auto p_rows = number_rows(poses.string());
  ASSERT_EQ(p_rows.size(), 16u);
  double path_m = 0.0, xy_path_m = 0.0, max_abs_z = 0.0;
  for (std::size_t i = 0; i < 16; ++i) {
    const Eigen::Isometry3d& t = track.lidar_to_world[i];
    const Eigen::Matrix4d expected = tr_matrix.inverse() * matrix_of_3x4(p_rows[i]) * tr_matrix;
    EXPECT_LT((t.matrix() - expected).cwiseAbs().maxCoeff(), 1e-9) << "pose " << i;
    EXPECT_LT(orthonormal_error(t.linear()), 1e-6) << "pose " << i;
    EXPECT_NEAR(t.linear().determinant(), 1.0, 1e-6) << "pose " << i;
    if (i > 0) {
      const Eigen::Vector3d step = t.translation() - track.lidar_to_world[i - 1].translation();
      path_m += step.norm();
      xy_path_m += step.head<2>().norm();
    }
    max_abs_z = std::max(max_abs_z, std::abs(t.translation().z()));
  }
  EXPECT_LT((track.lidar_to_world[0].matrix() - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-6);
  std::printf("[ kitti00  ] path %.4f m, xy path %.4f m, max |z| %.4f m\n", path_m, xy_path_m, max_abs_z);
  EXPECT_NEAR(path_m, 12.9, 0.1);  // README: 12.9 m of driving
  // The lidar frame is z up and the car drives a road: the travel is in x and y (0.33 m of
  // climb over 12.9 m here, a 1.5 degree slope; without Tr, z would be the camera's forward axis).
  EXPECT_LT(max_abs_z, 0.05 * xy_path_m);
  // Forward is +x in the Velodyne frame: the car drives ahead, not sideways.
  EXPECT_GT(track.lidar_to_world[15].translation().x(), 12.0);
}

/// `t` with its rotation made exactly orthonormal through a unit quaternion.
Eigen::Isometry3d orthonormalised(const Eigen::Isometry3d& t) {
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.linear() = Eigen::Quaterniond(t.linear()).normalized().toRotationMatrix();
  out.translation() = t.translation();
  return out;
}

TEST(PoseFileReader, TheSamePosesAsMatrixAndTumTextReadBackEqual) {
  OFFROAD_REQUIRE_DATA(poses, "sequences/kitti00_000000-000015/poses.txt");
  OFFROAD_REQUIRE_DATA(calib, "sequences/kitti00_000000-000015/calib.txt");
  const offroad::PoseTrack track =
      offroad::read_pose_file(poses.string(), PoseFormat::kKitti, offroad::read_kitti_calib_tr(calib.string()));
  std::string matrix_text = "# 16 numbers a line\n", tum_text = "# t x y z qx qy qz qw\n";
  std::vector<Eigen::Isometry3d> expected;
  char line[512];
  for (std::size_t i = 0; i < track.lidar_to_world.size(); ++i) {
    expected.push_back(orthonormalised(track.lidar_to_world[i]));
    const Eigen::Matrix4d& m = expected.back().matrix();
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        std::snprintf(line, sizeof line, "%.17g%c", m(r, c), r == 3 && c == 3 ? '\n' : ' ');
        matrix_text += line;
      }
    }
    const Eigen::Quaterniond q(expected.back().linear());
    const Eigen::Vector3d p = expected.back().translation();
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\r\n", 0.1 * double(i), p.x(),
                  p.y(), p.z(), q.x(), q.y(), q.z(), q.w());
    tum_text += line;
    if (i == 7) tum_text += "\n";  // a blank line in the middle
  }
  const offroad::PoseTrack as_matrix = offroad::parse_pose_text(matrix_text, "m.txt", PoseFormat::kMatrix);
  const offroad::PoseTrack as_tum = offroad::parse_pose_text(tum_text, "t.txt", PoseFormat::kTum);
  ASSERT_EQ(as_matrix.lidar_to_world.size(), expected.size());
  ASSERT_EQ(as_tum.lidar_to_world.size(), expected.size());
  ASSERT_EQ(as_tum.stamps_s.size(), expected.size());
  EXPECT_TRUE(as_matrix.stamps_s.empty());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_LT((expected[i].matrix() - track.lidar_to_world[i].matrix()).cwiseAbs().maxCoeff(), 1e-6) << i;
    EXPECT_LT((as_matrix.lidar_to_world[i].matrix() - expected[i].matrix()).cwiseAbs().maxCoeff(), 1e-9) << i;
    EXPECT_LT((as_tum.lidar_to_world[i].matrix() - expected[i].matrix()).cwiseAbs().maxCoeff(), 1e-9) << i;
    EXPECT_DOUBLE_EQ(as_tum.stamps_s[i], 0.1 * double(i));
  }
}

TEST(PoseFileReader, KittiPosesWithoutCalibAreTheCameraPoses) {
  const std::string text = "1 0 0 1.5  0 0 -1 2.5  0 1 0 -3.5\n";  // 90 deg about x
  const offroad::PoseTrack t = offroad::parse_pose_text(text, "p.txt", PoseFormat::kKitti);
  ASSERT_EQ(t.lidar_to_world.size(), 1u);
  Eigen::Matrix4d expected;
  expected << 1, 0, 0, 1.5, 0, 0, -1, 2.5, 0, 1, 0, -3.5, 0, 0, 0, 1;
  EXPECT_EQ(t.lidar_to_world[0].matrix(), expected);
}

TEST(PoseFileReader, TumQuaternionIsNormalisedWithinTolerance) {
  // A 90 deg turn about z, its quaternion scaled by 1.0005: accepted and normalised.
  const double s = 1.0005, h = std::sqrt(0.5);
  char text[256];
  std::snprintf(text, sizeof text, "5 1 2 3 0 0 %.17g %.17g\n", s * h, s * h);
  const offroad::PoseTrack t = offroad::parse_pose_text(text, "t.txt", PoseFormat::kTum);
  ASSERT_EQ(t.lidar_to_world.size(), 1u);
  const Eigen::Vector3d x_axis = t.lidar_to_world[0].linear() * Eigen::Vector3d::UnitX();
  EXPECT_LT((x_axis - Eigen::Vector3d::UnitY()).norm(), 1e-12);
  EXPECT_LT((t.lidar_to_world[0].translation() - Eigen::Vector3d(1, 2, 3)).norm(), 1e-15);
  EXPECT_EQ(t.stamps_s[0], 5.0);
}

const char* const kIdentity12 = "1 0 0 0 0 1 0 0 0 0 1 0";

/// `bad` as line 4 of a file whose lines 1-3 are a good pose, a comment and a blank line.
std::string at_line_4(const std::string& good, const std::string& bad) { return good + "\n# comment\n\n" + bad + "\n"; }

TEST(PoseFileReader, EveryRefusalNamesFileAndLine) {
  const std::string k = kIdentity12;
  const auto kitti = [&](const std::string& bad) {
    return [text = at_line_4(k, bad)] { offroad::parse_pose_text(text, "poses.txt", PoseFormat::kKitti); };
  };
  expect_parse_error(kitti("1 0 0 0 0 1 0 0 0 0 1"), {"poses.txt:4: ", "expected 12 numbers", "found 11"});
  expect_parse_error(kitti("1 0 0 0 0 1 0 0 0 0 1 0 7"), {"poses.txt:4: ", "expected 12 numbers", "found 13"});
  expect_parse_error(kitti("1 0 0 0 abc 1 0 0 0 0 1 0"), {"poses.txt:4: ", "value 5 'abc' is not a number"});
  expect_parse_error(kitti("1 nan 0 0 0 1 0 0 0 0 1 0"), {"poses.txt:4: ", "value 2 'nan' is not finite"});
  expect_parse_error(kitti("1 0 0 1e999 0 1 0 0 0 0 1 0"), {"poses.txt:4: ", "value 4 '1e999' is not finite"});
  expect_parse_error(kitti("1.1 0 0 0 0 1 0 0 0 0 1 0"),
                     {"poses.txt:4: ", "not a rigid transform: |R^T R - I| = 0.21"});
  expect_parse_error(kitti("0 1 0 0 1 0 0 0 0 0 1 0"), {"poses.txt:4: ", "det(R) = -1", "reflection"});

  const std::string m = "1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1";
  const auto matrix = [&](const std::string& bad) {
    return [text = at_line_4(m, bad)] { offroad::parse_pose_text(text, "m.txt", PoseFormat::kMatrix); };
  };
  expect_parse_error(matrix(k), {"m.txt:4: ", "expected 16 numbers", "found 12"});
  expect_parse_error(matrix("1 0 0 0 0 1 0 0 0 0 1 0 0 0 1 1"), {"m.txt:4: ", "last row", "must be 0 0 0 1"});
  expect_parse_error(matrix("1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 2"), {"m.txt:4: ", "must be 0 0 0 1"});
  expect_parse_error(matrix("1 0 0 0 0 1 0 0 0 0 -1 0 0 0 0 1"), {"m.txt:4: ", "det(R) = -1"});

  const std::string t = "0 0 0 0 0 0 0 1";
  const auto tum = [&](const std::string& bad) {
    return [text = at_line_4(t, bad)] { offroad::parse_pose_text(text, "t.txt", PoseFormat::kTum); };
  };
  expect_parse_error(tum("0 0 0 0 0 0 0.5"), {"t.txt:4: ", "expected 8 numbers", "found 7"});
  expect_parse_error(tum("0 1 2 3 0 0 0 0.5"), {"t.txt:4: ", "quaternion", "norm 0.5", "of 1"});
  expect_parse_error(tum("0 1 2 3 0 0 0 1.002"), {"t.txt:4: ", "quaternion", "norm 1"});
  expect_parse_error(tum("0 1 2 3 0 0 0 inf"), {"t.txt:4: ", "value 8 'inf' is not finite"});

  expect_parse_error([] { offroad::read_pose_file("/nonexistent/poses.txt", PoseFormat::kKitti); },
                     {"/nonexistent/poses.txt: ", "cannot open file"});
}

TEST(PoseFileReader, CalibTrRefusalsNameFileAndLine) {
  const std::string p0 = "P0: 7 0 6 0 0 7 1 0 0 0 1 0\n";
  const auto calib = [](const std::string& text) {
    return [text] { offroad::parse_kitti_calib_tr(text, "calib.txt"); };
  };
  expect_parse_error(calib(p0 + "P1: 7 0 6 0 0 7 1 0 0 0 1 0\n"), {"calib.txt:3: ", "no Tr: line"});
  expect_parse_error(calib(""), {"calib.txt:1: ", "no Tr: line"});
  expect_parse_error(calib(p0 + "Tr: 1 0 0 0 0 1 0 0 0 0 1\n"), {"calib.txt:2: ", "expected 12 numbers", "found 11"});
  expect_parse_error(calib(p0 + "Tr: 1 0 0 0 0 1 0 0 0 0 x 0\n"), {"calib.txt:2: ", "value 11 'x' is not a number"});
  expect_parse_error(calib(p0 + "Tr: 2 0 0 0 0 1 0 0 0 0 1 0\n"), {"calib.txt:2: ", "not a rigid transform"});
  expect_parse_error(calib(p0 + "Tr: " + kIdentity12 + "\nTr: " + kIdentity12 + "\n"),
                     {"calib.txt:3: ", "repeated (first on line 2)"});
  const Eigen::Isometry3d tr =
      offroad::parse_kitti_calib_tr(p0 + "Tr_velo_to_cam: 0 -1 0 1  0 0 -1 2  1 0 0 3\r\n", "calib.txt");
  Eigen::Matrix4d expected;
  expected << 0, -1, 0, 1, 0, 0, -1, 2, 1, 0, 0, 3, 0, 0, 0, 1;
  EXPECT_EQ(tr.matrix(), expected);
  expect_parse_error([] { offroad::read_kitti_calib_tr("/nonexistent/calib.txt"); },
                     {"/nonexistent/calib.txt: ", "cannot open file"});
}

}  // namespace
