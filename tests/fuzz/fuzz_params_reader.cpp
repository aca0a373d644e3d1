/// \file
/// libFuzzer target: offroad::ParamsFile::parse and the Warthog preset's ParamsBinding on
/// arbitrary bytes. ParseError is the expected outcome for bad input; its message must be one
/// line naming the file, at a line that exists. On success the table must survive a reprint
/// (same entries, same order), and applying it must either fail with such a ParseError or give
/// parameters that the components' own validate() accepts and that read back from to_text()
/// unchanged.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "fuzz_check.hpp"
#include "offroad/core/error.hpp"
#include "offroad/io/params_binding.hpp"
#include "offroad/io/params_reader.hpp"
#include "offroad/presets/warthog_vlp32c/params_file.hpp"

namespace {

bool one_line_error(const offroad::ParseError& e, long lines) {
  const std::string_view what = e.what();
  return e.file() == "fuzz.params" && what.rfind("fuzz.params", 0) == 0 &&
         what.find_first_of("\r\n") == std::string_view::npos && e.line() >= 0 && e.line() <= lines;
}

std::string values_of(offroad::WarthogVlp32cPipelineParams w) {
  offroad::ParamsBinding b;
  offroad::bind_warthog_vlp32c_params(b, w);
  return b.to_text();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const long lines = static_cast<long>(std::count(text.begin(), text.end(), '\n')) + 1;
  offroad::ParamsFile file;
  try {
    file = offroad::ParamsFile::parse(text, "fuzz.params");
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(one_line_error(e, lines) && e.line() >= 1, "parse error is not one line at a real line");
    return 0;
  }
  // The table: clean entries, in line order, and a reprint parses to the same table.
  std::string reprint;
  std::string section;
  long previous = 0;
  for (const auto& entry : file.entries()) {
    OFFROAD_FUZZ_CHECK(!entry.key.empty() && !entry.value.empty(), "empty key or value");
    OFFROAD_FUZZ_CHECK(entry.value.find('#') == std::string::npos, "comment left in a value");
    OFFROAD_FUZZ_CHECK(entry.value.front() != ' ' && entry.value.back() != ' ' && entry.value.back() != '\r',
                       "value not trimmed");
    OFFROAD_FUZZ_CHECK(entry.line > previous && entry.line <= lines, "entries out of line order");
    previous = entry.line;
    if (entry.section != section) {
      section = entry.section;
      reprint += "[" + section + "]\n";
    }
    reprint += entry.key + " = " + entry.value + "\n";
  }
  try {
    const offroad::ParamsFile again = offroad::ParamsFile::parse(reprint, "reprint");
    OFFROAD_FUZZ_CHECK(again.entries().size() == file.entries().size(), "reprint changed the entry count");
    for (std::size_t i = 0; i < again.entries().size(); ++i) {
      const auto& a = again.entries()[i];
      const auto& b = file.entries()[i];
      OFFROAD_FUZZ_CHECK(a.section == b.section && a.key == b.key && a.value == b.value, "reprint changed an entry");
    }
  } catch (const offroad::ParseError&) {
    OFFROAD_FUZZ_CHECK(false, "the reprint of an accepted file does not parse");
  }

  // The schema: a bad value or setting is a one-line ParseError; an accepted file is valid.
  offroad::WarthogVlp32cPipelineParams w;
  try {
    w = offroad::apply_warthog_vlp32c_params_file(file);
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(one_line_error(e, lines), "apply error is not one line at a real line");
    return 0;
  }
  try {
    w.validate();
  } catch (const offroad::InvalidParameter&) {
    OFFROAD_FUZZ_CHECK(false, "an accepted file gives parameters validate() rejects");
  }
  const std::string text_of_w = values_of(w);
  try {
    const auto back = offroad::apply_warthog_vlp32c_params_file(offroad::ParamsFile::parse(text_of_w, "to_text"));
    OFFROAD_FUZZ_CHECK(values_of(back) == text_of_w, "to_text() does not read back to the same values");
  } catch (const offroad::ParseError&) {
    OFFROAD_FUZZ_CHECK(false, "to_text() of accepted parameters does not read back");
  }
  return 0;
}
