#pragma once
/// \file
/// A planar pose: position in metres and yaw in radians, counter-clockwise from +x; and the
/// rigid-transform algebra on it (a pose is also the transform from its own frame to its parent's).

#include <Eigen/Core>

#include <cmath>

#include "offroad/core/math.hpp"

namespace offroad {

template <typename Scalar = double>
struct Pose2 {
  Scalar x = 0;
  Scalar y = 0;
  Scalar yaw = 0;
};
using Pose2f = Pose2<float>;
using Pose2d = Pose2<double>;

/// `a_from_b` applied to a point given in b's frame: the point in a's frame.
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> transform_point(const Pose2<Scalar>& a_from_b, const Eigen::Matrix<Scalar, 2, 1>& p_b) {
  const Scalar c = std::cos(a_from_b.yaw), s = std::sin(a_from_b.yaw);
  return {a_from_b.x + c * p_b.x() - s * p_b.y(), a_from_b.y + s * p_b.x() + c * p_b.y()};
}

/// a_from_c = a_from_b ∘ b_from_c (yaw wrapped to [-pi, pi)).
template <typename Scalar>
Pose2<Scalar> compose(const Pose2<Scalar>& a_from_b, const Pose2<Scalar>& b_from_c) {
  const Eigen::Matrix<Scalar, 2, 1> t = transform_point(a_from_b, Eigen::Matrix<Scalar, 2, 1>(b_from_c.x, b_from_c.y));
  return {t.x(), t.y(), wrap_angle(a_from_b.yaw + b_from_c.yaw)};
}

/// b_from_a from a_from_b.
template <typename Scalar>
Pose2<Scalar> inverse(const Pose2<Scalar>& a_from_b) {
  const Scalar c = std::cos(a_from_b.yaw), s = std::sin(a_from_b.yaw);
  return {-(c * a_from_b.x + s * a_from_b.y), s * a_from_b.x - c * a_from_b.y, wrap_angle(-a_from_b.yaw)};
}

}  // namespace offroad
