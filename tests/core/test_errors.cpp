#include <gtest/gtest.h>

#include <string>

#include "offroad/core/error.hpp"
#include "offroad/version.hpp"

namespace {

TEST(Errors, InvalidParameterNamesTheField) {
  try {
    offroad::require(false, "resolution_m", "must be > 0");
    FAIL() << "require(false, ...) did not throw";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "resolution_m");
    EXPECT_NE(std::string(e.what()).find("resolution_m"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("must be > 0"), std::string::npos);
  }
  EXPECT_NO_THROW(offroad::require(true, "resolution_m", "must be > 0"));
}

TEST(Errors, ParseErrorNamesFileAndLine) {
  const offroad::ParseError e("maps/a.map", 12, "unexpected character 'x'");
  EXPECT_STREQ(e.what(), "maps/a.map:12: unexpected character 'x'");
  EXPECT_EQ(e.line(), 12);
  const offroad::ParseError whole("scan.bin", 0, "size is not a multiple of 16 bytes");
  EXPECT_STREQ(whole.what(), "scan.bin: size is not a multiple of 16 bytes");
  // Every offroad exception is catchable as offroad::Error.
  EXPECT_THROW(throw offroad::ParseError("f", 1, "x"), offroad::Error);
}

TEST(Version, MatchesTheGeneratedString) {
  const std::string expected = std::to_string(offroad::kVersion.major) + "." + std::to_string(offroad::kVersion.minor) +
                               "." + std::to_string(offroad::kVersion.patch);
  EXPECT_EQ(expected, OFFROAD_VERSION_STRING);
}

}  // namespace
