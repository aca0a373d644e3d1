// ThreadedPipeline<Mapper> on hand-made cost maps: the mapping really runs on its own thread and
// step() never waits for it; every snapshot is consistent (its path was planned on its own map or
// an earlier one it names, never a torn copy); sequence numbers only grow; the lockstep mode gives
// the same commands as the synchronous Pipeline; goal changes, clear(), shutdown and mapper
// exceptions; a stress run of many fast scans. Run under ThreadSanitizer by .ci/run.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "offroad/compose/pipeline.hpp"
#include "offroad/compose/threaded_pipeline.hpp"
#include "offroad/compose/triple_buffer.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::GridArray;
using offroad::GridGeometry;
using offroad::PipelineParams;
using offroad::PipelineSnapshot;
using offroad::PipelineStatus;
using offroad::SnapshotPolicy;
using offroad::ThreadedPipeline;

/// 100 x 100 cells of 0.2 m centred on (0, 0). Update k (1, 2, ...) writes a map that names k: every
/// free cell costs stamp(k), and a lethal wall at x = 5 m has one gap whose row depends on k, so
/// the only path to a goal behind the wall passes the gap of the map it was planned on.
struct StampMapper {
  static constexpr int kSize = 100;
  static constexpr int kWallColumn = 75;  // x = 5.1 m
  static float stamp(std::uint64_t k) { return 1.0f + 0.001f * static_cast<float>(k % 1000); }
  static int gap_row(std::uint64_t k) { return 10 + static_cast<int>((k * 37) % 80); }

  GridGeometry geometry = GridGeometry::centred_on(0.0, 0.0, kSize, 0.2);
  GridArray<float> cost = GridArray<float>::Constant(kSize, kSize, 1.0f);
  std::uint64_t updates = 0;
  std::uint64_t clears = 0;
  std::size_t last_points = 0;
  std::thread::id thread;
  /// Extra work per update (spin), to give the other thread something to overlap with.
  std::chrono::microseconds work{0};
  /// When set, update() waits until it is cleared (the test holds the mapper mid-update).
  std::shared_ptr<std::atomic<bool>> hold;
  bool throw_on_update = false;

  template <typename Points>
  void update(const Points& points, const Eigen::Isometry3f& /*sensor_to_world*/) {
    thread = std::this_thread::get_id();
    if (throw_on_update) throw std::runtime_error("mapper failed");
    while (hold && hold->load()) std::this_thread::sleep_for(std::chrono::microseconds(200));
    const auto until = std::chrono::steady_clock::now() + work;
    while (std::chrono::steady_clock::now() < until) {
    }
    ++updates;
    last_points = static_cast<std::size_t>(points.size());
    write(updates);
  }
  void write(std::uint64_t k) {
    cost.setConstant(stamp(k));
    const int gap = gap_row(k);
    for (int iy = 0; iy < kSize; ++iy) {
      if (std::abs(iy - gap) > 1) cost(iy, kWallColumn) = offroad::kLethalCost;
    }
  }
  offroad::CostView cost_view() const { return offroad::CostView(cost.data(), cost.cols(), geometry); }
  void clear() {
    ++clears;
    cost.setConstant(1.0f);
  }
};

using TestPipeline = ThreadedPipeline<StampMapper>;
const std::vector<Eigen::Vector3f> kOnePoint{Eigen::Vector3f(1.0f, 2.0f, 3.0f)};

template <typename P>
void start_at(P& p, double x, double y, double yaw) {
  offroad::PlanarModel::State x0;
  x0 << x, y, yaw, 0.0, 0.0;
  p.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
}

PipelineParams params_without_hysteresis() {
  PipelineParams p;
  p.replan_hysteresis = 0.0;
  return p;
}

/// Everything a consumer may check about one snapshot of StampMapper maps; returns "" when it holds.
std::string inconsistency(const PipelineSnapshot& s) {
  if (!s.has_map) return "";
  const float stamp = StampMapper::stamp(s.map_sequence);
  const int gap = StampMapper::gap_row(s.map_sequence);
  for (int iy = 0; iy < s.costs.rows(); ++iy) {
    for (int ix = 0; ix < s.costs.cols(); ++ix) {
      const bool wall = ix == StampMapper::kWallColumn && std::abs(iy - gap) > 1;
      const float expected = wall ? offroad::kLethalCost : stamp;
      if (s.costs(iy, ix) != expected) return "torn cost map at cell " + std::to_string(ix) + "," + std::to_string(iy);
    }
  }
  if (s.path_map_sequence > s.map_sequence) return "path from a future map";
  if (s.planned && s.path_map_sequence != s.map_sequence) return "planned, but not on this map";
  if (!s.path.valid) return "";
  // The path crosses the wall column through the gap of the map it was planned on.
  const int path_gap = StampMapper::gap_row(s.path_map_sequence);
  bool crossed = false;
  for (const auto& q : s.path.result.points) {
    const Eigen::Vector2i c = s.geometry.cell_of(q.x(), q.y());
    if (c.x() != StampMapper::kWallColumn) continue;
    crossed = true;
    if (std::abs(c.y() - path_gap) > 1) return "path does not pass the gap of its map";
  }
  if (!crossed) return "path does not cross the wall";
  return "";
}

TEST(TripleBuffer, HandsOverTheNewestValueAndReportsDrops) {
  offroad::TripleBuffer<int> b([] { return 0; });
  EXPECT_FALSE(b.acquire());
  b.back() = 1;
  EXPECT_FALSE(b.publish());
  b.back() = 2;
  EXPECT_TRUE(b.publish());  // 1 was never taken
  EXPECT_TRUE(b.acquire());
  EXPECT_EQ(b.front(), 2);
  EXPECT_FALSE(b.acquire());
  EXPECT_EQ(b.front(), 2);
  b.back() = 3;
  EXPECT_FALSE(b.publish());
  EXPECT_TRUE(b.acquire());
  EXPECT_EQ(b.front(), 3);
}

TEST(TripleBuffer, TwoThreadsNeverShareASlot) {
  // Each value is an array filled with one number: a torn read shows two numbers.
  using Value = std::array<std::uint64_t, 256>;
  offroad::TripleBuffer<Value> b([] { return Value{}; });
  constexpr std::uint64_t kCount = 20000;
  std::thread producer([&] {
    for (std::uint64_t k = 1; k <= kCount; ++k) {
      b.back().fill(k);
      b.publish();
    }
  });
  std::uint64_t last = 0;
  std::uint64_t taken = 0;
  while (last < kCount) {
    if (!b.acquire()) continue;
    const Value& v = b.front();
    for (const std::uint64_t x : v) ASSERT_EQ(x, v[0]);
    ASSERT_GT(v[0], last);  // newest first, never an older one
    last = v[0];
    ++taken;
  }
  producer.join();
  EXPECT_GE(taken, 1u);
}

TEST(ThreadedPipeline, WaitsForGoalAndMapWithZeroCommand) {
  TestPipeline p;
  start_at(p, 0.0, 0.0, 0.0);
  auto cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kNoGoal);
  p.set_goal({9.0, 0.0});
  p.wait_for_mapping();  // a goal without a map: nothing to plan on, nothing published
  cmd = p.step(0.0);
  EXPECT_EQ(cmd.status, PipelineStatus::kWaitingForMap);
  EXPECT_EQ(cmd.speed_mps, 0.0);
  EXPECT_EQ(p.snapshot().sequence, 0u);
}

TEST(ThreadedPipeline, MapsOnItsOwnThreadAndPlansOnTheScanPose) {
  TestPipeline p(params_without_hysteresis());
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({9.0, 0.0});
  ASSERT_TRUE(p.add_scan(0.0, kOnePoint));
  p.wait_for_mapping();
  EXPECT_NE(p.mapper().thread, std::this_thread::get_id());
  EXPECT_NE(p.mapper().thread, std::thread::id());
  EXPECT_EQ(p.mapper().last_points, 1u);  // the points were copied and handed over
  const PipelineSnapshot& s = p.snapshot();
  EXPECT_EQ(s.sequence, 1u);
  EXPECT_EQ(s.map_sequence, 1u);
  EXPECT_TRUE(s.planned);
  ASSERT_TRUE(s.path.valid);
  EXPECT_EQ(inconsistency(s), "");
  EXPECT_LT((s.path.result.points.front() - Eigen::Vector2d(0.0, 0.0)).norm(), 0.2);
  const auto cmd = p.step(0.0);
  EXPECT_TRUE(cmd.planned);
  EXPECT_TRUE(cmd.sampled);
  EXPECT_EQ(cmd.status, PipelineStatus::kDriving);
  EXPECT_GT(cmd.speed_mps, 0.0);
  EXPECT_FALSE(p.step(1.0 / 30.0).planned);  // reported once
  EXPECT_EQ(p.telemetry().counters.scans_mapped, 1u);
  EXPECT_EQ(p.telemetry().counters.plans, 1u);
}

TEST(ThreadedPipeline, AGpsCorrectionMovesTheGoalNotTheMap) {
  // Straight along +x at 1 m/s (odometry only, a large initial position variance), a GPS fix
  // 0.5 m to the left at t = 1 s; lockstep (every scan mapped before the next step).
  TestPipeline p(params_without_hysteresis());
  offroad::PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.0, 1.0, 0.0;
  offroad::PlanarModel::Covariance p0 = offroad::PlanarModel::Covariance::Identity() * 1e-4;
  p0(0, 0) = p0(1, 1) = 1.0;
  p.fusion().reset(0.0, x0, p0);
  p.set_goal({9.0, 0.0});
  for (int k = 0; k <= 45; ++k) {
    const double t = k / 30.0;
    p.fusion().add_odometry(t, 1.0, 0.0, Eigen::Matrix2d::Identity() * 1e-6);
    if (k == 30) p.fusion().add_gps(t, Eigen::Vector2d(1.0, 0.5), Eigen::Matrix2d::Identity() * 1e-4);
    if (p.add_scan(t, kOnePoint)) p.wait_for_mapping();
    p.step(t);
  }
  const double jump = p.telemetry().world_pose.y;
  ASSERT_GT(jump, 0.45);
  // The scan was placed, and A* started, on the line y = 0 of the map's frame ...
  const PipelineSnapshot& s = p.snapshot();
  EXPECT_DOUBLE_EQ(s.scan_time_s, 1.5);
  EXPECT_NEAR(s.scan_pose.x, 1.5, 1e-6);
  EXPECT_NEAR(s.scan_pose.y, 0.0, 1e-6);
  EXPECT_NEAR(p.telemetry().pose.y, 0.0, 1e-6);
  // ... towards the world goal moved by the scan's world_from_local.
  // (world_from_local also turns by the yaw the fix corrected through its correlation with y, a
  // few 1e-5 rad, so its y is the jump to within that times x = 1.5 m.)
  EXPECT_NEAR(s.scan_world_from_local.y, jump, 1e-3);
  EXPECT_NEAR(p.telemetry().world_from_local.y, jump, 1e-3);
  EXPECT_NEAR(p.telemetry().local_goal.y(), -jump, 0.02);
  ASSERT_TRUE(s.path.valid);
  EXPECT_LT((s.path.result.points.back() - p.telemetry().local_goal).norm(), 0.2);  // the goal's cell centre
}

TEST(ThreadedPipeline, StepNeverWaitsForTheMapper) {
  StampMapper m;
  m.hold = std::make_shared<std::atomic<bool>>(false);
  auto hold = m.hold;
  TestPipeline p(params_without_hysteresis(), m);
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({9.0, 0.0});
  p.add_scan(0.0, kOnePoint);
  p.wait_for_mapping();
  ASSERT_EQ(p.snapshot().sequence, 1u);
  hold->store(true);  // the next update blocks until released
  ASSERT_TRUE(p.add_scan(0.1, kOnePoint));
  // Were step() to wait for the mapping thread, this loop would never end (ctest's timeout).
  for (int k = 0; k < 20; ++k) {
    const auto cmd = p.step(0.1 + k / 30.0);
    EXPECT_EQ(cmd.status, PipelineStatus::kDriving);
    EXPECT_EQ(p.snapshot().sequence, 1u);  // still the first map: the second is held
  }
  hold->store(false);
  p.wait_for_mapping();
  EXPECT_EQ(p.snapshot().sequence, 2u);
  EXPECT_EQ(p.snapshot().map_sequence, 2u);
  EXPECT_EQ(inconsistency(p.snapshot()), "");
}

TEST(ThreadedPipeline, PlansAtTheAStarRateOnTheScanClock) {
  PipelineParams params;  // 10 / 5 / 30 / 30 Hz
  StampMapper m;
  TestPipeline p(params, m);
  start_at(p, 0.0, 0.0, 0.0);
  p.set_snapshot_policy(SnapshotPolicy::kOnWait);
  // The goal lies in front of the wall: the moving gap never touches the path, so only the clock
  // triggers A*.
  p.set_goal({4.0, 0.0});
  int plans = 0, samples = 0;
  for (int k = 0; k < 90; ++k) {
    const double t = k / 30.0;
    if (k % 3 == 0) {
      ASSERT_TRUE(p.add_scan(t, kOnePoint));
    } else if (k % 3 == 1) {
      EXPECT_FALSE(p.add_scan(t, kOnePoint));  // too soon
    }
    p.wait_for_mapping();
    const auto cmd = p.step(t);
    plans += cmd.planned ? 1 : 0;
    samples += cmd.sampled ? 1 : 0;
    EXPECT_EQ(cmd.status, PipelineStatus::kDriving) << "t=" << t;
  }
  EXPECT_EQ(p.telemetry().counters.scans_mapped, 30u);
  EXPECT_EQ(p.telemetry().counters.scans_skipped, 30u);
  EXPECT_EQ(plans, 15);  // 5 Hz over 3 s
  EXPECT_EQ(p.telemetry().counters.plans, 15u);
  EXPECT_EQ(samples, 90);
  EXPECT_EQ(p.stats().scans_dropped, 0u);
  EXPECT_EQ(p.stats().snapshots_skipped, 0u);
}

TEST(ThreadedPipeline, LockstepGivesTheSynchronousPipelinesCommands) {
  // Same inputs to Pipeline and to ThreadedPipeline in lockstep (wait after each scan): the map,
  // the pose of every plan and the plan times agree, so every command must be bit-identical.
  // The map changes with each scan (the gap moves), which exercises on-demand re-planning too.
  const PipelineParams params;
  offroad::Pipeline<StampMapper> sync(params);
  TestPipeline threaded(params);
  threaded.set_snapshot_policy(SnapshotPolicy::kOnWait);
  start_at(sync, -3.0, 0.5, 0.1);
  start_at(threaded, -3.0, 0.5, 0.1);
  sync.set_goal({9.0, -1.0});
  threaded.set_goal({9.0, -1.0});
  const Eigen::Matrix2d odo = Eigen::Matrix2d::Identity() * 0.01;
  int compared = 0, driving = 0;
  // 3 s of steps in optimised builds, 1.2 s in Debug / sanitizer builds (iLQR is slow there).
#ifdef NDEBUG
  constexpr int kSteps = 90;
#else
  constexpr int kSteps = 36;
#endif
  for (int k = 0; k < kSteps; ++k) {
    const double t = k / 30.0;
    if (k > 0) {
      // The same odometry to both filters: the estimate moves ahead at 1 m/s.
      sync.fusion().add_odometry(t, 1.0, 0.05, odo);
      threaded.fusion().add_odometry(t, 1.0, 0.05, odo);
    }
    if (k % 3 == 0) {
      ASSERT_TRUE(sync.add_scan(t, kOnePoint));
      ASSERT_TRUE(threaded.add_scan(t, kOnePoint));
      threaded.wait_for_mapping();
    }
    const auto a = sync.step(t);
    const auto b = threaded.step(t);
    ASSERT_EQ(a.status, b.status) << "t=" << t;
    ASSERT_EQ(a.planned, b.planned) << "t=" << t;
    ASSERT_EQ(a.sampled, b.sampled) << "t=" << t;
    ASSERT_EQ(a.speed_mps, b.speed_mps) << "t=" << t;
    ASSERT_EQ(a.yaw_rate_radps, b.yaw_rate_radps) << "t=" << t;
    ++compared;
    driving += a.status == PipelineStatus::kDriving ? 1 : 0;
  }
  EXPECT_EQ(compared, kSteps);
  EXPECT_GT(driving, kSteps * 5 / 6);
  EXPECT_EQ(sync.telemetry().counters.plans, threaded.telemetry().counters.plans);
  EXPECT_EQ(sync.telemetry().counters.replans_on_demand, threaded.telemetry().counters.replans_on_demand);
  EXPECT_GT(threaded.telemetry().counters.replans_on_demand, 5u);  // the moving gap invalidates the path
  EXPECT_EQ(sync.path().result.points, threaded.path().result.points);
}

TEST(ThreadedPipeline, NewGoalIsPlannedOnTheCurrentMapWithoutANewScan) {
  TestPipeline p(params_without_hysteresis());
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({9.0, 0.0});
  p.add_scan(0.0, kOnePoint);
  p.wait_for_mapping();
  ASSERT_EQ(p.step(0.0).status, PipelineStatus::kDriving);
  p.set_snapshot_policy(SnapshotPolicy::kOnWait);
  p.set_goal({3.0, 4.0});
  // Until the mapping thread has planned for the new goal, the old path is not followed.
  EXPECT_EQ(p.step(0.05).status, PipelineStatus::kWaitingForMap);
  p.wait_for_mapping();
  EXPECT_EQ(p.snapshot().map_sequence, 1u);  // no new scan
  EXPECT_TRUE(p.snapshot().planned);
  ASSERT_TRUE(p.path().valid);
  EXPECT_LT((p.path().result.points.back() - Eigen::Vector2d(3.0, 4.0)).norm(), 0.3);
  EXPECT_LT((p.telemetry().first_path.back() - Eigen::Vector2d(3.0, 4.0)).norm(), 0.3);  // first path of the new goal
  EXPECT_EQ(p.step(0.1).status, PipelineStatus::kDriving);
}

TEST(ThreadedPipeline, ClearStopsAtOnceAndDiscardsOlderScans) {
  TestPipeline p(params_without_hysteresis());
  start_at(p, 0.0, 0.0, 0.0);
  p.set_snapshot_policy(SnapshotPolicy::kOnWait);
  p.set_goal({9.0, 0.0});
  p.add_scan(0.0, kOnePoint);
  p.wait_for_mapping();
  ASSERT_EQ(p.step(0.0).status, PipelineStatus::kDriving);
  p.add_scan(0.1, kOnePoint);
  p.clear();
  EXPECT_EQ(p.step(0.1).status, PipelineStatus::kWaitingForMap);  // the old map is no longer used
  p.wait_for_mapping();
  EXPECT_EQ(p.mapper().clears, 1u);
  EXPECT_FALSE(p.snapshot().has_map);
  EXPECT_EQ(p.step(0.15).status, PipelineStatus::kWaitingForMap);
  p.add_scan(0.2, kOnePoint);
  p.wait_for_mapping();
  EXPECT_TRUE(p.snapshot().has_map);
  EXPECT_TRUE(p.snapshot().planned);
  EXPECT_EQ(p.step(0.2).status, PipelineStatus::kDriving);
  EXPECT_EQ(inconsistency(p.snapshot()), "");
}

TEST(ThreadedPipeline, MapperExceptionReachesTheCaller) {
  StampMapper m;
  m.throw_on_update = true;
  TestPipeline p(PipelineParams(), m);
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({9.0, 0.0});
  p.add_scan(0.0, kOnePoint);
  EXPECT_THROW(p.wait_for_mapping(), std::runtime_error);
  EXPECT_THROW(p.add_scan(0.1, kOnePoint), std::runtime_error);
  EXPECT_EQ(p.step(0.1).status, PipelineStatus::kWaitingForMap);  // step() itself never throws
}

TEST(ThreadedPipeline, ShutsDownCleanlyInEveryState) {
  { TestPipeline idle; }  // constructed and destroyed at once
  {
    StampMapper m;
    m.work = std::chrono::milliseconds(30);
    TestPipeline busy(PipelineParams(), m);
    start_at(busy, 0.0, 0.0, 0.0);
    busy.set_goal({9.0, 0.0});
    busy.add_scan(0.0, kOnePoint);
    busy.add_scan(0.1, kOnePoint);  // pending while the first is mapped
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }  // destroyed mid-update: the destructor joins after that update
  SUCCEED();
}

TEST(ThreadedPipeline, StressManyFastScansEverySnapshotConsistent) {
  const std::uint64_t seed = 9;
  OFFROAD_PRINT_SEED(seed);
  PipelineParams params = params_without_hysteresis();
  params.mapping_rate_hz = 1000.0;  // every scan accepted
  params.astar_rate_hz = 500.0;
  // The hand-over is under test, not the controller: pure pursuit keeps the thousands of steps
  // cheap in Debug and sanitizer builds (iLQR at every step would take minutes there).
  params.controller = offroad::PipelineController::kPurePursuit;
  StampMapper m;
  m.work = std::chrono::microseconds(50);
  TestPipeline p(params, m);
  start_at(p, 0.0, 0.0, 0.0);
  p.set_goal({9.0, 0.0});
  constexpr int kScans = 3000;
  std::uint64_t last_sequence = 0, last_map = 0, new_snapshots = 0;
  std::uint64_t rng = seed;
  for (int k = 0; k < kScans; ++k) {
    const double t = k * 0.001;
    ASSERT_TRUE(p.add_scan(t, kOnePoint));
    rng = rng * 6364136223846793005ULL + 1442695040888963407ULL;
    const int steps = static_cast<int>((rng >> 33) % 3);  // 0-2 control steps per scan, bursts of scans
    // Scans 0-150 us apart against 50 us of mapping each: sometimes the mapping thread keeps up,
    // sometimes a scan is replaced before it is taken.
    const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds((rng >> 40) % 150);
    while (std::chrono::steady_clock::now() < until) {
    }
    for (int j = 0; j < steps; ++j) {
      p.step(t);
      const PipelineSnapshot& s = p.snapshot();
      ASSERT_GE(s.sequence, last_sequence);
      ASSERT_GE(s.map_sequence, last_map);
      if (s.sequence != last_sequence) {
        ++new_snapshots;
        ASSERT_EQ(inconsistency(s), "") << "snapshot " << s.sequence;
      }
      last_sequence = s.sequence;
      last_map = s.map_sequence;
    }
  }
  p.wait_for_mapping();
  const auto& st = p.stats();
  EXPECT_EQ(st.scans_submitted, static_cast<std::uint64_t>(kScans));
  // Every scan was either mapped or replaced by a newer one before the mapping thread took it.
  EXPECT_EQ(p.telemetry().counters.scans_mapped + st.scans_dropped, st.scans_submitted);
  EXPECT_EQ(p.mapper().updates, p.telemetry().counters.scans_mapped);
  EXPECT_EQ(p.snapshot().map_sequence, p.telemetry().counters.scans_mapped);
  EXPECT_EQ(inconsistency(p.snapshot()), "");
  // The invariants above are the test; these only check that the two threads interleaved at all
  // (a loaded Debug + ASan run here: ~300 mapped, ~250 snapshots taken; Release: ~1000 / ~750).
  EXPECT_GT(new_snapshots, 20u);
  EXPECT_GT(p.telemetry().counters.scans_mapped, 20u);
  std::printf("stress: %llu scans, %llu mapped, %llu dropped, %llu snapshots published, %llu taken, %llu skipped\n",
              static_cast<unsigned long long>(st.scans_submitted),
              static_cast<unsigned long long>(p.telemetry().counters.scans_mapped),
              static_cast<unsigned long long>(st.scans_dropped), static_cast<unsigned long long>(p.snapshot().sequence),
              static_cast<unsigned long long>(st.snapshots_taken),
              static_cast<unsigned long long>(st.snapshots_skipped));
}

}  // namespace
