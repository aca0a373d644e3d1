#pragma once
/// \file
/// `PointCloud2View`: a sensor_msgs/PointCloud2 message read in place, with no copy and no ROS
/// header. Built from what the message carries (data, width, height, point_step, row_step,
/// is_bigendian, the field list); `for_each_point` / `point_count` (core/point_access.hpp) accept
/// it, so ScanRasterizer, TerrainMapper and the pipelines take it unchanged.
///
/// Accepted: x, y, z of any PointField datatype (INT8 ... FLOAT64, converted to float), either
/// byte order, any padding and extra fields, organised clouds (height > 1, row_step >= width *
/// point_step). Non-finite points (a driver's "no return" NaN) are passed on; the rasterizer
/// skips and counts them as invalid. A malformed description throws InvalidParameter naming the
/// field (docs/robustness.md lists every case).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"

namespace offroad {

/// sensor_msgs/PointField's datatype constants.
enum class PointFieldType : std::uint8_t {
  kInt8 = 1,
  kUint8 = 2,
  kInt16 = 3,
  kUint16 = 4,
  kInt32 = 5,
  kUint32 = 6,
  kFloat32 = 7,
  kFloat64 = 8
};

/// One entry of a PointCloud2's field list (sensor_msgs/PointField).
struct PointField {
  std::string name;
  std::uint32_t offset = 0;   ///< bytes from the start of a point
  std::uint8_t datatype = 0;  ///< a PointFieldType value
  std::uint32_t count = 1;    ///< elements of the field
};

/// The description half of a PointCloud2 (everything but the bytes). Construction-time only.
struct PointCloud2Layout {
  std::uint32_t height = 1;
  std::uint32_t width = 0;
  std::uint32_t point_step = 0;
  std::uint32_t row_step = 0;
  bool is_bigendian = false;
  bool is_dense = true;
  std::vector<PointField> fields;
};

/// Size in bytes of one element of a PointField datatype; 0 for an unknown datatype.
constexpr std::uint32_t point_field_size(std::uint8_t datatype) {
  switch (datatype) {
    case 1:
    case 2:
      return 1;
    case 3:
    case 4:
      return 2;
    case 5:
    case 6:
    case 7:
      return 4;
    case 8:
      return 8;
    default:
      return 0;
  }
}

namespace detail {

/// Where one coordinate lives in a point and how to decode it (resolved at construction).
struct Pc2Coordinate {
  std::uint32_t offset = 0;
  std::uint8_t datatype = 7;
};

inline constexpr bool kHostIsBigEndian =
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    true;
#else
    false;
#endif

template <typename U>
U pc2_load(const std::uint8_t* p, bool swap) {
  unsigned char b[sizeof(U)];
  std::memcpy(b, p, sizeof(U));
  if (swap) {
    for (std::size_t i = 0; i < sizeof(U) / 2; ++i) std::swap(b[i], b[sizeof(U) - 1 - i]);
  }
  U v;
  std::memcpy(&v, b, sizeof(U));
  return v;
}

/// One coordinate at `p` of the given datatype, in the message's byte order, as a float (integers
/// by value, FLOAT64 rounded to nearest).
inline float pc2_decode(const std::uint8_t* p, std::uint8_t datatype, bool swap) {
  switch (datatype) {
    case 1:
      return static_cast<float>(pc2_load<std::int8_t>(p, false));
    case 2:
      return static_cast<float>(pc2_load<std::uint8_t>(p, false));
    case 3:
      return static_cast<float>(pc2_load<std::int16_t>(p, swap));
    case 4:
      return static_cast<float>(pc2_load<std::uint16_t>(p, swap));
    case 5:
      return static_cast<float>(pc2_load<std::int32_t>(p, swap));
    case 6:
      return static_cast<float>(pc2_load<std::uint32_t>(p, swap));
    case 7:
      return pc2_load<float>(p, swap);
    default:
      return static_cast<float>(pc2_load<double>(p, swap));
  }
}

/// "fields[i] (name)": how a rejected field is named in InvalidParameter.
inline std::string pc2_field_label(std::size_t index, std::string_view name) {
  return "fields[" + std::to_string(index) + "] (" + std::string(name) + ")";
}

}  // namespace detail

/// A PointCloud2 message's bytes read in place. Keeps a pointer to the data: the message must
/// outlive the view. Copyable, allocation-free after construction.
class PointCloud2View {
 public:
  /// Validates `layout` against `size_bytes` of `data`; throws InvalidParameter naming the field.
  PointCloud2View(const std::uint8_t* data, std::size_t size_bytes, const PointCloud2Layout& layout)
      : PointCloud2View(data, size_bytes, layout.height, layout.width, layout.point_step, layout.row_step,
                        layout.is_bigendian, layout.fields) {}

  /// From any struct with sensor_msgs/msg/PointCloud2's member names (height, width, fields with
  /// name / offset / datatype / count, is_bigendian, point_step, row_step, data as a contiguous
  /// byte container, is_dense); no field list is copied.
  template <typename Msg>
  static PointCloud2View from_message(const Msg& msg) {
    return PointCloud2View(reinterpret_cast<const std::uint8_t*>(msg.data.data()), msg.data.size(),
                           static_cast<std::uint32_t>(msg.height), static_cast<std::uint32_t>(msg.width),
                           static_cast<std::uint32_t>(msg.point_step), static_cast<std::uint32_t>(msg.row_step),
                           static_cast<bool>(msg.is_bigendian), msg.fields);
  }

  /// Points, width x height, the non-finite ones included. An empty cloud reads as 0 x 0.
  std::size_t size() const { return static_cast<std::size_t>(width_) * height_; }
  std::uint32_t width() const { return width_; }
  std::uint32_t height() const { return height_; }
  std::uint32_t point_step() const { return point_step_; }
  std::uint32_t row_step() const { return row_step_; }
  const std::uint8_t* data() const { return data_; }

  /// True when x, y, z are FLOAT32 in the host's byte order at offsets o, o + 4, o + 8 (the layout
  /// of every common driver): the fast paths read them as three consecutive floats.
  bool xyz_packed_float32() const { return packed_float32_; }
  /// Offset of x in a point.
  std::uint32_t x_offset() const { return xyz_[0].offset; }

  /// Calls `f(float x, float y, float z)` for every point, row by row.
  template <typename F>
  void for_each_xyz(F&& f) const {
    if (packed_float32_) {
      for_each_row_point([&](const std::uint8_t* p) {
        float v[3];
        std::memcpy(v, p + xyz_[0].offset, sizeof v);
        f(v[0], v[1], v[2]);
      });
    } else {
      const bool swap = swap_;
      for_each_row_point([&](const std::uint8_t* p) {
        f(detail::pc2_decode(p + xyz_[0].offset, xyz_[0].datatype, swap),
          detail::pc2_decode(p + xyz_[1].offset, xyz_[1].datatype, swap),
          detail::pc2_decode(p + xyz_[2].offset, xyz_[2].datatype, swap));
      });
    }
  }

 private:
  template <typename Fields>
  PointCloud2View(const std::uint8_t* data, std::size_t size_bytes, std::uint32_t height, std::uint32_t width,
                  std::uint32_t point_step, std::uint32_t row_step, bool is_bigendian, const Fields& fields)
      : data_(data),
        height_(height),
        width_(width),
        point_step_(point_step),
        row_step_(row_step),
        swap_(is_bigendian != detail::kHostIsBigEndian) {
    validate_geometry(size_bytes);
    validate_fields(fields);
    // An empty cloud (width or height 0) has no rows: every loop over rows and points then does
    // nothing, and no code offsets its data pointer (null for an empty message) by a row step.
    if (size() == 0) height_ = width_ = 0;
    packed_float32_ = !swap_ && xyz_[0].datatype == 7 && xyz_[1].datatype == 7 && xyz_[2].datatype == 7 &&
                      xyz_[1].offset == xyz_[0].offset + 4 && xyz_[2].offset == xyz_[0].offset + 8;
  }

  template <typename G>
  void for_each_row_point(G&& g) const {
    for (std::uint32_t r = 0; r < height_; ++r) {
      const std::uint8_t* p = data_ + static_cast<std::size_t>(r) * row_step_;
      for (std::uint32_t c = 0; c < width_; ++c, p += point_step_) g(p);
    }
  }

  // The byte extent: every point's bytes lie inside the data (the fields check then keeps every
  // read inside its point).
  void validate_geometry(std::size_t size_bytes) const {
    const std::uint64_t points = static_cast<std::uint64_t>(width_) * height_;
    if (points == 0) {
      require(size_bytes == 0, width_ == 0 ? "width" : "height",
              "is 0 (an empty cloud) but the data is not empty: width x height must count the points");
      return;
    }
    require(point_step_ > 0, "point_step", "must be > 0");
    require(static_cast<std::uint64_t>(row_step_) >= static_cast<std::uint64_t>(width_) * point_step_, "row_step",
            "is smaller than width x point_step (rows would overlap)");
    require(static_cast<std::uint64_t>(size_bytes) >= static_cast<std::uint64_t>(row_step_) * height_, "data",
            "is shorter than row_step x height");
    require(data_ != nullptr, "data", "is null for a non-empty cloud");
  }

  template <typename Fields>
  void validate_fields(const Fields& fields) {
    bool found[3] = {false, false, false};
    std::size_t i = 0;
    for (const auto& field : fields) {
      const std::string_view name(field.name);
      const auto datatype = static_cast<std::uint8_t>(field.datatype);
      const auto count = static_cast<std::uint64_t>(field.count);
      const auto offset = static_cast<std::uint64_t>(field.offset);
      const std::uint64_t end = offset + count * point_field_size(datatype);
      if (point_field_size(datatype) == 0) fail(i, name, "has an unknown datatype (PointField defines 1 to 8)");
      if (count == 0) fail(i, name, "has count 0");
      if (end > point_step_) fail(i, name, "runs past point_step (offset + count x size > point_step)");
      check_against_earlier(fields, i, name, offset, end);
      const int axis = name == "x" ? 0 : name == "y" ? 1 : name == "z" ? 2 : -1;
      if (axis >= 0) {
        if (count != 1) fail(i, name, "is a coordinate and must have count 1");
        xyz_[axis] = detail::Pc2Coordinate{static_cast<std::uint32_t>(offset), datatype};
        found[axis] = true;
      }
      ++i;
    }
    require(found[0], "fields", "has no 'x' field");
    require(found[1], "fields", "has no 'y' field");
    require(found[2], "fields", "has no 'z' field");
  }

  // Field `index` (bytes [begin, end)) against the fields before it: no duplicated name, no
  // shared byte (the earlier ones were validated already, so their extents are in range).
  template <typename Fields>
  static void check_against_earlier(const Fields& fields, std::size_t index, std::string_view name, std::uint64_t begin,
                                    std::uint64_t end) {
    std::size_t j = 0;
    for (const auto& earlier : fields) {
      if (j == index) break;
      const std::string_view earlier_name(earlier.name);
      if (earlier_name == name) fail(index, name, "duplicates the name of " + detail::pc2_field_label(j, earlier_name));
      const auto e_begin = static_cast<std::uint64_t>(earlier.offset);
      const auto e_end = e_begin + static_cast<std::uint64_t>(earlier.count) *
                                       point_field_size(static_cast<std::uint8_t>(earlier.datatype));
      if (begin < e_end && e_begin < end) {
        fail(index, name, "overlaps the bytes of " + detail::pc2_field_label(j, earlier_name));
      }
      ++j;
    }
  }

  // Labels are built only here, on the error path: a valid message allocates nothing.
  [[noreturn]] static void fail(std::size_t index, std::string_view name, const std::string& problem) {
    throw InvalidParameter(detail::pc2_field_label(index, name), problem);
  }

  const std::uint8_t* data_;
  std::uint32_t height_;
  std::uint32_t width_;
  std::uint32_t point_step_;
  std::uint32_t row_step_;
  bool swap_;
  bool packed_float32_ = false;
  detail::Pc2Coordinate xyz_[3]{};
};

}  // namespace offroad
