#pragma once
/// \file
/// Exceptions thrown by offroad. Only construction and file reading throw: hot paths report
/// expected misses through result types and count bad data instead.

#include <stdexcept>
#include <string>

namespace offroad {

/// Base of every exception offroad throws.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A configuration value is out of its valid range; `parameter()` names the field.
class InvalidParameter : public Error {
 public:
  InvalidParameter(std::string parameter, const std::string& problem)
      : Error("invalid parameter '" + parameter + "': " + problem), parameter_(std::move(parameter)) {}

  /// The name of the offending field, e.g. "resolution_m".
  const std::string& parameter() const noexcept { return parameter_; }

 private:
  std::string parameter_;
};

/// A file could not be read or parsed; the message names the file and, where known, the position.
class ParseError : public Error {
 public:
  ParseError(std::string file, long line, const std::string& problem)
      : Error(file + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": " + problem),
        file_(std::move(file)),
        line_(line) {}

  const std::string& file() const noexcept { return file_; }
  /// 1-based line (or record) number; 0 when the problem is not tied to a position.
  long line() const noexcept { return line_; }

 private:
  std::string file_;
  long line_;
};

/// Throws InvalidParameter naming `parameter` unless `condition` holds. Used by every
/// `Params::validate()`.
inline void require(bool condition, const char* parameter, const char* problem) {
  if (!condition) throw InvalidParameter(parameter, problem);
}

}  // namespace offroad
