// ArcSegmentSampler: closed-form geometry against an independent chord construction, exact cell
// traversal against dense sampling, scoring against a naive scorer, and the paper's figure (an
// obstacle inside a corner of the A* path: pure pursuit cuts into it, the sampler does not).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/math.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/pure_pursuit.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::ArcFamily;
using offroad::ArcSamplerStatus;
using offroad::ArcSegmentSampler;
using offroad::ArcSegmentSamplerParams;
using offroad::GridGeometry;
using offroad::Pose2d;
using offroad::SpeedAdvice;
using Path = std::vector<Eigen::Vector2d>;
constexpr double kPi = offroad::kPi<double>;
constexpr float kLethal = offroad::kLethalCost;

// ---- helpers ------------------------------------------------------------------------------------

struct Map {
  GridGeometry geometry;
  offroad::GridArray<float> cost;

  Map(int n, double resolution, double centre_x, double centre_y, float fill = 0.0f)
      : geometry(GridGeometry::centred_on(centre_x, centre_y, n, resolution)), cost(n, n) {
    cost.setConstant(fill);
  }
  offroad::CostView view() const { return offroad::CostView(cost.data(), cost.cols(), geometry); }
  float at(const Eigen::Vector2i& c) const { return geometry.contains(c.x(), c.y()) ? cost(c.y(), c.x()) : kLethal; }
  float at_world(double x, double y) const { return at(geometry.cell_of(x, y)); }
  // Marks every cell whose centre lies in the axis-aligned box lethal.
  void block(double x0, double y0, double x1, double y1) {
    for (int iy = 0; iy < geometry.height; ++iy) {
      for (int ix = 0; ix < geometry.width; ++ix) {
        const Eigen::Vector2d c = geometry.cell_center(ix, iy);
        if (c.x() >= x0 && c.x() <= x1 && c.y() >= y0 && c.y() <= y1) cost(iy, ix) = kLethal;
      }
    }
  }
};

// Independent closed form: an arc of signed rate w for tau moves the position along the chord
// 2 (v/w) sin(w tau / 2) in the direction of the mean heading (no centre, unlike the library).
Pose2d chord_step(const Pose2d& p, double v, double w, double tau) {
  const double delta = w * tau;
  const double chord = std::abs(w) < 1e-15 ? v * tau : 2.0 * (v / w) * std::sin(delta / 2.0);
  return {p.x + chord * std::cos(p.yaw + delta / 2.0), p.y + chord * std::sin(p.yaw + delta / 2.0), p.yaw + delta};
}

Pose2d reference_end(const offroad::ArcTrajectory& t, double v) {
  const double first = t.family == ArcFamily::kRightStraightLeft ? -1.0 : 1.0;
  Pose2d p;
  p = chord_step(p, v, first * t.omega_rps, t.t1_s);
  p = chord_step(p, v, 0.0, t.t2_s);
  p = chord_step(p, v, -first * t.omega_rps, t.t3_s);
  return p;
}

// Dense points along a trajectory, every `ds` metres (plus the end point).
std::vector<Eigen::Vector2d> dense_points(const ArcSegmentSampler& s, int index, const Pose2d& start, double ds) {
  const double T = s.params().horizon_s;
  const double dt = ds / s.speed_mps();
  std::vector<Eigen::Vector2d> out;
  const auto n = static_cast<long>(T / dt);
  out.reserve(static_cast<std::size_t>(n) + 2);
  for (long k = 0; k <= n; ++k) {
    const Pose2d p = s.pose_at(index, start, static_cast<double>(k) * dt);
    out.emplace_back(p.x, p.y);
  }
  const Pose2d e = s.pose_at(index, start, T);
  out.emplace_back(e.x, e.y);
  return out;
}

double box_distance(const GridGeometry& g, const Eigen::Vector2i& c, const Eigen::Vector2d& p) {
  const double x0 = g.origin_x_m() + c.x() * g.resolution_m;
  const double y0 = g.origin_y_m() + c.y() * g.resolution_m;
  const double dx = std::max({x0 - p.x(), 0.0, p.x() - (x0 + g.resolution_m)});
  const double dy = std::max({y0 - p.y(), 0.0, p.y() - (y0 + g.resolution_m)});
  return std::hypot(dx, dy);
}

// Exact unicycle step with constant controls.
Pose2d unicycle(const Pose2d& p, double v, double w, double dt) {
  if (std::abs(w) < 1e-12) return {p.x + v * dt * std::cos(p.yaw), p.y + v * dt * std::sin(p.yaw), p.yaw};
  const double r = v / w;
  return {p.x + r * (std::sin(p.yaw + w * dt) - std::sin(p.yaw)),
          p.y - r * (std::cos(p.yaw + w * dt) - std::cos(p.yaw)), p.yaw + w * dt};
}

Path polyline(std::initializer_list<Eigen::Vector2d> corners, double step) {
  Path path;
  std::vector<Eigen::Vector2d> c(corners);
  for (std::size_t i = 0; i + 1 < c.size(); ++i) {
    const double len = (c[i + 1] - c[i]).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / step)));
    for (int k = 0; k < n; ++k) path.push_back(c[i] + (c[i + 1] - c[i]) * (static_cast<double>(k) / n));
  }
  path.push_back(c.back());
  return path;
}

ArcSegmentSamplerParams no_dedupe() {
  ArcSegmentSamplerParams p;
  p.remove_duplicates = false;
  return p;
}

// ---- geometry -----------------------------------------------------------------------------------

TEST(ArcSegmentSampler, SampleCountsFollowTheGrid) {
  // 2 families x 10 omegas x 55 (T1, T2) pairs with T1 + T2 <= T.
  EXPECT_EQ(ArcSegmentSampler(no_dedupe()).size(), 1100u);
  // Duplicates: 1 straight line for all omega = 0 and T2 = T samples; per omega > 0, the pure
  // left and pure right arcs appear in both families.
  EXPECT_EQ(ArcSegmentSampler().size(), 1100u - (110u - 1u) - 9u * 2u - 9u * 2u);
  ArcSegmentSamplerParams p = no_dedupe();
  p.omega_samples = 3;
  p.t1_samples = 4;
  p.t2_samples = 2;  // T2 in {0, T}
  // T1 in {0, 1, 2, 3} with T2 = 0 (4) and T1 = 0 with T2 = T (1): 5 pairs.
  EXPECT_EQ(ArcSegmentSampler(p).size(), 2u * 3u * 5u);
}

TEST(ArcSegmentSampler, EndpointsAndHeadingsMatchClosedForm) {
  for (double v : {3.0, 0.7, 4.5}) {
    ArcSegmentSamplerParams p = no_dedupe();
    p.speed_mps = v;
    p.max_omega_rps = 1.3;
    const ArcSegmentSampler s(p);
    double max_err = 0.0;
    for (const auto& t : s.trajectories()) {
      EXPECT_NEAR(t.t1_s + t.t2_s + t.t3_s, p.horizon_s, 1e-12);
      EXPECT_GE(t.t3_s, 0.0);
      EXPECT_NEAR(t.omega_rps, p.max_omega_rps * t.omega_index / (p.omega_samples - 1), 1e-12);
      EXPECT_NEAR(t.t1_s, p.horizon_s * t.t1_index / (p.t1_samples - 1), 1e-12);
      const Pose2d ref = reference_end(t, v);
      max_err = std::max({max_err, std::abs(ref.x - t.end.x), std::abs(ref.y - t.end.y)});
      EXPECT_NEAR(offroad::wrap_angle(ref.yaw - t.end.yaw), 0.0, 1e-12);
      // The heading is the integral of omega: -w T1 + w T3 for R-S-L.
      const double sign = t.family == ArcFamily::kRightStraightLeft ? 1.0 : -1.0;
      EXPECT_NEAR(t.end.yaw, sign * t.omega_rps * (t.t3_s - t.t1_s), 1e-12);
    }
    EXPECT_LT(max_err, 1e-9) << "v = " << v;
  }
  // One worked example: a pure left arc (R-S-L with T1 = T2 = 0) at w = 1, v = 3, T = 3 ends
  // at (3 sin 3, 3 (1 - cos 3)) heading 3 rad.
  const ArcSegmentSampler s(no_dedupe());
  for (const auto& t : s.trajectories()) {
    if (t.family == ArcFamily::kRightStraightLeft && t.omega_index == 9 && t.t1_index == 0 && t.t2_index == 0) {
      EXPECT_NEAR(t.end.x, 3.0 * std::sin(3.0), 1e-12);
      EXPECT_NEAR(t.end.y, 3.0 * (1.0 - std::cos(3.0)), 1e-12);
      EXPECT_NEAR(t.end.yaw, 3.0, 1e-12);
    }
  }
}

TEST(ArcSegmentSampler, EveryTrajectoryHasLengthVT) {
  const ArcSegmentSampler s;
  const double T = s.params().horizon_s;
  const double v = s.speed_mps();
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto& t = s.trajectories()[i];
    double length = 0.0;
    for (std::uint32_t k = 0; k < t.segment_count; ++k) length += s.segments()[t.first_segment + k].length_m;
    EXPECT_NEAR(length, v * T, 1e-12);
    if (i % 50 == 0) {
      // The polyline through dense samples has the same length (a chord is shorter by ~ds^2).
      const auto pts = dense_points(s, static_cast<int>(i), {1.0, 2.0, 0.4}, 0.01);
      double poly = 0.0;
      for (std::size_t k = 1; k < pts.size(); ++k) poly += (pts[k] - pts[k - 1]).norm();
      EXPECT_NEAR(poly, v * T, 1e-5);
    }
  }
}

TEST(ArcSegmentSampler, FamiliesMirrorEachOther) {
  const ArcSegmentSampler s(no_dedupe());
  std::size_t pairs = 0;
  for (const auto& a : s.trajectories()) {
    if (a.family != ArcFamily::kRightStraightLeft) continue;
    for (const auto& b : s.trajectories()) {
      if (b.family != ArcFamily::kLeftStraightRight || b.omega_index != a.omega_index || b.t1_index != a.t1_index ||
          b.t2_index != a.t2_index)
        continue;
      ++pairs;
      EXPECT_NEAR(b.end.x, a.end.x, 1e-12);
      EXPECT_NEAR(b.end.y, -a.end.y, 1e-12);
      EXPECT_NEAR(b.end.yaw, -a.end.yaw, 1e-12);
      // Mid-trajectory too.
      const int ia = static_cast<int>(&a - s.trajectories().data());
      const int ib = static_cast<int>(&b - s.trajectories().data());
      for (double t = 0.0; t <= 3.0; t += 0.25) {
        const Pose2d pa = s.pose_at(ia, {}, t);
        const Pose2d pb = s.pose_at(ib, {}, t);
        EXPECT_NEAR(pb.x, pa.x, 1e-12);
        EXPECT_NEAR(pb.y, -pa.y, 1e-12);
        EXPECT_NEAR(offroad::wrap_angle(pb.yaw + pa.yaw), 0.0, 1e-12);
      }
    }
  }
  EXPECT_EQ(pairs, 550u);
}

TEST(ArcSegmentSampler, SetSpeedRebuildsClosedForm) {
  ArcSegmentSampler s;
  s.set_speed(1.5);
  EXPECT_EQ(s.speed_mps(), 1.5);
  for (const auto& t : s.trajectories()) {
    const Pose2d ref = reference_end(t, 1.5);
    EXPECT_NEAR(ref.x, t.end.x, 1e-9);
    EXPECT_NEAR(ref.y, t.end.y, 1e-9);
  }
  EXPECT_THROW(s.set_speed(0.0), offroad::InvalidParameter);
  EXPECT_THROW(s.set_speed(5.0), offroad::InvalidParameter);  // above max_speed_mps
  EXPECT_THROW(s.set_speed(std::numeric_limits<double>::quiet_NaN()), offroad::InvalidParameter);
}

TEST(ArcSegmentSampler, TimedPosesAndControlsReproduceTheTrajectory) {
  const ArcSegmentSampler s;
  const Pose2d start{-3.0, 7.0, 2.9};
  std::vector<offroad::TimedPose> poses;
  for (int index : {0, 17, 300, 611, 954}) {
    s.sample(index, start, 0.05, poses);
    ASSERT_EQ(poses.size(), 61u);
    EXPECT_DOUBLE_EQ(poses.front().t_s, 0.0);
    EXPECT_DOUBLE_EQ(poses.back().t_s, 3.0);
    EXPECT_NEAR(poses.front().pose.x, start.x, 1e-12);
    EXPECT_NEAR(poses.front().pose.y, start.y, 1e-12);
    const Pose2d end = s.end_pose(index, start);
    EXPECT_NEAR(poses.back().pose.x, end.x, 1e-9);
    EXPECT_NEAR(poses.back().pose.y, end.y, 1e-9);
    // Integrating the control profile exactly (one unicycle step per constant piece) gives the
    // same poses.
    const offroad::ControlProfile controls = s.control_profile(index);
    for (const auto& tp : poses) {
      Pose2d p = start;
      for (int k = 0; k < controls.count; ++k) {
        const auto& c = controls.segments[static_cast<std::size_t>(k)];
        const double tau = std::clamp(tp.t_s - c.t_start_s, 0.0, c.duration_s);
        if (tau > 0.0) p = unicycle(p, c.v_mps, c.omega_rps, tau);
      }
      EXPECT_NEAR(p.x, tp.pose.x, 1e-9);
      EXPECT_NEAR(p.y, tp.pose.y, 1e-9);
      EXPECT_NEAR(offroad::wrap_angle(p.yaw - tp.pose.yaw), 0.0, 1e-9);
      EXPECT_DOUBLE_EQ(tp.v_mps, 3.0);
      EXPECT_DOUBLE_EQ(tp.omega_rps, controls.omega_at(tp.t_s));
    }
    // Each control piece has the trajectory's |omega| or 0 and they tile [0, T].
    double t = 0.0;
    for (int k = 0; k < controls.count; ++k) {
      const auto& c = controls.segments[static_cast<std::size_t>(k)];
      EXPECT_NEAR(c.t_start_s, t, 1e-12);
      t += c.duration_s;
      EXPECT_TRUE(c.omega_rps == 0.0 || std::abs(std::abs(c.omega_rps) -
                                                 s.trajectories()[static_cast<std::size_t>(index)].omega_rps) < 1e-12);
    }
    EXPECT_NEAR(t, 3.0, 1e-12);
  }
  EXPECT_THROW(s.sample(0, start, 0.0, poses), offroad::InvalidParameter);
}

// ---- cell traversal -----------------------------------------------------------------------------

// Every cell a dense sampling (every ds) of the curve lands in is traversed; every traversed cell
// that no sample landed in is within ds of a sample (a corner the curve only clips).
void check_traversal_against_dense_sampling(double resolution, double speed, double max_omega, std::uint64_t seed) {
  ArcSegmentSamplerParams p;
  p.speed_mps = speed;
  p.max_omega_rps = max_omega;
  const ArcSegmentSampler s(p);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> pos(-50.0, 50.0);
  std::uniform_real_distribution<double> yaw(-4.0, 4.0);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(s.size()) - 1);
  GridGeometry g;
  g.width = g.height = 100;
  g.resolution_m = resolution;
  g.origin_gx = -37;
  g.origin_gy = 12;
  const double ds = 2e-4;
  std::size_t extra = 0;
  std::size_t total = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Pose2d start{pos(rng), pos(rng), yaw(rng)};
    const int index = pick(rng);
    const std::vector<Eigen::Vector2i> cells = s.traverse_cells(index, start, g);
    const std::vector<Eigen::Vector2d> pts = dense_points(s, index, start, ds);
    std::set<std::pair<int, int>> traversed;
    for (const auto& c : cells) EXPECT_TRUE(traversed.insert({c.x(), c.y()}).second) << "cell repeated";
    std::set<std::pair<int, int>> sampled;
    for (const auto& q : pts) {
      const Eigen::Vector2i c = g.cell_of(q.x(), q.y());
      sampled.insert({c.x(), c.y()});
      ASSERT_TRUE(traversed.count({c.x(), c.y()}))
          << "trial " << trial << " index " << index << " missed cell (" << c.x() << ", " << c.y() << ")";
    }
    for (const auto& c : cells) {
      ++total;
      if (sampled.count({c.x(), c.y()})) continue;
      ++extra;
      double best = std::numeric_limits<double>::infinity();
      for (const auto& q : pts) best = std::min(best, box_distance(g, c, q));
      EXPECT_LE(best, ds) << "trial " << trial << ": cell (" << c.x() << ", " << c.y() << ") is not on the curve";
    }
    // The first cell is the start's, the last the end's.
    const Eigen::Vector2i c0 = g.cell_of(start.x, start.y);
    EXPECT_EQ(cells.front(), c0);
  }
  // Clipped corners are rare: nearly every traversed cell is also found by dense sampling.
  EXPECT_LT(static_cast<double>(extra), 0.01 * static_cast<double>(total));
}

TEST(ArcSegmentSampler, CellTraversalMatchesDenseSampling) {
  const std::uint64_t seed = 20260601;
  OFFROAD_PRINT_SEED(seed);
  check_traversal_against_dense_sampling(0.2, 3.0, 1.0, seed);
  check_traversal_against_dense_sampling(0.5, 4.5, 2.5, seed + 1);  // sweeps beyond 2 pi
  check_traversal_against_dense_sampling(0.05, 1.0, 0.3, seed + 2);
}

TEST(ArcSegmentSampler, StraightTraversalWorkedExample) {
  // The omega = 0 line from (0.1, 0.1) heading +x for 9 m: cells (0, 0) .. (45, 0).
  const ArcSegmentSampler s;
  GridGeometry g;
  g.width = g.height = 100;
  g.resolution_m = 0.2;
  const auto& ts = s.trajectories();
  const auto it = std::find_if(ts.begin(), ts.end(), [](const auto& t) { return t.omega_rps == 0.0; });
  ASSERT_NE(it, ts.end());
  const auto cells = s.traverse_cells(static_cast<int>(it - ts.begin()), {0.1, 0.1, 0.0}, g);
  ASSERT_EQ(cells.size(), 46u);
  for (int i = 0; i < 46; ++i) EXPECT_EQ(cells[static_cast<std::size_t>(i)], Eigen::Vector2i(i, 0));
}

// ---- scoring ------------------------------------------------------------------------------------

struct Naive {
  double map = 0.0;
  bool lethal = false;
  double total = 0.0;
};

// Naive scorer: the cost formula over traverse_cells(), no pruning, no shared state.
Naive naive_score(const ArcSegmentSampler& s, int index, const Map& m, const Pose2d& pose,
                  const offroad::PathTarget& target) {
  Naive out;
  for (const auto& c : s.traverse_cells(index, pose, m.geometry)) {
    const float v = m.at(c);
    if (offroad::is_lethal(v)) {
      out.lethal = true;
      break;
    }
    out.map += v;
  }
  const auto& p = s.params();
  const Pose2d end = s.end_pose(index, pose);
  const double dist = std::hypot(target.point.x() - end.x, target.point.y() - end.y);
  const double herr = offroad::wrap_angle(end.yaw - target.heading_rad);
  out.total = out.lethal ? std::numeric_limits<double>::infinity()
                         : out.map +
                               p.curvature_weight * s.trajectories()[static_cast<std::size_t>(index)].omega_rps /
                                   p.max_omega_rps +
                               p.distance_weight * dist + p.heading_weight * std::abs(herr);
  return out;
}

TEST(ArcSegmentSampler, ScoresMatchNaiveScorerAndPruningIsExact) {
  const std::uint64_t seed = 77;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> cost(0.0f, 2.0f);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int trial = 0; trial < 4; ++trial) {
    const Pose2d pose{3.0 + trial, -2.0, -1.0 + 0.7 * trial};
    Map m(160, 0.2, pose.x, pose.y);
    for (int iy = 0; iy < 160; ++iy)
      for (int ix = 0; ix < 160; ++ix) m.cost(iy, ix) = unit(rng) < 0.01 ? kLethal : cost(rng);
    if (trial == 3) m.cost(5, 5) = std::numeric_limits<float>::quiet_NaN();
    offroad::PathTarget target;
    target.point = {pose.x + 8.0 * std::cos(pose.yaw + 0.3), pose.y + 8.0 * std::sin(pose.yaw + 0.3)};
    target.heading_rad = pose.yaw + 0.5;

    ArcSegmentSamplerParams all_params;
    all_params.keep_best = 2000;  // keep everything: nothing can be pruned
    all_params.curvature_weight = 3.0;
    all_params.distance_weight = 2.0;
    all_params.heading_weight = 4.0;
    all_params.remove_duplicates = trial != 2;  // duplicates share a prefix-tree walk too
    if (trial == 1) {
      all_params.omega_samples = 4;
      all_params.t1_samples = 3;
      all_params.t2_samples = 5;
      all_params.max_omega_rps = 2.5;
    }
    ArcSegmentSampler all(all_params);
    ArcSegmentSamplerParams top_params = all_params;
    top_params.keep_best = 10;
    ArcSegmentSampler top(top_params);

    std::vector<std::pair<double, int>> naive;
    std::size_t naive_lethal = 0;
    for (int i = 0; i < static_cast<int>(all.size()); ++i) {
      const Naive n = naive_score(all, i, m, pose, target);
      if (n.lethal) {
        ++naive_lethal;
      } else {
        naive.push_back({n.total, i});
      }
    }
    std::sort(naive.begin(), naive.end());
    ASSERT_GT(naive.size(), 10u);

    const auto& r = all.evaluate(m.view(), pose, target);
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.lethal, naive_lethal);
    EXPECT_EQ(r.pruned, 0u);
    ASSERT_EQ(r.candidates.size(), naive.size());
    for (std::size_t k = 0; k < naive.size(); ++k) {
      EXPECT_EQ(r.candidates[k].index, naive[k].second);
      EXPECT_NEAR(r.candidates[k].cost.total, naive[k].first, 1e-9 * (1.0 + naive[k].first));
      const auto& c = r.candidates[k].cost;
      EXPECT_NEAR(c.map + c.curvature + c.distance + c.heading, c.total, 1e-9 * (1.0 + c.total));
    }

    const auto& rt = top.evaluate(m.view(), pose, target);
    ASSERT_TRUE(rt.ok());
    ASSERT_EQ(rt.candidates.size(), 10u);
    for (std::size_t k = 0; k < 10; ++k) EXPECT_EQ(rt.candidates[k].index, naive[k].second);
    EXPECT_EQ(rt.best.index, naive[0].second);
    EXPECT_GT(rt.pruned, 0u);  // branch and bound did cut work
    EXPECT_EQ(rt.completed + rt.lethal + rt.pruned, top.size());
    EXPECT_EQ(rt.advice, SpeedAdvice::kProceed);
  }
}

TEST(ArcSegmentSampler, HeadingErrorIsWrapped) {
  ArcSegmentSamplerParams p;
  p.keep_best = 2000;
  ArcSegmentSampler s(p);
  const Pose2d pose{0.0, 0.0, kPi - 0.05};
  Map m(200, 0.2, 0.0, 0.0);
  offroad::PathTarget target;
  target.point = {-20.0, 0.0};
  target.heading_rad = -kPi + 0.05;  // 0.1 rad left of the vehicle's heading, across +-pi
  const auto& r = s.evaluate(m.view(), pose, target);
  ASSERT_TRUE(r.ok());
  bool found = false;
  for (const auto& c : r.candidates) {
    EXPECT_GE(c.cost.heading_error_rad, -kPi);
    EXPECT_LE(c.cost.heading_error_rad, kPi);
    if (s.trajectories()[static_cast<std::size_t>(c.index)].omega_rps == 0.0) {
      found = true;
      EXPECT_NEAR(c.cost.heading_error_rad, -0.1, 1e-12);
    }
  }
  EXPECT_TRUE(found);
}

TEST(ArcSegmentSampler, FreeMapWinnerEndsNearTarget) {
  // At V_max the trajectories are as long as the lookahead, so the target is reachable.
  ArcSegmentSamplerParams p;
  p.speed_mps = 4.5;
  ArcSegmentSampler s(p);
  Map m(256, 0.2, 0.0, 0.0);
  // Straight ahead: the straight line, exactly.
  {
    const Path path = polyline({{0.0, 0.0}, {30.0, 0.0}}, 0.2);
    const auto& r = s.evaluate(m.view(), {0.0, 0.0, 0.0}, path);
    ASSERT_TRUE(r.ok());
    EXPECT_NEAR(r.target.point.x(), 13.5, 1e-9);
    EXPECT_LT(r.best.cost.distance_m, 1e-9);
    EXPECT_EQ(s.trajectories()[static_cast<std::size_t>(r.best.index)].omega_rps, 0.0);
  }
  // Curving paths (radius 12 m left and right, and an S-bend): the winner ends within a metre of
  // the target and roughly along the path.
  for (double sign : {1.0, -1.0}) {
    Path path;
    for (double a = 0.0; a < 2.0; a += 0.01) path.emplace_back(12.0 * std::sin(a), sign * 12.0 * (1.0 - std::cos(a)));
    const auto& r = s.evaluate(m.view(), {0.0, 0.0, 0.0}, path);
    ASSERT_TRUE(r.ok());
    EXPECT_LT(r.best.cost.distance_m, 1.0) << "sign " << sign;
    EXPECT_LT(std::abs(r.best.cost.heading_error_rad), 0.35) << "sign " << sign;
    const Pose2d end = s.end_pose(r.best.index, {0.0, 0.0, 0.0});
    EXPECT_NEAR(end.x, r.target.point.x(), 1.0);
    EXPECT_NEAR(end.y, r.target.point.y(), 1.0);
  }
  {
    Path path;
    for (double x = 0.0; x < 30.0; x += 0.1) path.emplace_back(x, 2.0 * std::sin(x / 3.0));
    const auto& r = s.evaluate(m.view(), {0.0, 0.0, 0.6}, path);
    ASSERT_TRUE(r.ok());
    EXPECT_LT(r.best.cost.distance_m, 1.0);
  }
}

// The paper's figure: an A* path around a corner (free), an obstacle inside the corner on the
// chord pure pursuit cuts. Pure pursuit collides; the sampler, closed loop at 30 Hz, does not.
TEST(ArcSegmentSampler, AvoidsObstacleThatPurePursuitHits) {
  Map m(300, 0.2, 5.0, 8.0);
  m.block(2.0, 1.2, 8.8, 14.0);
  const Path path = polyline({{0.0, 0.0}, {10.0, 0.0}, {10.0, 22.0}}, 0.2);
  for (const auto& q : path) ASSERT_FALSE(offroad::is_lethal(m.at_world(q.x(), q.y()))) << "the A* path is free";
  const double v = 3.0;
  const double horizon = 4.0;

  // Pure pursuit with the paper's lookahead T * V_max.
  offroad::PurePursuitParams pp_params;
  pp_params.lookahead_m = 13.5;
  const offroad::PurePursuit pp(pp_params);
  Pose2d pose{0.0, 0.0, 0.0};
  bool pp_collided = false;
  for (double t = 0.0; t < horizon && !pp_collided; t += 0.01) {
    const auto cmd = pp.command(pose, path, v);
    ASSERT_TRUE(cmd.has_value());
    pose = unicycle(pose, v, cmd->omega_rps, 0.01);
    pp_collided = offroad::is_lethal(m.at_world(pose.x, pose.y));
  }
  EXPECT_TRUE(pp_collided) << "pure pursuit should cut the corner into the obstacle";

  // The sampler, re-planning at 30 Hz and driving 1/30 s of each winner.
  ArcSegmentSampler sampler;
  pose = {0.0, 0.0, 0.0};
  const double dt = 1.0 / 30.0;
  bool min_clearance_cost_free = true;
  int cycles = 0;
  for (double t = 0.0; t < horizon; t += dt, ++cycles) {
    const auto& r = sampler.evaluate(m.view(), pose, path);
    ASSERT_TRUE(r.ok()) << "cycle " << cycles;
    for (double tau = 0.0; tau < dt; tau += 0.002) {
      const Pose2d q = sampler.pose_at(r.best.index, pose, tau);
      if (offroad::is_lethal(m.at_world(q.x, q.y))) min_clearance_cost_free = false;
    }
    pose = sampler.pose_at(r.best.index, pose, dt);
  }
  EXPECT_TRUE(min_clearance_cost_free) << "the sampler drove into the obstacle";
  // ... and it followed the path round the corner: heading up the second leg near x = 10.
  EXPECT_GT(pose.y, 3.0);
  EXPECT_NEAR(pose.x, 10.0, 2.5);

  // On the same map without the obstacle the first winner would have gone through it: the
  // obstacle, not the target, is what changed the choice.
  Map free_map(300, 0.2, 5.0, 8.0);
  const auto& r_free = sampler.evaluate(free_map.view(), {0.0, 0.0, 0.0}, path);
  ASSERT_TRUE(r_free.ok());
  bool through = false;
  for (const auto& c : sampler.traverse_cells(r_free.best.index, {0.0, 0.0, 0.0}, m.geometry))
    through = through || offroad::is_lethal(m.at(c));
  EXPECT_TRUE(through);
}

// ---- failure modes ------------------------------------------------------------------------------

TEST(ArcSegmentSampler, AllLethalGivesLeastBadAndSlowDown) {
  ArcSegmentSampler s;
  const Pose2d pose{0.05, 0.05, 0.3};
  Map m(200, 0.2, 0.0, 0.0);
  for (int iy = 0; iy < 200; ++iy) {
    for (int ix = 0; ix < 200; ++ix) {
      const Eigen::Vector2d c = m.geometry.cell_center(ix, iy);
      const double d = std::hypot(c.x() - pose.x, c.y() - pose.y);
      if (d > 3.0 && d < 3.6) m.cost(iy, ix) = kLethal;  // a ring nothing 9 m long escapes
    }
  }
  const Path path = polyline({{0.0, 0.0}, {20.0, 0.0}}, 0.2);
  const auto& r = s.evaluate(m.view(), pose, path);
  EXPECT_EQ(r.status, ArcSamplerStatus::kAllLethal);
  EXPECT_FALSE(r.ok());
  EXPECT_EQ(r.lethal, s.size());
  ASSERT_GE(r.best.index, 0);
  EXPECT_TRUE(r.best.lethal);
  EXPECT_TRUE(std::isinf(r.best.cost.total));
  // Reference free length: the first dense sample in a lethal cell, maximised over the set.
  double best_free = 0.0;
  for (int i = 0; i < static_cast<int>(s.size()); i += 1) {
    const auto pts = dense_points(s, i, pose, 0.002);
    double free = 9.0;
    for (std::size_t k = 0; k < pts.size(); ++k) {
      if (offroad::is_lethal(m.at_world(pts[k].x(), pts[k].y()))) {
        free = 0.002 * static_cast<double>(k);
        break;
      }
    }
    for (const auto& cand : r.candidates) {
      if (cand.index == i) {
        EXPECT_NEAR(cand.free_length_m, free, 0.003) << "trajectory " << i;
      }
    }
    best_free = std::max(best_free, free);
  }
  EXPECT_NEAR(r.best.free_length_m, best_free, 0.003);
  EXPECT_GT(r.best.free_length_m, 2.8);
  for (std::size_t k = 1; k < r.candidates.size(); ++k)
    EXPECT_LE(r.candidates[k].free_length_m, r.candidates[k - 1].free_length_m);
  EXPECT_EQ(r.advice, SpeedAdvice::kSlowDown);
  EXPECT_NEAR(r.suggested_speed_mps, 0.8 * r.best.free_length_m / 3.0, 1e-12);

  // Re-planning at the suggested speed finds a free trajectory inside the ring.
  s.set_speed(r.suggested_speed_mps);
  EXPECT_TRUE(s.evaluate(m.view(), pose, path).ok());

  // Standing in a lethal cell: nothing is free, stop.
  ArcSegmentSampler s2;
  Map blocked(200, 0.2, 0.0, 0.0);
  blocked.block(-0.3, -0.3, 0.3, 0.3);
  const auto& r2 = s2.evaluate(blocked.view(), pose, path);
  EXPECT_EQ(r2.status, ArcSamplerStatus::kAllLethal);
  EXPECT_EQ(r2.best.free_length_m, 0.0);
  EXPECT_EQ(r2.advice, SpeedAdvice::kStop);
  EXPECT_EQ(r2.suggested_speed_mps, 0.0);
}

TEST(ArcSegmentSampler, OutsideTheMapIsLethalUnlessConfigured) {
  Map small(20, 0.2, 0.0, 0.0);  // 4 m square: every 9 m trajectory leaves it
  const Path path = polyline({{0.0, 0.0}, {20.0, 0.0}}, 0.2);
  ArcSegmentSampler s;
  EXPECT_EQ(s.evaluate(small.view(), {0.0, 0.0, 0.0}, path).status, ArcSamplerStatus::kAllLethal);
  ArcSegmentSamplerParams p;
  p.outside_map_cost = 0.5f;
  ArcSegmentSampler lenient(p);
  const auto& r = lenient.evaluate(small.view(), {0.0, 0.0, 0.0}, path);
  ASSERT_TRUE(r.ok());
  // Every traversed cell outside the map costs 0.5, inside 0.
  int outside = 0;
  for (const auto& c : lenient.traverse_cells(r.best.index, {0.0, 0.0, 0.0}, small.geometry))
    outside += small.geometry.contains(c.x(), c.y()) ? 0 : 1;
  EXPECT_GT(outside, 20);
  EXPECT_NEAR(r.best.cost.map, 0.5 * outside, 1e-9);
}

TEST(ArcSegmentSampler, BadInputGivesStatusNotGarbage) {
  ArcSegmentSampler s;
  Map m(100, 0.2, 0.0, 0.0);
  const Path path = polyline({{0.0, 0.0}, {20.0, 0.0}}, 0.2);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const auto& r1 = s.evaluate(m.view(), {nan, 0.0, 0.0}, path);
  EXPECT_EQ(r1.status, ArcSamplerStatus::kInvalidPose);
  EXPECT_EQ(r1.advice, SpeedAdvice::kStop);
  EXPECT_EQ(r1.best.index, -1);
  EXPECT_EQ(s.evaluate(m.view(), {0.0, 0.0, nan}, path).status, ArcSamplerStatus::kInvalidPose);
  EXPECT_EQ(s.evaluate(m.view(), {1e12, 0.0, 0.0}, path).status, ArcSamplerStatus::kInvalidPose);
  const auto& r2 = s.evaluate(m.view(), {0.0, 0.0, 0.0}, Path{});
  EXPECT_EQ(r2.status, ArcSamplerStatus::kNoTarget);
  EXPECT_EQ(r2.advice, SpeedAdvice::kStop);
  EXPECT_TRUE(r2.candidates.empty());
  // Far away but sane: everything is outside the map, hence lethal.
  EXPECT_EQ(s.evaluate(m.view(), {5000.0, 0.0, 0.0}, path).status, ArcSamplerStatus::kAllLethal);
  // And a good call afterwards still works.
  EXPECT_TRUE(s.evaluate(m.view(), {0.0, 0.0, 0.0}, path).ok());
}

// Found by fuzz_arc_segment_sampler: a finite target at 1e300 m made |end - target| infinite and,
// with a zero distance weight, every total NaN; a target heading of 3e38 rad overflowed the
// integer wrap of the heading error (undefined behaviour).
TEST(ArcSegmentSampler, AbsurdTargetsGiveNoTargetOrFiniteCosts) {
  ArcSegmentSamplerParams p;
  p.distance_weight = 0.0;
  ArcSegmentSampler s(p);
  Map m(100, 0.2, 0.0, 0.0);
  offroad::PathTarget target;
  target.point = {1e300, 0.0};
  const auto& far = s.evaluate(m.view(), {0.0, 0.0, 0.0}, target);
  EXPECT_EQ(far.status, ArcSamplerStatus::kNoTarget);
  EXPECT_EQ(far.advice, SpeedAdvice::kStop);
  target.point = {2e9, 0.0};
  EXPECT_EQ(s.evaluate(m.view(), {0.0, 0.0, 0.0}, target).status, ArcSamplerStatus::kNoTarget);
  target.point = {5.0, 0.0};
  target.heading_rad = 3e38;
  const auto& r = s.evaluate(m.view(), {0.0, 0.0, 0.0}, target);
  ASSERT_TRUE(r.ok());
  for (const auto& c : r.candidates) {
    EXPECT_TRUE(std::isfinite(c.cost.total));
    EXPECT_LE(std::abs(c.cost.heading_error_rad), offroad::kPi<double>);
  }
  // The same as the wrapped heading.
  ArcSegmentSampler s2(p);
  target.heading_rad = offroad::wrap_angle(3e38);
  const auto& r2 = s2.evaluate(m.view(), {0.0, 0.0, 0.0}, target);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r.best.index, r2.best.index);
  EXPECT_DOUBLE_EQ(r.best.cost.total, r2.best.cost.total);
}

TEST(ArcSegmentSampler, ParameterValidationNamesTheField) {
  auto expect_invalid = [](ArcSegmentSamplerParams p, const char* field) {
    try {
      ArcSegmentSampler s(p);
      ADD_FAILURE() << "expected InvalidParameter for " << field;
    } catch (const offroad::InvalidParameter& e) {
      EXPECT_EQ(e.parameter(), field);
    }
  };
  ArcSegmentSamplerParams p;
  p.max_omega_rps = 0.0;
  expect_invalid(p, "max_omega_rps");
  p.max_omega_rps = -1.0;
  expect_invalid(p, "max_omega_rps");
  p = {};
  p.horizon_s = 0.0;
  expect_invalid(p, "horizon_s");
  p.horizon_s = -3.0;
  expect_invalid(p, "horizon_s");
  p = {};
  p.omega_samples = 0;
  expect_invalid(p, "omega_samples");
  p = {};
  p.t1_samples = 0;
  expect_invalid(p, "t1_samples");
  p = {};
  p.t2_samples = 0;
  expect_invalid(p, "t2_samples");
  p = {};
  p.keep_best = 0;
  expect_invalid(p, "keep_best");
  p = {};
  p.speed_mps = 0.0;
  expect_invalid(p, "speed_mps");
  p = {};
  p.distance_weight = -1.0;
  expect_invalid(p, "distance_weight");
  p = {};
  p.horizon_s = std::numeric_limits<double>::quiet_NaN();
  expect_invalid(p, "horizon_s");
}

}  // namespace
