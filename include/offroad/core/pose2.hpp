#pragma once
/// \file
/// A planar pose: position in metres and yaw in radians, counter-clockwise from +x.

#include <cmath>

namespace offroad {

template <typename Scalar = double>
struct Pose2 {
  Scalar x = 0;
  Scalar y = 0;
  Scalar yaw = 0;
};
using Pose2f = Pose2<float>;
using Pose2d = Pose2<double>;

}  // namespace offroad
