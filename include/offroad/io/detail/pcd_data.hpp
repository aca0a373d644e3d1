#pragma once
/// \file
/// The steps of parse_pcd() that read the data section, one per DATA kind, given the checked
/// layout of pcd_header.hpp. Neither reads outside the buffer nor allocates more points than the
/// remaining bytes can hold, whatever the header claims.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/detail/pcd_header.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/point_cloud.hpp"

namespace offroad::detail {

/// A binary value of the field's type and size as double (little-endian, as PCL writes on x86).
inline double load_pcd_value(const unsigned char* p, const PcdField& field) {
  switch (field.type) {
    case 'F':
      return field.size == 4 ? static_cast<double>(load_le_f32(p)) : load_le_f64(p);
    case 'U':
      switch (field.size) {
        case 1:
          return p[0];
        case 2:
          return static_cast<double>(p[0] | (p[1] << 8));
        case 4:
          return static_cast<double>(load_le_u32(p));
        default:
          return static_cast<double>(load_le_u64(p));
      }
    default:  // 'I': two's complement
      switch (field.size) {
        case 1:
          return static_cast<double>(static_cast<std::int8_t>(p[0]));
        case 2:
          return static_cast<double>(static_cast<std::int16_t>(static_cast<std::uint16_t>(p[0] | (p[1] << 8))));
        case 4:
          return static_cast<double>(static_cast<std::int32_t>(load_le_u32(p)));
        default:
          return static_cast<double>(static_cast<std::int64_t>(load_le_u64(p)));
      }
  }
}

/// The float32 x/y/z loop of read_pcd_binary(), with the intensity read by `intensity(p)` from
/// the record at p: a template so that each intensity type gets its own loop without a per-point
/// type dispatch.
template <typename Intensity>
void append_pcd_float32_points(PointAppender& append, const unsigned char* base, std::size_t n_points,
                               std::size_t point_step, const PcdField& fx, const PcdField& fy, const PcdField& fz,
                               Intensity intensity) {
  const std::size_t ox = fx.offset, oy = fy.offset, oz = fz.offset;  // in registers, not re-read
  for (std::size_t k = 0; k < n_points; ++k) {
    const unsigned char* p = base + k * point_step;
    append.add(load_le_f32(p + ox), load_le_f32(p + oy), load_le_f32(p + oz), intensity(p));
  }
}

/// DATA binary: `layout.points` records of `layout.point_step` bytes from `data_offset` on;
/// bytes after the last record are ignored (PCL pads).
inline PointCloudRead read_pcd_binary(const void* data, std::size_t size, std::size_t data_offset,
                                      const PcdLayout& layout, const std::string& file) {
  const std::size_t n_points = layout.points;
  const std::size_t point_step = layout.point_step;
  const std::size_t available = size - data_offset;
  if (point_step == 0 || n_points > available / point_step) {
    const std::size_t complete = point_step == 0 ? 0 : available / point_step;
    throw ParseError(file, 0,
                     "truncated binary data: POINTS " + std::to_string(n_points) + " x " + std::to_string(point_step) +
                         " bytes needed after the header at byte offset " + std::to_string(data_offset) + ", only " +
                         std::to_string(available) + " bytes present; point " + std::to_string(complete + 1) +
                         " at byte offset " + std::to_string(data_offset + complete * point_step) + " is incomplete");
  }
  PointCloudRead out;
  const auto* base = static_cast<const unsigned char*>(data) + data_offset;
  PointAppender append(out, n_points);  // n_points <= available / point_step, checked above
  // Copies, so that the loops read them from registers, not through `layout`.
  const bool has_intensity = layout.has(kPcdIntensity);
  const PcdField fx = layout.field(kPcdX);
  const PcdField fy = layout.field(kPcdY);
  const PcdField fz = layout.field(kPcdZ);
  const PcdField fi = has_intensity ? layout.field(kPcdIntensity) : PcdField{};
  if (fx.size == 4 && fy.size == 4 && fz.size == 4) {
    // The common float32 layouts without the per-value type dispatch. A float32 intensity goes
    // through double as load_pcd_value() does, so every layout gives the same bits.
    const std::size_t oi = fi.offset;
    if (!has_intensity) {
      append_pcd_float32_points(append, base, n_points, point_step, fx, fy, fz,
                                [](const unsigned char*) { return 0.0f; });
    } else if (fi.type == 'F' && fi.size == 4) {
      append_pcd_float32_points(append, base, n_points, point_step, fx, fy, fz, [oi](const unsigned char* p) {
        return narrow_to_float(static_cast<double>(load_le_f32(p + oi)));
      });
    } else {
      append_pcd_float32_points(append, base, n_points, point_step, fx, fy, fz, [fi](const unsigned char* p) {
        return narrow_to_float(load_pcd_value(p + fi.offset, fi));
      });
    }
  } else {
    for (std::size_t k = 0; k < n_points; ++k) {
      const unsigned char* p = base + k * point_step;
      const auto value = [p](const PcdField& f) { return narrow_to_float(load_pcd_value(p + f.offset, f)); };
      append.add(value(fx), value(fy), value(fz), has_intensity ? value(fi) : 0.0f);
    }
  }
  append.finish();
  return out;
}

/// The role (PcdRole, or -1 for a skipped value) of each value position on an ascii line: only
/// the first value of a role's field counts.
inline std::vector<int> pcd_position_roles(const PcdLayout& layout) {
  std::vector<int> position_role;
  position_role.reserve(layout.values_per_point);
  for (std::size_t i = 0; i < layout.fields.size(); ++i) {
    for (std::size_t c = 0; c < layout.fields[i].count; ++c) {
      int r = -1;
      for (int q = 0; q < kPcdRoles; ++q) {
        if (layout.role[q] == i && c == 0) r = q;
      }
      position_role.push_back(r);
    }
  }
  return position_role;
}

/// DATA ascii: one point per line of `values_per_point` blank-separated numbers, blank lines
/// ignored, exactly `layout.points` points; `scanner` is at the first data line.
inline PointCloudRead read_pcd_ascii(LineScanner& scanner, std::size_t size, std::size_t data_offset,
                                     const PcdLayout& layout, const std::string& file) {
  const std::size_t n_points = layout.points;
  const std::size_t values_per_point = layout.values_per_point;
  const std::vector<int> position_role = pcd_position_roles(layout);
  PointCloudRead out;
  // Each point needs at least 2 bytes per value ("0 "), which bounds the size on a lying header.
  PointAppender append(out, std::min(n_points, (size - data_offset) / (2 * values_per_point) + 1));
  std::size_t read = 0;
  std::string_view line;
  while (scanner.next(line)) {
    std::size_t pos = 0;
    std::string_view token = next_token(line, pos);
    if (token.empty()) continue;
    const long here = scanner.line_number();
    if (read == n_points) {
      throw ParseError(file, here, "more data than POINTS " + std::to_string(n_points) + " declares");
    }
    float v[kPcdRoles] = {0.0f, 0.0f, 0.0f, 0.0f};
    std::size_t found = 0;
    for (; !token.empty(); token = next_token(line, pos), ++found) {
      if (found == values_per_point) {
        throw ParseError(file, here, "too many values: expected " + std::to_string(values_per_point) + " per point");
      }
      double value = 0;
      if (!parse_double(token, value)) {
        throw ParseError(file, here, "value " + std::to_string(found + 1) + " " + quoted(token) + " is not a number");
      }
      const int r = position_role[found];
      if (r >= 0) v[r] = narrow_to_float(value);
    }
    if (found != values_per_point) {
      throw ParseError(file, here,
                       "too few values: expected " + std::to_string(values_per_point) + " per point, found " +
                           std::to_string(found));
    }
    append.add(v[kPcdX], v[kPcdY], v[kPcdZ], v[kPcdIntensity]);
    ++read;
  }
  if (read != n_points) {
    throw ParseError(file, scanner.line_number() + 1,
                     "truncated ascii data: POINTS " + std::to_string(n_points) + " declared, only " +
                         std::to_string(read) + " found");
  }
  append.finish();
  return out;
}

}  // namespace offroad::detail
