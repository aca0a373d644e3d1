/// \file
/// libFuzzer target: offroad::ArcSegmentSampler with small random sample sets (at most 54 trajectories) and weights on
/// random cost maps of at most 16 x 16 cells (costs 0 to 1e30, +inf, NaN; outside the map lethal, free or costly), from
/// random poses (NaN, 1e12 and off the map included) towards a random target point or pure-pursuit path (with NaN
/// points). Checked against the sampler's own exact traversal (traverse_cells, which does not stop at lethal cells) and
/// a score computed here:
///  - kInvalidPose / kNoTarget exactly for a non-finite or absurd pose / target, with kStop;
///  - otherwise kOk exactly when some trajectory enters no lethal cell; then best is such a
///    trajectory, its map cost is the sum of its cells, its terms are finite and >= 0 and add up
///    to its total, that total is the lowest of all free trajectories, and the candidates are
///    free and in ascending order;
///  - kAllLethal otherwise: every candidate lethal with the longest free prefix first, the
///    advice kSlowDown at a speed in (0, speed] or kStop at 0;
///  - completed + lethal + pruned = the number of trajectories; no NaN in any reported number.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <vector>

#include "fuzz_check.hpp"
#include "fuzz_input.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/math.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"

namespace {

using offroad::ArcSamplerStatus;
using offroad::SpeedAdvice;
constexpr double kInf = std::numeric_limits<double>::infinity();

OFFROAD_FUZZ_REFERENCE bool close(double a, double b) {
  return a == b || std::abs(a - b) <= 1e-6 * std::max(std::abs(a), std::abs(b)) + 1e-9;
}

/// |x| and |y| below `limit` (false for NaN; Eigen's maxCoeff would skip a NaN).
OFFROAD_FUZZ_REFERENCE bool within(const Eigen::Vector2d& p, double limit) {
  return std::abs(p.x()) < limit && std::abs(p.y()) < limit;
}

OFFROAD_FUZZ_REFERENCE bool finite_non_negative(double v) { return std::isfinite(v) && v >= 0.0; }

struct Reference {
  bool lethal = false;
  double map = 0.0;
  double total = kInf;
};

/// Map cost and lethality of trajectory i from its full traversal; the total from the same terms
/// as the sampler's formula.
OFFROAD_FUZZ_REFERENCE Reference score(const offroad::ArcSegmentSampler& sampler, int i, const offroad::Pose2d& pose,
                                       const offroad::CostView& view, const offroad::PathTarget& target) {
  const offroad::ArcSegmentSamplerParams& p = sampler.params();
  Reference r;
  for (const Eigen::Vector2i& c : sampler.traverse_cells(i, pose, view.geometry())) {
    const float cost = view.geometry().contains(c.x(), c.y()) ? view(c.x(), c.y()) : p.outside_map_cost;
    if (offroad::is_lethal(cost)) {
      r.lethal = true;
      return r;
    }
    r.map += static_cast<double>(cost);
  }
  // Scored from the wrapped yaw, as the sampler does (cos and sin of a yaw of 1e13 rad and of
  // its wrapped value differ by 1e-3).
  const offroad::Pose2d end = sampler.end_pose(i, {pose.x, pose.y, offroad::wrap_angle(pose.yaw)});
  const double dx = target.point.x() - end.x;
  const double dy = target.point.y() - end.y;
  const double distance = std::sqrt(dx * dx + dy * dy);
  const double reference = p.heading_reference == offroad::HeadingReference::kBearingToTarget && distance > 0.0
                               ? std::atan2(dy, dx)
                               : offroad::wrap_angle(target.heading_rad);
  const double omega = sampler.trajectories()[static_cast<std::size_t>(i)].omega_rps;
  r.total = r.map + p.curvature_weight * omega / p.max_omega_rps + p.distance_weight * distance +
            p.heading_weight * std::abs(offroad::wrap_angle(end.yaw - reference));
  return r;
}

OFFROAD_FUZZ_REFERENCE void check_candidate_numbers(const offroad::ArcCandidate& c) {
  if (std::getenv("OFFROAD_FUZZ_TRACE") != nullptr)
    std::fprintf(stderr,
                 "candidate %d lethal %d map %g curvature %g distance %g heading %g total %g distance_m %g "
                 "heading_error %g free %g\n",
                 c.index, static_cast<int>(c.lethal), c.cost.map, c.cost.curvature, c.cost.distance, c.cost.heading,
                 c.cost.total, c.cost.distance_m, c.cost.heading_error_rad, c.free_length_m);
  OFFROAD_FUZZ_CHECK(finite_non_negative(c.cost.map) && finite_non_negative(c.cost.curvature) &&
                         finite_non_negative(c.cost.distance) && finite_non_negative(c.cost.heading) &&
                         finite_non_negative(c.cost.distance_m) && std::isfinite(c.cost.heading_error_rad),
                     "a cost term is NaN, infinite or negative");
  OFFROAD_FUZZ_CHECK(finite_non_negative(c.free_length_m), "free length NaN or negative");
  OFFROAD_FUZZ_CHECK(c.lethal ? c.cost.total == kInf
                              : close(c.cost.total, c.cost.map + c.cost.curvature + c.cost.distance + c.cost.heading),
                     "total != sum of the terms");
}

OFFROAD_FUZZ_REFERENCE void check(const offroad::ArcSegmentSampler& sampler, const offroad::CostView& view,
                                  const offroad::Pose2d& pose, const offroad::ArcSamplerResult& r,
                                  ArcSamplerStatus expected) {
  if (expected != ArcSamplerStatus::kOk) {
    OFFROAD_FUZZ_CHECK(r.status == expected, "bad pose or target without its status");
    OFFROAD_FUZZ_CHECK(r.advice == SpeedAdvice::kStop && r.suggested_speed_mps == 0.0, "no stop on bad input");
    OFFROAD_FUZZ_CHECK(r.best.index == -1 && r.candidates.empty(), "a trajectory on bad input");
    return;
  }
  if (std::getenv("OFFROAD_FUZZ_TRACE") != nullptr) std::fprintf(stderr, "status %d\n", static_cast<int>(r.status));
  OFFROAD_FUZZ_CHECK(r.status == ArcSamplerStatus::kOk || r.status == ArcSamplerStatus::kAllLethal,
                     "valid input without a result");
  const int n = static_cast<int>(sampler.size());
  OFFROAD_FUZZ_CHECK(r.completed + r.lethal + r.pruned == sampler.size(), "completed + lethal + pruned != size");
  std::vector<Reference> ref(sampler.size());
  double best_total = kInf;
  bool any_free = false;
  for (int i = 0; i < n; ++i) {
    ref[static_cast<std::size_t>(i)] = score(sampler, i, pose, view, r.target);
    if (!ref[static_cast<std::size_t>(i)].lethal) {
      any_free = true;
      best_total = std::min(best_total, ref[static_cast<std::size_t>(i)].total);
    }
  }
  OFFROAD_FUZZ_CHECK(
      !r.candidates.empty() && r.candidates.size() <= static_cast<std::size_t>(sampler.params().keep_best),
      "candidate count");
  OFFROAD_FUZZ_CHECK(r.best.index == r.candidates.front().index, "best is not the first candidate");
  for (const offroad::ArcCandidate& c : r.candidates) {
    OFFROAD_FUZZ_CHECK(c.index >= 0 && c.index < n, "candidate index out of range");
    check_candidate_numbers(c);
  }
  if (any_free) {
    OFFROAD_FUZZ_CHECK(r.status == ArcSamplerStatus::kOk, "a free trajectory exists but the status is not kOk");
    OFFROAD_FUZZ_CHECK(r.advice == SpeedAdvice::kProceed && r.suggested_speed_mps == sampler.speed_mps(),
                       "kOk without kProceed at the current speed");
    for (std::size_t k = 0; k < r.candidates.size(); ++k) {
      const offroad::ArcCandidate& c = r.candidates[k];
      const Reference& e = ref[static_cast<std::size_t>(c.index)];
      OFFROAD_FUZZ_CHECK(!c.lethal && !e.lethal, "a lethal candidate in a kOk result");
      OFFROAD_FUZZ_CHECK(close(c.cost.map, e.map), "map cost != sum of the traversed cells");
      if (!close(c.cost.total, e.total)) {
        std::fprintf(stderr, "candidate %d: total %.17g reference %.17g (map %.17g / %.17g)\n", c.index, c.cost.total,
                     e.total, c.cost.map, e.map);
        check_candidate_numbers(c);
      }
      OFFROAD_FUZZ_CHECK(close(c.cost.total, e.total), "total differs from the reference score");
      if (k > 0) OFFROAD_FUZZ_CHECK(r.candidates[k - 1].cost.total <= c.cost.total, "candidates not ascending");
    }
    OFFROAD_FUZZ_CHECK(close(r.best.cost.total, best_total), "best is not the cheapest free trajectory");
  } else {
    OFFROAD_FUZZ_CHECK(r.status == ArcSamplerStatus::kAllLethal, "every trajectory lethal but not kAllLethal");
    OFFROAD_FUZZ_CHECK(r.completed == 0 && r.lethal == sampler.size(), "all lethal but completed/lethal counts");
    for (std::size_t k = 0; k < r.candidates.size(); ++k) {
      OFFROAD_FUZZ_CHECK(r.candidates[k].lethal, "a free candidate in kAllLethal");
      if (k > 0) {
        OFFROAD_FUZZ_CHECK(r.candidates[k - 1].free_length_m >= r.candidates[k].free_length_m,
                           "kAllLethal candidates not by descending free length");
      }
    }
    if (r.advice == SpeedAdvice::kSlowDown) {
      OFFROAD_FUZZ_CHECK(r.suggested_speed_mps > 0.0 && r.suggested_speed_mps <= sampler.speed_mps(),
                         "slow-down speed outside (0, speed]");
    } else {
      OFFROAD_FUZZ_CHECK(r.advice == SpeedAdvice::kStop && r.suggested_speed_mps == 0.0, "bad advice for kAllLethal");
    }
  }
}

float cell_cost(std::uint8_t b) {
  const float table[16] = {0.0f,
                           0.0f,
                           0.0f,
                           0.0f,
                           0.0f,
                           1.0f,
                           2.0f,
                           0.5f,
                           10.0f,
                           100.0f,
                           1e30f,
                           offroad::kLethalCost,
                           offroad::kLethalCost,
                           offroad::kLethalCost,
                           std::numeric_limits<float>::quiet_NaN(),
                           3.0f};
  return table[b & 15u];
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  offroad_fuzz::FuzzInput in(data, size);
  offroad::ArcSegmentSamplerParams params;
  params.omega_samples = in.range(1, 3);
  params.t1_samples = in.range(1, 3);
  params.t2_samples = in.range(1, 3);
  const std::uint8_t shape = in.u8();
  const double horizons[4] = {3.0, 1.0, 0.5, 6.0};
  const double omegas[4] = {1.0, 0.3, 3.0, 1e-3};
  params.horizon_s = horizons[shape & 3u];
  params.max_omega_rps = omegas[(shape >> 2) & 3u];
  params.max_speed_mps = 4.5;
  params.speed_mps = 0.5 + 4.0 * static_cast<double>((shape >> 4) & 7u) / 7.0;
  params.remove_duplicates = (shape & 128u) == 0;
  const std::uint8_t weights = in.u8();
  const double w[4] = {1.0, 0.0, 2.5, 1e3};
  params.curvature_weight = w[weights & 3u];
  params.distance_weight = w[(weights >> 2) & 3u];
  params.heading_weight = w[(weights >> 4) & 3u];
  params.heading_reference =
      (weights & 64u) ? offroad::HeadingReference::kBearingToTarget : offroad::HeadingReference::kPathTangent;
  const std::uint8_t misc = in.u8();
  params.keep_best = 1 + (misc & 3u);
  const float outside[4] = {offroad::kLethalCost, 0.0f, 5.0f, offroad::kLethalCost};
  params.outside_map_cost = outside[(misc >> 2) & 3u];
  params.min_speed_mps = (misc & 16u) ? 0.0 : 0.5;
  params.lookahead_m = (misc & 32u) ? 2.0 : 0.0;
  offroad::ArcSegmentSampler sampler(params);

  offroad::GridGeometry g;
  g.width = in.range(1, 16);
  g.height = in.range(1, 16);
  const double resolutions[4] = {0.5, 0.25, 1.0, 0.2};
  g.resolution_m = resolutions[in.u8() & 3u];
  g.origin_gx = in.range(-20, 4);
  g.origin_gy = in.range(-20, 4);
  offroad::GridArray<float> costs(g.height, g.width);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) costs(y, x) = cell_cost(in.u8());
  }
  const offroad::CostView view(costs, g);

  const offroad::Pose2d pose{in.real(8.0), in.real(8.0), in.real(4.0)};
  // The sampler's documented checks, in its order: a finite pose within 1e9 m, a finite target,
  // then a pose within 1e8 cells of the map's origin.
  const bool pose_finite = std::isfinite(pose.x) && std::isfinite(pose.y) && std::isfinite(pose.yaw) &&
                           std::abs(pose.x) < 1e9 && std::abs(pose.y) < 1e9;
  const double pu = pose.x / g.resolution_m - static_cast<double>(g.origin_gx);
  const double pv = pose.y / g.resolution_m - static_cast<double>(g.origin_gy);
  const bool pose_near = std::abs(pu) < 1e8 && std::abs(pv) < 1e8;
  auto expected_for = [&](bool target_ok) {
    if (!pose_finite) return ArcSamplerStatus::kInvalidPose;
    if (!target_ok) return ArcSamplerStatus::kNoTarget;
    return pose_near ? ArcSamplerStatus::kOk : ArcSamplerStatus::kInvalidPose;
  };
  if (in.flag()) {
    offroad::PathTarget target;
    target.point = {in.real(10.0), in.real(10.0)};
    target.heading_rad = in.real(4.0);
    const bool target_ok = within(target.point, 1e9) && std::isfinite(target.heading_rad);
    const offroad::ArcSamplerResult& r = sampler.evaluate(view, pose, target);
    check(sampler, view, pose, r, expected_for(target_ok));
    if (r.ok()) OFFROAD_FUZZ_CHECK(r.target.point == target.point, "target not reported");
  } else {
    std::vector<Eigen::Vector2d> path(static_cast<std::size_t>(in.range(0, 4)));
    for (Eigen::Vector2d& q : path) q = {in.real(10.0), in.real(10.0)};
    const offroad::ArcSamplerResult& r = sampler.evaluate(view, pose, path);
    if (std::getenv("OFFROAD_FUZZ_TRACE") != nullptr) {
      std::fprintf(stderr, "pose %.17g %.17g %.17g path", pose.x, pose.y, pose.yaw);
      for (const Eigen::Vector2d& q : path) std::fprintf(stderr, " (%.17g %.17g)", q.x(), q.y());
      std::fprintf(stderr, " -> status %d target %.17g %.17g %.17g\n", static_cast<int>(r.status), r.target.point.x(),
                   r.target.point.y(), r.target.heading_rad);
    }
    // Without a target from pure pursuit (no finite path point, or a non-finite pose) the status
    // is kInvalidPose for a non-finite pose and kNoTarget otherwise (an absurd but finite pose
    // included); with one, the explicit-target rules apply to the target it chose.
    if (r.status == ArcSamplerStatus::kNoTarget || (r.status == ArcSamplerStatus::kInvalidPose && !pose_finite)) {
      bool any_finite_point = false;
      for (const Eigen::Vector2d& q : path) any_finite_point = any_finite_point || q.allFinite();
      if (r.status == ArcSamplerStatus::kNoTarget && pose_finite && pose_near && any_finite_point) {
        // No target on a path with finite points: only a point beyond the 1e9 m target limit
        // may cause that.
        bool huge = false;
        for (const Eigen::Vector2d& q : path) huge = huge || !within(q, 1e9);
        OFFROAD_FUZZ_CHECK(huge, "kNoTarget on a usable path");
      }
      check(sampler, view, pose, r, r.status);
    } else {
      const bool target_ok = within(r.target.point, 1e9) && std::isfinite(r.target.heading_rad);
      check(sampler, view, pose, r, expected_for(target_ok));
    }
  }
  return 0;
}
