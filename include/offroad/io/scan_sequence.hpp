#pragma once
/// \file
/// A recorded drive on disk: the scans of a folder in the order they were taken, and the pose and
/// calibration files of the KITTI odometry layout beside them.

#include <algorithm>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad/io/point_cloud.hpp"

namespace offroad {

/// The file format of the scans of a sequence.
enum class ScanFormat { kKittiBin, kPcd };

/// "kitti_bin" or "pcd".
inline std::string to_string(ScanFormat format) { return format == ScanFormat::kPcd ? "pcd" : "kitti_bin"; }

/// Natural order of file names: digit runs compare as numbers (leading zeros ignored, the shorter
/// run first on a tie), the rest bytewise: "scan2" < "scan10", "000009" < "000010". A strict
/// weak ordering, and a total one: names that differ never compare equal.
inline bool natural_less(std::string_view a, std::string_view b) {
  const auto is_digit = [](char c) { return c >= '0' && c <= '9'; };
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (!is_digit(a[i]) || !is_digit(b[j])) {
      const auto ca = static_cast<unsigned char>(a[i]), cb = static_cast<unsigned char>(b[j]);
      if (ca != cb) return ca < cb;
      ++i, ++j;
      continue;
    }
    const std::size_t run_a = i, run_b = j;
    while (i < a.size() && is_digit(a[i])) ++i;
    while (j < b.size() && is_digit(b[j])) ++j;
    std::size_t za = run_a, zb = run_b;  // first significant digit of each run
    while (za + 1 < i && a[za] == '0') ++za;
    while (zb + 1 < j && b[zb] == '0') ++zb;
    // Without leading zeros, the longer run is the larger number; equal lengths compare by digits.
    if (i - za != j - zb) return i - za < j - zb;
    const int digits = a.substr(za, i - za).compare(b.substr(zb, j - zb));
    if (digits != 0) return digits < 0;
    if (i - run_a != j - run_b) return i - run_a < j - run_b;
  }
  return a.size() - i < b.size() - j;
}

/// The scans of a recorded drive and the files beside them.
struct ScanSequence {
  std::string folder;  ///< the folder the scans are in
  ScanFormat format = ScanFormat::kKittiBin;
  std::vector<std::string> scans;    ///< full paths, natural-number order of their file names
  std::optional<std::string> poses;  ///< DIR/poses.txt when present (KITTI odometry layout)
  std::optional<std::string> calib;  ///< DIR/calib.txt when present
};

namespace detail {

/// The scan format of a file name by its extension (.bin / .pcd, any case), or nullopt.
inline std::optional<ScanFormat> scan_format_of(const std::filesystem::path& file) {
  const std::string ext = file.extension().string();
  if (iequals(ext, ".bin")) return ScanFormat::kKittiBin;
  if (iequals(ext, ".pcd")) return ScanFormat::kPcd;
  return std::nullopt;
}

/// The .bin or .pcd files directly in `folder` (other files are ignored: labels, READMEs), in
/// natural order, into `sequence`. Throws naming `path` (what the caller gave) when the folder
/// cannot be listed, holds no scan, or holds both kinds.
inline void list_scan_folder(const std::filesystem::path& folder, const std::string& path, ScanSequence& sequence) {
  std::vector<std::string> names[2];  // by ScanFormat
  std::error_code error;
  for (std::filesystem::directory_iterator it(folder, error), end; !error && it != end; it.increment(error)) {
    std::error_code entry_error;  // a broken entry (a dangling link) is not a scan, and no failure
    if (!it->is_regular_file(entry_error)) continue;
    const auto format = scan_format_of(it->path());
    if (format) names[static_cast<int>(*format)].push_back(it->path().filename().string());
  }
  if (error) throw ParseError(path, 0, "cannot list the folder " + folder.string() + ": " + error.message());
  std::vector<std::string>& bin = names[static_cast<int>(ScanFormat::kKittiBin)];
  std::vector<std::string>& pcd = names[static_cast<int>(ScanFormat::kPcd)];
  if (!bin.empty() && !pcd.empty()) {
    throw ParseError(path, 0,
                     "the folder " + folder.string() + " mixes .bin and .pcd scans (" + std::to_string(bin.size()) +
                         " .bin, " + std::to_string(pcd.size()) + " .pcd); keep one format per sequence");
  }
  if (bin.empty() && pcd.empty())
    throw ParseError(path, 0, "the folder " + folder.string() + " holds no .bin or .pcd scan");
  sequence.format = bin.empty() ? ScanFormat::kPcd : ScanFormat::kKittiBin;
  std::vector<std::string>& files = bin.empty() ? pcd : bin;
  std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) { return natural_less(a, b); });
  sequence.folder = folder.string();
  for (const auto& name : files) sequence.scans.push_back((folder / name).string());
}

/// `folder/name` when it is a regular file.
inline std::optional<std::string> file_beside(const std::filesystem::path& folder, const char* name) {
  std::error_code error;
  const std::filesystem::path file = folder / name;
  if (std::filesystem::is_regular_file(file, error)) return file.string();
  return std::nullopt;
}

}  // namespace detail

/// The scans at `path`, which is one of:
/// - the KITTI odometry layout: `path/velodyne/` holds the scans, `path/poses.txt` and
///   `path/calib.txt` are picked up when present;
/// - a plain folder of .bin or .pcd scans (no pose or calibration file is guessed);
/// - one .bin or .pcd scan file: a sequence of one.
///
/// Throws ParseError naming `path` when it does not exist, is a file of another kind, holds no
/// scan, or mixes .bin and .pcd scans. Files of other extensions in the folder are ignored.
inline ScanSequence list_scan_sequence(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::path root(path);
  const fs::file_status status = fs::status(root, error);
  if (status.type() == fs::file_type::not_found) {
    throw ParseError(path, 0, "no such file or folder (expected a folder of scans or a scan)");
  }
  if (!fs::exists(status)) throw ParseError(path, 0, "cannot access: " + error.message());
  ScanSequence sequence;
  if (!fs::is_directory(status)) {
    const auto format = detail::scan_format_of(root);
    if (!format || !fs::is_regular_file(status)) {
      throw ParseError(path, 0, "not a scan: expected a folder of scans or a .bin or .pcd file");
    }
    sequence.folder = root.parent_path().string();
    sequence.format = *format;
    sequence.scans.push_back(path);
    return sequence;
  }
  const fs::path velodyne = root / "velodyne";
  if (fs::is_directory(velodyne, error)) {
    detail::list_scan_folder(velodyne, path, sequence);
    sequence.poses = detail::file_beside(root, "poses.txt");
    sequence.calib = detail::file_beside(root, "calib.txt");
    return sequence;
  }
  detail::list_scan_folder(root, path, sequence);
  return sequence;
}

/// Reads one scan of the given format: read_kitti_scan() or read_pcd(), whose errors it throws.
inline PointCloudRead read_scan(const std::string& path, ScanFormat format) {
  return format == ScanFormat::kPcd ? read_pcd(path) : read_kitti_scan(path);
}

}  // namespace offroad
