#pragma once
/// \file
/// `ParamsBinding`: the schema that ties a ParamsFile's `[section] key` entries to the fields of
/// a Params struct. Each `add()` binds one key to one field (by reference) with its type; `apply()`
/// sets the fields named in a file and reports every unknown section or key as a ParseError at its
/// line; `validate()` runs the components' own checks and turns an InvalidParameter into a
/// ParseError at the line that set the offending field. `to_text()` writes the current values back
/// in the same format (numbers in their shortest round-trip form), so a file can be generated from
/// the defaults. The binding is generic: which Params it describes is up to the caller (see
/// presets/warthog_vlp32c/pipeline_params_file.hpp and presets/warthog_vlp32c/params_file.hpp).

#include <charconv>
#include <cstddef>
#include <functional>
#include <limits>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/params_reader.hpp"

namespace offroad {

class ParamsBinding {
 public:
  /// Sets the field from one entry (throws through ParamsFile's getters) / formats its value.
  using Setter = std::function<void(const ParamsFile&, const ParamsEntry&)>;
  using Getter = std::function<std::string()>;
  struct Slot {
    std::string section;
    std::string key;
    Setter set;
    Getter get;
  };

  void add(const std::string& section, const std::string& key, double& field,
           ParamsNumber rule = ParamsNumber::kFinite) {
    add_custom(
        section, key, [&field, rule](const ParamsFile& f, const ParamsEntry& e) { field = f.get_double(e, rule); },
        [&field] { return format(field); });
  }
  void add(const std::string& section, const std::string& key, float& field,
           ParamsNumber rule = ParamsNumber::kFinite) {
    add_custom(
        section, key, [&field, rule](const ParamsFile& f, const ParamsEntry& e) { field = f.get_float(e, rule); },
        [&field] { return format(field); });
  }
  void add(const std::string& section, const std::string& key, int& field) {
    add_custom(
        section, key,
        [&field](const ParamsFile& f, const ParamsEntry& e) {
          field = static_cast<int>(f.get_integer(e, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
        },
        [&field] { return std::to_string(field); });
  }
  void add(const std::string& section, const std::string& key, std::size_t& field) {
    add_custom(
        section, key,
        [&field](const ParamsFile& f, const ParamsEntry& e) {
          field = static_cast<std::size_t>(f.get_integer(e, 0, std::numeric_limits<long long>::max()));
        },
        [&field] { return std::to_string(field); });
  }
  void add(const std::string& section, const std::string& key, bool& field) {
    add_custom(
        section, key, [&field](const ParamsFile& f, const ParamsEntry& e) { field = f.get_bool(e); },
        [&field] { return std::string(field ? "true" : "false"); });
  }
  /// An enum spelled by one of `names`.
  template <typename Enum>
  void add_enum(const std::string& section, const std::string& key, Enum& field,
                std::vector<std::pair<std::string, Enum>> names) {
    add_custom(
        section, key,
        [&field, names](const ParamsFile& f, const ParamsEntry& e) {
          std::string choices;
          for (const auto& [name, value] : names) {
            if (e.value == name) {
              field = value;
              return;
            }
            choices += (choices.empty() ? "" : ", ") + name;
          }
          f.fail(e, "expected one of " + choices + ", got " + detail::quoted(e.value));
        },
        [&field, names] {
          for (const auto& [name, value] : names) {
            if (value == field) return name;
          }
          return std::string("?");
        });
  }
  void add_custom(const std::string& section, const std::string& key, Setter set, Getter get) {
    check_unique(find(section, key) == nullptr);
    slots_.push_back({section, key, std::move(set), std::move(get)});
  }
  /// A check (a component's validate()) for the fields of `section`; validate() runs them in order.
  void add_check(const std::string& section, std::function<void()> check) {
    checks_.emplace_back(section, std::move(check));
  }

  /// Sets every field the file names. An unknown section or key is a ParseError at its line.
  void apply(const ParamsFile& file) const {
    for (const ParamsSection& s : file.sections()) {
      if (!has_section(s.name)) {
        throw ParseError(file.file(), s.line, "unknown section [" + s.name + "] (known: " + section_list() + ")");
      }
    }
    for (const ParamsEntry& e : file.entries()) {
      const Slot* slot = find(e.section, e.key);
      if (slot == nullptr) throw ParseError(file.file(), e.line, "unknown key '" + e.key + "' in [" + e.section + "]");
      slot->set(file, e);
    }
  }

  /// Runs the checks. An InvalidParameter naming field `p` of section S becomes a ParseError at
  /// the line of S that set `p` (its key is `p` or ends in `.p`), or at no line when the file did
  /// not set it (the value is a default, made invalid by another setting).
  void validate(const ParamsFile& file) const {
    for (const auto& [section, check] : checks_) {
      try {
        check();
      } catch (const InvalidParameter& error) {
        const std::string& p = error.parameter();
        for (const ParamsEntry& e : file.entries()) {
          const bool same = e.key == p || (e.key.size() > p.size() && e.key[e.key.size() - p.size() - 1] == '.' &&
                                           e.key.compare(e.key.size() - p.size(), p.size(), p) == 0);
          if (e.section == section && same) {
            throw ParseError(file.file(), e.line, "[" + section + "] " + error.what());
          }
        }
        throw ParseError(file.file(), 0, "[" + section + "] " + error.what());
      }
    }
  }

  /// The current values in the file format: one `[section]` per section, keys in binding order.
  std::string to_text() const {
    std::string out;
    std::vector<std::string> done;
    for (const Slot& first : slots_) {
      bool seen = false;
      for (const auto& d : done) seen = seen || d == first.section;
      if (seen) continue;
      done.push_back(first.section);
      out += (out.empty() ? "[" : "\n[") + first.section + "]\n";
      for (const Slot& s : slots_) {
        if (s.section == first.section) out += s.key + " = " + s.get() + "\n";
      }
    }
    return out;
  }

  const std::vector<Slot>& slots() const { return slots_; }
  const Slot* find(const std::string& section, const std::string& key) const {
    for (const Slot& s : slots_) {
      if (s.section == section && s.key == key) return &s;
    }
    return nullptr;
  }
  bool has_section(const std::string& section) const {
    for (const Slot& s : slots_) {
      if (s.section == section) return true;
    }
    return false;
  }

  /// Shortest text that reads back to the same value ("0.2", "inf", "1e-06").
  template <typename Real>
  static std::string format(Real value) {
    char buffer[64];
    const auto r = std::to_chars(buffer, buffer + sizeof buffer, value);
    return std::string(buffer, r.ptr);
  }

 private:
  static void check_unique(bool unique) {
    if (!unique) throw Error("ParamsBinding: a key was bound twice");
  }
  std::string section_list() const {
    std::string out;
    std::vector<std::string> names;
    for (const Slot& s : slots_) {
      bool seen = false;
      for (const auto& n : names) seen = seen || n == s.section;
      if (!seen) names.push_back(s.section);
    }
    for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
    return out;
  }

  std::vector<Slot> slots_;
  std::vector<std::pair<std::string, std::function<void()>>> checks_;
};

}  // namespace offroad
