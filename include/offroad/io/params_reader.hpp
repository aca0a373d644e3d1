#pragma once
/// \file
/// `ParamsFile`: a YAML-free parameter file parsed into a table of `key = value` entries with
/// their line numbers, plus typed getters that throw ParseError(file, line, problem).
///
/// The format (docs/params.md):
/// ```
/// # comment to the end of the line (anywhere)
/// [mapper]                       # a section header: [name], name of [a-z0-9_]
/// grid.resolution_m = 0.2        # key = value; keys of [A-Za-z0-9_.]; the value is the rest
/// ```
/// Blank lines are ignored, CRLF line endings are accepted, an empty file is valid (no entries).
/// The parser knows no schema: which sections and keys exist, and what type a value has, is the
/// business of a ParamsBinding. It rejects only what is malformed whatever the schema: a line that
/// is neither a header nor `key = value`, a key before the first header, an empty key or value,
/// characters after `]`, a section or a key given twice (both lines named), control characters.

#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/file_bytes.hpp"

namespace offroad {

/// One `key = value` line.
struct ParamsEntry {
  std::string section;  ///< the section it belongs to, without brackets
  std::string key;
  std::string value;  ///< trimmed, comment removed; never empty
  long line = 0;      ///< 1-based
};

/// One `[section]` header.
struct ParamsSection {
  std::string name;
  long line = 0;
};

/// Whether a number may be infinite. NaN is never a valid setting.
enum class ParamsNumber : std::uint8_t {
  kFinite,      ///< only finite values
  kInfAllowed,  ///< also inf / -inf (fields where infinity means "no limit" or "lethal")
};

/// The parsed table of one parameter file.
class ParamsFile {
 public:
  /// Parses `text`; `file_name` is only used in error messages. Throws ParseError.
  static ParamsFile parse(std::string_view text, std::string file_name) {
    ParamsFile f;
    f.file_ = std::move(file_name);
    detail::LineScanner lines(text.data(), text.size());
    std::string_view line;
    std::size_t current = kNoSection;
    while (lines.next(line)) {
      const long n = lines.line_number();
      for (const char c : line) {
        if ((static_cast<unsigned char>(c) < 32 && c != '\t') || c == 127) {
          throw ParseError(f.file_, n, "control character in line");
        }
      }
      const std::size_t hash = line.find('#');
      if (hash != std::string_view::npos) line = line.substr(0, hash);
      line = trim(line);
      if (line.empty()) continue;
      if (line.front() == '[') {
        f.add_section(line, n);
        current = f.sections_.size() - 1;
      } else {
        f.add_entry(line, n, current);
      }
    }
    return f;
  }

  /// Reads and parses the file at `path`. Throws ParseError (also for a missing file).
  static ParamsFile read(const std::string& path) {
    const std::vector<unsigned char> bytes = detail::read_file_bytes(path);
    return parse(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), path);
  }

  const std::string& file() const { return file_; }
  const std::vector<ParamsEntry>& entries() const { return entries_; }
  const std::vector<ParamsSection>& sections() const { return sections_; }
  bool empty() const { return entries_.empty() && sections_.empty(); }

  /// The entry for `key` in `section`, or nullptr.
  const ParamsEntry* find(std::string_view section, std::string_view key) const {
    for (const ParamsEntry& e : entries_) {
      if (e.section == section && e.key == key) return &e;
    }
    return nullptr;
  }

  /// Throws ParseError(file, entry.line, "key: problem").
  [[noreturn]] void fail(const ParamsEntry& e, const std::string& problem) const {
    throw ParseError(file_, e.line, "'" + e.key + "' in [" + e.section + "]: " + problem);
  }

  // ---- typed getters: each parses the whole value or throws naming file and line ----------------
  double get_double(const ParamsEntry& e, ParamsNumber rule = ParamsNumber::kFinite) const {
    return number(e, e.value, rule);
  }
  float get_float(const ParamsEntry& e, ParamsNumber rule = ParamsNumber::kFinite) const {
    const double d = number(e, e.value, rule);
    const float f = detail::narrow_to_float(d);
    if (std::isinf(f) && !std::isinf(d)) fail(e, detail::quoted(e.value) + " is out of the float range");
    return f;
  }
  /// An integer in [lo, hi] (decimal, optional sign).
  long long get_integer(const ParamsEntry& e, long long lo, long long hi) const {
    std::string_view t = e.value;
    const bool plus = !t.empty() && t.front() == '+';
    if (plus) t.remove_prefix(1);
    long long v = 0;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    if (t.empty() || (plus && t.front() == '-') || r.ptr != t.data() + t.size() ||
        (r.ec != std::errc() && r.ec != std::errc::result_out_of_range)) {
      fail(e, "expected an integer, got " + detail::quoted(e.value));
    }
    if (r.ec == std::errc::result_out_of_range || v < lo || v > hi) {
      fail(e, detail::quoted(e.value) + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    }
    return v;
  }
  bool get_bool(const ParamsEntry& e) const {
    if (e.value == "true") return true;
    if (e.value == "false") return false;
    fail(e, "expected true or false, got " + detail::quoted(e.value));
  }
  /// A list of numbers separated by blanks and/or commas, exactly `count` of them.
  std::vector<double> get_doubles(const ParamsEntry& e, std::size_t count,
                                  ParamsNumber rule = ParamsNumber::kFinite) const {
    std::vector<double> out;
    std::string_view rest = e.value;
    while (!rest.empty()) {
      const std::size_t end = rest.find_first_of(" \t,");
      const std::string_view token = rest.substr(0, end);
      if (!token.empty()) out.push_back(number(e, token, rule));
      if (end == std::string_view::npos) break;
      rest.remove_prefix(end + 1);
    }
    if (out.size() != count) {
      fail(e, "expected " + std::to_string(count) + " numbers, got " + std::to_string(out.size()));
    }
    return out;
  }

 private:
  /// A `[name]` line (comment removed, trimmed); a name given twice names both lines.
  void add_section(std::string_view line, long n) {
    const std::size_t close = line.find(']');
    if (close == std::string_view::npos) throw ParseError(file_, n, "section header without ']'");
    const std::string_view name = trim(line.substr(1, close - 1));
    if (name.empty()) throw ParseError(file_, n, "empty section name");
    if (!is_name(name, false)) {
      throw ParseError(file_, n, "section name " + detail::quoted(name) + " is not made of [a-z0-9_]");
    }
    if (!trim(line.substr(close + 1)).empty()) {
      throw ParseError(
          file_, n,
          "trailing characters " + detail::quoted(trim(line.substr(close + 1))) + " after [" + std::string(name) + "]");
    }
    for (const ParamsSection& s : sections_) {
      if (s.name == name) {
        throw ParseError(
            file_, n, "section [" + std::string(name) + "] given twice (first on line " + std::to_string(s.line) + ")");
      }
    }
    sections_.push_back({std::string(name), n});
  }

  /// A `key = value` line (comment removed, trimmed) of section `current` (kNoSection before the
  /// first header); a key given twice in one section names both lines.
  void add_entry(std::string_view line, long n, std::size_t current) {
    const std::size_t eq = line.find('=');
    if (eq == std::string_view::npos) {
      throw ParseError(file_, n, "expected 'key = value' or '[section]', got " + detail::quoted(line));
    }
    const std::string_view key = trim(line.substr(0, eq));
    const std::string_view value = trim(line.substr(eq + 1));
    if (key.empty()) throw ParseError(file_, n, "missing key before '='");
    if (!is_name(key, true)) {
      throw ParseError(file_, n, "key " + detail::quoted(key) + " is not made of [A-Za-z0-9_.]");
    }
    if (value.empty()) throw ParseError(file_, n, "missing value after '" + std::string(key) + " ='");
    if (current == kNoSection) {
      throw ParseError(file_, n, "key '" + std::string(key) + "' before the first [section]");
    }
    const std::string& section = sections_[current].name;
    for (const ParamsEntry& e : entries_) {
      if (e.section == section && e.key == key) {
        throw ParseError(file_, n,
                         "duplicate key '" + std::string(key) + "' in [" + section + "] (first on line " +
                             std::to_string(e.line) + ")");
      }
    }
    entries_.push_back({section, std::string(key), std::string(value), n});
  }

  static std::string_view trim(std::string_view s) {
    while (!s.empty() && detail::is_space(s.front())) s.remove_prefix(1);
    while (!s.empty() && detail::is_space(s.back())) s.remove_suffix(1);
    return s;
  }
  static bool is_name(std::string_view s, bool key) {
    for (const char c : s) {
      const bool ok =
          (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || (key && ((c >= 'A' && c <= 'Z') || c == '.'));
      if (!ok) return false;
    }
    return true;
  }
  double number(const ParamsEntry& e, std::string_view token, ParamsNumber rule) const {
    double v = 0.0;
    if (!detail::parse_double(token, v)) fail(e, "expected a number, got " + detail::quoted(token));
    if (std::isnan(v)) fail(e, "NaN is not a valid value");
    if (std::isinf(v) && rule == ParamsNumber::kFinite) {
      fail(e, detail::quoted(token) + " must be finite");
    }
    return v;
  }

  static constexpr std::size_t kNoSection = std::numeric_limits<std::size_t>::max();

  std::string file_;
  std::vector<ParamsEntry> entries_;
  std::vector<ParamsSection> sections_;
};

}  // namespace offroad
