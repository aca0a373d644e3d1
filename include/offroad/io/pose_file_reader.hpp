#pragma once
/// \file
/// Pose files of recorded drives (one pose a line: KITTI odometry, row-major 4x4 matrices, TUM)
/// and the Velodyne-to-camera transform of KITTI's calib.txt, read into lidar-to-world
/// transforms. Every error is one ParseError "FILE:LINE: problem".

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/file_bytes.hpp"

namespace offroad {

/// The layout of a pose file's lines.
enum class PoseFormat {
  kKitti,   ///< 12 numbers: row-major 3x4 camera-0 pose (KITTI odometry poses.txt)
  kMatrix,  ///< 16 numbers: row-major 4x4 lidar-to-world
  kTum,     ///< 8 numbers: t x y z qx qy qz qw (TUM RGB-D trajectory format)
};

/// "kitti", "matrix" or "tum".
inline std::string to_string(PoseFormat format) {
  switch (format) {
    case PoseFormat::kMatrix:
      return "matrix";
    case PoseFormat::kTum:
      return "tum";
    default:
      return "kitti";
  }
}

/// The format named by `text` ("kitti", "matrix", "tum", exactly as to_string() writes them).
inline std::optional<PoseFormat> parse_pose_format(std::string_view text) {
  for (PoseFormat f : {PoseFormat::kKitti, PoseFormat::kMatrix, PoseFormat::kTum}) {
    if (text == to_string(f)) return f;
  }
  return std::nullopt;
}

/// The poses of a pose file, one per pose line, in file order.
struct PoseTrack {
  std::vector<Eigen::Isometry3d> lidar_to_world;  ///< p_world = T * p_lidar
  std::vector<double> stamps_s;                   ///< the tum lines' times (empty for the other formats)
};

namespace detail {

/// |R^T R - I| (largest entry) above which a rotation is not a rotation: the files print 6 to 9
/// digits, which leaves errors near 1e-7, while a wrong column order or a scaled matrix is >= 1e-2.
constexpr double kPoseOrthonormalTolerance = 1e-4;
/// |q| - 1 within which a TUM quaternion is taken as a rounded unit quaternion and normalised.
constexpr double kPoseQuaternionNormTolerance = 1e-3;

/// One line of a pose or calibration file, for its error messages.
struct PoseLine {
  const std::string& file;
  long number;

  ParseError fail(const std::string& problem) const { return ParseError(file, number, problem); }
};

inline std::string pose_number_text(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", value);
  return text;
}

/// Parses tokens[first ...] as exactly `count` finite numbers into `out`. `what` names the
/// expected layout in the count error.
inline void read_pose_numbers(const std::vector<std::string_view>& tokens, std::size_t first, std::size_t count,
                              const char* what, const PoseLine& line, double* out) {
  const std::size_t found = tokens.size() - first;
  if (found != count) {
    throw line.fail("expected " + std::to_string(count) + " numbers (" + what + "), found " + std::to_string(found));
  }
  for (std::size_t k = 0; k < count; ++k) {
    const std::string_view token = tokens[first + k];
    if (!parse_double(token, out[k])) {
      throw line.fail("value " + std::to_string(k + 1) + " " + quoted(token) + " is not a number");
    }
    if (!std::isfinite(out[k])) {
      throw line.fail("value " + std::to_string(k + 1) + " " + quoted(token) + " is not finite");
    }
  }
}

/// Throws unless `r` is a rotation: orthonormal within kPoseOrthonormalTolerance and det > 0.
inline void check_rotation(const Eigen::Matrix3d& r, const PoseLine& line) {
  const double error = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(error <= kPoseOrthonormalTolerance)) {
    throw line.fail("not a rigid transform: |R^T R - I| = " + pose_number_text(error) + " exceeds " +
                    pose_number_text(kPoseOrthonormalTolerance));
  }
  const double det = r.determinant();
  if (det < 0.0) throw line.fail("not a rigid transform: det(R) = " + pose_number_text(det) + " (a reflection)");
}

/// The rigid transform of 12 row-major numbers [R | t], checked by check_rotation().
inline Eigen::Isometry3d rigid_from_rows(const double* v, const PoseLine& line) {
  Eigen::Matrix3d r;
  r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
  check_rotation(r, line);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = r;
  t.translation() = Eigen::Vector3d(v[3], v[7], v[11]);
  return t;
}

/// A tum line's pose: translation and a quaternion that is normalised when it is a rounded unit one.
inline Eigen::Isometry3d pose_from_tum(const double* v, const PoseLine& line) {
  Eigen::Quaterniond q(v[7], v[4], v[5], v[6]);  // Eigen's order is w, x, y, z
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= kPoseQuaternionNormTolerance)) {
    throw line.fail("quaternion (qx qy qz qw) has norm " + pose_number_text(norm) + ", not within " +
                    pose_number_text(kPoseQuaternionNormTolerance) + " of 1");
  }
  q.normalize();
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = q.toRotationMatrix();
  t.translation() = Eigen::Vector3d(v[1], v[2], v[3]);
  return t;
}

/// Appends the pose of one non-comment line to `track`.
/// `cam0_to_velo` is the inverse of `velo_to_cam0`.
inline void read_pose_line(const std::vector<std::string_view>& tokens, PoseFormat format,
                           const Eigen::Isometry3d& velo_to_cam0, const Eigen::Isometry3d& cam0_to_velo,
                           const PoseLine& line, PoseTrack& track) {
  double v[16];
  switch (format) {
    case PoseFormat::kKitti: {
      read_pose_numbers(tokens, 0, 12, "kitti: row-major 3x4 camera-0 pose", line, v);
      const Eigen::Isometry3d cam0_pose = rigid_from_rows(v, line);
      track.lidar_to_world.push_back(cam0_to_velo * cam0_pose * velo_to_cam0);
      break;
    }
    case PoseFormat::kMatrix: {
      read_pose_numbers(tokens, 0, 16, "matrix: row-major 4x4 lidar-to-world", line, v);
      if (v[12] != 0.0 || v[13] != 0.0 || v[14] != 0.0 || v[15] != 1.0) {
        throw line.fail("the last row of a 4x4 pose must be 0 0 0 1, got " + pose_number_text(v[12]) + " " +
                        pose_number_text(v[13]) + " " + pose_number_text(v[14]) + " " + pose_number_text(v[15]));
      }
      track.lidar_to_world.push_back(rigid_from_rows(v, line));
      break;
    }
    case PoseFormat::kTum:
      read_pose_numbers(tokens, 0, 8, "tum: t x y z qx qy qz qw", line, v);
      track.lidar_to_world.push_back(pose_from_tum(v, line));
      track.stamps_s.push_back(v[0]);
      break;
  }
}

}  // namespace detail

/// Parses pose text held in memory; `name` is the file name in error messages.
///
/// - kitti: 12 numbers a line, camera-0 poses P; the lidar pose is inv(Tr) * P * Tr with
///   Tr = `velo_to_cam0` (identity when the caller has no calibration: then the poses are P).
/// - matrix: 16 numbers a line, row-major 4x4 lidar-to-world; the last row must be exactly 0 0 0 1.
/// - tum: `t x y z qx qy qz qw`; the quaternion is normalised when its norm is within 1e-3 of 1.
///
/// Blank lines and lines whose first token starts with '#' are skipped; CRLF is accepted. An
/// empty text gives an empty track. Throws ParseError "name:LINE: problem" for a wrong count of
/// numbers, a non-number, a non-finite number, a rotation that is not orthonormal
/// (|R^T R - I| > 1e-4, largest entry) or is a reflection (det(R) < 0), a matrix whose last row
/// is not 0 0 0 1, and a tum quaternion far from unit norm.
inline PoseTrack parse_pose_text(std::string_view text, const std::string& name, PoseFormat format,
                                 const Eigen::Isometry3d& velo_to_cam0 = Eigen::Isometry3d::Identity()) {
  PoseTrack track;
  // The general inverse, as KITTI's and SemanticKITTI's tools compute inv(Tr): calib.txt's rotation
  // is orthonormal only to about 1e-7, and the transpose would move the poses by about 1e-6 m.
  Eigen::Isometry3d cam0_to_velo = Eigen::Isometry3d::Identity();
  cam0_to_velo.linear() = velo_to_cam0.linear().inverse();
  cam0_to_velo.translation() = -(cam0_to_velo.linear() * velo_to_cam0.translation());
  detail::LineScanner scanner(text.data(), text.size());
  std::vector<std::string_view> tokens;
  std::string_view line;
  while (scanner.next(line)) {
    detail::split_blanks(line, tokens);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    detail::read_pose_line(tokens, format, velo_to_cam0, cam0_to_velo, detail::PoseLine{name, scanner.line_number()},
                           track);
  }
  return track;
}

/// Reads a pose file (see parse_pose_text()); a missing or unreadable file is a ParseError too.
inline PoseTrack read_pose_file(const std::string& path, PoseFormat format,
                                const Eigen::Isometry3d& velo_to_cam0 = Eigen::Isometry3d::Identity()) {
  const std::vector<unsigned char> bytes = detail::read_file_bytes(path);
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  return parse_pose_text(text, path, format, velo_to_cam0);
}

/// The `Tr:` line of KITTI calibration text held in memory (12 numbers, row-major 3x4, Velodyne
/// to camera 0) as a rigid transform; KITTI object's name `Tr_velo_to_cam:` is accepted too.
/// Other lines (P0: ... P3:) are ignored. Throws ParseError "name:LINE: problem" when the line
/// is missing (LINE is then the one after the last), repeated, has the wrong count of numbers,
/// a non-number, or is not rigid (the rules of parse_pose_text()).
inline Eigen::Isometry3d parse_kitti_calib_tr(std::string_view text, const std::string& name) {
  detail::LineScanner scanner(text.data(), text.size());
  std::vector<std::string_view> tokens;
  std::string_view line;
  std::optional<Eigen::Isometry3d> tr;
  long tr_line = 0;
  while (scanner.next(line)) {
    detail::split_blanks(line, tokens);
    if (tokens.empty() || (tokens[0] != "Tr:" && tokens[0] != "Tr_velo_to_cam:")) continue;
    const detail::PoseLine here{name, scanner.line_number()};
    if (tr) throw here.fail("the Tr: line is repeated (first on line " + std::to_string(tr_line) + ")");
    double v[12];
    detail::read_pose_numbers(tokens, 1, 12, "Tr: row-major 3x4 Velodyne-to-camera-0 transform", here, v);
    tr = detail::rigid_from_rows(v, here);
    tr_line = here.number;
  }
  if (!tr) {
    throw ParseError(name, scanner.line_number() + 1,
                     "no Tr: line (the 3x4 Velodyne-to-camera-0 transform) before the end of the file");
  }
  return *tr;
}

/// Reads calib.txt's `Tr:` line (see parse_kitti_calib_tr()).
inline Eigen::Isometry3d read_kitti_calib_tr(const std::string& path) {
  const std::vector<unsigned char> bytes = detail::read_file_bytes(path);
  return parse_kitti_calib_tr(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path);
}

}  // namespace offroad
