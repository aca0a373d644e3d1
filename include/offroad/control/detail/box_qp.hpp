#pragma once
/// \file
/// The box-constrained QP of the ILQR backward pass (not API: included only from control/).

#include <Eigen/Core>
#include <Eigen/LU>
#include <cmath>

#include "offroad/core/small_cholesky.hpp"

namespace offroad::detail {

/// Projected-Newton solver for min 0.5 x'Hx + g'x s.t. lower <= x <= upper (Tassa 2014, Alg. 1),
/// for a fixed small dimension M. On return `x` is the minimiser, `clamped(i)` marks the active
/// bounds at it, and `free_inverse` holds the inverse of H restricted to the free subspace (with
/// identity on clamped rows/columns) so the caller can form free-subspace feedback gains. It is an
/// explicit inverse because Eigen's fixed small inverses are closed form, while LLT's solve on a
/// fixed M x kStateDim right-hand side takes the generic blocked path (docs/control.md).
template <typename Scalar, int M>
struct BoxQP {
  using Vector = Eigen::Matrix<Scalar, M, 1>;
  using Matrix = Eigen::Matrix<Scalar, M, M>;

  Matrix factor;  ///< the Cholesky factor of H on the free subspace (lower triangle)
  Matrix free_inverse;
  Eigen::Matrix<bool, M, 1> clamped;

  /// Returns false when H is not positive definite on the free subspace (the caller then raises
  /// the regularisation). `x` holds the warm start on entry.
  bool solve(const Matrix& H, const Vector& g, const Vector& lower, const Vector& upper, Vector& x, int max_iterations,
             Scalar tolerance) {
    for (int i = 0; i < M; ++i) {
      if (!std::isfinite(x(i))) x(i) = Scalar(0);
    }
    x = x.cwiseMax(lower).cwiseMin(upper);
    Scalar value = objective(H, g, x);
    for (int iteration = 0; iteration < max_iterations; ++iteration) {
      const Vector gradient = g + H * x;
      if (!factor_free(H, x, gradient, lower, upper)) return false;
      Vector free_gradient = gradient;
      for (int i = 0; i < M; ++i) {
        if (clamped(i)) free_gradient(i) = Scalar(0);
      }
      if (clamped.all() || free_gradient.norm() <= tolerance) return true;
      // Newton step on the free subspace; clamped components stay put (identity block, zero rhs).
      const Vector direction = -(free_inverse * free_gradient);
      // Armijo search along the projected arc: the projection may trim the step at a bound.
      Scalar step = Scalar(1);
      bool moved = false;
      for (int trial = 0; trial < 30; ++trial) {
        const Vector candidate = (x + step * direction).cwiseMax(lower).cwiseMin(upper);
        const Scalar candidate_value = objective(H, g, candidate);
        if (candidate_value - value <= Scalar(0.1) * gradient.dot(candidate - x)) {
          moved = (candidate - x).cwiseAbs().maxCoeff() > Scalar(0);
          x = candidate;
          value = candidate_value;
          break;
        }
        step *= Scalar(0.6);
      }
      if (!moved) break;
    }
    // Gains must match the active set at the returned point.
    return factor_free(H, x, g + H * x, lower, upper);
  }

 private:
  static Scalar objective(const Matrix& H, const Vector& g, const Vector& x) {
    return Scalar(0.5) * x.dot(H * x) + g.dot(x);
  }

  bool factor_free(const Matrix& H, const Vector& x, const Vector& gradient, const Vector& lower, const Vector& upper) {
    Matrix masked = H;
    for (int i = 0; i < M; ++i) {
      // A bound is active when the variable sits on it and the gradient pushes outward. A
      // degenerate box (lower == upper) is always active.
      clamped(i) = (lower(i) >= upper(i)) || (x(i) <= lower(i) && gradient(i) > Scalar(0)) ||
                   (x(i) >= upper(i) && gradient(i) < Scalar(0));
      if (clamped(i)) {
        masked.row(i).setZero();
        masked.col(i).setZero();
        masked(i, i) = Scalar(1);
      }
    }
    // Cholesky only as the positive-definiteness test; the solves use the inverse.
    factor = masked;
    if (!cholesky_in_place(factor) || !factor.diagonal().allFinite()) return false;
    free_inverse = masked.inverse();
    return free_inverse.allFinite();
  }
};

}  // namespace offroad::detail
