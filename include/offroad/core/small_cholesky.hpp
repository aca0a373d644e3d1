#pragma once
/// \file
/// Factorisations of small fixed-size matrices for the EKF and iLQR (not API): Cholesky (LLᵀ)
/// with its two triangular solves, and a positive-semi-definiteness test by LDLᵀ with diagonal
/// pivoting.
///
/// Plain loops instead of Eigen::LLT / Eigen::LDLT, whose blocked algorithms are instantiated for
/// every matrix size and made up half the compile time of every translation unit that includes
/// the pipeline (docs/conventions.md, "Compile time"). The operations are Eigen's, in Eigen's
/// order up to size 3, so the results are the same to the bit there (the EKF's measurements and
/// iLQR's controls are of sizes 1 and 2); beyond, the sums run in index order.

#include <Eigen/Core>
#include <cmath>
#include <utility>

namespace offroad::detail {

/// Overwrites the lower triangle of symmetric `a` with its Cholesky factor L (a = L Lᵀ); the
/// strict upper triangle is not touched. False (a partly overwritten) when a pivot is <= 0: `a`
/// is not positive definite. A NaN pivot is not a failure, as in Eigen::LLT: it propagates into
/// the factor and every solution, where the caller's finiteness checks see it.
template <typename Scalar, int N>
bool cholesky_in_place(Eigen::Matrix<Scalar, N, N>& a) {
  for (int k = 0; k < N; ++k) {
    Scalar pivot = a(k, k);
    if (k > 0) {
      Scalar squares = a(k, 0) * a(k, 0);
      for (int j = 1; j < k; ++j) squares += a(k, j) * a(k, j);
      pivot -= squares;
    }
    if (pivot <= Scalar(0)) return false;
    pivot = std::sqrt(pivot);
    a(k, k) = pivot;
    for (int i = k + 1; i < N; ++i) {
      Scalar v = a(i, k);
      for (int j = 0; j < k; ++j) v -= a(i, j) * a(k, j);
      a(i, k) = v / pivot;
    }
  }
  return true;
}

/// Solves L w = b in place for one right-hand side (L from cholesky_in_place).
template <typename Scalar, int N>
void solve_lower_in_place(const Eigen::Matrix<Scalar, N, N>& l, Eigen::Matrix<Scalar, N, 1>& b) {
  for (int i = 0; i < N; ++i) {
    if (i > 0) {
      Scalar dot = l(i, 0) * b(0);
      for (int j = 1; j < i; ++j) dot += l(i, j) * b(j);
      b(i) -= dot;
    }
    b(i) /= l(i, i);
  }
}

/// Solves L Lᵀ X = B in place for the columns of B (L from cholesky_in_place): forward by
/// columns of L, backward by rows of Lᵀ, each dividing by a pivot through its reciprocal.
template <typename Scalar, int N, int C>
void solve_cholesky_in_place(const Eigen::Matrix<Scalar, N, N>& l, Eigen::Matrix<Scalar, N, C>& b) {
  for (int c = 0; c < C; ++c) {
    for (int i = 0; i < N; ++i) {
      b(i, c) *= Scalar(1) / l(i, i);
      for (int r = i + 1; r < N; ++r) b(r, c) -= b(i, c) * l(r, i);
    }
    for (int i = N - 1; i >= 0; --i) {
      Scalar dot(0);
      for (int r = i + 1; r < N; ++r) dot += l(r, i) * b(r, c);
      b(i, c) = (b(i, c) - dot) * (Scalar(1) / l(i, i));
    }
  }
}

/// Symmetric pivoting of LDLᵀ: brings the largest remaining |diagonal| to position k, swapping
/// rows and columns k and p of the lower triangle.
template <typename Scalar, int N>
void swap_symmetric_lower(Eigen::Matrix<Scalar, N, N>& a, int k, int p) {
  for (int j = 0; j < k; ++j) std::swap(a(k, j), a(p, j));
  for (int i = p + 1; i < N; ++i) std::swap(a(i, k), a(i, p));
  std::swap(a(k, k), a(p, p));
  for (int i = k + 1; i < p; ++i) std::swap(a(i, k), a(p, i));
}

/// True when finite symmetric `a` (its lower triangle is read) is positive semi-definite as
/// LDLᵀ with diagonal pivoting sees it: no negative pivot, and once a pivot is zero the rest of
/// its column and every later pivot are zero too (a factorisation that exists).
template <typename Scalar, int N>
bool positive_semi_definite_ldlt(Eigen::Matrix<Scalar, N, N> a) {
  bool zero_pivot_seen = false;
  for (int k = 0; k < N; ++k) {
    int biggest = k;
    for (int i = k + 1; i < N; ++i) {
      if (std::abs(a(i, i)) > std::abs(a(biggest, biggest))) biggest = i;
    }
    if (biggest != k) swap_symmetric_lower(a, k, biggest);
    if (k > 0) {
      Eigen::Matrix<Scalar, N, 1> scaled;  // D L(k, 0..k)ᵀ
      for (int j = 0; j < k; ++j) scaled(j) = a(j, j) * a(k, j);
      Scalar dot = a(k, 0) * scaled(0);
      for (int j = 1; j < k; ++j) dot += a(k, j) * scaled(j);
      a(k, k) -= dot;
      for (int i = k + 1; i < N; ++i) {
        Scalar v = a(i, 0) * scaled(0);
        for (int j = 1; j < k; ++j) v += a(i, j) * scaled(j);
        a(i, k) -= v;
      }
    }
    const Scalar pivot = a(k, k);
    if (pivot < Scalar(0)) return false;
    const bool valid = pivot > Scalar(0);
    if (valid && zero_pivot_seen) return false;
    for (int i = k + 1; i < N; ++i) {
      if (valid) {
        a(i, k) /= pivot;
      } else if (a(i, k) != Scalar(0)) {
        return false;
      }
    }
    if (!valid) zero_pivot_seen = true;
  }
  return true;
}

}  // namespace offroad::detail
