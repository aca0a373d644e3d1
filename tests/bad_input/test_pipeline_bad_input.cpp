// Issue 10's bad-input rows at the pipeline level: NaN and far goals, blocked paths and a lethal
// start end in a clear status and a zero command; a NaN time never reaches the stages; a pose
// jump longer than the map clears the whole map; a 2-million-point scan with bad points in it is
// mapped without a single allocation after warm-up (and its time is reported).
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <vector>

#include "offroad/compose/pipeline.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad_test_data.hpp"

#include "offroad_alloc_counter.hpp"  // this executable's one replacement of operator new

namespace {

using offroad::GridArray;
using offroad::GridGeometry;
using offroad::PipelineParams;
using offroad::PipelineStatus;

/// A cost map written by hand: 200 x 200 cells of 0.2 m centred on (0, 0).
struct FakeMapper {
  GridGeometry geometry = GridGeometry::centred_on(0.0, 0.0, 200, 0.2);
  GridArray<float> cost = GridArray<float>::Constant(200, 200, 0.1f);
  int updates = 0;
  template <typename Points>
  void update(const Points& /*points*/, const Eigen::Isometry3f& /*sensor_to_world*/) {
    ++updates;
  }
  offroad::CostView cost_view() const { return offroad::CostView(cost.data(), cost.cols(), geometry); }
  void clear() { updates = 0; }
  /// Every cell whose centre satisfies `lethal(centre)` becomes lethal.
  template <typename Fn>
  void make_lethal(Fn&& lethal) {
    for (int iy = 0; iy < geometry.height; ++iy) {
      for (int ix = 0; ix < geometry.width; ++ix) {
        if (lethal(geometry.cell_center(ix, iy))) cost(iy, ix) = offroad::kLethalCost;
      }
    }
  }
};

using TestPipeline = offroad::Pipeline<FakeMapper>;
const std::vector<Eigen::Vector3f> kNoPoints;

void start_at(TestPipeline& p, double x, double y, double yaw) {
  offroad::PlanarModel::State x0;
  x0 << x, y, yaw, 0.0, 0.0;
  p.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
}

void expect_stop(const offroad::PipelineCommand& cmd, PipelineStatus status) {
  EXPECT_EQ(cmd.status, status) << offroad::to_string(cmd.status);
  EXPECT_EQ(cmd.speed_mps, 0.0);
  EXPECT_EQ(cmd.yaw_rate_radps, 0.0);
}

TEST(PipelineBadGoal, NonFiniteGoalIsRejectedWithTheFieldAndThePreviousGoalKept) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({10.0, 0.0});
  p.add_scan(0.0, kNoPoints);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& bad :
       {Eigen::Vector2d(nan, 0.0), Eigen::Vector2d(0.0, inf), Eigen::Vector2d(-inf, nan)}) {
    try {
      p.set_goal(bad);
      ADD_FAILURE() << "no throw";
    } catch (const offroad::InvalidParameter& e) {
      EXPECT_EQ(e.parameter(), "goal_xy");
    }
  }
  ASSERT_TRUE(p.goal().has_value());
  EXPECT_EQ(*p.goal(), Eigen::Vector2d(10.0, 0.0));
  const auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kDriving);
  EXPECT_GT(cmd.speed_mps, 0.0);
}

TEST(PipelineBadGoal, AGoalABillionMetresAwayIsProjectedOntoTheMap) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({1e9, -1e9});
  p.add_scan(0.0, kNoPoints);
  const auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kDriving);
  ASSERT_TRUE(p.path().valid);
  EXPECT_TRUE(p.path().result.goal_projected);
  EXPECT_EQ(p.path().result.end_cell, Eigen::Vector2i(p.mapper().geometry.width - 1, 0));  // the corner towards it
  EXPECT_TRUE(std::isfinite(cmd.speed_mps) && std::isfinite(cmd.yaw_rate_radps));
  EXPECT_LT(cmd.yaw_rate_radps, 0.0);  // turning right, towards -45 degrees
}

TEST(PipelineBlocked, EveryPathBlockedGivesStoppedAndAZeroCommand) {
  // The goal sits inside a sealed lethal ring; without the closest-cell fallback A* has no path.
  PipelineParams params;
  params.astar.fallback_to_closest = false;
  TestPipeline p(params);
  start_at(p, 0.0, 0.0, 0.0);
  p.mapper().make_lethal([](const Eigen::Vector2d& c) {
    const double r = (c - Eigen::Vector2d(12.0, 0.0)).norm();
    return r > 2.0 && r < 3.0;
  });
  p.set_goal({12.0, 0.0});
  p.add_scan(0.0, kNoPoints);
  expect_stop(p.step(0.0), PipelineStatus::kStopped);
  EXPECT_FALSE(p.path().valid);
  EXPECT_EQ(p.path().result.status, offroad::AStarStatus::kNoPath);
  // Later cycles keep stopping (and keep re-planning at the A* rate), never a NaN or a motion.
  for (int k = 1; k <= 30; ++k) expect_stop(p.step(k / 30.0), PipelineStatus::kStopped);
  EXPECT_GE(p.telemetry().counters.plans, 5u);
}

TEST(PipelineBlocked, StartInsideALethalCellEscapesOrStopsClearly) {
  // The vehicle stands in a lethal blob (e.g. its own inflated obstacle after a pose correction).
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.mapper().make_lethal([](const Eigen::Vector2d& c) { return c.norm() < 0.5; });
  p.set_goal({10.0, 0.0});
  p.add_scan(0.0, kNoPoints);
  const auto cmd = p.step(0.0);
  // A* escapes to the nearest free cell and plans from there ...
  ASSERT_TRUE(p.path().valid);
  EXPECT_TRUE(p.path().result.start_escaped);
  EXPECT_EQ(p.path().result.status, offroad::AStarStatus::kReached);
  // ... but every trajectory starts in the lethal cell: the sampler says stop, the command is zero.
  expect_stop(cmd, PipelineStatus::kStopped);

  // With the escape disabled A* reports an invalid start: stopped, zero command, no path.
  PipelineParams params;
  params.astar.max_start_escape_m = 0.0;
  TestPipeline q(params);
  start_at(q, 0.0, 0.0, 0.0);
  q.mapper().make_lethal([](const Eigen::Vector2d& c) { return c.norm() < 0.5; });
  q.set_goal({10.0, 0.0});
  q.add_scan(0.0, kNoPoints);
  expect_stop(q.step(0.0), PipelineStatus::kStopped);
  EXPECT_FALSE(q.path().valid);
  EXPECT_EQ(q.path().result.status, offroad::AStarStatus::kInvalidStart);
}

TEST(PipelineBadTime, NonFiniteTimesAreSkippedWithAZeroCommand) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({10.0, 0.0});
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(p.add_scan(nan, kNoPoints));
  EXPECT_EQ(p.telemetry().counters.scans_skipped, 1u);
  EXPECT_EQ(p.mapper().updates, 0);
  p.add_scan(0.0, kNoPoints);
  expect_stop(p.step(nan), PipelineStatus::kWaitingForMap);
  expect_stop(p.step(std::numeric_limits<double>::infinity()), PipelineStatus::kWaitingForMap);
  EXPECT_EQ(p.step(0.0).status, PipelineStatus::kDriving);  // and a good time works again
}

/// Ground points (sensor frame, the Warthog's lidar at 1.08 m) with bad ones every 100th point.
std::vector<Eigen::Vector3f> big_scan(std::uint64_t seed, std::size_t n, std::size_t& bad) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> xy(-20.0f, 20.0f), dz(-0.02f, 0.02f);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const Eigen::Vector3f bad_points[] = {
      {nan, 0.0f, 0.0f}, {0.0f, inf, 0.0f}, {0.0f, 0.0f, 0.0f}, {1e6f, 1.0f, -1.0f}, {1.0f, -2e6f, -1.0f}};
  std::vector<Eigen::Vector3f> pts(n);
  bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (i % 100 == 0) {
      pts[i] = bad_points[(i / 100) % 5];
      ++bad;
    } else {
      pts[i] = Eigen::Vector3f(xy(rng), xy(rng), -1.08f + dz(rng));
    }
  }
  return pts;
}

TEST(PipelineBigScan, TwoMillionPointsWithBadOnesMapWithoutAllocatingAndTheCycleGoesOn) {
  constexpr std::uint64_t seed = 2024;
  OFFROAD_PRINT_SEED(seed);
  std::size_t bad = 0;
  const std::vector<Eigen::Vector3f> scan = big_scan(seed, 2000000, bad);
  offroad::WarthogVlp32cPipeline p;
  offroad::PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.0, 0.0, 0.0;
  p.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  p.set_goal({30.0, 0.0});
  // Warm-up: first scan and step (buffers sized on first use).
  ASSERT_TRUE(p.add_scan(0.0, scan));
  p.step(0.0);
  const long before = offroad::test::allocations();
  double worst_ms = 0.0;
  for (int k = 1; k <= 3; ++k) {
    const double t = 0.1 * k;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(p.add_scan(t, scan));
    worst_ms =
        std::max(worst_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    const auto& s = p.mapper().stats();
    EXPECT_EQ(s.scan.points_in, scan.size());
    EXPECT_EQ(s.scan.points_invalid, bad);  // every bad point counted, nothing else
    const auto cmd = p.step(t);
    EXPECT_TRUE(std::isfinite(cmd.speed_mps) && std::isfinite(cmd.yaw_rate_radps));
    EXPECT_EQ(cmd.status, PipelineStatus::kDriving) << offroad::to_string(cmd.status);
  }
  EXPECT_EQ(offroad::test::allocations() - before, 0);
  // Reported, not asserted (docs/robustness.md quotes it): the mapping deadline is 100 ms.
  std::printf("2M-point scan through WarthogVlp32cPipeline::add_scan: worst of 3 = %.1f ms\n", worst_ms);
  ::testing::Test::RecordProperty("two_million_point_scan_ms", std::to_string(worst_ms));
}

TEST(PipelineBigJump, InTheWorldFrameAPoseJumpLongerThanTheMapClearsTheWholeMap) {
  // The mapper sees the jump only when it maps in the world frame (in the default odometry frame
  // the jump moves the goal instead: the next test).
  offroad::WarthogVlp32cPipelineParams params = offroad::warthog_vlp32c_pipeline_params();
  params.pipeline.map_frame = offroad::PipelineMapFrame::kWorld;
  offroad::WarthogVlp32cPipeline p(params);
  offroad::PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.0, 0.0, 0.0;
  p.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  std::size_t bad = 0;
  const auto scan = big_scan(3, 50000, bad);
  ASSERT_TRUE(p.add_scan(0.0, scan));
  EXPECT_GT((p.mapper().fused().certainty.array() > 0.0f).count(), 10000);
  const auto observed_before = (p.mapper().fused().certainty.array() > 0.0f).count();
  // The estimate jumps 1 km (a re-initialisation after a GPS outage). A scan without points
  // changes nothing (TerrainMapper's no-data rule): the map stays where it was.
  x0 << 1000.0, -500.0, 0.0, 0.0, 0.0;
  p.fusion().reset(1.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  ASSERT_TRUE(p.add_scan(1.0, std::vector<Eigen::Vector3f>{}));
  EXPECT_EQ((p.mapper().fused().certainty.array() > 0.0f).count(), observed_before);
  EXPECT_EQ(p.telemetry().counters.scans_without_data, 1u);
  // The next scan with data recentres the map 1 km away and nothing of the first map is left:
  // the cells observed, and their heights, are those of a pipeline that only ever saw this scan
  // at the new pose. (Certainty differs: the first scan is still one of the n held.)
  ASSERT_TRUE(p.add_scan(2.0, scan));
  offroad::WarthogVlp32cPipeline fresh(params);
  fresh.fusion().reset(2.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  ASSERT_TRUE(fresh.add_scan(2.0, scan));
  const auto& a = p.mapper().fused();
  const auto& b = fresh.mapper().fused();
  EXPECT_EQ(a.geometry.origin_gx, b.geometry.origin_gx);
  EXPECT_EQ(a.geometry.origin_gy, b.geometry.origin_gy);
  EXPECT_TRUE(((a.certainty > 0.0f) == (b.certainty > 0.0f)).all());
  EXPECT_EQ((a.certainty > 0.0f).count(), (b.certainty > 0.0f).count());
  EXPECT_GT((a.certainty > 0.0f).count(), 10000);
  EXPECT_TRUE((a.max_height_m.isNaN() == b.max_height_m.isNaN()).all());
  const auto observed = b.certainty > 0.0f;
  EXPECT_LT(observed.select((a.max_height_m - b.max_height_m).abs(), 0.0f).maxCoeff(), 1e-5f);
  EXPECT_LT(observed.select((a.min_height_m - b.min_height_m).abs(), 0.0f).maxCoeff(), 1e-5f);
  EXPECT_LT(observed.select((a.obstacle - b.obstacle).abs(), 0.0f).maxCoeff(), 1e-6f);
  // The map now sits around the sensor, 0.3 m ahead of the base.
  EXPECT_NEAR(a.geometry.cell_center(256, 256).x(), 1000.3, 0.2);
  EXPECT_NEAR(a.geometry.cell_center(256, 256).y(), -500.0, 0.2);
}

TEST(PipelineBigJump, InTheOdometryFrameAPoseJumpKeepsTheMapAndMovesTheGoal) {
  // The estimate jumps 1 km (a re-initialisation after a GPS outage) while the vehicle stands:
  // the map around it is still right, so it stays; the world goal moves by the jump instead.
  offroad::WarthogVlp32cPipeline p;  // map_frame = kOdometry
  offroad::PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.0, 0.0, 0.0;
  p.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  p.set_goal({10.0, 0.0});
  std::size_t bad = 0;
  const auto scan = big_scan(3, 50000, bad);
  ASSERT_TRUE(p.add_scan(0.0, scan));
  p.step(0.0);
  const auto origin_gx = p.mapper().fused().geometry.origin_gx;
  const auto origin_gy = p.mapper().fused().geometry.origin_gy;
  const auto observed_before = (p.mapper().fused().certainty.array() > 0.0f).count();
  ASSERT_GT(observed_before, 10000);
  x0 << 1000.0, -500.0, 0.0, 0.0, 0.0;
  p.fusion().reset(1.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  ASSERT_TRUE(p.add_scan(1.0, scan));
  const auto cmd = p.step(1.0);
  EXPECT_TRUE(std::isfinite(cmd.speed_mps) && std::isfinite(cmd.yaw_rate_radps));
  EXPECT_EQ(p.mapper().fused().geometry.origin_gx, origin_gx);
  EXPECT_EQ(p.mapper().fused().geometry.origin_gy, origin_gy);
  EXPECT_GE((p.mapper().fused().certainty.array() > 0.0f).count(), observed_before);
  EXPECT_NEAR(p.telemetry().pose.x, 0.0, 1e-9);
  EXPECT_NEAR(p.telemetry().pose.y, 0.0, 1e-9);
  EXPECT_NEAR(p.telemetry().world_from_local.x, 1000.0, 1e-9);
  EXPECT_NEAR(p.telemetry().world_from_local.y, -500.0, 1e-9);
  EXPECT_NEAR((p.telemetry().local_goal - Eigen::Vector2d(-990.0, 500.0)).norm(), 0.0, 1e-9);
  // A* projects the far goal onto the map (bad-input row "goal at 1e9 m").
  ASSERT_TRUE(p.path().valid);
  EXPECT_TRUE(p.path().result.goal_projected);
}

TEST(PipelineEmptyScan, AFirstScanWithoutDataIsNoMap) {
  offroad::WarthogVlp32cPipeline p;
  offroad::PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.0, 0.0, 0.0;
  p.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  p.set_goal({10.0, 0.0});
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<Eigen::Vector3f> rejected(1000, Eigen::Vector3f(nan, 1.0f, 0.0f));
  ASSERT_TRUE(p.add_scan(0.0, std::vector<Eigen::Vector3f>{}));
  ASSERT_TRUE(p.add_scan(0.1, rejected));
  EXPECT_EQ(p.telemetry().counters.scans_without_data, 2u);
  // No map was made, so the pipeline neither plans nor drives on the blank map it was built with.
  const auto cmd = p.step(0.15);
  EXPECT_EQ(cmd.status, offroad::PipelineStatus::kWaitingForMap);
  EXPECT_FALSE(cmd.planned);
}

}  // namespace
