// ILQR on problems with known answers: linear dynamics + quadratic cost against a discrete Riccati
// recursion written here, the box QP against active-set enumeration, the control-limited LQ
// problem against a condensed QP solved by coordinate descent, and the failure statuses.

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "offroad/control/ilqr.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::ILQR;
using offroad::ILQRParams;
using offroad::ILQRStatus;

// x' = A x + B u, no analytic Jacobians: ILQR must fall back to finite differences.
template <typename S, int NX, int NU>
struct LinearModel {
  using Scalar = S;
  static constexpr int kStateDim = NX;
  static constexpr int kControlDim = NU;
  Eigen::Matrix<S, NX, NX> A = Eigen::Matrix<S, NX, NX>::Identity();
  Eigen::Matrix<S, NX, NU> B = Eigen::Matrix<S, NX, NU>::Zero();
  void step(const Eigen::Matrix<S, NX, 1>& x, const Eigen::Matrix<S, NU, 1>& u, Eigen::Matrix<S, NX, 1>& next) const {
    next = A * x + B * u;
  }
};

template <typename S, int NX, int NU>
struct LinearModelAnalytic : LinearModel<S, NX, NU> {
  void jacobians(const Eigen::Matrix<S, NX, 1>&, const Eigen::Matrix<S, NU, 1>&, Eigen::Matrix<S, NX, NX>& a,
                 Eigen::Matrix<S, NX, NU>& b) const {
    a = this->A;
    b = this->B;
  }
};

template <typename S, int NX, int NU>
struct BoundedLinearModel : LinearModelAnalytic<S, NX, NU> {
  Eigen::Matrix<S, NU, 1> lo = Eigen::Matrix<S, NU, 1>::Constant(-1);
  Eigen::Matrix<S, NU, 1> hi = Eigen::Matrix<S, NU, 1>::Constant(1);
  void control_bounds(const Eigen::Matrix<S, NX, 1>&, Eigen::Matrix<S, NU, 1>& lower,
                      Eigen::Matrix<S, NU, 1>& upper) const {
    lower = lo;
    upper = hi;
  }
};

// A model whose analytic Jacobians are broken (NaN): no backward pass can ever succeed.
template <typename S, int NX, int NU>
struct BrokenJacobianModel : LinearModel<S, NX, NU> {
  void jacobians(const Eigen::Matrix<S, NX, 1>&, const Eigen::Matrix<S, NU, 1>&, Eigen::Matrix<S, NX, NX>& a,
                 Eigen::Matrix<S, NX, NU>& b) const {
    a.setConstant(std::numeric_limits<S>::quiet_NaN());
    b = this->B;
  }
};

// l = x'Qx + u'Ru, terminal x'Qf x.
template <typename S, int NX, int NU>
struct QuadraticCost {
  using Expansion = offroad::CostExpansion<S, NX, NU>;
  Eigen::Matrix<S, NX, NX> Q = Eigen::Matrix<S, NX, NX>::Identity();
  Eigen::Matrix<S, NU, NU> R = Eigen::Matrix<S, NU, NU>::Identity();
  Eigen::Matrix<S, NX, NX> Qf = Eigen::Matrix<S, NX, NX>::Identity();
  S stage_cost(int, const Eigen::Matrix<S, NX, 1>& x, const Eigen::Matrix<S, NU, 1>& u) const {
    return x.dot(Q * x) + u.dot(R * u);
  }
  void stage_expansion(int, const Eigen::Matrix<S, NX, 1>& x, const Eigen::Matrix<S, NU, 1>& u, Expansion& e) const {
    e.lx = S(2) * Q * x;
    e.lu = S(2) * R * u;
    e.lxx = S(2) * Q;
    e.luu = S(2) * R;
    e.lux.setZero();
  }
  S terminal_cost(int, const Eigen::Matrix<S, NX, 1>& x) const { return x.dot(Qf * x); }
  void terminal_expansion(int, const Eigen::Matrix<S, NX, 1>& x, Expansion& e) const {
    e.lx = S(2) * Qf * x;
    e.lxx = S(2) * Qf;
  }
};

// Discrete finite-horizon LQR by the Riccati recursion (double precision): u_k = -K_k x_k.
template <int NX, int NU>
struct Riccati {
  std::vector<Eigen::Matrix<double, NU, NX>> K;
  std::vector<Eigen::Matrix<double, NX, 1>> x;
  std::vector<Eigen::Matrix<double, NU, 1>> u;
  double cost = 0;
};

template <int NX, int NU>
Riccati<NX, NU> solve_riccati(const Eigen::Matrix<double, NX, NX>& A, const Eigen::Matrix<double, NX, NU>& B,
                              const Eigen::Matrix<double, NX, NX>& Q, const Eigen::Matrix<double, NU, NU>& R,
                              const Eigen::Matrix<double, NX, NX>& Qf, const Eigen::Matrix<double, NX, 1>& x0,
                              int horizon) {
  Riccati<NX, NU> out;
  out.K.resize(static_cast<std::size_t>(horizon));
  Eigen::Matrix<double, NX, NX> P = Qf;
  for (int k = horizon - 1; k >= 0; --k) {
    const Eigen::Matrix<double, NU, NU> S = R + B.transpose() * P * B;
    const Eigen::Matrix<double, NU, NX> K = S.ldlt().solve(B.transpose() * P * A);
    P = Q + A.transpose() * P * A - A.transpose() * P * B * K;
    P = 0.5 * (P + P.transpose()).eval();
    out.K[static_cast<std::size_t>(k)] = K;
  }
  Eigen::Matrix<double, NX, 1> x = x0;
  for (int k = 0; k < horizon; ++k) {
    const Eigen::Matrix<double, NU, 1> u = -out.K[static_cast<std::size_t>(k)] * x;
    out.x.push_back(x);
    out.u.push_back(u);
    out.cost += x.dot(Q * x) + u.dot(R * u);
    x = A * x + B * u;
  }
  out.x.push_back(x);
  out.cost += x.dot(Qf * x);
  return out;
}

template <typename T>
class ILQRLinearQuadratic : public ::testing::Test {};
using Scalars = ::testing::Types<double, float>;
TYPED_TEST_SUITE(ILQRLinearQuadratic, Scalars, );  // trailing comma: clang -Wgnu-zero-variadic-macro-arguments

template <typename Model, typename S>
void set_random_system(Model& model, QuadraticCost<S, 4, 2>& cost, std::mt19937& rng, Eigen::Matrix4d& A,
                       Eigen::Matrix<double, 4, 2>& B, Eigen::Matrix4d& Q, Eigen::Matrix2d& R, Eigen::Matrix4d& Qf) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  // A slightly unstable system (spectral radius ~1.05), so the optimal gains matter.
  for (int i = 0; i < 4; ++i) {
    for (int j = 0; j < 4; ++j) A(i, j) = (i == j ? 1.0 : 0.0) + 0.15 * uni(rng);
    for (int j = 0; j < 2; ++j) B(i, j) = 0.5 * uni(rng);
  }
  Q.setZero();
  Qf.setZero();
  R.setZero();
  for (int i = 0; i < 4; ++i) {
    Q(i, i) = 0.5 + 0.5 * (uni(rng) + 1.0);
    Qf(i, i) = 5.0 * Q(i, i);
  }
  R(0, 0) = 0.2 + 0.1 * (uni(rng) + 1.0);
  R(1, 1) = 0.2 + 0.1 * (uni(rng) + 1.0);
  model.A = A.cast<S>();
  model.B = B.cast<S>();
  cost.Q = Q.cast<S>();
  cost.R = R.cast<S>();
  cost.Qf = Qf.cast<S>();
}

template <typename Model, typename S>
void check_against_riccati(std::uint32_t seed, double tolerance, int max_iterations) {
  constexpr int kN = 40;
  std::mt19937 rng(seed);
  for (int trial = 0; trial < 10; ++trial) {
    Model model;
    QuadraticCost<S, 4, 2> cost;
    Eigen::Matrix4d A, Q, Qf;
    Eigen::Matrix<double, 4, 2> B;
    Eigen::Matrix2d R;
    set_random_system(model, cost, rng, A, B, Q, R, Qf);
    std::uniform_real_distribution<double> uni(-3.0, 3.0);
    const Eigen::Vector4d x0(uni(rng), uni(rng), uni(rng), uni(rng));
    const auto reference = solve_riccati<4, 2>(A, B, Q, R, Qf, x0, kN);

    auto solver = std::make_unique<ILQR<Model, QuadraticCost<S, 4, 2>, kN>>(model, cost);
    // Start from an arbitrary non-optimal guess.
    solver->fill_controls(Eigen::Matrix<S, 2, 1>(S(0.3), S(-0.2)));
    const auto& result = solver->solve(x0.cast<S>());
    ASSERT_EQ(result.status, ILQRStatus::kConverged) << offroad::to_string(result.status) << " trial " << trial;
    // One Newton step solves an LQ problem exactly; the next backward pass only confirms it.
    EXPECT_LE(result.iterations, max_iterations) << "trial " << trial;
    EXPECT_GE(result.iterations, 1) << "trial " << trial;
    EXPECT_NEAR(result.cost, reference.cost, tolerance * (1.0 + reference.cost));
    double worst_u = 0;
    double worst_x = 0;
    double worst_gain = 0;
    for (int k = 0; k < kN; ++k) {
      const auto i = static_cast<std::size_t>(k);
      worst_u = std::max(worst_u, (solver->control(k).template cast<double>() - reference.u[i]).cwiseAbs().maxCoeff());
      worst_x = std::max(worst_x, (solver->state(k).template cast<double>() - reference.x[i]).cwiseAbs().maxCoeff());
      // ILQR's feedback is u = u_bar + K dx, Riccati's u = -K x.
      worst_gain =
          std::max(worst_gain, (solver->gain(k).template cast<double>() + reference.K[i]).cwiseAbs().maxCoeff());
    }
    EXPECT_LT(worst_u, tolerance) << "trial " << trial;
    EXPECT_LT(worst_x, tolerance) << "trial " << trial;
    EXPECT_LT(worst_gain, tolerance) << "trial " << trial;
  }
}

TYPED_TEST(ILQRLinearQuadratic, AnalyticJacobiansMatchRiccatiInOneIteration) {
  using S = TypeParam;
  const std::uint32_t seed = 81;
  OFFROAD_PRINT_SEED(seed);
  check_against_riccati<LinearModelAnalytic<S, 4, 2>, S>(seed, std::is_same_v<S, double> ? 1e-8 : 2e-3, 1);
}

TYPED_TEST(ILQRLinearQuadratic, FiniteDifferenceFallbackMatchesRiccati) {
  using S = TypeParam;
  static_assert(!ILQR<LinearModel<S, 4, 2>, QuadraticCost<S, 4, 2>, 4>::kHasAnalyticJacobians);
  static_assert(ILQR<LinearModelAnalytic<S, 4, 2>, QuadraticCost<S, 4, 2>, 4>::kHasAnalyticJacobians);
  const std::uint32_t seed = 82;
  OFFROAD_PRINT_SEED(seed);
  // Float central differences carry ~1e-5 relative rounding error even on a linear model, so the
  // first step is not exact there: allow one correcting iteration in float.
  check_against_riccati<LinearModel<S, 4, 2>, S>(seed, std::is_same_v<S, double> ? 1e-6 : 1e-2,
                                                 std::is_same_v<S, double> ? 1 : 2);
}

// Brute-force box QP: enumerate every active set (free / at lower / at upper per coordinate), solve
// the free part exactly, keep the feasible candidate of lowest value.
template <int M>
Eigen::Matrix<double, M, 1> brute_force_box_qp(const Eigen::Matrix<double, M, M>& H,
                                               const Eigen::Matrix<double, M, 1>& g,
                                               const Eigen::Matrix<double, M, 1>& lo,
                                               const Eigen::Matrix<double, M, 1>& hi) {
  int patterns = 1;
  for (int i = 0; i < M; ++i) patterns *= 3;
  double best_value = std::numeric_limits<double>::infinity();
  Eigen::Matrix<double, M, 1> best = Eigen::Matrix<double, M, 1>::Zero();
  for (int p = 0; p < patterns; ++p) {
    int code = p;
    std::vector<int> free_index;
    Eigen::Matrix<double, M, 1> x = Eigen::Matrix<double, M, 1>::Zero();
    for (int i = 0; i < M; ++i) {
      const int c = code % 3;
      code /= 3;
      if (c == 0) free_index.push_back(i);
      if (c == 1) x(i) = lo(i);
      if (c == 2) x(i) = hi(i);
    }
    const int nf = static_cast<int>(free_index.size());
    if (nf > 0) {
      Eigen::MatrixXd Hf(nf, nf);
      Eigen::VectorXd rhs(nf);
      for (int a = 0; a < nf; ++a) {
        const int ia = free_index[static_cast<std::size_t>(a)];
        rhs(a) = -g(ia);
        for (int i = 0; i < M; ++i) {
          bool is_free = false;
          for (int f : free_index) is_free = is_free || f == i;
          if (!is_free) rhs(a) -= H(ia, i) * x(i);
        }
        for (int b = 0; b < nf; ++b) Hf(a, b) = H(ia, free_index[static_cast<std::size_t>(b)]);
      }
      const Eigen::VectorXd xf = Hf.ldlt().solve(rhs);
      for (int a = 0; a < nf; ++a) x(free_index[static_cast<std::size_t>(a)]) = xf(a);
    }
    bool feasible = true;
    for (int i = 0; i < M; ++i) feasible = feasible && x(i) >= lo(i) - 1e-12 && x(i) <= hi(i) + 1e-12;
    if (!feasible) continue;
    const double value = 0.5 * x.dot(H * x) + g.dot(x);
    if (value < best_value) {
      best_value = value;
      best = x;
    }
  }
  return best;
}

template <int M>
void check_box_qp(std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  int with_active = 0;
  for (int trial = 0; trial < 500; ++trial) {
    Eigen::Matrix<double, M, M> L;
    for (int i = 0; i < M; ++i)
      for (int j = 0; j < M; ++j) L(i, j) = uni(rng);
    const Eigen::Matrix<double, M, M> H = L * L.transpose() + 0.05 * Eigen::Matrix<double, M, M>::Identity();
    Eigen::Matrix<double, M, 1> g, lo, hi;
    for (int i = 0; i < M; ++i) {
      g(i) = 3.0 * uni(rng);
      lo(i) = -std::abs(uni(rng));
      hi(i) = std::abs(uni(rng));
    }
    const auto reference = brute_force_box_qp<M>(H, g, lo, hi);
    offroad::detail::BoxQP<double, M> qp;
    Eigen::Matrix<double, M, 1> x = Eigen::Matrix<double, M, 1>::Zero();
    ASSERT_TRUE(qp.solve(H, g, lo, hi, x, 50, 1e-12)) << "trial " << trial;
    EXPECT_LT((x - reference).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial;
    for (int i = 0; i < M; ++i) {
      EXPECT_GE(x(i), lo(i));
      EXPECT_LE(x(i), hi(i));
      const bool at_bound = x(i) == lo(i) || x(i) == hi(i);
      if (qp.clamped(i)) {
        EXPECT_TRUE(at_bound) << "trial " << trial;
      }
    }
    with_active += qp.clamped.any() ? 1 : 0;
  }
  // The cases must exercise the constraints, or the test proves little.
  EXPECT_GT(with_active, 100);
}

TEST(BoxQP, MatchesActiveSetEnumeration2D) {
  const std::uint32_t seed = 83;
  OFFROAD_PRINT_SEED(seed);
  check_box_qp<2>(seed);
}

TEST(BoxQP, MatchesActiveSetEnumeration3D) {
  const std::uint32_t seed = 84;
  OFFROAD_PRINT_SEED(seed);
  check_box_qp<3>(seed);
}

TEST(BoxQP, RejectsIndefiniteHessian) {
  offroad::detail::BoxQP<double, 2> qp;
  Eigen::Matrix2d H;
  H << 1.0, 0.0, 0.0, -1.0;
  Eigen::Vector2d x = Eigen::Vector2d::Zero();
  // Zero gradient keeps both coordinates free: the indefinite free block must be refused.
  EXPECT_FALSE(qp.solve(H, Eigen::Vector2d(0.1, 0.0), Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 1), x, 20, 1e-12));
}

// Control-limited LQ: the exact answer is the box-constrained QP over the whole control sequence
// (the dynamics are condensed away), solved here by cyclic coordinate descent, which converges for
// a convex QP. ILQR's box QP in the backward pass must reach the same controls.
TEST(ILQRControlLimited, MatchesCondensedBoxQP) {
  constexpr int kN = 30;
  using Model = BoundedLinearModel<double, 2, 1>;
  using Cost = QuadraticCost<double, 2, 1>;
  Model model;
  const double dt = 0.1;
  model.A << 1.0, dt, 0.0, 1.0;
  model.B << 0.5 * dt * dt, dt;
  model.lo << -0.8;
  model.hi << 0.5;
  Cost cost;
  cost.Q = Eigen::Vector2d(1.0, 0.1).asDiagonal();
  cost.R << 0.05;
  cost.Qf = Eigen::Vector2d(50.0, 5.0).asDiagonal();
  const Eigen::Vector2d x0(3.0, 0.0);

  // Condensed: x_k = Phi_k x0 + sum_j G_kj u_j; J(U) = U'HU + 2 f'U + c.
  std::vector<Eigen::Matrix2d> Phi(kN + 1);
  Phi[0].setIdentity();
  for (int k = 1; k <= kN; ++k) Phi[static_cast<std::size_t>(k)] = model.A * Phi[static_cast<std::size_t>(k - 1)];
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(kN, kN);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(kN);
  for (int k = 1; k <= kN; ++k) {
    const Eigen::Matrix2d& W = k == kN ? cost.Qf : cost.Q;
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2, kN);
    for (int j = 0; j < k; ++j) G.col(j) = Phi[static_cast<std::size_t>(k - 1 - j)] * model.B;
    H += G.transpose() * W * G;
    f += G.transpose() * W * (Phi[static_cast<std::size_t>(k)] * x0);
  }
  H += cost.R(0, 0) * Eigen::MatrixXd::Identity(kN, kN);
  Eigen::VectorXd U = Eigen::VectorXd::Zero(kN);
  for (int sweep = 0; sweep < 20000; ++sweep) {
    for (int i = 0; i < kN; ++i) {
      const double gi = H.row(i).dot(U) + f(i);
      U(i) = std::min(model.hi(0), std::max(model.lo(0), U(i) - gi / H(i, i)));
    }
  }
  int active = 0;
  for (int i = 0; i < kN; ++i) active += (U(i) == model.lo(0) || U(i) == model.hi(0)) ? 1 : 0;
  ASSERT_GT(active, 3) << "the reference problem must have active bounds";

  ILQRParams params;
  params.cost_tolerance = 1e-12;
  params.gradient_tolerance = 1e-9;
  auto solver = std::make_unique<ILQR<Model, Cost, kN>>(model, cost, params);
  const auto& result = solver->solve(x0);
  EXPECT_EQ(result.status, ILQRStatus::kConverged) << offroad::to_string(result.status);
  double worst = 0;
  for (int k = 0; k < kN; ++k) {
    const double u = solver->control(k)(0);
    EXPECT_GE(u, model.lo(0));
    EXPECT_LE(u, model.hi(0));
    worst = std::max(worst, std::abs(u - U(k)));
  }
  EXPECT_LT(worst, 1e-5);
  // ILQR's cost equals the condensed objective at the reference solution.
  double constant = 0;
  for (int k = 0; k <= kN; ++k) {
    const Eigen::Vector2d xk = Phi[static_cast<std::size_t>(k)] * x0;
    constant += xk.dot((k == kN ? cost.Qf : cost.Q) * xk);
  }
  EXPECT_NEAR(result.cost, U.dot(H * U) + 2.0 * f.dot(U) + constant, 1e-6 * (1.0 + result.cost));
  // Clamped steps get no feedback on the control they cannot move.
  for (int k = 0; k < kN; ++k) {
    const double u = solver->control(k)(0);
    if (u == model.lo(0) || u == model.hi(0)) {
      EXPECT_EQ(solver->gain(k).cwiseAbs().maxCoeff(), 0.0) << "step " << k;
    }
  }
}

// A rate limit is a box that moves with the previous control (kept in the state). With only rate
// limits the exact answer is a box QP in the increments w_k = u_k - u_{k-1}: U = u_prev + L W with
// L lower-triangular ones. That checks the clamped rows' gains (the bound's slope) end to end.
struct RateLimitedIntegrator {
  using Scalar = double;
  static constexpr int kStateDim = 3;  // position, velocity, previous control
  static constexpr int kControlDim = 1;
  double dt = 0.1;
  double max_change = 0.15;
  void step(const Eigen::Vector3d& x, const Eigen::Matrix<double, 1, 1>& u, Eigen::Vector3d& next) const {
    next << x(0) + dt * x(1) + 0.5 * dt * dt * u(0), x(1) + dt * u(0), u(0);
  }
  void jacobians(const Eigen::Vector3d&, const Eigen::Matrix<double, 1, 1>&, Eigen::Matrix3d& A,
                 Eigen::Vector3d& B) const {
    A << 1, dt, 0, 0, 1, 0, 0, 0, 0;
    B << 0.5 * dt * dt, dt, 1;
  }
  void control_bounds(const Eigen::Vector3d& x, Eigen::Matrix<double, 1, 1>& lower,
                      Eigen::Matrix<double, 1, 1>& upper) const {
    lower(0) = x(2) - max_change;
    upper(0) = x(2) + max_change;
  }
  void control_bounds_jacobians(const Eigen::Vector3d&, Eigen::Matrix<double, 1, 3>& dlower,
                                Eigen::Matrix<double, 1, 3>& dupper) const {
    dlower << 0, 0, 1;
    dupper << 0, 0, 1;
  }
};

TEST(ILQRControlLimited, RateLimitsMatchIncrementBoxQP) {
  constexpr int kN = 40;
  using Cost = QuadraticCost<double, 3, 1>;
  using Solver = ILQR<RateLimitedIntegrator, Cost, kN>;
  static_assert(Solver::kHasBoundJacobians);
  const RateLimitedIntegrator model;
  Cost cost;
  cost.Q = Eigen::Vector3d(1.0, 0.2, 0.0).asDiagonal();
  cost.R << 0.01;
  cost.Qf = Eigen::Vector3d(20.0, 5.0, 0.0).asDiagonal();
  const Eigen::Vector3d x0(4.0, 0.0, 0.0);

  // Condensed over U first (position/velocity only), then substituted U = c + L W.
  Eigen::Matrix2d A2;
  A2 << 1, model.dt, 0, 1;
  const Eigen::Vector2d B2(0.5 * model.dt * model.dt, model.dt);
  Eigen::MatrixXd Hu = Eigen::MatrixXd::Zero(kN, kN);
  Eigen::VectorXd fu = Eigen::VectorXd::Zero(kN);
  double constant = 0;
  Eigen::Matrix2d Phi = Eigen::Matrix2d::Identity();
  for (int k = 0; k <= kN; ++k) {
    const Eigen::Matrix2d W = (k == kN ? cost.Qf : cost.Q).topLeftCorner<2, 2>();
    Eigen::MatrixXd G = Eigen::MatrixXd::Zero(2, kN);
    Eigen::Matrix2d P = Eigen::Matrix2d::Identity();
    for (int j = k - 1; j >= 0; --j) {
      G.col(j) = P * B2;
      P = A2 * P;
    }
    const Eigen::Vector2d free = Phi * x0.head<2>();
    Hu += G.transpose() * W * G;
    fu += G.transpose() * W * free;
    constant += free.dot(W * free);
    Phi = A2 * Phi;
  }
  Hu += cost.R(0, 0) * Eigen::MatrixXd::Identity(kN, kN);
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(kN, kN);
  for (int i = 0; i < kN; ++i)
    for (int j = 0; j <= i; ++j) L(i, j) = 1.0;
  const Eigen::VectorXd c = Eigen::VectorXd::Constant(kN, x0(2));
  const Eigen::MatrixXd Hw = L.transpose() * Hu * L;
  const Eigen::VectorXd fw = L.transpose() * (Hu * c + fu);
  Eigen::VectorXd Wv = Eigen::VectorXd::Zero(kN);
  for (int sweep = 0; sweep < 20000; ++sweep) {
    for (int i = 0; i < kN; ++i) {
      const double gi = Hw.row(i).dot(Wv) + fw(i);
      Wv(i) = std::min(model.max_change, std::max(-model.max_change, Wv(i) - gi / Hw(i, i)));
    }
  }
  const Eigen::VectorXd U = c + L * Wv;
  int active = 0;
  for (int i = 0; i < kN; ++i) active += std::abs(std::abs(Wv(i)) - model.max_change) < 1e-12 ? 1 : 0;
  ASSERT_GT(active, 5) << "the reference problem must have active rate limits";

  ILQRParams params;
  params.cost_tolerance = 1e-13;
  params.gradient_tolerance = 1e-10;
  auto solver = std::make_unique<Solver>(model, cost, params);
  const auto& result = solver->solve(x0);
  EXPECT_EQ(result.status, ILQRStatus::kConverged) << offroad::to_string(result.status);
  double worst = 0;
  double previous = x0(2);
  for (int k = 0; k < kN; ++k) {
    const double u = solver->control(k)(0);
    EXPECT_LE(std::abs(u - previous), model.max_change + 1e-12) << "step " << k;
    previous = u;
    worst = std::max(worst, std::abs(u - U(k)));
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_NEAR(result.cost, U.dot(Hu * U) + 2.0 * fu.dot(U) + constant, 1e-7 * (1.0 + result.cost));
  // Few iterations: with the bound slopes in the gains the local model is exact between
  // active-set changes.
  EXPECT_LE(result.iterations, 10);
}

using SmallModel = LinearModelAnalytic<double, 2, 1>;
using SmallCost = QuadraticCost<double, 2, 1>;
using SmallSolver = ILQR<SmallModel, SmallCost, 20>;

SmallModel unstable_model() {
  SmallModel m;
  m.A << 1.5, 0.1, 0.0, 1.5;
  m.B << 0.0, 0.1;
  return m;
}

TEST(ILQRStatus, ZeroOrTooLongHorizonIsInvalid) {
  SmallSolver solver(unstable_model(), SmallCost{});
  EXPECT_EQ(solver.solve(Eigen::Vector2d(1, 0), 0).status, ILQRStatus::kInvalidHorizon);
  EXPECT_EQ(solver.solve(Eigen::Vector2d(1, 0), -3).status, ILQRStatus::kInvalidHorizon);
  EXPECT_EQ(solver.solve(Eigen::Vector2d(1, 0), 21).status, ILQRStatus::kInvalidHorizon);
  EXPECT_FALSE(solver.result().usable());
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(solver.control(k).allFinite());
  // A valid horizon shorter than N works.
  EXPECT_TRUE(solver.solve(Eigen::Vector2d(1, 0), 5).usable());
  EXPECT_EQ(solver.horizon(), 5);
}

TEST(ILQRStatus, NonFiniteStartIsRejected) {
  SmallSolver solver(unstable_model(), SmallCost{});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solver.solve(Eigen::Vector2d(nan, 0)).status, ILQRStatus::kNonFiniteInput);
  EXPECT_EQ(solver.solve(Eigen::Vector2d(0, std::numeric_limits<double>::infinity())).status,
            ILQRStatus::kNonFiniteInput);
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(solver.control(k).allFinite());
}

TEST(ILQRStatus, OverflowingRolloutReportsNonFiniteCost) {
  // An unstable system from a start near the top of the double range: the cost overflows.
  SmallSolver solver(unstable_model(), SmallCost{});
  solver.fill_controls(Eigen::Matrix<double, 1, 1>(std::numeric_limits<double>::quiet_NaN()));
  const auto& result = solver.solve(Eigen::Vector2d(1e300, 1e300));
  EXPECT_EQ(result.status, ILQRStatus::kNonFiniteCost);
  EXPECT_FALSE(result.usable());
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(solver.control(k).allFinite()) << k;
}

TEST(ILQRStatus, BrokenModelHitsRegularizationLimit) {
  using Solver = ILQR<BrokenJacobianModel<double, 2, 1>, SmallCost, 20>;
  BrokenJacobianModel<double, 2, 1> model;
  model.B << 0.0, 0.1;
  Solver solver(model, SmallCost{});
  const auto& result = solver.solve(Eigen::Vector2d(1, 0));
  EXPECT_EQ(result.status, ILQRStatus::kRegularizationLimit);
  EXPECT_GT(result.backward_failures, 0);
  EXPECT_GT(result.regularization, solver.params().regularization_max);
  EXPECT_FALSE(result.usable());
  for (int k = 0; k < 20; ++k) EXPECT_TRUE(solver.control(k).allFinite());
  EXPECT_TRUE(std::isfinite(result.cost));
}

TEST(ILQRStatus, TimeBudgetStopsBeforeIterating) {
  ILQRParams params;
  params.time_budget_s = 1e-12;
  SmallSolver solver(unstable_model(), SmallCost{}, params);
  const auto& result = solver.solve(Eigen::Vector2d(1, 0));
  EXPECT_EQ(result.status, ILQRStatus::kTimeBudget);
  EXPECT_EQ(result.iterations, 0);
  EXPECT_EQ(result.cost, result.initial_cost);
  EXPECT_TRUE(result.usable());
}

TEST(ILQRWarmStart, ShiftDropsTheAppliedControl) {
  SmallSolver solver(unstable_model(), SmallCost{});
  ASSERT_EQ(solver.solve(Eigen::Vector2d(1, 0.5)).status, ILQRStatus::kConverged);
  std::vector<double> before;
  for (int k = 0; k < 20; ++k) before.push_back(solver.control(k)(0));
  const Eigen::Vector2d x1 = solver.state(1);
  solver.shift_controls();
  for (int k = 0; k < 19; ++k) EXPECT_EQ(solver.control(k)(0), before[static_cast<std::size_t>(k + 1)]);
  EXPECT_EQ(solver.control(19)(0), before[19]);
  // The warm-started solve from the predicted state reaches the same optimum as a cold one.
  ASSERT_TRUE(solver.solve(x1).usable());
  SmallSolver cold(unstable_model(), SmallCost{});
  ASSERT_TRUE(cold.solve(x1).usable());
  for (int k = 0; k < 20; ++k) EXPECT_NEAR(solver.control(k)(0), cold.control(k)(0), 1e-9);
}

TEST(ILQRParamsTest, ValidateNamesTheField) {
  ILQRParams params;
  params.line_search_factor = 1.5;
  try {
    params.validate();
    FAIL() << "expected InvalidParameter";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "line_search_factor");
  }
  params = ILQRParams{};
  params.max_iterations = 0;
  EXPECT_THROW(SmallSolver(unstable_model(), SmallCost{}, params), offroad::InvalidParameter);
}

}  // namespace
