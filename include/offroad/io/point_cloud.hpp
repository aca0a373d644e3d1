#pragma once
/// \file
/// `PointCloud`: the points a file reader returns, stored as one contiguous N x 4 float buffer
/// (x, y, z, intensity) so the mapping layer can read it through an `Eigen::Map` without copying.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"

namespace offroad {

/// N points of (x, y, z, intensity) in float, row-major and contiguous: point i occupies
/// data()[4 i .. 4 i + 3]. Intensity is 0 when the source has none.
class PointCloud {
 public:
  /// The layout of the buffer seen as a matrix: one row per point, columns x, y, z, intensity.
  using Matrix = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;
  using ConstMap = Eigen::Map<const Matrix>;

  PointCloud() = default;
  /// Takes ownership of an interleaved x, y, z, intensity buffer; its size must be a multiple of 4.
  explicit PointCloud(std::vector<float> xyzi) : data_(std::move(xyzi)) {
    OFFROAD_ASSERT(data_.size() % 4 == 0, "a PointCloud buffer holds 4 floats per point");
  }

  /// Number of points.
  std::size_t size() const { return data_.size() / 4; }
  bool empty() const { return data_.empty(); }

  /// The points as an N x 4 row-major matrix view (no copy). Valid until the cloud is modified.
  ConstMap points() const { return ConstMap(data_.data(), static_cast<Eigen::Index>(size()), 4); }
  /// The x, y, z of point i as a view (no copy).
  Eigen::Map<const Eigen::Vector3f> xyz(std::size_t i) const {
    OFFROAD_ASSERT(i < size(), "point index out of range");
    return Eigen::Map<const Eigen::Vector3f>(data_.data() + 4 * i);
  }
  float intensity(std::size_t i) const {
    OFFROAD_ASSERT(i < size(), "point index out of range");
    return data_[4 * i + 3];
  }

  /// The raw interleaved buffer, 4 floats per point.
  const float* data() const { return data_.data(); }
  const std::vector<float>& buffer() const { return data_; }

  void reserve(std::size_t points) { data_.reserve(4 * points); }
  /// Sets the number of points; new points are zero.
  void resize(std::size_t points) { data_.resize(4 * points); }
  /// Writable interleaved buffer (4 floats per point), for readers filling a resized cloud.
  float* mutable_data() { return data_.data(); }
  void clear() { data_.clear(); }
  void push_back(float x, float y, float z, float intensity = 0.0f) {
    data_.push_back(x);
    data_.push_back(y);
    data_.push_back(z);
    data_.push_back(intensity);
  }

 private:
  std::vector<float> data_;
};

/// What a reader saw besides the points it returned.
struct PointCloudReadStats {
  /// Point records in the file (including the dropped ones).
  std::size_t records = 0;
  /// Records with x = y = z = 0 exactly, dropped: sensors write them for "no return" (a real
  /// return at zero range is impossible).
  std::size_t zero_points_dropped = 0;
  /// Records kept although x, y or z is NaN or infinite: organised clouds mark "no return" so,
  /// and the mapper skips and counts them itself, so a reader neither drops nor fails on them.
  std::size_t non_finite_points = 0;
  /// The 0-based index of every dropped record, ascending (size() = zero_points_dropped), so that
  /// per-record data beside the scan (a .label file) can be matched to the kept points: kept point
  /// i is the i-th record not listed here.
  std::vector<std::uint32_t> dropped_records;
};

/// A reader's result: the cloud and its statistics.
struct PointCloudRead {
  PointCloud cloud;
  PointCloudReadStats stats;
};

namespace detail {

/// Shared rule of every point reader: drop, count and list all-zero points, count non-finite ones.
/// Writes into a cloud sized for the most points the input can hold, trimmed by finish(). The
/// kept points fill that buffer from the front (16 bytes each) and the dropped records' indices
/// its back (4 bytes each, descending), which cannot meet: 16 kept + 4 dropped <= 16 records
/// (in bytes, as kept + dropped = records <= max_points). So
/// the per-point path makes no call and allocates nothing, and its counters stay in registers;
/// finish() publishes them.
class PointAppender {
 public:
  /// Record indices are stored as uint32: at 12 bytes a record at least, 2^32 records would be a
  /// 48 GB scan, so the limit costs nothing real and keeps the list small.
  static constexpr std::size_t kMaxRecords = std::size_t{1} << 32;

  PointAppender(PointCloudRead& out, std::size_t max_points) : out_(out) {
    if (max_points > kMaxRecords) throw Error("a scan of more than 2^32 point records is not supported");
    out_.cloud.resize(max_points);
    next_ = out_.cloud.mutable_data();
    dropped_ = next_ + 4 * max_points;
  }
  void add(float x, float y, float z, float intensity) {
    const auto record = static_cast<std::uint32_t>(records_++);  // records_ < kMaxRecords
    if (x == 0.0f && y == 0.0f && z == 0.0f) {
      OFFROAD_ASSERT(next_ < dropped_, "PointAppender sized too small");
      --dropped_;
      std::memcpy(dropped_, &record, sizeof record);
      return;
    }
    const bool finite = std::isfinite(x) && std::isfinite(y) && std::isfinite(z);
    non_finite_ += finite ? 0 : 1;
    OFFROAD_ASSERT(next_ + 4 <= dropped_, "PointAppender sized too small");
    next_[0] = x;
    next_[1] = y;
    next_[2] = z;
    next_[3] = intensity;
    next_ += 4;
  }
  /// Publishes the counts and the dropped records (ascending) and trims the cloud to the points added.
  void finish() {
    PointCloudReadStats& stats = out_.stats;
    const float* back = out_.cloud.data() + out_.cloud.buffer().size();
    const auto dropped = static_cast<std::size_t>(back - dropped_);
    stats.records = records_;
    stats.zero_points_dropped = dropped;
    stats.non_finite_points = non_finite_;
    stats.dropped_records.resize(dropped);
    if (dropped > 0) std::memcpy(stats.dropped_records.data(), dropped_, dropped * sizeof(float));
    std::reverse(stats.dropped_records.begin(), stats.dropped_records.end());
    out_.cloud.resize(records_ - dropped);
  }

 private:
  PointCloudRead& out_;
  float* next_;     // where the next kept point goes
  float* dropped_;  // the last dropped record's index; the buffer's end before any
  std::size_t records_ = 0;
  std::size_t non_finite_ = 0;
};

}  // namespace detail

}  // namespace offroad
