// Filter consistency on simulated drives with known noise (Bar-Shalom's NEES/NIS tests): over M
// Monte-Carlo runs the average normalised estimation error squared must lie in the two-sided 95 %
// chi-square interval of M·n degrees of freedom (divided by M), and likewise the average NIS of
// each sensor. A deliberately overconfident filter must fail the same test.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "drive_simulator.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::PlanarFusion;
using offroad::PlanarFusionParams;
using offroad::PlanarModel;
using offroad::test::DriveNoise;

// Chi-square quantile by the Wilson-Hilferty cube approximation (accurate to < 0.5 % for the
// hundreds of degrees of freedom used here); z is the standard normal quantile.
double chi_square_quantile(double dof, double z) {
  const double c = 2.0 / (9.0 * dof);
  return dof * std::pow(1.0 - c + z * std::sqrt(c), 3.0);
}
constexpr double kZ975 = 1.959963984540054;

TEST(ChiSquare, WilsonHilfertyMatchesTables) {
  EXPECT_NEAR(chi_square_quantile(100, kZ975), 129.561, 0.05);
  EXPECT_NEAR(chi_square_quantile(100, -kZ975), 74.222, 0.1);
  EXPECT_NEAR(chi_square_quantile(250, kZ975), 295.689, 0.05);
  EXPECT_NEAR(chi_square_quantile(250, -kZ975), 208.098, 0.1);
}

struct ConsistencyResult {
  double nees_fraction_inside = 0;  // fraction of check times whose average NEES is in the band
  double nees_mean = 0;             // average NEES over all runs and times (n = 5 if consistent)
  double gps_nis_fraction_inside = 0;
  double gps_nis_mean = 0;
  double heading_nis_fraction_inside = 0;
  double heading_nis_mean = 0;
};

double fraction_inside(const std::vector<double>& sums, int runs, double dof_per_run) {
  const double lo = chi_square_quantile(runs * dof_per_run, -kZ975) / runs;
  const double hi = chi_square_quantile(runs * dof_per_run, kZ975) / runs;
  int inside = 0;
  for (double s : sums) {
    const double avg = s / runs;
    inside += (avg >= lo && avg <= hi) ? 1 : 0;
  }
  return static_cast<double>(inside) / static_cast<double>(sums.size());
}
double mean_of(const std::vector<double>& sums, int runs) {
  double total = 0;
  for (double s : sums) total += s;
  return total / (static_cast<double>(sums.size()) * runs);
}

ConsistencyResult run_monte_carlo(std::uint64_t base_seed, int runs, double gps_variance_scale,
                                  double process_noise_scale) {
  const DriveNoise noise;
  const Eigen::Vector2d antenna(0.6, 0.25);
  constexpr int kSteps = 500;  // 10 s at 50 Hz: odometry + IMU every step, heading 10 Hz, GPS 5 Hz
  constexpr double kStepS = 0.02;
  constexpr int kCheckEvery = 5;
  PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.3, 2.0, 0.1;
  const PlanarModel::Covariance P0 = Eigen::Matrix<double, 5, 1>(1.0, 1.0, 0.05, 0.25, 0.01).asDiagonal();
  const PlanarModel::Covariance L0 = P0.llt().matrixL();

  PlanarFusionParams params = offroad::test::matched_params(noise, antenna);
  params.accel_noise_mps2 *= process_noise_scale;
  params.yaw_accel_noise_radps2 *= process_noise_scale;
  params.gps_gate_chi2 = std::numeric_limits<double>::infinity();  // NIS statistics need every fix
  params.heading_gate_chi2 = std::numeric_limits<double>::infinity();

  std::vector<double> nees_sums(kSteps / kCheckEvery, 0.0);
  std::vector<double> gps_nis_sums(kSteps / 10, 0.0);
  std::vector<double> heading_nis_sums(kSteps / 5, 0.0);
  for (int r = 0; r < runs; ++r) {
    const std::uint64_t seed = base_seed + static_cast<std::uint64_t>(r);
    std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
    std::normal_distribution<double> normal(0.0, 1.0);
    PlanarModel::State n0;
    for (int i = 0; i < 5; ++i) n0[i] = normal(rng);
    const PlanarModel::State truth0 = x0 + L0 * n0;
    const auto steps = offroad::test::simulate_drive(seed, truth0, kSteps, kStepS, noise, antenna);

    PlanarFusion fusion(params);
    fusion.reset(0.0, x0, P0);
    int gps_index = 0, heading_index = 0;
    for (int k = 0; k < kSteps; ++k) {
      const auto& s = steps[static_cast<std::size_t>(k)];
      fusion.add_odometry(
          s.t_s, s.odom[0], s.odom[1],
          Eigen::Vector2d(offroad::square(noise.odom_v_mps), offroad::square(noise.odom_omega_radps)).asDiagonal());
      fusion.add_yaw_rate(s.t_s, s.imu_omega, offroad::square(noise.imu_omega_radps));
      if (s.has_heading) {
        const auto res = fusion.add_heading(s.t_s, s.heading, offroad::square(noise.heading_rad));
        EXPECT_TRUE(res.accepted());
        heading_nis_sums[static_cast<std::size_t>(heading_index++)] += res.nis;
      }
      if (s.has_gps) {
        const auto res = fusion.add_gps(
            s.t_s, s.gps, gps_variance_scale * offroad::square(noise.gps_m) * Eigen::Matrix2d::Identity());
        EXPECT_TRUE(res.accepted());
        gps_nis_sums[static_cast<std::size_t>(gps_index++)] += res.nis;
      }
      if ((k + 1) % kCheckEvery == 0) {
        PlanarModel::State e = fusion.state() - s.truth;
        e[PlanarModel::kYaw] = offroad::wrap_angle(e[PlanarModel::kYaw]);
        const double nees = fusion.covariance().llt().matrixL().solve(e).squaredNorm();
        nees_sums[static_cast<std::size_t>(k / kCheckEvery)] += nees;
      }
    }
  }
  ConsistencyResult out;
  out.nees_fraction_inside = fraction_inside(nees_sums, runs, 5.0);
  out.nees_mean = mean_of(nees_sums, runs);
  out.gps_nis_fraction_inside = fraction_inside(gps_nis_sums, runs, 2.0);
  out.gps_nis_mean = mean_of(gps_nis_sums, runs);
  out.heading_nis_fraction_inside = fraction_inside(heading_nis_sums, runs, 1.0);
  out.heading_nis_mean = mean_of(heading_nis_sums, runs);
  return out;
}

TEST(PlanarFusionConsistency, NeesAndNisWithinChiSquareBoundsOverMonteCarloRuns) {
  constexpr std::uint64_t base_seed = 1000;  // runs use seeds 1000 .. 1049
  constexpr int kRuns = 50;
  OFFROAD_PRINT_SEED(base_seed);
  const ConsistencyResult r = run_monte_carlo(base_seed, kRuns, 1.0, 1.0);
  std::printf("NEES: mean %.3f (n = 5), %.1f %% of times inside the 95 %% band\n", r.nees_mean,
              100 * r.nees_fraction_inside);
  std::printf("GPS NIS: mean %.3f (m = 2), %.1f %% of fixes inside the 95 %% band\n", r.gps_nis_mean,
              100 * r.gps_nis_fraction_inside);
  // A consistent filter has ~95 % of the averages inside the band (100 NEES check times; they
  // are correlated in time, so allow some slack) and a long-run mean equal to the dimension.
  EXPECT_GE(r.nees_fraction_inside, 0.88);
  EXPECT_NEAR(r.nees_mean, 5.0, 0.5);
  EXPECT_GE(r.gps_nis_fraction_inside, 0.85);  // 50 fixes: 0.85 is 3 sigma below 0.95
  EXPECT_NEAR(r.gps_nis_mean, 2.0, 0.2);
  std::printf("heading NIS: mean %.3f (m = 1), %.1f %% inside the 95 %% band\n", r.heading_nis_mean,
              100 * r.heading_nis_fraction_inside);
  EXPECT_GE(r.heading_nis_fraction_inside, 0.88);  // 100 headings
  EXPECT_NEAR(r.heading_nis_mean, 1.0, 0.1);
}

TEST(PlanarFusionConsistency, AnOverconfidentFilterFailsTheSameTest) {
  constexpr std::uint64_t base_seed = 1000;
  constexpr int kRuns = 20;  // the failure is gross: fewer runs show it
  OFFROAD_PRINT_SEED(base_seed);
  // GPS variance told 10x too small and process noise 3x too small (in sigma).
  const ConsistencyResult r = run_monte_carlo(base_seed, kRuns, 0.1, 1.0 / 3.0);
  std::printf("overconfident NEES: mean %.3f, %.1f %% inside; GPS NIS mean %.3f\n", r.nees_mean,
              100 * r.nees_fraction_inside, r.gps_nis_mean);
  EXPECT_LT(r.nees_fraction_inside, 0.3);
  EXPECT_GT(r.nees_mean, 2 * 5.0);
  EXPECT_LT(r.gps_nis_fraction_inside, 0.3);
}

}  // namespace
