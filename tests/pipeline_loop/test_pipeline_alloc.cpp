// The WHOLE pipeline allocates nothing per cycle after warm-up: WarthogVlp32cPipeline fed
// simulated VLP-32C scans and vehicle sensors in closed loop, through four worlds with one
// pipeline (cones: re-plans and on-demand A*; trap: an unreachable goal, A* on its budget; a small
// pen: boxed in, stopped; a bigger pen: slowed), counting heap allocations inside the pipeline's calls only
// (add_scan, step, set_goal and every EKF feed; the simulator may allocate). This file replaces
// the global operator new for the whole executable (tests/support/offroad_alloc_counter.hpp).
#include <gtest/gtest.h>

#include <cstdio>

#include "loop_scenarios.hpp"
#include "offroad_test_data.hpp"

#include "offroad_alloc_counter.hpp"

namespace {

using offroad::PipelineStatus;

TEST(PipelineLoopAlloc, CountingWorks) {
  const long before = offroad::test::allocations();
  void* p = ::operator new(64);  // a direct call: unlike a new-expression, it may not be elided
  ::operator delete(p);
  EXPECT_EQ(offroad::test::allocations() - before, 1);
}

TEST(PipelineLoopAlloc, WholePipelineAllocatesNothingPerCycleAfterWarmUp) {
#ifndef NDEBUG
  GTEST_SKIP() << "closed-loop drive runs in Release builds only (minutes under Debug/ASan)";
#else
  const std::uint64_t seed = 7;
  OFFROAD_PRINT_SEED(seed);
  offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
  sp.seed = seed;
  const offroad::sim::Scenario cones = offroad::sim::make_scenario("cones", sp);
  const offroad::sim::Scenario trap = offroad::test::make_trap_scenario(seed);
  const offroad::sim::Scenario small_pen = offroad::test::make_pen_scenario(seed, 2.0);
  const offroad::sim::Scenario big_pen = offroad::test::make_pen_scenario(seed, 3.5);

  offroad::WarthogVlp32cPipeline pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
  offroad::examples::ClosedLoopDriverOptions options;
  options.lidar.seed = seed + 1000;
  options.allocation_count = &offroad::test::allocations;
  offroad::examples::ClosedLoopDriver<offroad::WarthogVlp32cPipeline> driver(pipeline, options);

  // Warm-up: the first second (10 scans fill the ring; the first plans and samples size their
  // buffers). Everything after it, over every world, must allocate nothing.
  constexpr double kWarmUpS = 1.0;
  long warm_up_allocations = 0, allocations = 0, cycles = 0, first_bad_cycle = -1;
  long stopped = 0, slowed = 0, arrived = 0, planned = 0;
  long leg_status[4][6] = {};
  std::size_t first_bad_leg = 0;
  long call_allocations = 0;
  offroad::test::drive_legs(driver, {{&cones, 40.0}, {&trap, 25.0}, {&small_pen, 4.0}, {&big_pen, 8.0}}, seed,
                            [&](const auto& d, const offroad::examples::DriverCycle& c, std::size_t leg) {
                              const long n = c.allocations + (d.call_allocations() - call_allocations);
                              call_allocations = d.call_allocations();
                              if (c.t_s < kWarmUpS) {
                                warm_up_allocations += n;
                                return;
                              }
                              ++cycles;
                              ++leg_status[leg][static_cast<int>(c.command.status)];
                              allocations += n;
                              if (n > 0 && first_bad_cycle < 0) {
                                first_bad_cycle = d.cycles();
                                first_bad_leg = leg;
                              }
                              stopped += c.command.status == PipelineStatus::kStopped;
                              slowed += c.command.status == PipelineStatus::kSlowed;
                              arrived += c.command.status == PipelineStatus::kArrived;
                              planned += c.command.planned;
                            });
  const offroad::PipelineCounters k = pipeline.telemetry().counters;
  std::printf(
      "cycles=%ld warm_up_allocations=%ld stopped=%ld slowed=%ld arrived=%ld plans=%ld replans_on_demand=%llu "
      "budget_hits=%llu plans_kept=%llu samples_infeasible=%llu collisions=%d\n",
      cycles, warm_up_allocations, stopped, slowed, arrived, planned,
      static_cast<unsigned long long>(k.replans_on_demand), static_cast<unsigned long long>(k.plans_budget_exhausted),
      static_cast<unsigned long long>(k.plans_kept), static_cast<unsigned long long>(k.samples_infeasible),
      driver.collisions());
  for (const auto& l : leg_status) {
    std::printf("leg: driving=%ld slowed=%ld stopped=%ld arrived=%ld\n", l[2], l[3], l[4], l[5]);
  }
  EXPECT_EQ(allocations, 0) << "first allocating cycle " << first_bad_cycle << " in leg " << first_bad_leg;
  // The warm-up did allocate (the counter sees the pipeline), and the drive went through every
  // state the issue names: re-plans (periodic and on demand), A* on its budget, slowed, stopped.
  EXPECT_GT(warm_up_allocations, 0);
  EXPECT_GT(cycles, 1500);
  EXPECT_GT(planned, 250);
  EXPECT_GT(k.replans_on_demand, 0u);
  EXPECT_GT(k.plans_kept, 0u);
  EXPECT_GT(k.plans_budget_exhausted, 0u);  // the trap's unreachable goal
  const auto status = [](PipelineStatus s) { return static_cast<int>(s); };
  EXPECT_GT(leg_status[0][status(PipelineStatus::kArrived)], 0);  // cones: arrived
  EXPECT_GT(leg_status[2][status(PipelineStatus::kStopped)], 0);  // small pen: stopped
  EXPECT_GT(leg_status[3][status(PipelineStatus::kSlowed)], 0);   // big pen: slowed
  EXPECT_GT(stopped, 0);
  EXPECT_GT(slowed, 0);
  EXPECT_EQ(driver.collisions(), 0);
#endif
}

}  // namespace
