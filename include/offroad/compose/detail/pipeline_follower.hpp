#pragma once
/// \file
/// `detail::PipelineFollower`: the control half of a pipeline (not API; see PipelineCore).

#include <Eigen/Core>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <vector>

#include "offroad/compose/detail/pipeline_frames.hpp"
#include "offroad/compose/pipeline_params.hpp"
#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/pose2.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/pure_pursuit.hpp"

namespace offroad {
namespace detail {

/// The control half of a pipeline: the sampler (at its rate, with the approach speed and the
/// slow-down attempts) and the iLQR tracker, or pure pursuit; turns a cost map, a path and a pose
/// into a command. Owned by PipelineCore and used by the caller's thread only.
template <int N>
class PipelineFollower {
 public:
  using Tracker = DiffDriveTracker<double, N>;

  explicit PipelineFollower(const PipelineParams& params)
      : params_(params),
        sampler_(sampler_params(params_)),
        pursuit_(pursuit_params(params_)),
        tracker_(tracker_params(params_)) {
    const auto steps = static_cast<std::size_t>(std::ceil(params_.sampler.horizon_s * params_.control_rate_hz)) + 2;
    timed_.reserve(steps);
    ref_poses_.reserve(steps);
    ref_controls_.reserve(steps);
  }
  // The last sampler result is referenced by pointer into sampler_: not copyable.
  PipelineFollower(const PipelineFollower&) = delete;
  PipelineFollower& operator=(const PipelineFollower&) = delete;

  const ArcSegmentSampler& sampler() const { return sampler_; }
  const Tracker& tracker() const { return tracker_; }
  /// The last sampler result (nullptr before the first sample): points into sampler_.
  const ArcSamplerResult* sampler_result() const { return sampler_result_; }
  const std::vector<Pose2d>& reference() const { return ref_poses_; }
  bool reference_valid() const { return reference_valid_; }
  double reference_start_s() const { return reference_t0_; }

  /// Zero command with `status`.
  PipelineCommand& stop(PipelineCommand& cmd, PipelineStatus status) {
    cmd.speed_mps = 0.0;
    cmd.yaw_rate_radps = 0.0;
    cmd.status = status;
    // The next trajectory starts from standstill as far as the rate limits are concerned.
    if (status != PipelineStatus::kWaitingForMap && status != PipelineStatus::kNoGoal) tracker_.reset();
    return cmd;
  }

  /// Forgets the reference (the pipeline's clear()).
  void clear() {
    reference_valid_ = false;
    tracker_.reset();
  }

  /// The command at t_s following `path` (non-empty) on `costs` from `pose` towards `goal`: pure
  /// pursuit, or the sampler when due and the tracker.
  PipelineCommand& follow(PipelineCommand& cmd, const CostView& costs, PathView path, const Pose2d& pose,
                          const Eigen::Vector2d& goal, double t_s, PipelineCounters& counters,
                          PipelineStageTimes& times) {
    if (params_.controller == PipelineController::kPurePursuit) {
      const auto t0 = PipelineClock::now();
      const std::optional<PurePursuitCommand> pp = pursuit_.command(pose, path, params_.speed_mps);
      times.control_ms = pipeline_ms_since(t0);
      ++counters.controls;
      if (!pp) return stop(cmd, PipelineStatus::kStopped);
      cmd.speed_mps = pp->v_mps;
      cmd.yaw_rate_radps = pp->omega_rps;
      cmd.status = PipelineStatus::kDriving;
      return cmd;
    }

    if (t_s + kPipelineTimeEps >= next_sample_t_) {
      next_sample_t_ = pipeline_advance(next_sample_t_, t_s, 1.0 / params_.sampler_rate_hz);
      sample(costs, path, pose, goal, t_s, counters, times);
      cmd.sampled = true;
    }
    if (!reference_valid_) return stop(cmd, PipelineStatus::kStopped);

    const auto t0 = PipelineClock::now();
    const TrackerCommand<double> tc = tracker_.command(pose, ref_poses_, ref_controls_, t_s - reference_t0_);
    times.control_ms = pipeline_ms_since(t0);
    ++counters.controls;
    if (tc.fallback()) ++counters.tracker_fallbacks;
    cmd.speed_mps = tc.speed_mps;
    cmd.yaw_rate_radps = tc.yaw_rate_radps;
    cmd.status = slowed_ ? PipelineStatus::kSlowed : PipelineStatus::kDriving;
    return cmd;
  }

 private:
  static ArcSegmentSamplerParams sampler_params(const PipelineParams& p) {
    ArcSegmentSamplerParams s = p.sampler;
    s.speed_mps = p.speed_mps;
    return s;
  }
  static PurePursuitParams pursuit_params(const PipelineParams& p) {
    PurePursuitParams pp;
    pp.lookahead_m = p.sampler.effective_lookahead_m();
    pp.max_omega_rps = p.sampler.max_omega_rps;
    return pp;
  }
  static DiffDriveTrackerParams tracker_params(const PipelineParams& p) {
    DiffDriveTrackerParams t = p.tracker;
    t.vehicle.dt_s = 1.0 / p.control_rate_hz;
    t.validate();
    return t;
  }

  void sample(const CostView& costs, PathView path, const Pose2d& pose, const Eigen::Vector2d& goal, double t_s,
              PipelineCounters& counters, PipelineStageTimes& times) {
    const auto t0 = PipelineClock::now();
    ++counters.samples;
    // Speed for this cycle: nominal, or lower near the goal (see slow_at_goal).
    double speed = params_.speed_mps;
    if (params_.slow_at_goal) {
      const double d = (Eigen::Vector2d(pose.x, pose.y) - goal).norm();
      speed = std::clamp(d / params_.sampler.horizon_s, params_.approach_min_speed_mps, params_.speed_mps);
    }
    // The trajectory set is rebuilt only for a speed change of more than 5 % (docs/demo.md).
    if (std::abs(sampler_.speed_mps() - speed) > 0.05 * speed) sampler_.set_speed(speed);
    const ArcSamplerResult* r = &sampler_.evaluate(costs, pose, path);
    slowed_ = false;
    for (int attempt = 0; attempt < params_.slow_down_attempts && !r->ok() && r->advice == SpeedAdvice::kSlowDown;
         ++attempt) {
      sampler_.set_speed(std::min(r->suggested_speed_mps, params_.sampler.max_speed_mps));
      r = &sampler_.evaluate(costs, pose, path);
      slowed_ = true;
    }
    // Last resort before stopping: the slowest trajectories (tightest turns, shortest reach). The
    // sampler's advice extrapolates from the straight-ahead free length, which says "stop" in
    // front of an obstacle even when a slow turn away from it is free.
    if (!r->ok() && r->status == ArcSamplerStatus::kAllLethal && params_.slow_down_attempts > 0) {
      const double slowest = std::max(params_.sampler.min_speed_mps, 0.1 * params_.speed_mps);
      if (std::abs(sampler_.speed_mps() - slowest) > 1e-9) {
        sampler_.set_speed(slowest);
        r = &sampler_.evaluate(costs, pose, path);
        slowed_ = true;
      }
    }
    sampler_result_ = r;
    if (r->ok()) {
      if (slowed_) ++counters.samples_slowed;
      sampler_.sample(r->best.index, pose, 1.0 / params_.control_rate_hz, timed_);
      ref_poses_.clear();
      ref_controls_.clear();
      for (const TimedPose& tp : timed_) {
        ref_poses_.push_back(tp.pose);
        ref_controls_.emplace_back(tp.v_mps, tp.omega_rps);
      }
      reference_t0_ = t_s;
      reference_valid_ = true;
    } else {
      ++counters.samples_infeasible;
      reference_valid_ = false;
    }
    times.sample_ms = pipeline_ms_since(t0);
  }

  PipelineParams params_;
  ArcSegmentSampler sampler_;
  PurePursuit pursuit_;
  Tracker tracker_;
  const ArcSamplerResult* sampler_result_ = nullptr;
  std::vector<TimedPose> timed_;
  std::vector<Pose2d> ref_poses_;
  std::vector<Eigen::Vector2d> ref_controls_;
  double reference_t0_ = 0.0;
  double next_sample_t_ = -std::numeric_limits<double>::infinity();
  bool reference_valid_ = false;
  bool slowed_ = false;
};

}  // namespace detail
}  // namespace offroad
