#pragma once
/// \file
/// Compile-time detection of the optional parts of an ILQR model (not API: included only from
/// control/). A model without them gets finite differences and no control box, with no virtual call.

#include <Eigen/Core>

#include <type_traits>
#include <utility>

namespace offroad::detail {

template <typename D, typename = void>
struct HasJacobians : std::false_type {};
template <typename D>
struct HasJacobians<D, std::void_t<decltype(std::declval<const D&>().jacobians(
                           std::declval<const Eigen::Matrix<typename D::Scalar, D::kStateDim, 1>&>(),
                           std::declval<const Eigen::Matrix<typename D::Scalar, D::kControlDim, 1>&>(),
                           std::declval<Eigen::Matrix<typename D::Scalar, D::kStateDim, D::kStateDim>&>(),
                           std::declval<Eigen::Matrix<typename D::Scalar, D::kStateDim, D::kControlDim>&>()))>>
    : std::true_type {};

template <typename D, typename = void>
struct HasControlBounds : std::false_type {};
template <typename D>
struct HasControlBounds<D, std::void_t<decltype(std::declval<const D&>().control_bounds(
                               std::declval<const Eigen::Matrix<typename D::Scalar, D::kStateDim, 1>&>(),
                               std::declval<Eigen::Matrix<typename D::Scalar, D::kControlDim, 1>&>(),
                               std::declval<Eigen::Matrix<typename D::Scalar, D::kControlDim, 1>&>()))>>
    : std::true_type {};

template <typename D, typename = void>
struct HasBoundJacobians : std::false_type {};
template <typename D>
struct HasBoundJacobians<D, std::void_t<decltype(std::declval<const D&>().control_bounds_jacobians(
                                std::declval<const Eigen::Matrix<typename D::Scalar, D::kStateDim, 1>&>(),
                                std::declval<Eigen::Matrix<typename D::Scalar, D::kControlDim, D::kStateDim>&>(),
                                std::declval<Eigen::Matrix<typename D::Scalar, D::kControlDim, D::kStateDim>&>()))>>
    : std::true_type {};

}  // namespace offroad::detail
