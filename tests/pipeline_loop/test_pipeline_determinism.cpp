// The same inputs give bit-identical maps, paths and commands: the same closed-loop drive (cones,
// then into forest with the same pipeline; shortened in Debug builds) run twice in one process with fresh objects
// matches bit for bit in every command, every A* path, the trajectory, the estimate and the final cost map; a run with
// one different noise seed does not (so the comparison can fail). Across processes, the soak tool's digest is compared
// by a CTest script (examples/tests/soak_twice.cmake).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <vector>

#include "loop_scenarios.hpp"
#include "offroad_test_data.hpp"

namespace {

struct Record {
  std::vector<double> commands;    ///< speed, yaw rate, status per control period
  std::vector<double> paths;       ///< every planned path's points, each followed by a NaN pair
  std::vector<double> trajectory;  ///< true x, y, yaw per control period
  std::vector<double> estimate;    ///< EKF x, y, yaw per control period
  std::vector<float> cost_map;     ///< the final cost map
  std::vector<float> height_map;   ///< the final filled height
  int collisions = 0;
};

/// Bitwise equality (NaN == NaN when the bits agree; +0 != -0).
template <typename T>
bool same_bits(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

/// One drive with fresh objects (pipeline, driver, simulated vehicle and lidar) through the two
/// worlds (inputs, never modified).
Record drive(const offroad::sim::Scenario& first, const offroad::sim::Scenario& second, std::uint64_t seed,
             std::uint64_t vehicle_seed, double leg_s, double azimuth_step_deg) {
  offroad::WarthogVlp32cPipeline pipeline(offroad::warthog_vlp32c_pipeline_params(3.0));
  offroad::examples::ClosedLoopDriverOptions options;
  options.lidar.seed = seed + 1000;
  options.lidar.azimuth_step_deg = azimuth_step_deg;
  offroad::examples::ClosedLoopDriver<offroad::WarthogVlp32cPipeline> driver(pipeline, options);
  Record r;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  offroad::test::drive_legs(driver, {{&first, leg_s}, {&second, leg_s}}, vehicle_seed,
                            [&](const auto& d, const offroad::examples::DriverCycle& c, std::size_t) {
                              r.commands.insert(r.commands.end(), {c.command.speed_mps, c.command.yaw_rate_radps,
                                                                   static_cast<double>(c.command.status)});
                              const offroad::Pose2d t = d.true_pose();
                              r.trajectory.insert(r.trajectory.end(), {t.x, t.y, t.yaw});
                              const offroad::Pose2d e = pipeline.fusion().pose();
                              r.estimate.insert(r.estimate.end(), {e.x, e.y, e.yaw});
                              if (c.command.planned) {
                                for (const auto& p : pipeline.path().result.points)
                                  r.paths.insert(r.paths.end(), {p.x(), p.y()});
                                r.paths.insert(r.paths.end(), {nan, nan});
                              }
                            });
  const auto& cost = pipeline.mapper().cost();
  r.cost_map.assign(cost.data(), cost.data() + cost.size());
  const auto& height = pipeline.mapper().height_filled();
  r.height_map.assign(height.data(), height.data() + height.size());
  r.collisions = driver.collisions();
  return r;
}

TEST(PipelineLoopDeterminism, SameInputsGiveBitIdenticalRuns) {
  const std::uint64_t seed = 3;
  OFFROAD_PRINT_SEED(seed);
  offroad::sim::ScenarioParams sp = offroad::warthog_scenario_params();
  sp.seed = seed;
  const offroad::sim::Scenario cones = offroad::sim::make_scenario("cones", sp);
#ifdef NDEBUG
  const offroad::sim::Scenario second = offroad::sim::make_scenario("forest", sp);
  const double leg_s = 30.0, azimuth_step_deg = 0.2;  // both legs to their goals (~40 s)
#else
  // Debug / sanitizer builds: cones twice, the first second of each leg, a coarse lidar (the full
  // drive takes many minutes there; this takes about a minute of CPU under ASan).
  const offroad::sim::Scenario& second = cones;
  const double leg_s = 1.0, azimuth_step_deg = 2.0;
#endif
  const Record a = drive(cones, second, seed, seed, leg_s, azimuth_step_deg);
  const Record b = drive(cones, second, seed, seed, leg_s, azimuth_step_deg);
  EXPECT_TRUE(same_bits(a.commands, b.commands));
  EXPECT_TRUE(same_bits(a.paths, b.paths));
  EXPECT_TRUE(same_bits(a.trajectory, b.trajectory));
  EXPECT_TRUE(same_bits(a.estimate, b.estimate));
  EXPECT_TRUE(same_bits(a.cost_map, b.cost_map));
  EXPECT_TRUE(same_bits(a.height_map, b.height_map));
  EXPECT_EQ(a.collisions, 0);
  // The runs did something: plans, lethal cells (cones, trunks) and known heights.
  long lethal = 0, known = 0;
  for (float c : a.cost_map) lethal += offroad::is_lethal(c);
  for (float h : a.height_map) known += !std::isnan(h);
  EXPECT_GT(a.paths.size(), 100u);
  EXPECT_GT(lethal, 20);
  EXPECT_GT(known, 1000);
#ifdef NDEBUG
  EXPECT_GT(a.commands.size(), 3u * 900u);  // two legs, about 40 s
  // One different vehicle noise seed: different commands, trajectory and map (the comparison can
  // fail). Release only, to keep the sanitizer run short.
  const Record c = drive(cones, second, seed, seed + 1, leg_s, azimuth_step_deg);
  EXPECT_FALSE(same_bits(a.commands, c.commands));
  EXPECT_FALSE(same_bits(a.trajectory, c.trajectory));
  EXPECT_FALSE(same_bits(a.cost_map, c.cost_map));
#endif
}

}  // namespace
