// A downstream program: includes the whole library through the umbrella header and runs the
// README's composition example, so a consumer build proves that the installed or fetched headers,
// Eigen and the version file resolve and that the example compiles under strict flags.
#include <offroad/offroad.hpp>

#include <cstdio>
#include <vector>

int main() {
  // ---- the README example ----------------------------------------------------------------------
  offroad::WarthogVlp32cPipeline robot;  // mapper, A*, sampler, iLQR and EKF with the paper's numbers
  robot.fusion().reset(0.0, offroad::PlanarFusion::State::Zero(), offroad::PlanarFusion::Covariance::Identity());
  robot.set_goal({40.0, 0.0});  // world frame; may lie far outside the map
  robot.fusion().add_odometry(0.05, 0.0, 0.0, Eigen::Matrix2d::Identity() * 1e-2);  // wheel odometry
  std::vector<Eigen::Vector3f> cloud;                                               // a revolution, sensor frame
  for (int i = 0; i < 360; ++i) cloud.emplace_back(10.0f, 0.1f * static_cast<float>(i - 180), -1.1f);
  robot.add_scan(0.05, cloud, 0.0);                           // at 10 Hz
  const offroad::PipelineCommand command = robot.step(0.05);  // at 30 Hz: runs whatever is due
  // ----------------------------------------------------------------------------------------------

  if (command.status == offroad::PipelineStatus::kNoGoal) {
    std::fprintf(stderr, "the goal was not taken\n");
    return 1;
  }
  std::printf("consumer built against offroad %s: command v=%.2f m/s w=%.2f rad/s\n", OFFROAD_VERSION_STRING,
              command.speed_mps, command.yaw_rate_radps);
  return 0;
}
