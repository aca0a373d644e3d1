#pragma once
/// \file
/// A GoogleTest fixture base for running one of the project's tools as a user does: a fresh
/// temporary folder per test, the tool run through the shell with stdout and stderr captured.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>

namespace offroad::test {

/// Exit status (-1 when the tool did not exit normally) and what it printed.
struct ToolRun {
  int status = -1;
  std::string out;
  std::string err;
};

inline std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class ToolTest : public ::testing::Test {
 protected:
  /// `exe`: the tool's path; `prefix`: the temporary folder's name, followed by the test's name.
  ToolTest(std::string exe, std::string prefix) : exe_(std::move(exe)), prefix_(std::move(prefix)) {}

  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           (prefix_ + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  ToolRun run(const std::string& args) const {
    const std::string cmd = "\"" + exe_ + "\" " + args + " >\"" + (dir_ / "stdout.txt").string() + "\" 2>\"" +
                            (dir_ / "stderr.txt").string() + "\"";
    ToolRun r;
    const int raw = std::system(cmd.c_str());
    r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    r.out = slurp(dir_ / "stdout.txt");
    r.err = slurp(dir_ / "stderr.txt");
    return r;
  }
  /// Writes `text` byte for byte to dir_/name.
  std::filesystem::path write(const std::string& name, const std::string& text) const {
    const std::filesystem::path path = dir_ / name;
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }

  std::filesystem::path dir_;

 private:
  std::string exe_;
  std::string prefix_;
};

}  // namespace offroad::test
