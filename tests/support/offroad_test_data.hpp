#pragma once
// Locating the shared real data (the OFFROAD_DATA_DIR cache variable; tests skip without it) and printing seeds, for
// every test executable.

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace offroad::test {

/// The data folder: $OFFROAD_DATA_DIR when set, else the CMake cache value; empty when unknown.
inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("OFFROAD_DATA_DIR"); env != nullptr && *env != '\0') return env;
  return OFFROAD_DATA_DIR_DEFAULT;
}

/// Full path of a file below the data folder, or an empty path when it does not exist.
inline std::filesystem::path data_file(const std::string& relative) {
  const auto dir = data_dir();
  if (dir.empty()) return {};
  auto path = dir / relative;
  return std::filesystem::exists(path) ? path : std::filesystem::path{};
}

}  // namespace offroad::test

/// Skips the current test with a message when the data file is absent; otherwise binds `var`.
#define OFFROAD_REQUIRE_DATA(var, relative)                                                     \
  const std::filesystem::path var = ::offroad::test::data_file(relative);                       \
  if (var.empty()) {                                                                            \
    GTEST_SKIP() << "shared data file '" << (relative) << "' not found (set OFFROAD_DATA_DIR)"; \
  }

/// Records the seed of a randomized test in its output, so a failure can be replayed.
#define OFFROAD_PRINT_SEED(seed)                                 \
  ::testing::Test::RecordProperty("seed", std::to_string(seed)); \
  std::printf("[ seed     ] %llu\n", static_cast<unsigned long long>(seed))
