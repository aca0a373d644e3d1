#pragma once
/// \file
/// Reader for PCL's PCD point cloud files (version 0.7, tolerant of 0.5/0.6 headers): DATA ascii
/// and binary; x, y, z in float32 or float64 in any field order, an optional `intensity` field of
/// any numeric type, every other field skipped. DATA binary_compressed is rejected.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/point_cloud.hpp"

namespace offroad {

namespace detail {

/// One PCD field as declared by FIELDS / SIZE / TYPE / COUNT.
struct PcdField {
  std::string_view name;
  std::size_t size = 0;
  char type = 0;  // 'I', 'U' or 'F'
  std::size_t count = 1;
  std::size_t offset = 0;  // byte offset in a binary point
};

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

/// Header lines of a PCD file, by keyword; 0 = absent.
struct PcdHeaderLines {
  long version = 0, fields = 0, size = 0, type = 0, count = 0, width = 0, height = 0, viewpoint = 0, points = 0,
       data = 0;
};

}  // namespace detail

/// Parses a PCD file held in memory; `name` is used in error messages.
///
/// Returns the x, y, z (and `intensity` when present, else 0) of every point, dropping and
/// counting all-zero points and keeping (and counting) NaN/Inf ones, which organised clouds use
/// for "no return". VIEWPOINT is checked but not applied: points are returned as stored.
/// Throws ParseError naming `name` and the line (header, ascii data) or byte offset (binary
/// data) for: an empty buffer, a header without DATA, unknown or repeated keywords, FIELDS /
/// SIZE / TYPE / COUNT that disagree, missing or non-float x/y/z, WIDTH * HEIGHT != POINTS,
/// bad numbers, lines with the wrong number of values, too few or too many points, truncated
/// binary data, and DATA binary_compressed (unsupported). Never reads outside [data, data + size).
inline PointCloudRead parse_pcd(const void* data, std::size_t size, const std::string& name = "<memory>") {
  using detail::PcdField;
  const char* text = static_cast<const char*>(data);
  if (size == 0) throw ParseError(name, 0, "empty file: no PCD header");
  detail::LineScanner scanner(text, size);
  detail::PcdHeaderLines at;
  std::vector<std::string_view> tokens;
  std::vector<PcdField> fields;
  std::vector<std::string_view> size_tokens, type_tokens, count_tokens;
  std::int64_t width = -1, height = 1, points = -1;
  std::string_view data_kind;
  std::string_view line;

  const auto fail = [&](long line_number, const std::string& problem) -> ParseError {
    return ParseError(name, line_number, problem);
  };
  const auto parse_count_token = [&](std::string_view token, const char* keyword) {
    std::int64_t value = 0;
    if (!detail::parse_count(token, value) || value > (std::int64_t{1} << 40)) {
      throw fail(scanner.line_number(),
                 std::string(keyword) + " must be a non-negative integer, got " + detail::quoted(token));
    }
    return value;
  };

  while (data_kind.empty()) {
    if (!scanner.next(line)) {
      throw fail(scanner.line_number(), "the header ends without a DATA line (not a PCD file, or truncated)");
    }
    detail::split_blanks(line, tokens);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    const std::string_view key = tokens[0];
    const long here = scanner.line_number();
    const auto once = [&](long& slot) {
      if (slot != 0)
        throw fail(here,
                   "header keyword " + std::string(key) + " repeated (first on line " + std::to_string(slot) + ")");
      slot = here;
    };
    const auto want_values = [&](std::size_t n) {
      if (tokens.size() != n + 1) {
        throw fail(here, std::string(key) + " takes " + std::to_string(n) + " value(s), got " +
                             std::to_string(tokens.size() - 1));
      }
    };
    if (detail::iequals(key, "VERSION")) {
      once(at.version);
      want_values(1);
      const std::string_view v = tokens[1];
      if (v != "0.7" && v != ".7" && v != "0.6" && v != ".6" && v != "0.5" && v != ".5") {
        throw fail(here, "unsupported PCD VERSION " + detail::quoted(v) + " (expected 0.7, 0.6 or 0.5)");
      }
    } else if (detail::iequals(key, "FIELDS") || detail::iequals(key, "COLUMNS")) {
      once(at.fields);
      if (tokens.size() < 2) throw fail(here, "FIELDS lists no field");
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        for (const auto& f : fields) {
          if (f.name == tokens[i] && f.name != "_")
            throw fail(here, "field " + detail::quoted(tokens[i]) + " repeated");
        }
        PcdField f;
        f.name = tokens[i];
        fields.push_back(f);
      }
    } else if (detail::iequals(key, "SIZE")) {
      once(at.size);
      size_tokens.assign(tokens.begin() + 1, tokens.end());
    } else if (detail::iequals(key, "TYPE")) {
      once(at.type);
      type_tokens.assign(tokens.begin() + 1, tokens.end());
    } else if (detail::iequals(key, "COUNT")) {
      once(at.count);
      count_tokens.assign(tokens.begin() + 1, tokens.end());
    } else if (detail::iequals(key, "WIDTH")) {
      once(at.width);
      want_values(1);
      width = parse_count_token(tokens[1], "WIDTH");
    } else if (detail::iequals(key, "HEIGHT")) {
      once(at.height);
      want_values(1);
      height = parse_count_token(tokens[1], "HEIGHT");
    } else if (detail::iequals(key, "VIEWPOINT")) {
      once(at.viewpoint);
      want_values(7);
      for (std::size_t i = 1; i < tokens.size(); ++i) {
        double v = 0;
        if (!detail::parse_double(tokens[i], v)) {
          throw fail(here, "VIEWPOINT value " + detail::quoted(tokens[i]) + " is not a number");
        }
      }
    } else if (detail::iequals(key, "POINTS")) {
      once(at.points);
      want_values(1);
      points = parse_count_token(tokens[1], "POINTS");
    } else if (detail::iequals(key, "DATA")) {
      once(at.data);
      want_values(1);
      if (tokens[1] == "ascii" || tokens[1] == "binary") {
        data_kind = tokens[1];
      } else if (tokens[1] == "binary_compressed") {
        throw fail(here,
                   "DATA binary_compressed is not supported; convert the file to binary or ascii first "
                   "(e.g. pcl_convert_pcd_ascii_binary IN OUT 1)");
      } else {
        throw fail(here, "unknown DATA kind " + detail::quoted(tokens[1]) + " (expected ascii or binary)");
      }
    } else {
      throw fail(here, "unknown PCD header keyword " + detail::quoted(key));
    }
  }
  const long data_line = at.data;

  // Cross-check the header.
  if (at.fields == 0) throw fail(data_line, "the header has no FIELDS line");
  if (at.size == 0) throw fail(data_line, "the header has no SIZE line");
  if (at.type == 0) throw fail(data_line, "the header has no TYPE line");
  if (at.width == 0) {
    // Version 0.5 headers may give only POINTS: an unorganised cloud.
    if (at.points == 0) throw fail(data_line, "the header has neither WIDTH nor POINTS");
    width = points;
    height = 1;
  }
  const auto check_arity = [&](const std::vector<std::string_view>& list, long where, const char* key) {
    if (list.size() != fields.size()) {
      throw fail(where, std::string(key) + " has " + std::to_string(list.size()) + " entries but FIELDS has " +
                            std::to_string(fields.size()));
    }
  };
  check_arity(size_tokens, at.size, "SIZE");
  check_arity(type_tokens, at.type, "TYPE");
  if (at.count != 0) check_arity(count_tokens, at.count, "COUNT");
  std::size_t point_step = 0;
  std::size_t values_per_point = 0;
  for (std::size_t i = 0; i < fields.size(); ++i) {
    PcdField& f = fields[i];
    const std::string_view s = size_tokens[i];
    if (s != "1" && s != "2" && s != "4" && s != "8") {
      throw fail(at.size,
                 "SIZE of field " + detail::quoted(f.name) + " must be 1, 2, 4 or 8, got " + detail::quoted(s));
    }
    f.size = static_cast<std::size_t>(s[0] - '0');
    const std::string_view t = type_tokens[i];
    if (t != "F" && t != "I" && t != "U") {
      throw fail(at.type, "TYPE of field " + detail::quoted(f.name) + " must be F, I or U, got " + detail::quoted(t));
    }
    f.type = t[0];
    if (f.type == 'F' && f.size != 4 && f.size != 8) {
      throw fail(at.type, "field " + detail::quoted(f.name) + " is TYPE F with SIZE " + std::to_string(f.size) +
                              " (only 4 and 8 are floating point)");
    }
    if (at.count != 0) {
      std::int64_t c = 0;
      if (!detail::parse_count(count_tokens[i], c) || c < 1 || c > (1 << 20)) {
        throw fail(at.count, "COUNT of field " + detail::quoted(f.name) + " must be a positive integer, got " +
                                 detail::quoted(count_tokens[i]));
      }
      f.count = static_cast<std::size_t>(c);
    }
    f.offset = point_step;
    point_step += f.size * f.count;
    values_per_point += f.count;
  }
  // Field roles: index into `fields` of x, y, z and intensity.
  std::size_t role[4] = {fields.size(), fields.size(), fields.size(), fields.size()};
  const char* const role_name[4] = {"x", "y", "z", "intensity"};
  for (std::size_t i = 0; i < fields.size(); ++i) {
    for (int r = 0; r < 4; ++r) {
      if (fields[i].name == role_name[r]) role[r] = i;
    }
  }
  for (int r = 0; r < 3; ++r) {
    if (role[r] == fields.size()) throw fail(at.fields, std::string("FIELDS has no '") + role_name[r] + "' field");
    const PcdField& f = fields[role[r]];
    if (f.type != 'F' || f.count != 1) {
      throw fail(at.fields, std::string("field '") + role_name[r] +
                                "' must be a single float32 or float64 (TYPE F, SIZE 4 or 8, COUNT 1)");
    }
  }
  if (height == 0 && width != 0) throw fail(at.height, "HEIGHT is 0 but WIDTH is not");
  if (height != 0 && width > (std::int64_t{1} << 40) / height) {
    throw fail(at.width,
               "WIDTH * HEIGHT = " + std::to_string(width) + " * " + std::to_string(height) + " is too large");
  }
  const std::int64_t declared = width * height;
  if (points < 0) {
    points = declared;
  } else if (points != declared) {
    throw fail(at.points, "POINTS " + std::to_string(points) + " does not equal WIDTH * HEIGHT = " +
                              std::to_string(width) + " * " + std::to_string(height));
  }
  const auto n_points = static_cast<std::size_t>(points);

  PointCloudRead out;
  const std::size_t data_offset = scanner.offset();
  const bool has_intensity = role[3] != fields.size();

  if (data_kind == "binary") {
    const std::size_t available = size - data_offset;
    if (point_step == 0 || n_points > available / point_step) {
      const std::size_t complete = point_step == 0 ? 0 : available / point_step;
      throw ParseError(name, 0,
                       "truncated binary data: POINTS " + std::to_string(n_points) + " x " +
                           std::to_string(point_step) + " bytes needed after the header at byte offset " +
                           std::to_string(data_offset) + ", only " + std::to_string(available) +
                           " bytes present; point " + std::to_string(complete + 1) + " at byte offset " +
                           std::to_string(data_offset + complete * point_step) + " is incomplete");
    }
    const auto* base = static_cast<const unsigned char*>(data) + data_offset;
    detail::PointAppender append(out, n_points);  // n_points <= size / point_step, checked above
    const PcdField& fx = fields[role[0]];
    const PcdField& fy = fields[role[1]];
    const PcdField& fz = fields[role[2]];
    if (fx.size == 4 && fy.size == 4 && fz.size == 4) {
      // The common float32 layout without the per-value type dispatch.
      for (std::size_t k = 0; k < n_points; ++k) {
        const unsigned char* p = base + k * point_step;
        append.add(
            detail::load_le_f32(p + fx.offset), detail::load_le_f32(p + fy.offset), detail::load_le_f32(p + fz.offset),
            has_intensity ? detail::narrow_to_float(detail::load_pcd_value(p + fields[role[3]].offset, fields[role[3]]))
                          : 0.0f);
      }
    } else {
      for (std::size_t k = 0; k < n_points; ++k) {
        const unsigned char* p = base + k * point_step;
        const auto value = [&](int r) {
          return detail::narrow_to_float(detail::load_pcd_value(p + fields[role[r]].offset, fields[role[r]]));
        };
        append.add(value(0), value(1), value(2), has_intensity ? value(3) : 0.0f);
      }
    }
    append.finish();
    return out;
  }

  // ASCII: one point per line, values_per_point blank-separated numbers; blank lines ignored.
  // Map each value position on a line to its role (-1 = skipped).
  std::vector<int> position_role;
  position_role.reserve(values_per_point);
  for (std::size_t i = 0; i < fields.size(); ++i) {
    for (std::size_t c = 0; c < fields[i].count; ++c) {
      int r = -1;
      for (int q = 0; q < 4; ++q) {
        if (role[q] == i && c == 0) r = q;
      }
      position_role.push_back(r);
    }
  }
  // Each point needs at least 2 bytes per value ("0 "), which bounds the size on a lying header.
  detail::PointAppender append(out, std::min(n_points, (size - data_offset) / (2 * values_per_point) + 1));
  std::size_t read = 0;
  while (scanner.next(line)) {
    std::size_t pos = 0;
    std::string_view token = detail::next_token(line, pos);
    if (token.empty()) continue;
    const long here = scanner.line_number();
    if (read == n_points) {
      throw fail(here, "more data than POINTS " + std::to_string(n_points) + " declares");
    }
    float v[4] = {0.0f, 0.0f, 0.0f, 0.0f};
    std::size_t found = 0;
    for (; !token.empty(); token = detail::next_token(line, pos), ++found) {
      if (found == values_per_point) {
        throw fail(here, "too many values: expected " + std::to_string(values_per_point) + " per point");
      }
      double value = 0;
      if (!detail::parse_double(token, value)) {
        throw fail(here, "value " + std::to_string(found + 1) + " " + detail::quoted(token) + " is not a number");
      }
      const int r = position_role[found];
      if (r >= 0) v[r] = detail::narrow_to_float(value);
    }
    if (found != values_per_point) {
      throw fail(here, "too few values: expected " + std::to_string(values_per_point) + " per point, found " +
                           std::to_string(found));
    }
    append.add(v[0], v[1], v[2], v[3]);
    ++read;
  }
  if (read != n_points) {
    throw fail(scanner.line_number() + 1, "truncated ascii data: POINTS " + std::to_string(n_points) +
                                              " declared, only " + std::to_string(read) + " found");
  }
  append.finish();
  return out;
}

/// Reads a PCD file; throws ParseError naming the file (see parse_pcd()).
inline PointCloudRead read_pcd(const std::string& path) {
  const auto bytes = detail::read_file_bytes(path);
  return parse_pcd(bytes.data(), bytes.size(), path);
}

}  // namespace offroad
