// ILQR diff-drive tracking at the sampler's horizon: 60 steps of 0.05 s (3 s).
//  warm: one receding-horizon step of DiffDriveTracker in closed loop along a long chain of
//        sampler-style arcs, warm-started from the previous solution shifted by one step, with a
//        small deterministic pose disturbance each step (estimator noise) so the solve has work.
//  cold: one ILQR solve from an all-zero control guess, vehicle 0.3 m / 0.1 rad off a
//        right-straight-left arc while driving at 3 m/s.
#include <benchmark/benchmark.h>

#include <Eigen/Core>

#include <cmath>
#include <memory>
#include <vector>

#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/pose2.hpp"

namespace {

constexpr double kDt = 0.05;

struct Segment {
  double v, w, duration_s;
};

struct Reference {
  std::vector<offroad::Pose2d> poses;
  std::vector<Eigen::Vector2d> controls;
};

offroad::Pose2d drive(const offroad::Pose2d& p, double v, double w, double t) {
  const double half = 0.5 * w * t;
  const double chord = std::abs(half) < 1e-12 ? v * t : 2.0 * (v / w) * std::sin(half);
  return {p.x + chord * std::cos(p.yaw + half), p.y + chord * std::sin(p.yaw + half), p.yaw + w * t};
}

// Closed-form poses every kDt along constant-(v, w) segments whose durations are multiples of kDt.
Reference make_reference(const std::vector<Segment>& segments) {
  Reference ref;
  offroad::Pose2d p{0, 0, 0};
  ref.poses.push_back(p);
  for (const auto& s : segments) {
    const int steps = static_cast<int>(std::lround(s.duration_s / kDt));
    for (int k = 0; k < steps; ++k) {
      p = drive(p, s.v, s.w, kDt);
      ref.poses.push_back({p.x, p.y, offroad::wrap_angle(p.yaw)});
      ref.controls.emplace_back(s.v, s.w);
    }
  }
  return ref;
}

void BM_IlqrDiffDriveWarm(benchmark::State& state) {
  std::vector<Segment> segments;
  for (int i = 0; i < 40; ++i) {
    segments.push_back({3.0, (i % 2 == 0 ? -0.8 : 0.8), 1.5});
    segments.push_back({3.0, 0.0, 1.0});
  }
  const Reference ref = make_reference(segments);
  const int last_start = static_cast<int>(ref.controls.size()) - 61;
  auto tracker = std::make_unique<offroad::DiffDriveTracker<double, 60>>();
  offroad::Pose2d pose{0, 0, 0};
  int step = 0;
  long iterations = 0;
  long fallbacks = 0;
  const auto restart = [&] {
    step = 0;
    pose = ref.poses[0];
    tracker->reset(ref.controls[0]);
    const auto cmd = tracker->command(pose, ref.poses, ref.controls, 0.0);
    pose = drive(pose, cmd.speed_mps, cmd.yaw_rate_radps, kDt);
    step = 1;
  };
  restart();
  for (auto _ : state) {
    const auto cmd = tracker->command(pose, ref.poses, ref.controls, step * kDt);
    benchmark::DoNotOptimize(cmd.speed_mps);
    iterations += cmd.solver.iterations;
    fallbacks += cmd.fallback() ? 1 : 0;
    // The plant step and the rare restart (one cold solve per ~2400 steps) stay in the timing:
    // both are negligible next to the solve, and pausing the timer costs more than they do.
    pose = drive(pose, cmd.speed_mps, cmd.yaw_rate_radps, kDt);
    // Estimator noise of a few centimetres and milliradians.
    pose.x += 0.01 * std::sin(0.7 * step);
    pose.y += 0.01 * std::cos(1.3 * step);
    pose.yaw += 0.005 * std::sin(2.1 * step);
    if (++step >= last_start) restart();
  }
  state.counters["iterations"] =
      benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kAvgIterations);
  state.counters["fallbacks"] = static_cast<double>(fallbacks);
}
BENCHMARK(BM_IlqrDiffDriveWarm)->Name("ILQR/diffdrive/N:60/warm")->Unit(benchmark::kMicrosecond);

using Solver = offroad::DiffDriveTracker<double, 60>::Solver;

std::unique_ptr<Solver> make_cold_solver(const Reference& ref) {
  offroad::DiffDriveTrackerParams params;
  auto solver = std::make_unique<Solver>(offroad::DiffDrive<double>(params.vehicle),
                                         offroad::DiffDriveTrackingCost<double, 60>(params.cost, kDt), params.solver);
  for (int k = 0; k <= 60; ++k) solver->cost().set_reference_pose(k, ref.poses[static_cast<std::size_t>(k)]);
  for (int k = 0; k < 60; ++k) solver->cost().set_nominal_control(k, ref.controls[static_cast<std::size_t>(k)]);
  return solver;
}

void run_cold(benchmark::State& state, bool nominal_guess) {
  // The sampler's right-straight-left family: 1 s right at 1 rad/s, 1 s straight, 1 s left.
  const Reference ref = make_reference({{3.0, -1.0, 1.0}, {3.0, 0.0, 1.0}, {3.0, 1.0, 1.0}});
  auto solver = make_cold_solver(ref);
  const auto x0 = offroad::DiffDrive<double>::make_state({0.0, 0.3, 0.1}, Eigen::Vector2d(3.0, -1.0));
  long iterations = 0;
  long unusable = 0;
  for (auto _ : state) {
    if (nominal_guess) {
      for (int k = 0; k < 60; ++k) solver->set_control(k, ref.controls[static_cast<std::size_t>(k)]);
    } else {
      solver->fill_controls(Eigen::Vector2d::Zero());
    }
    const auto& result = solver->solve(x0);
    benchmark::DoNotOptimize(solver->control(0).data());
    iterations += result.iterations;
    unusable += result.usable() ? 0 : 1;
  }
  state.counters["iterations"] =
      benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kAvgIterations);
  state.counters["unusable"] = static_cast<double>(unusable);
}

void BM_IlqrDiffDriveCold(benchmark::State& state) { run_cold(state, false); }
BENCHMARK(BM_IlqrDiffDriveCold)->Name("ILQR/diffdrive/N:60/cold")->Unit(benchmark::kMicrosecond);

void BM_IlqrDiffDriveColdNominal(benchmark::State& state) { run_cold(state, true); }
BENCHMARK(BM_IlqrDiffDriveColdNominal)->Name("ILQR/diffdrive/N:60/cold_nominal")->Unit(benchmark::kMicrosecond);

}  // namespace
