// The Warthog/VLP-32C pipeline in threaded mode: the closed-loop `cones` drive arrives without a
// collision, and a lockstep run is reproducible bit for bit however the threads are scheduled.
#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "common/closed_loop.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/presets/warthog_vlp32c/threaded_pipeline.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad_test_data.hpp"

// ThreadSanitizer build (clang: __has_feature; GCC: __SANITIZE_THREAD__).
#if defined(__SANITIZE_THREAD__)
#define OFFROAD_UNDER_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define OFFROAD_UNDER_TSAN 1
#endif
#endif
#ifndef OFFROAD_UNDER_TSAN
#define OFFROAD_UNDER_TSAN 0
#endif

namespace {

[[maybe_unused]] offroad::examples::ClosedLoopOptions loop_options(std::uint64_t seed, double time_limit_s) {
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
  offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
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
  EXPECT_EQ(pipeline.telemetry().counters.samples_infeasible, 0u);
  // Lockstep: every scan mapped, every snapshot used, and A* ran on the mapping thread (the loop
  // may stop on arrival before it waits for the last scan's map).
  pipeline.wait_for_mapping();
  EXPECT_EQ(pipeline.stats().scans_dropped, 0u);
  EXPECT_EQ(pipeline.stats().snapshots_skipped, 0u);
  EXPECT_EQ(pipeline.telemetry().counters.scans_mapped, pipeline.stats().scans_submitted);
  EXPECT_GE(pipeline.telemetry().counters.plans, static_cast<std::uint64_t>(r.time_s * 5.0) - 1);
  EXPECT_FALSE(r.map_ms.empty());
#endif
}

TEST(ThreadedClosedLoop, LockstepRunIsReproducible) {
#if !defined(NDEBUG)
  GTEST_SKIP() << "closed-loop drive runs in optimised builds only";
#elif OFFROAD_UNDER_TSAN
  GTEST_SKIP() << "a determinism check, not a race check: ConesArrivesWithoutCollision runs the same threads under "
                  "ThreadSanitizer, and two more drives would double the CI step";
#else
  const std::uint64_t seed = 3;
  OFFROAD_PRINT_SEED(seed);
  offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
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

}  // namespace
