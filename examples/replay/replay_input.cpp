// offroad_replay: the command line and the input checked before anything is mapped.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iterator>
#include <string>
#include <system_error>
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
    "               [--label-classes rellis3d|semantic_kitti] [--obstacle-classes N,N,...] [--ground-classes N,N,...]\n"
    "               [--body x0,y0,z0,x1,y1,z1|none] [--out DIR]";

/// The flags that take a value (apply_flag() handles each).
constexpr const char* kFlags[] = {"--poses", "--pose-format",      "--calib",         "--every",         "--first",
                                  "--count", "--params",           "--labels",        "--label-classes", "--body",
                                  "--out",   "--obstacle-classes", "--ground-classes"};

/// kUsage on one line: every error is one line, so that a log or a script reads it whole.
std::string usage_one_line() {
  std::string line;
  for (const char* c = kUsage; *c != '\0'; ++c) {
    if (*c != '\n') {
      line += *c;
      continue;
    }
    while (c[1] == ' ') ++c;
    line += ' ';
  }
  return line;
}

[[noreturn]] void usage_error(const std::string& problem) { fail(problem + " (usage: " + usage_one_line() + ")"); }

bool is_flag(const std::string& arg) {
  return std::find_if(std::begin(kFlags), std::end(kFlags), [&](const char* f) { return arg == f; }) !=
         std::end(kFlags);
}

long parse_whole(const std::string& flag, const std::string& text, long min_value) {
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (text.empty() || end != text.c_str() + text.size() || value < min_value) {
    usage_error(flag + " expects a whole number >= " + std::to_string(min_value) + ", got '" + text + "'");
  }
  return value;
}

/// --obstacle-classes / --ground-classes: class ids 0..65535 separated by commas, at least one.
std::vector<std::uint16_t> parse_class_list(const std::string& flag, const std::string& text) {
  std::vector<std::uint16_t> ids;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t comma = std::min(text.find(',', start), text.size());
    const std::string item = text.substr(start, comma - start);
    char* end = nullptr;
    const long id = std::strtol(item.c_str(), &end, 10);
    if (item.empty() || end != item.c_str() + item.size() || id < 0 || id > 65535) {
      usage_error(flag + " expects class ids 0..65535 separated by commas, got '" + text + "'");
    }
    ids.push_back(static_cast<std::uint16_t>(id));
    start = comma + 1;
  }
  return ids;
}

std::string id_list(const std::vector<std::uint16_t>& ids) {
  std::string text;
  for (const std::uint16_t id : ids) text += (text.empty() ? "" : ",") + std::to_string(id);
  return text;
}

/// The options that replace a built-in class list, as an error names them.
std::string class_options(const Options& o) {
  if (o.obstacle_classes && o.ground_classes) return "--obstacle-classes and --ground-classes";
  return o.obstacle_classes ? "--obstacle-classes" : "--ground-classes";
}

/// The built-in lists of --label-classes with the given ids in place of its obstacle / ground
/// ones; a usage error naming the option when a class ends up in both (LabelClasses::validate()).
LabelClasses chosen_label_classes(const Options& o) {
  LabelClasses classes =
      o.label_classes == "semantic_kitti" ? LabelClasses::semantic_kitti() : LabelClasses::rellis3d();
  if (o.obstacle_classes) classes.obstacle = *o.obstacle_classes;
  if (o.ground_classes) classes.ground = *o.ground_classes;
  try {
    classes.validate();
  } catch (const InvalidParameter&) {
    const auto both = std::find_if(classes.ground.begin(), classes.ground.end(), [&](std::uint16_t c) {
      return std::find(classes.obstacle.begin(), classes.obstacle.end(), c) != classes.obstacle.end();
    });
    usage_error(class_options(o) + ": class " + std::to_string(*both) + " would be both an obstacle class (" +
                id_list(classes.obstacle) + ") and a ground class (" + id_list(classes.ground) +
                "); a class may be in one list only");
  }
  if (o.obstacle_classes || o.ground_classes) classes.name += " with " + class_options(o);
  return classes;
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
  } else if (flag == "--obstacle-classes") {
    o.obstacle_classes = parse_class_list(flag, value);
  } else if (flag == "--ground-classes") {
    o.ground_classes = parse_class_list(flag, value);
  } else if (flag == "--body") {
    o.body = parse_body(value);
  } else if (flag == "--out") {
    o.out = value;
  } else {
    return false;
  }
  return true;
}

/// A folder sequence's entries named as scans (.bin / .pcd) that are no readable file, such as a
/// dangling link: list_scan_sequence() passes over them, but a scan missing from the middle of a
/// drive would shift every later scan onto another scan's pose.
void check_no_missing_scan(const Options& o, const ScanSequence& sequence) {
  std::error_code ec;
  if (!fs::is_directory(o.sequence, ec)) return;  // one scan file: nothing else belongs to it
  for (fs::directory_iterator it(sequence.folder, ec), end; !ec && it != end; it.increment(ec)) {
    std::string ext = it->path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    std::error_code entry_ec;
    if ((ext != ".bin" && ext != ".pcd") || fs::is_regular_file(it->path(), entry_ec)) continue;
    std::string what = "not a regular file";
    if (it->is_symlink(entry_ec) && !fs::exists(it->path(), entry_ec)) {
      what = "a link to " + fs::read_symlink(it->path(), entry_ec).string() + ", which does not exist";
    }
    throw Error(it->path().string() + ": missing scan: " + what + " (every scan of " + sequence.folder +
                " must be readable, or each later scan would take another's pose)");
  }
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
    usage_error("--first " + std::to_string(o.first) + " is past the last scan of " + o.sequence + " (" +
                std::to_string(scans) + " scans, indices 0 to " + std::to_string(scans - 1) + ")");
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

/// Every replayed scan's .label file is there before anything is mapped (its size is checked
/// against the scan when both are read: read_semantic_labels()).
void check_label_files(const Input& in) {
  for (const std::size_t i : in.frames) {
    const std::string label = label_file_of(in.labels_dir, in.sequence.scans[i]);
    std::error_code ec;
    if (!fs::is_regular_file(label, ec)) {
      throw Error(label + ": missing .label file for the scan " + in.sequence.scans[i] +
                  " (--labels DIR holds one per scan, named as the scan)");
    }
  }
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
    if (!is_flag(arg)) usage_error("unknown option '" + arg + "'");
    if (i + 1 >= argc) usage_error(arg + " needs a value");
    if (!apply_flag(o, arg, argv[++i])) usage_error("unknown option '" + arg + "'");  // kFlags lists it
  }
  if (o.sequence.empty()) usage_error("SEQUENCE_DIR is required");
  if (o.out.empty()) usage_error("--out DIR is required");
  if ((o.obstacle_classes || o.ground_classes) && o.labels.empty()) {
    usage_error(class_options(o) + " needs --labels DIR (the classes score the labels)");
  }
  if (!o.labels.empty()) chosen_label_classes(o);  // a class in both lists is a usage error
  return o;
}

Input load_input(const Options& o) {
  Input in;
  try {
    in.sequence = list_scan_sequence(o.sequence);
    check_no_missing_scan(o, in.sequence);
    in.lidar_to_world = read_poses(o, in.sequence, in.identity_poses);
    in.frames = select_frames(o, in.sequence.scans.size());
    in.params = preset_params(o);
    in.body = o.body.value_or(in.sequence.calib ? kitti_car_body() : BodyFilterParams());
    if (!o.labels.empty()) {
      if (!fs::is_directory(o.labels)) throw Error(o.labels + ": --labels expects a folder of .label files");
      in.labels_dir = o.labels;
      in.classes = chosen_label_classes(o);
      check_label_files(in);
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
