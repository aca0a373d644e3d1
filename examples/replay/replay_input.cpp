// offroad_replay: the command line and the input checked before anything is mapped.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/presets/warthog_vlp32c/params_file.hpp"
#include "replay/replay.hpp"

namespace offroad::replay {
namespace {

namespace fs = std::filesystem;

constexpr const char* kUsage =
    "offroad_replay SEQUENCE_DIR [--poses FILE] [--pose-format kitti|matrix|tum] [--calib FILE]\n"
    "               [--every K] [--first I] [--count M] [--params FILE] [--labels DIR]\n"
    "               [--label-classes rellis3d|semantic_kitti] [--body x0,y0,z0,x1,y1,z1|none] [--out DIR]";

[[noreturn]] void usage_error(const std::string& problem) { fail(problem + " (usage: " + kUsage + ")"); }

long parse_whole(const std::string& flag, const std::string& text, long min_value) {
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || value < min_value) {
    usage_error(flag + " expects a whole number >= " + std::to_string(min_value) + ", got '" + text + "'");
  }
  return value;
}

/// --body: six numbers (the box's corners in the sensor frame) or `none`.
BodyFilterParams parse_body(const std::string& text) {
  BodyFilterParams body;
  if (text == "none") return body;
  std::vector<float> v;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || end != item.c_str() + item.size() || !std::isfinite(x)) break;
    v.push_back(static_cast<float>(x));
    start = comma + 1;
  }
  if (v.size() != 6 || start <= text.size()) {
    usage_error("--body expects six numbers x0,y0,z0,x1,y1,z1 or none, got '" + text + "'");
  }
  body.min_m = Eigen::Vector3f(v[0], v[1], v[2]);
  body.max_m = Eigen::Vector3f(v[3], v[4], v[5]);
  try {
    body.validate();
  } catch (const InvalidParameter& e) {
    usage_error(std::string("--body: ") + e.what());
  }
  return body;
}

/// Applies one flag and its value; false when `flag` is not one of the tool's.
bool apply_flag(Options& o, const std::string& flag, const std::string& value) {
  if (flag == "--poses") {
    o.poses = value;
  } else if (flag == "--pose-format") {
    o.pose_format = parse_pose_format(value);
    if (!o.pose_format) usage_error("--pose-format expects kitti, matrix or tum, got '" + value + "'");
  } else if (flag == "--calib") {
    o.calib = value;
  } else if (flag == "--every") {
    o.every = static_cast<int>(parse_whole(flag, value, 1));
  } else if (flag == "--first") {
    o.first = parse_whole(flag, value, 0);
  } else if (flag == "--count") {
    o.count = parse_whole(flag, value, 1);
  } else if (flag == "--params") {
    o.params = value;
  } else if (flag == "--labels") {
    o.labels = value;
  } else if (flag == "--label-classes") {
    if (value != "rellis3d" && value != "semantic_kitti") {
      usage_error("--label-classes expects rellis3d or semantic_kitti, got '" + value + "'");
    }
    o.label_classes = value;
  } else if (flag == "--body") {
    o.body = parse_body(value);
  } else if (flag == "--out") {
    o.out = value;
  } else {
    return false;
  }
  return true;
}

/// The lidar poses of the sequence: the pose file (the option or the sequence's poses.txt), or
/// the identity for every scan when there is none.
std::vector<Eigen::Isometry3d> read_poses(const Options& o, const ScanSequence& sequence, bool& identity) {
  const std::string poses = !o.poses.empty() ? o.poses : sequence.poses.value_or("");
  identity = poses.empty();
  if (identity) return std::vector<Eigen::Isometry3d>(sequence.scans.size(), Eigen::Isometry3d::Identity());
  const PoseFormat format = o.pose_format.value_or(PoseFormat::kKitti);
  Eigen::Isometry3d velo_to_cam0 = Eigen::Isometry3d::Identity();
  const std::string calib = !o.calib.empty() ? o.calib : sequence.calib.value_or("");
  if (format == PoseFormat::kKitti && !calib.empty()) velo_to_cam0 = read_kitti_calib_tr(calib);
  PoseTrack track = read_pose_file(poses, format, velo_to_cam0);
  if (track.lidar_to_world.size() != sequence.scans.size()) {
    throw Error(poses + ": " + std::to_string(track.lidar_to_world.size()) + " poses for " +
                std::to_string(sequence.scans.size()) + " scans in " + sequence.folder +
                " (one pose a scan, in the scans' order)");
  }
  return std::move(track.lidar_to_world);
}

/// The replayed scans: first, first + every, ... (count of them, or to the end).
std::vector<std::size_t> select_frames(const Options& o, std::size_t scans) {
  if (static_cast<std::size_t>(o.first) >= scans) {
    usage_error("--first " + std::to_string(o.first) + " is past the last scan (" + std::to_string(scans) + " scans)");
  }
  std::vector<std::size_t> frames;
  for (std::size_t i = static_cast<std::size_t>(o.first); i < scans; i += static_cast<std::size_t>(o.every)) {
    if (o.count >= 0 && frames.size() >= static_cast<std::size_t>(o.count)) break;
    frames.push_back(i);
  }
  return frames;
}

/// The Warthog preset, then the params file's keys (docs/params.md).
WarthogVlp32cPipelineParams preset_params(const Options& o) {
  WarthogVlp32cPipelineParams params = warthog_vlp32c_pipeline_params();
  if (!o.params.empty()) params = read_warthog_vlp32c_params(o.params, params);
  params.validate();
  return params;
}

}  // namespace

void fail(const std::string& message) {
  std::fprintf(stderr, "offroad_replay: %s\n", message.c_str());
  std::exit(2);
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::printf("%s\n", kUsage);
      std::exit(0);
    }
    if (arg.rfind("--", 0) != 0) {
      if (!o.sequence.empty()) usage_error("more than one SEQUENCE_DIR ('" + o.sequence + "', '" + arg + "')");
      o.sequence = arg;
      continue;
    }
    if (i + 1 >= argc) usage_error(arg + " needs a value");
    if (!apply_flag(o, arg, argv[++i])) usage_error("unknown argument '" + arg + "'");
  }
  if (o.sequence.empty()) usage_error("SEQUENCE_DIR is required");
  if (o.out.empty()) usage_error("--out DIR is required");
  return o;
}

Input load_input(const Options& o) {
  Input in;
  try {
    in.sequence = list_scan_sequence(o.sequence);
    in.lidar_to_world = read_poses(o, in.sequence, in.identity_poses);
    in.frames = select_frames(o, in.sequence.scans.size());
    in.params = preset_params(o);
    in.body = o.body.value_or(in.sequence.calib ? kitti_car_body() : BodyFilterParams());
    if (!o.labels.empty()) {
      if (!fs::is_directory(o.labels)) throw Error(o.labels + ": --labels expects a folder of .label files");
      in.labels_dir = o.labels;
      in.classes = o.label_classes == "semantic_kitti" ? LabelClasses::semantic_kitti() : LabelClasses::rellis3d();
    }
  } catch (const InvalidParameter& e) {
    fail(std::string("parameters: ") + e.what());
  } catch (const Error& e) {
    fail(e.what());
  }
  const Eigen::Isometry3d& base_from_sensor = in.params.pipeline.base_from_sensor;
  for (const Eigen::Isometry3d& pose : in.lidar_to_world) {
    in.base_xy.push_back((pose * base_from_sensor.inverse()).translation().head<2>());
  }
  return in;
}

}  // namespace offroad::replay
