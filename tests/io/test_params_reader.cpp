// ParamsFile (the YAML-free `key = value` reader) and ParamsBinding (its schema): every malformed
// kind is a ParseError naming the file and the line; values are parsed strictly.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/io/params_binding.hpp"
#include "offroad/io/params_reader.hpp"

namespace {

using offroad::ParamsBinding;
using offroad::ParamsFile;
using offroad::ParamsNumber;
using offroad::ParseError;

/// The ParseError `text` gives (parsed and applied to a small schema), or "" when it parses.
struct Schema {
  double rate_hz = 10.0;
  double escape_m = 1.0;
  float threshold_m = 0.5f;
  int samples = 10;
  std::size_t budget = 0;
  bool inflate = true;
  enum class Mode { kA, kB } mode = Mode::kA;
  ParamsBinding binding;
  Schema() {
    binding.add("a", "rate_hz", rate_hz);
    binding.add("a", "escape_m", escape_m, ParamsNumber::kInfAllowed);
    binding.add("a", "nested.threshold_m", threshold_m);
    binding.add("b", "samples", samples);
    binding.add("b", "budget", budget);
    binding.add("b", "inflate", inflate);
    binding.add_enum("b", "mode", mode, {{"a", Mode::kA}, {"b", Mode::kB}});
    binding.add_check("a", [this] { offroad::require(rate_hz > 0.0, "rate_hz", "must be > 0"); });
    binding.add_check("b", [this] { offroad::require(samples >= 1, "samples", "must be at least 1"); });
  }
};

struct Failure {
  bool failed = false;
  long line = -1;
  std::string message;
};

Failure load(const std::string& text) {
  Schema s;
  try {
    const ParamsFile f = ParamsFile::parse(text, "test.params");
    s.binding.apply(f);
    s.binding.validate(f);
  } catch (const ParseError& e) {
    return {true, e.line(), e.what()};
  }
  return {};
}

void expect_error(const std::string& text, long line, const std::string& fragment) {
  const Failure f = load(text);
  ASSERT_TRUE(f.failed) << "parsed: " << text;
  EXPECT_EQ(f.line, line) << f.message;
  const std::string prefix = line > 0 ? "test.params:" + std::to_string(line) + ": " : "test.params: ";
  EXPECT_EQ(f.message.rfind(prefix, 0), 0u) << f.message;
  EXPECT_NE(f.message.find(fragment), std::string::npos) << f.message;
  EXPECT_EQ(f.message.find('\n'), std::string::npos) << "one line: " << f.message;
}

TEST(ParamsFile, ParsesSectionsKeysCommentsAndLines) {
  const ParamsFile f = ParamsFile::parse(
      "# header comment\n\n[a]\nrate_hz = 20   # trailing comment\n  nested.threshold_m=0.25\n"
      "\t[b]  # comment after a header\nsamples = 3\n",
      "x.params");
  ASSERT_EQ(f.entries().size(), 3u);
  EXPECT_EQ(f.entries()[0].section, "a");
  EXPECT_EQ(f.entries()[0].key, "rate_hz");
  EXPECT_EQ(f.entries()[0].value, "20");
  EXPECT_EQ(f.entries()[0].line, 4);
  EXPECT_EQ(f.entries()[1].key, "nested.threshold_m");
  EXPECT_EQ(f.entries()[1].value, "0.25");
  EXPECT_EQ(f.entries()[1].line, 5);
  EXPECT_EQ(f.entries()[2].section, "b");
  EXPECT_EQ(f.entries()[2].line, 7);
  ASSERT_EQ(f.sections().size(), 2u);
  EXPECT_EQ(f.sections()[1].name, "b");
  EXPECT_EQ(f.sections()[1].line, 6);
  ASSERT_NE(f.find("b", "samples"), nullptr);
  EXPECT_EQ(f.find("a", "samples"), nullptr);
}

TEST(ParamsBinding, AppliesTypedValuesAndKeepsTheRest) {
  Schema s;
  const ParamsFile f = ParamsFile::parse(
      "[a]\nrate_hz = 2.5e1\nescape_m = inf\nnested.threshold_m = 0.1\n[b]\nbudget = +42\ninflate = false\nmode = b\n",
      "t");
  s.binding.apply(f);
  s.binding.validate(f);
  EXPECT_EQ(s.rate_hz, 25.0);
  EXPECT_EQ(s.escape_m, std::numeric_limits<double>::infinity());
  EXPECT_EQ(s.threshold_m, 0.1f);  // rounded to float once, not via a double -> float -> double trip
  EXPECT_EQ(s.samples, 10);        // not named: unchanged
  EXPECT_EQ(s.budget, 42u);
  EXPECT_FALSE(s.inflate);
  EXPECT_EQ(s.mode, Schema::Mode::kB);
  // to_text() reads back to the same values.
  Schema t;
  t.rate_hz = 0.1;  // different before the read
  t.binding.apply(ParamsFile::parse(s.binding.to_text(), "round trip"));
  EXPECT_EQ(t.binding.to_text(), s.binding.to_text());
  EXPECT_EQ(t.rate_hz, 25.0);
}

TEST(ParamsFile, EmptyFileAndCommentsOnlyChangeNothing) {
  for (const std::string text : {"", "\n\n", "# nothing\n   # here\n", "\r\n"}) {
    Schema s;
    const ParamsFile f = ParamsFile::parse(text, "t");
    EXPECT_TRUE(f.entries().empty());
    s.binding.apply(f);
    s.binding.validate(f);
    EXPECT_EQ(s.rate_hz, 10.0);
    EXPECT_EQ(s.samples, 10);
  }
}

TEST(ParamsFile, CrlfLineEndingsAreAccepted) {
  Schema s;
  const ParamsFile f = ParamsFile::parse("[a]\r\nrate_hz = 7\r\n[b]\r\nmode = b\r\ninflate = false", "t");
  s.binding.apply(f);
  EXPECT_EQ(s.rate_hz, 7.0);
  EXPECT_EQ(s.mode, Schema::Mode::kB);
  EXPECT_FALSE(s.inflate);
  EXPECT_EQ(f.entries()[2].line, 5);
}

TEST(ParamsFile, MalformedLinesNameFileAndLine) {
  expect_error("[a]\nrate_hz 20\n", 2, "expected 'key = value'");  // missing '='
  expect_error("[a]\n= 20\n", 2, "missing key");
  expect_error("[a]\nrate_hz =\n", 2, "missing value");
  expect_error("[a]\nrate_hz = # only a comment\n", 2, "missing value");
  expect_error("rate_hz = 20\n[a]\n", 1, "before the first [section]");
  expect_error("[a\nrate_hz = 20\n", 1, "without ']'");
  expect_error("[]\n", 1, "empty section name");
  expect_error("[a] x\n", 1, "trailing characters");
  expect_error("[A b]\n", 1, "not made of");
  expect_error("[a]\nrate hz = 1\n", 2, "not made of");
  expect_error("[a]\nrate_hz = 1\nrate_hz = 2\n", 3, "duplicate key 'rate_hz' in [a] (first on line 2)");
  expect_error("[a]\n[b]\n[a]\n", 3, "given twice (first on line 1)");
  expect_error(std::string("[a]\nrate_hz = 1\0", 16) + "2\n", 2, "control character");
}

TEST(ParamsBinding, UnknownSectionsAndKeysNameTheLine) {
  expect_error("[a]\nrate_hz = 1\n\n[c]\n", 4, "unknown section [c] (known: a, b)");
  expect_error("[a]\nrate_hz = 1\nrate_hz_typo = 2\n", 3, "unknown key 'rate_hz_typo' in [a]");
  expect_error("[b]\nrate_hz = 1\n", 2, "unknown key 'rate_hz' in [b]");  // a key of another section
}

TEST(ParamsBinding, BadValuesNameFileLineAndKey) {
  expect_error("[a]\nrate_hz = fast\n", 2, "'rate_hz' in [a]: expected a number, got 'fast'");
  expect_error("[a]\nrate_hz = 10 Hz\n", 2, "expected a number");  // trailing garbage
  expect_error("[a]\nrate_hz = 10,\n", 2, "expected a number");
  expect_error("[a]\nrate_hz = 1 = 2\n", 2, "expected a number");
  expect_error("[a]\nrate_hz = +-5\n", 2, "expected a number");
  expect_error("[a]\nrate_hz = 0x10\n", 2, "expected a number");
  expect_error("[a]\nrate_hz = nan\n", 2, "NaN is not a valid value");
  expect_error("[a]\nescape_m = NaN\n", 2, "NaN");  // NaN is rejected even where inf is allowed
  expect_error("[a]\nrate_hz = inf\n", 2, "must be finite");
  expect_error("[a]\nrate_hz = -infinity\n", 2, "must be finite");
  expect_error("[a]\nrate_hz = 1e999\n", 2, "must be finite");  // overflows to inf
  expect_error("[a]\nnested.threshold_m = 1e39\n", 2, "out of the float range");
  expect_error("[b]\nsamples = 2.5\n", 2, "expected an integer");
  expect_error("[b]\nsamples = 1e3\n", 2, "expected an integer");
  expect_error("[b]\nsamples = 99999999999\n", 2, "outside [");
  expect_error("[b]\nsamples = +-1\n", 2, "expected an integer");
  expect_error("[b]\nbudget = -1\n", 2, "outside [0, ");
  expect_error("[b]\ninflate = yes\n", 2, "expected true or false");
  expect_error("[b]\ninflate = True\n", 2, "expected true or false");
  expect_error("[b]\nmode = c\n", 2, "expected one of a, b, got 'c'");
}

TEST(ParamsBinding, ValidateNamesTheLineThatSetTheField) {
  // Parsed fine, rejected by the component's validate(): the line that set it and the field.
  expect_error("[a]\nescape_m = 1\nrate_hz = -3\n", 3, "invalid parameter 'rate_hz'");
  expect_error("[b]\nmode = b\nsamples = 0\n", 3, "[b] invalid parameter 'samples': must be at least 1");
  const Failure ok = load("[a]\nrate_hz = 3\n[b]\nsamples = 1\n");
  EXPECT_FALSE(ok.failed) << ok.message;
}

TEST(ParamsBinding, ValidateWithoutALineWhenTheDefaultIsAtFault) {
  Schema s;
  s.rate_hz = -1.0;  // an invalid base, not set by the file
  const ParamsFile f = ParamsFile::parse("[b]\nsamples = 2\n", "t.params");
  s.binding.apply(f);
  try {
    s.binding.validate(f);
    FAIL() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(std::string(e.what()), "t.params: [a] invalid parameter 'rate_hz': must be > 0");
  }
}

TEST(ParamsFile, ListsOfNumbers) {
  const ParamsFile f = ParamsFile::parse("[a]\nv = 1, 2.5 -3\nw = 1 2\nx = 1 nan\n", "t");
  EXPECT_EQ(f.get_doubles(f.entries()[0], 3), (std::vector<double>{1.0, 2.5, -3.0}));
  EXPECT_THROW(f.get_doubles(f.entries()[1], 3), ParseError);
  EXPECT_THROW(f.get_doubles(f.entries()[2], 2), ParseError);
}

TEST(ParamsFile, ReadNamesAMissingFile) {
  const auto dir = std::filesystem::temp_directory_path() / "offroad_params_reader_test";
  std::filesystem::create_directories(dir);
  const auto path = (dir / "p.params").string();
  std::ofstream(path) << "[a]\nrate_hz = 4\n";
  const ParamsFile f = ParamsFile::read(path);
  EXPECT_EQ(f.file(), path);
  EXPECT_EQ(f.get_double(f.entries()[0]), 4.0);
  try {
    ParamsFile::read((dir / "missing.params").string());
    FAIL() << "no throw";
  } catch (const ParseError& e) {
    EXPECT_NE(std::string(e.what()).find("missing.params"), std::string::npos);
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
