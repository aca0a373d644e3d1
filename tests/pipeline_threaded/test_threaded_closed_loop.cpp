// The Warthog/VLP-32C pipeline in threaded mode: the closed-loop `cones` drive arrives without a
// collision, a lockstep run is reproducible bit for bit however the threads are scheduled, and a
// cycle allocates nothing on either thread after warm-up (global operator new counted across all
// threads: this TU replaces it for the whole executable).
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "common/closed_loop.hpp"
#include "offroad/hardware/warthog_vlp32c_threaded_pipeline.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"
#include "offroad_alloc_counter.hpp"
#include "offroad_test_data.hpp"

namespace {

offroad::examples::ClosedLoopOptions loop_options(std::uint64_t seed, double time_limit_s) {
  offroad::examples::ClosedLoopOptions options;
  options.vehicle.seed = seed;
  options.lidar.seed = seed + 1000;
  options.time_limit_s = time_limit_s;
  return options;
}

TEST(ThreadedClosedLoop, ConesArrivesWithoutCollision) {
#ifndef NDEBUG
  GTEST_SKIP() << "closed-loop drive runs in optimised builds only (minutes under Debug/ASan)";
#else
  const std::uint64_t seed = 1;
  OFFROAD_PRINT_SEED(seed);
  offroad::sim::ScenarioParams sp;
  sp.seed = seed;
  const offroad::sim::Scenario scenario = offroad::sim::make_scenario("cones", sp);
  offroad::WarthogVlp32cThreadedPipeline pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
  const auto r = offroad::examples::run_closed_loop(scenario, pipeline, loop_options(seed, 40.0), [](auto&&...) {});
  EXPECT_TRUE(r.arrived);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(r.min_clearance_m, 0.0);
  EXPECT_LT(r.final_goal_distance_m, pipeline.params().goal_tolerance_m + 1.0);
  EXPECT_LT(r.time_s, 25.0);
  EXPECT_LT(r.path_m, 50.0);
  EXPECT_LT(r.max_position_error_m, 1.0);
  EXPECT_EQ(pipeline.counters().samples_infeasible, 0u);
  // Lockstep: every scan mapped, every snapshot used, and A* ran on the mapping thread.
  EXPECT_EQ(pipeline.stats().scans_dropped, 0u);
  EXPECT_EQ(pipeline.stats().snapshots_skipped, 0u);
  EXPECT_EQ(pipeline.counters().scans_mapped, pipeline.stats().scans_submitted);
  EXPECT_GE(pipeline.counters().plans, static_cast<std::uint64_t>(r.time_s * 5.0) - 1);
  EXPECT_FALSE(r.map_ms.empty());
#endif
}

TEST(ThreadedClosedLoop, LockstepRunIsReproducible) {
#ifndef NDEBUG
  GTEST_SKIP() << "closed-loop drive runs in optimised builds only";
#else
  const std::uint64_t seed = 3;
  OFFROAD_PRINT_SEED(seed);
  offroad::sim::ScenarioParams sp;
  sp.seed = seed;
  const offroad::sim::Scenario scenario = offroad::sim::make_scenario("forest", sp);
  std::vector<offroad::examples::ClosedLoopResult> runs;
  for (int run = 0; run < 2; ++run) {
    offroad::WarthogVlp32cThreadedPipeline pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
    runs.push_back(offroad::examples::run_closed_loop(scenario, pipeline, loop_options(seed, 6.0), [](auto&&...) {}));
  }
  ASSERT_GT(runs[0].driven.size(), 100u);
  EXPECT_GT(runs[0].path_m, 5.0);  // it drove
  ASSERT_EQ(runs[0].driven.size(), runs[1].driven.size());
  for (std::size_t i = 0; i < runs[0].driven.size(); ++i) {
    ASSERT_EQ(runs[0].driven[i], runs[1].driven[i]) << "control period " << i;
    ASSERT_EQ(runs[0].estimated[i], runs[1].estimated[i]) << "control period " << i;
  }
#endif
}

TEST(ThreadedPipelineAlloc, NoAllocationPerCycleOnEitherThreadAfterWarmUp) {
  // The real mapper on simulated scans, mapping concurrently with the control steps (kLatest: no
  // waiting), the EKF fed every period.
  offroad::sim::Scenario scenario = offroad::sim::make_scenario("cones", {});
  offroad::sim::VehicleSimulator vehicle(scenario.world, scenario.start);
  offroad::sim::LidarSimulator lidar;
  std::vector<std::vector<Eigen::Vector3f>> scans(4);
  for (auto& s : scans) lidar.scan(scenario.world, vehicle.world_from_sensor(), s);

  offroad::WarthogVlp32cThreadedPipeline pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
  offroad::PlanarModel::State x0;
  x0 << scenario.start.x, scenario.start.y, scenario.start.yaw, 0.0, 0.0;
  pipeline.fusion().reset(0.0, x0, offroad::PlanarModel::Covariance::Identity() * 0.01);
  pipeline.set_goal(scenario.goal_m);
  const Eigen::Matrix2d odo = Eigen::Matrix2d::Identity() * 0.01;
  const Eigen::Matrix2d gps = Eigen::Matrix2d::Identity() * 0.09;

  int k = 0;
  std::size_t driving = 0;
  const auto cycles = [&](int n) {
    for (int i = 0; i < n; ++i, ++k) {
      const double t = k / 30.0;
      pipeline.fusion().add_odometry(t, 0.0, 0.0, odo);
      pipeline.fusion().add_yaw_rate(t, 0.0, 1e-4);
      if (k % 6 == 0) pipeline.fusion().add_gps(t, Eigen::Vector2d(scenario.start.x, scenario.start.y), gps);
      if (k % 3 == 0) pipeline.add_scan(t, scans[static_cast<std::size_t>(k / 3) % scans.size()], vehicle.state().z_m);
      const offroad::PipelineCommand cmd = pipeline.step(t);
      driving += cmd.status == offroad::PipelineStatus::kDriving ? 1u : 0u;
      if (k % 9 == 8) pipeline.wait_for_mapping();  // and sometimes waiting, as the lockstep loop does
    }
  };
  cycles(60);  // warm-up: first scans, first plans, sampler speeds
  pipeline.wait_for_mapping();
  const long before = offroad::test::allocations();
  const std::uint64_t mapped_before = pipeline.counters().scans_mapped;
  cycles(60);
  pipeline.wait_for_mapping();
  const long after = offroad::test::allocations();
  EXPECT_EQ(after - before, 0) << "allocations in 60 cycles after warm-up";
  EXPECT_GE(pipeline.counters().scans_mapped - mapped_before, 5u);  // the mapping thread did work
  EXPECT_GT(pipeline.counters().plans, 2u);
  EXPECT_GT(driving, 60u);
}

}  // namespace
