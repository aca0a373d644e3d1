#pragma once
/// \file
/// The steps of parse_pcd() that read the header: one function per keyword line, the cross-check
/// of FIELDS / SIZE / TYPE / COUNT into a field layout, and the point count. Every error is a
/// ParseError at the line of the keyword it concerns.

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/file_bytes.hpp"

namespace offroad::detail {

/// One PCD field as declared by FIELDS / SIZE / TYPE / COUNT.
struct PcdField {
  std::string_view name;
  std::size_t size = 0;
  char type = 0;  // 'I', 'U' or 'F'
  std::size_t count = 1;
  std::size_t offset = 0;  // byte offset in a binary point
};

/// Header lines of a PCD file, by keyword; 0 = absent.
struct PcdHeaderLines {
  long version = 0, fields = 0, size = 0, type = 0, count = 0, width = 0, height = 0, viewpoint = 0, points = 0,
       data = 0;
};

/// The header as declared, before the cross-check. The views point into the parsed buffer.
struct PcdHeader {
  PcdHeaderLines at;
  std::vector<PcdField> fields;
  std::vector<std::string_view> size_tokens, type_tokens, count_tokens;
  std::int64_t width = -1, height = 1, points = -1;  // -1 = not given
  std::string_view data_kind;                        // "ascii", "binary" or "binary_compressed" once DATA is read
};

/// The role of a field in a point: x, y, z, intensity.
enum PcdRole : int { kPcdX = 0, kPcdY = 1, kPcdZ = 2, kPcdIntensity = 3, kPcdRoles = 4 };

/// The checked field layout of a point and the number of points.
struct PcdLayout {
  std::vector<PcdField> fields;
  std::size_t point_step = 0;        // bytes of a binary point
  std::size_t values_per_point = 0;  // numbers on an ascii line
  std::size_t role[kPcdRoles] = {};  // index into `fields` per PcdRole; fields.size() = absent
  std::size_t points = 0;

  bool has(PcdRole r) const { return role[r] != fields.size(); }
  const PcdField& field(PcdRole r) const { return fields[role[r]]; }
};

/// One header line (keyword first) with its number, and the checks every keyword shares.
struct PcdHeaderLine {
  const std::vector<std::string_view>& tokens;
  long number;
  const std::string& file;

  std::string_view key() const { return tokens[0]; }
  ParseError fail(const std::string& problem) const { return ParseError(file, number, problem); }
  /// Records this line as the keyword's; a keyword given twice names both lines.
  void once(long& slot) const {
    if (slot != 0)
      throw fail("header keyword " + std::string(key()) + " repeated (first on line " + std::to_string(slot) + ")");
    slot = number;
  }
  void want_values(std::size_t n) const {
    if (tokens.size() != n + 1) {
      throw fail(std::string(key()) + " takes " + std::to_string(n) + " value(s), got " +
                 std::to_string(tokens.size() - 1));
    }
  }
  /// The single value as a count; capped at 2^40 so that products of counts cannot overflow.
  std::int64_t count_value(const char* keyword) const {
    std::int64_t value = 0;
    if (!parse_count(tokens[1], value) || value > (std::int64_t{1} << 40)) {
      throw fail(std::string(keyword) + " must be a non-negative integer, got " + quoted(tokens[1]));
    }
    return value;
  }
};

inline void read_pcd_version(const PcdHeaderLine& line) {
  line.want_values(1);
  const std::string_view v = line.tokens[1];
  if (v != "0.7" && v != ".7" && v != "0.6" && v != ".6" && v != "0.5" && v != ".5") {
    throw line.fail("unsupported PCD VERSION " + quoted(v) + " (expected 0.7, 0.6 or 0.5)");
  }
}

/// FIELDS names; "_" (PCL's padding) may repeat, every other name may not.
inline void read_pcd_fields(const PcdHeaderLine& line, std::vector<PcdField>& fields) {
  const std::vector<std::string_view>& tokens = line.tokens;
  if (tokens.size() < 2) throw line.fail("FIELDS lists no field");
  for (std::size_t i = 1; i < tokens.size(); ++i) {
    for (const auto& f : fields) {
      if (f.name == tokens[i] && f.name != "_") throw line.fail("field " + quoted(tokens[i]) + " repeated");
    }
    PcdField f;
    f.name = tokens[i];
    fields.push_back(f);
  }
}

/// VIEWPOINT is checked for 7 numbers but not applied: points are returned as stored.
inline void read_pcd_viewpoint(const PcdHeaderLine& line) {
  line.want_values(7);
  for (std::size_t i = 1; i < line.tokens.size(); ++i) {
    double v = 0;
    if (!parse_double(line.tokens[i], v)) {
      throw line.fail("VIEWPOINT value " + quoted(line.tokens[i]) + " is not a number");
    }
  }
}

inline std::string_view read_pcd_data_kind(const PcdHeaderLine& line) {
  line.want_values(1);
  const std::string_view kind = line.tokens[1];
  if (kind == "ascii" || kind == "binary" || kind == "binary_compressed") return kind;
  throw line.fail("unknown DATA kind " + quoted(kind) + " (expected ascii, binary or binary_compressed)");
}

/// Applies one keyword line to `h`. Keywords are case-insensitive; COLUMNS is FIELDS' old name.
inline void read_pcd_keyword(const PcdHeaderLine& line, PcdHeader& h) {
  const std::string_view key = line.key();
  if (iequals(key, "VERSION")) {
    line.once(h.at.version);
    read_pcd_version(line);
  } else if (iequals(key, "FIELDS") || iequals(key, "COLUMNS")) {
    line.once(h.at.fields);
    read_pcd_fields(line, h.fields);
  } else if (iequals(key, "SIZE")) {
    line.once(h.at.size);
    h.size_tokens.assign(line.tokens.begin() + 1, line.tokens.end());
  } else if (iequals(key, "TYPE")) {
    line.once(h.at.type);
    h.type_tokens.assign(line.tokens.begin() + 1, line.tokens.end());
  } else if (iequals(key, "COUNT")) {
    line.once(h.at.count);
    h.count_tokens.assign(line.tokens.begin() + 1, line.tokens.end());
  } else if (iequals(key, "WIDTH")) {
    line.once(h.at.width);
    line.want_values(1);
    h.width = line.count_value("WIDTH");
  } else if (iequals(key, "HEIGHT")) {
    line.once(h.at.height);
    line.want_values(1);
    h.height = line.count_value("HEIGHT");
  } else if (iequals(key, "VIEWPOINT")) {
    line.once(h.at.viewpoint);
    read_pcd_viewpoint(line);
  } else if (iequals(key, "POINTS")) {
    line.once(h.at.points);
    line.want_values(1);
    h.points = line.count_value("POINTS");
  } else if (iequals(key, "DATA")) {
    line.once(h.at.data);
    h.data_kind = read_pcd_data_kind(line);
  } else {
    throw line.fail("unknown PCD header keyword " + quoted(key));
  }
}

/// Reads header lines up to and including DATA; `scanner` is then at the first data byte.
inline PcdHeader read_pcd_header(LineScanner& scanner, const std::string& file) {
  PcdHeader h;
  std::vector<std::string_view> tokens;
  std::string_view line;
  while (h.data_kind.empty()) {
    if (!scanner.next(line)) {
      throw ParseError(file, scanner.line_number(),
                       "the header ends without a DATA line (not a PCD file, or truncated)");
    }
    split_blanks(line, tokens);
    if (tokens.empty() || tokens[0].front() == '#') continue;
    read_pcd_keyword(PcdHeaderLine{tokens, scanner.line_number(), file}, h);
  }
  return h;
}

/// The keywords every header needs, and SIZE / TYPE / COUNT with one entry per field. Version
/// 0.5 headers may give only POINTS: an unorganised cloud of WIDTH = POINTS, HEIGHT = 1.
inline void check_pcd_keywords(PcdHeader& h, const std::string& file) {
  const long data_line = h.at.data;
  if (h.at.fields == 0) throw ParseError(file, data_line, "the header has no FIELDS line");
  if (h.at.size == 0) throw ParseError(file, data_line, "the header has no SIZE line");
  if (h.at.type == 0) throw ParseError(file, data_line, "the header has no TYPE line");
  if (h.at.width == 0) {
    if (h.at.points == 0) throw ParseError(file, data_line, "the header has neither WIDTH nor POINTS");
    h.width = h.points;
    h.height = 1;
  }
  const auto check_arity = [&](const std::vector<std::string_view>& list, long where, const char* key) {
    if (list.size() != h.fields.size()) {
      throw ParseError(file, where,
                       std::string(key) + " has " + std::to_string(list.size()) + " entries but FIELDS has " +
                           std::to_string(h.fields.size()));
    }
  };
  check_arity(h.size_tokens, h.at.size, "SIZE");
  check_arity(h.type_tokens, h.at.type, "TYPE");
  if (h.at.count != 0) check_arity(h.count_tokens, h.at.count, "COUNT");
}

/// Sets size, type, count and offset of every field of `layout` (h's FIELDS) from h's SIZE /
/// TYPE / COUNT, whose arity check_pcd_keywords() checked.
inline void lay_out_pcd_fields(const PcdHeader& h, PcdLayout& layout, const std::string& file) {
  for (std::size_t i = 0; i < layout.fields.size(); ++i) {
    PcdField& f = layout.fields[i];
    const std::string_view s = h.size_tokens[i];
    if (s != "1" && s != "2" && s != "4" && s != "8") {
      throw ParseError(file, h.at.size, "SIZE of field " + quoted(f.name) + " must be 1, 2, 4 or 8, got " + quoted(s));
    }
    f.size = static_cast<std::size_t>(s[0] - '0');
    const std::string_view t = h.type_tokens[i];
    if (t != "F" && t != "I" && t != "U") {
      throw ParseError(file, h.at.type, "TYPE of field " + quoted(f.name) + " must be F, I or U, got " + quoted(t));
    }
    f.type = t[0];
    if (f.type == 'F' && f.size != 4 && f.size != 8) {
      throw ParseError(file, h.at.type,
                       "field " + quoted(f.name) + " is TYPE F with SIZE " + std::to_string(f.size) +
                           " (only 4 and 8 are floating point)");
    }
    if (h.at.count != 0) {
      std::int64_t c = 0;
      if (!parse_count(h.count_tokens[i], c) || c < 1 || c > (1 << 20)) {
        throw ParseError(
            file, h.at.count,
            "COUNT of field " + quoted(f.name) + " must be a positive integer, got " + quoted(h.count_tokens[i]));
      }
      f.count = static_cast<std::size_t>(c);
    }
    f.offset = layout.point_step;
    layout.point_step += f.size * f.count;
    layout.values_per_point += f.count;
  }
}

/// Finds x, y, z (required, each a single float) and intensity (optional, any type) by name;
/// when a name repeats, its last field wins.
inline void assign_pcd_roles(const PcdHeader& h, PcdLayout& layout, const std::string& file) {
  const char* const role_name[kPcdRoles] = {"x", "y", "z", "intensity"};
  for (std::size_t& r : layout.role) r = layout.fields.size();
  for (std::size_t i = 0; i < layout.fields.size(); ++i) {
    for (int r = 0; r < kPcdRoles; ++r) {
      if (layout.fields[i].name == role_name[r]) layout.role[r] = i;
    }
  }
  for (int r = kPcdX; r <= kPcdZ; ++r) {
    const auto role = static_cast<PcdRole>(r);
    if (!layout.has(role)) {
      throw ParseError(file, h.at.fields, std::string("FIELDS has no '") + role_name[r] + "' field");
    }
    const PcdField& f = layout.field(role);
    if (f.type != 'F' || f.count != 1) {
      throw ParseError(file, h.at.fields,
                       std::string("field '") + role_name[r] +
                           "' must be a single float32 or float64 (TYPE F, SIZE 4 or 8, COUNT 1)");
    }
  }
}

/// POINTS, or WIDTH * HEIGHT when POINTS is absent; the two must agree. Capped at 2^40.
inline std::size_t pcd_point_count(const PcdHeader& h, const std::string& file) {
  const std::int64_t width = h.width, height = h.height;
  if (height == 0 && width != 0) throw ParseError(file, h.at.height, "HEIGHT is 0 but WIDTH is not");
  if (height != 0 && width > (std::int64_t{1} << 40) / height) {
    throw ParseError(file, h.at.width,
                     "WIDTH * HEIGHT = " + std::to_string(width) + " * " + std::to_string(height) + " is too large");
  }
  const std::int64_t declared = width * height;
  if (h.points >= 0 && h.points != declared) {
    throw ParseError(file, h.at.points,
                     "POINTS " + std::to_string(h.points) +
                         " does not equal WIDTH * HEIGHT = " + std::to_string(width) + " * " + std::to_string(height));
  }
  return static_cast<std::size_t>(h.points < 0 ? declared : h.points);
}

/// The checked layout of a header read by read_pcd_header(), in the order the checks report.
inline PcdLayout pcd_layout(PcdHeader& h, const std::string& file) {
  check_pcd_keywords(h, file);
  PcdLayout layout;
  layout.fields = std::move(h.fields);
  lay_out_pcd_fields(h, layout, file);
  assign_pcd_roles(h, layout, file);
  layout.points = pcd_point_count(h, file);
  return layout;
}

}  // namespace offroad::detail
