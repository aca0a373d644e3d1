// A cycle of the threaded Warthog/VLP-32C pipeline allocates nothing on either thread after
// warm-up. Its own executable: it replaces the global operator new, whose counter is one atomic
// shared by all threads (so the mapping thread's allocations count too). Not built under
// ThreadSanitizer, whose static runtime defines operator new itself.
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "offroad/presets/warthog_vlp32c/simulator.hpp"
#include "offroad/presets/warthog_vlp32c/threaded_pipeline.hpp"
#include "offroad/sim/lidar_simulator.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/vehicle_simulator.hpp"
#include "offroad_alloc_counter.hpp"

namespace {

TEST(ThreadedPipelineAlloc, NoAllocationPerCycleOnEitherThreadAfterWarmUp) {
  // The real mapper on simulated scans, mapping concurrently with the control steps (kLatest: no
  // waiting), the EKF fed every period.
  offroad::sim::Scenario scenario = offroad::sim::make_scenario("cones", offroad::warthog_scenario_params());
  offroad::sim::VehicleSimulator vehicle(scenario.world, scenario.start, offroad::warthog_vehicle_simulator_params());
  offroad::sim::LidarSimulator lidar(offroad::vlp32c_lidar_simulator_params());
  std::vector<std::vector<Eigen::Vector3f>> scans(4);
  const Eigen::Isometry3d sensor = vehicle.world_from_sensor(offroad::hardware::kWarthogLidarMount);
  for (auto& s : scans) lidar.scan(scenario.world, sensor, s);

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
  const std::uint64_t mapped_before = pipeline.telemetry().counters.scans_mapped;
  cycles(60);
  pipeline.wait_for_mapping();
  const long after = offroad::test::allocations();
  EXPECT_EQ(after - before, 0) << "allocations in 60 cycles after warm-up";
  EXPECT_GE(pipeline.telemetry().counters.scans_mapped - mapped_before, 5u);  // the mapping thread did work
  EXPECT_GT(pipeline.telemetry().counters.plans, 2u);
  EXPECT_GT(driving, 60u);
}

}  // namespace
