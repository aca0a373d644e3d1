// The whole Warthog/VLP-32C pipeline in closed loop on the simulator: the `cones` field test
// (seed 1) must arrive without touching a cone. Release only: in a Debug or sanitizer build the
// same drive takes minutes, so it is skipped there (NDEBUG tells them apart).
#include <gtest/gtest.h>

#include "common/closed_loop.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad_test_data.hpp"

namespace {

TEST(PipelineClosedLoop, ConesArrivesWithoutCollision) {
#ifndef NDEBUG
  GTEST_SKIP() << "closed-loop drive runs in Release builds only (minutes under Debug/ASan)";
#else
  const std::uint64_t seed = 1;
  OFFROAD_PRINT_SEED(seed);
  offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
  sp.seed = seed;
  const offroad::sim::Scenario scenario = offroad::sim::make_scenario("cones", sp);
  offroad::WarthogVlp32cPipeline pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
  offroad::examples::ClosedLoopOptions options;
  options.vehicle.seed = seed;
  options.lidar.seed = seed + 1000;
  options.time_limit_s = 40.0;
  const auto r = offroad::examples::run_closed_loop(scenario, pipeline, options, [](auto&&...) {});
  EXPECT_TRUE(r.arrived);
  EXPECT_EQ(r.collisions, 0);
  EXPECT_GT(r.min_clearance_m, 0.0);
  // Arrival is judged on the estimate; the truth must agree within the tolerance plus the EKF error.
  EXPECT_LT(r.final_goal_distance_m, pipeline.params().goal_tolerance_m + 1.0);
  // 40 m at 3 m/s: no dithering on the way.
  EXPECT_LT(r.time_s, 25.0);
  EXPECT_LT(r.path_m, 50.0);
  // The planner drove on the estimate, and the estimate stayed close to the truth.
  EXPECT_LT(r.max_position_error_m, 1.0);
  EXPECT_EQ(pipeline.telemetry().counters.samples_infeasible, 0u);
#endif
}

}  // namespace
