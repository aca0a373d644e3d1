#pragma once
/// \file
/// The marker for a simulator parameter that has no default: a property of the simulated robot or
/// sensor (track width, beam angles, ...). Such a field starts as kUnset and the Params'
/// validate() rejects it by name until the caller sets it, so no simulation runs on a made-up
/// robot. presets/warthog_vlp32c/simulator.hpp has the Warthog's and the VLP-32C's values.

#include <cmath>
#include <limits>

#include "offroad/core/error.hpp"

namespace offroad::sim {

/// The value of a field nobody has set: NaN, which no range check accepts.
inline constexpr double kUnset = std::numeric_limits<double>::quiet_NaN();

/// Throws InvalidParameter naming `parameter` when `value` is still kUnset.
inline void require_set(double value, const char* parameter) {
  require(!std::isnan(value), parameter,
          "is unset: it has no default; give the robot's or sensor's value (the Warthog's and VLP-32C's are in "
          "presets/warthog_vlp32c/simulator.hpp)");
}

}  // namespace offroad::sim
