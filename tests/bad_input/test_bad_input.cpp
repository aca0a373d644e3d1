// Issue 10's bad-input table, the rows that no component test covered: bad points through the
// whole mapping half (every cell equal to the clean scan's), a path made only of NaN points,
// 100 m GPS jumps, and invalid parameters of every component named at construction.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/control/diff_drive_tracker.hpp"
#include "offroad/control/ilqr.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/costmap/cost_map.hpp"
#include "offroad/costmap/default_cost.hpp"
#include "offroad/costmap/inflation.hpp"
#include "offroad/costmap/slope_limited_cost.hpp"
#include "offroad/estimation/ekf.hpp"
#include "offroad/estimation/planar_fusion.hpp"
#include "offroad/filters/gradient.hpp"
#include "offroad/filters/normalized_convolution.hpp"
#include "offroad/grid/circular_map_buffer.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/grid/wrapping_grid_map.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"
#include "offroad/planning/arc_segment_sampler.hpp"
#include "offroad/planning/astar_grid.hpp"
#include "offroad/planning/pure_pursuit.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad/sim/scenario.hpp"
#include "offroad/sim/terrain_world.hpp"
#include "offroad/sim/vehicle_simulator.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::GridArray;

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

bool same_layer(const GridArray<float>& a, const GridArray<float>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() && (a.isNaN() == b.isNaN()).all() && (a.isNaN() || a == b).all();
}

Eigen::Isometry3f pose_at(float x, float y, float yaw) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(x, y, 1.1f);
  return pose;
}

/// Ground at z = -1.1 (sensor frame) with a few boxes, around the sensor.
std::vector<Eigen::Vector3f> clean_scan(std::uint64_t seed, int n) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<float> xy(-12.0f, 12.0f), noise(-0.03f, 0.03f), box(0.0f, 1.2f);
  std::vector<Eigen::Vector3f> pts;
  for (int i = 0; i < n; ++i) {
    const float x = xy(rng), y = xy(rng);
    const bool on_box = (std::abs(x - 4.0f) < 0.5f && std::abs(y) < 0.5f) || (std::abs(x + 3.0f) < 0.4f && y > 5.0f);
    pts.emplace_back(x, y, -1.1f + noise(rng) + (on_box ? box(rng) : 0.0f));
  }
  return pts;
}

// Row "points with NaN/Inf, all-zero, |coord| > 1e6: skipped and counted; map unchanged elsewhere",
// through the whole mapping half (the rasterizer's own test checks its layers only).
TEST(TerrainMapperBadPoints, BadPointsAreCountedAndEveryLayerEqualsTheCleanScans) {
  constexpr std::uint64_t seed = 42;
  OFFROAD_PRINT_SEED(seed);
  offroad::TerrainMapperParams params;
  params.grid.size_cells = 160;  // 32 m at 0.2 m: small and quick
  params.scans = 3;
  offroad::TerrainMapper<> clean(params), dirty(params);
  const Eigen::Vector3f bad[] = {{kNaN, 1.0f, -1.0f},  {1.0f, kNaN, -1.0f}, {1.0f, 1.0f, kNaN}, {kInf, 0.0f, 0.0f},
                                 {0.0f, -kInf, 0.0f},  {2.0f, 2.0f, kInf},  {0.0f, 0.0f, 0.0f}, {1e6f, 0.0f, -1.0f},
                                 {0.0f, -2e6f, -1.0f}, {3.0f, 3.0f, 1e7f},  {kNaN, kNaN, kNaN}, {-1e30f, 1e30f, 0.0f}};
  constexpr std::size_t kBad = sizeof bad / sizeof bad[0];
  for (int k = 0; k < 4; ++k) {
    const auto pts = clean_scan(seed + static_cast<std::uint64_t>(k), 20000);
    std::vector<Eigen::Vector3f> mixed;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      mixed.push_back(pts[i]);
      if (i % 1000 == 0) mixed.push_back(bad[(i / 1000) % kBad]);  // spread through the scan
    }
    const std::size_t n_bad = mixed.size() - pts.size();
    const auto pose =
        pose_at(0.7f * static_cast<float>(k), -0.3f * static_cast<float>(k), 0.1f * static_cast<float>(k));
    const auto& sc = clean.update(pts, pose);
    const std::size_t clean_invalid = sc.scan.points_invalid;
    const auto& sd = dirty.update(mixed, pose);
    EXPECT_EQ(sd.scan.points_invalid, clean_invalid + n_bad) << "scan " << k;
    EXPECT_EQ(sd.scan.points_used, clean.stats().scan.points_used);
    EXPECT_EQ(sd.scan.cells_observed, clean.stats().scan.cells_observed);
    EXPECT_GT(sd.scan.cells_observed, 1000u);
    ASSERT_TRUE(same_layer(dirty.fused().max_height_m, clean.fused().max_height_m)) << "scan " << k;
    ASSERT_TRUE(same_layer(dirty.fused().min_height_m, clean.fused().min_height_m));
    ASSERT_TRUE(same_layer(dirty.fused().certainty, clean.fused().certainty));
    ASSERT_TRUE(same_layer(dirty.fused().obstacle, clean.fused().obstacle));
    ASSERT_TRUE(same_layer(dirty.height_filled(), clean.height_filled()));
    ASSERT_TRUE(same_layer(dirty.certainty_filled(), clean.certainty_filled()));
    ASSERT_TRUE(same_layer(dirty.slope(), clean.slope()));
    ASSERT_TRUE(same_layer(dirty.cost(), clean.cost()));
  }
  EXPECT_GT((clean.fused().obstacle.array() > 0.0f).count(), 0);  // the boxes are in the map
}

// Row "goal NaN": the sampler's goal is the A* path; a path with no finite point has no target.
TEST(SamplerBadPath, APathOfOnlyNonFinitePointsHasNoTargetAndStops) {
  const GridArray<float> costs = GridArray<float>::Constant(100, 100, 1.0f);
  const offroad::GridGeometry g = offroad::GridGeometry::centred_on(0.0, 0.0, 100, 0.2);
  const offroad::CostView view(costs.data(), costs.cols(), g);
  offroad::ArcSegmentSampler s;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const std::vector<Eigen::Vector2d>& path :
       {std::vector<Eigen::Vector2d>(20, Eigen::Vector2d(nan, nan)),
        std::vector<Eigen::Vector2d>{{nan, 1.0}, {1.0, nan}, {inf, 0.0}, {0.0, -inf}}}) {
    const auto& r = s.evaluate(view, {0.0, 0.0, 0.0}, offroad::PathView(path));
    EXPECT_EQ(r.status, offroad::ArcSamplerStatus::kNoTarget);
    EXPECT_EQ(r.advice, offroad::SpeedAdvice::kStop);
    EXPECT_EQ(r.best.index, -1);
  }
  const std::vector<Eigen::Vector2d> good{{0.0, 0.0}, {5.0, 0.0}, {10.0, 0.0}};
  EXPECT_TRUE(s.evaluate(view, {0.0, 0.0, 0.0}, offroad::PathView(good)).ok());
}

// Row "EKF: GPS 100 m off -> gated with a reason, estimate intact" (the existing test uses 50 m).
TEST(PlanarFusionBadGps, A100mJumpIsGatedCountedAndTheEstimateIsIntact) {
  using offroad::MeasurementStatus;
  using offroad::PlanarFusion;
  using offroad::PlanarSensor;
  constexpr std::uint64_t seed = 7;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  PlanarFusion clean, jumped;
  offroad::PlanarModel::State x0;
  x0 << 0.0, 0.0, 0.3, 2.0, 0.05;
  const offroad::PlanarModel::Covariance p0 = offroad::PlanarModel::Covariance::Identity() * 0.1;
  clean.reset(0.0, x0, p0);
  jumped.reset(0.0, x0, p0);
  const Eigen::Matrix2d gps_r = Eigen::Matrix2d::Identity() * 0.25;
  int gated = 0;
  for (int k = 1; k <= 200; ++k) {
    const double t = 0.05 * k;
    // Truth: a gentle arc at 2 m/s; odometry every step, GPS at 5 Hz.
    const double yaw = 0.3 + 0.05 * t;
    const Eigen::Vector2d truth(2.0 / 0.05 * (std::sin(yaw) - std::sin(0.3)),
                                -2.0 / 0.05 * (std::cos(yaw) - std::cos(0.3)));
    const double v = 2.0 + 0.05 * n01(rng), w = 0.05 + 0.01 * n01(rng);
    clean.add_odometry(t, v, w, Eigen::Matrix2d::Identity() * 0.01);
    jumped.add_odometry(t, v, w, Eigen::Matrix2d::Identity() * 0.01);
    if (k % 4 == 0) {
      const Eigen::Vector2d fix = truth + 0.5 * Eigen::Vector2d(n01(rng), n01(rng));
      clean.add_gps(t, fix, gps_r);
      jumped.add_gps(t, fix, gps_r);
    }
    if (k == 81 || k == 150) {  // between two fixes: 100 m east, then 100 m south-west
      const Eigen::Vector2d off = k == 81 ? Eigen::Vector2d(100.0, 0.0) : Eigen::Vector2d(-70.71, -70.71);
      const offroad::PlanarFusion::State before = jumped.state();
      const auto r = jumped.add_gps(t, truth + off, gps_r);
      EXPECT_EQ(r.status, MeasurementStatus::kRejectedGate);
      EXPECT_GT(r.nis, 1e4);
      EXPECT_TRUE((jumped.state().array() == before.array()).all());
      ++gated;
    }
  }
  EXPECT_EQ(gated, 2);
  EXPECT_EQ(jumped.count(PlanarSensor::kGps, MeasurementStatus::kRejectedGate), 2u);
  EXPECT_EQ(clean.count(PlanarSensor::kGps, MeasurementStatus::kRejectedGate), 0u);
  EXPECT_EQ(jumped.count(PlanarSensor::kGps, MeasurementStatus::kAccepted), 50u);
  // Bit for bit the estimate of the filter that never saw the outliers.
  EXPECT_TRUE((jumped.state().array() == clean.state().array()).all());
  EXPECT_TRUE((jumped.covariance().array() == clean.covariance().array()).all());
}

// Row "invalid parameters (resolution <= 0, ROI >= map, zero samples): exception at construction
// naming the field", one or more fields of every component's Params, through its constructor.
void expect_field(const std::string& field, const std::function<void()>& construct) {
  try {
    construct();
    ADD_FAILURE() << "no InvalidParameter for " << field;
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), field);
    EXPECT_NE(std::string(e.what()).find("'" + field + "'"), std::string::npos) << e.what();
  }
}

template <typename Params, typename Fn, typename Construct>
void expect_field(const std::string& field, Fn&& mutate, Construct&& construct) {
  Params p;
  mutate(p);
  expect_field(field, [&] { construct(p); });
}

TEST(InvalidParameters, EveryComponentNamesTheFieldAtConstruction) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  using offroad::WrappingGridParams;
  const auto grid = [](const WrappingGridParams& p) { offroad::ScanLayers layers(p); };
  expect_field<WrappingGridParams>(
      "resolution_m", [](auto& p) { p.resolution_m = 0.0; }, grid);
  expect_field<WrappingGridParams>(
      "resolution_m", [](auto& p) { p.resolution_m = -0.2; }, grid);
  expect_field<WrappingGridParams>(
      "resolution_m", [&](auto& p) { p.resolution_m = nan; }, grid);
  expect_field<WrappingGridParams>(
      "size_cells", [](auto& p) { p.size_cells = 0; }, grid);
  expect_field<WrappingGridParams>(
      "roi_size_cells", [](auto& p) { p.roi_size_cells = 513; }, grid);
  expect_field<WrappingGridParams>(
      "roi_size_cells", [](auto& p) { p.roi_size_cells = -1; }, grid);
  expect_field<WrappingGridParams>(
      "roi_size_cells", [](auto& p) { p.roi_size_cells = 600; },
      [](const WrappingGridParams& p) { offroad::WrappingGridMap<float> m(p); });

  using offroad::CircularMapBufferParams;
  const auto ring = [](const CircularMapBufferParams& p) { offroad::CircularMapBuffer b(p); };
  expect_field<CircularMapBufferParams>(
      "scans", [](auto& p) { p.scans = 0; }, ring);
  expect_field<CircularMapBufferParams>(
      "scans", [](auto& p) { p.scans = 1001; }, ring);
  expect_field<CircularMapBufferParams>(
      "rebase_interval_scans", [](auto& p) { p.rebase_interval_scans = 0; }, ring);
  expect_field<CircularMapBufferParams>(
      "resolution_m", [](auto& p) { p.grid.resolution_m = 0.0; }, ring);

  using offroad::ScanRasterizerParams;
  const auto raster = [](const ScanRasterizerParams& p) { offroad::ScanRasterizer r(p); };
  expect_field<ScanRasterizerParams>(
      "roi_radius_m", [](auto& p) { p.roi_radius_m = 0.0; }, raster);
  expect_field<ScanRasterizerParams>(
      "obstacle_threshold_m", [](auto& p) { p.obstacle_threshold_m = -0.1f; }, raster);
  expect_field<ScanRasterizerParams>(
      "max_abs_coordinate_m", [](auto& p) { p.max_abs_coordinate_m = kInf; }, raster);

  using offroad::TerrainMapperParams;
  const auto mapper = [](const TerrainMapperParams& p) { offroad::TerrainMapper<> m(p); };
  expect_field<TerrainMapperParams>(
      "resolution_m", [](auto& p) { p.grid.resolution_m = 0.0; }, mapper);
  expect_field<TerrainMapperParams>(
      "roi_size_cells", [](auto& p) { p.grid.roi_size_cells = 1024; }, mapper);
  expect_field<TerrainMapperParams>(
      "scans", [](auto& p) { p.scans = 0; }, mapper);
  expect_field<TerrainMapperParams>(
      "radius_cells", [](auto& p) { p.fill.radius_cells = 0; }, mapper);
  expect_field<TerrainMapperParams>(
      "obstacle_cost", [](auto& p) { p.cost.obstacle_cost = 0.0f; }, mapper);
  expect_field<TerrainMapperParams>(
      "robot_radius_m", [](auto& p) { p.cost_map.inflation.robot_radius_m = -1.0; }, mapper);
  expect_field<TerrainMapperParams>(
      "obstacle_fraction", [](auto& p) { p.obstacle_fraction = 1.0f; }, mapper);
  expect_field<TerrainMapperParams>(
      "rise_edge_m", [](auto& p) { p.rise_edge_m = 0.0f; }, mapper);
  expect_field<TerrainMapperParams>(
      "min_push_distance_m", [](auto& p) { p.min_push_distance_m = -0.1; }, mapper);
  expect_field<TerrainMapperParams>(
      "max_replacements", [](auto& p) { p.max_replacements = 0; }, mapper);
  expect_field<TerrainMapperParams>(
      "lethal_memory_radius_m", [](auto& p) { p.lethal_memory_radius_m = -1.0; }, mapper);

  using offroad::NormalizedConvolutionParams;
  const auto fill = [](const NormalizedConvolutionParams& p) { offroad::NormalizedConvolution<float> f(p, 8, 8); };
  expect_field<NormalizedConvolutionParams>(
      "sigma_cells", [](auto& p) { p.sigma_cells = 0.0; }, fill);
  expect_field<NormalizedConvolutionParams>(
      "min_support", [](auto& p) { p.min_support = 0.0; }, fill);
  expect_field<NormalizedConvolutionParams>(
      "observed_min_certainty", [](auto& p) { p.observed_min_certainty = 1.0; }, fill);
  expect_field<offroad::GradientParams>(
      "resolution_m", [](auto& p) { p.resolution_m = 0.0; },
      [](const offroad::GradientParams& p) { offroad::Gradient<float> g(p, 8, 8); });

  using offroad::InflationParams;
  const auto inflation = [](const InflationParams& p) { offroad::Inflation i(p, 8, 8); };
  expect_field<InflationParams>(
      "resolution_m", [](auto& p) { p.resolution_m = 0.0; }, inflation);
  expect_field<InflationParams>(
      "robot_radius_m", [](auto& p) { p.robot_radius_m = 30.0; }, inflation);  // > 126 cells
  expect_field<InflationParams>(
      "inflated_cost", [](auto& p) { p.inflated_cost = kInf; }, inflation);
  expect_field<offroad::CostMapParams>(
      "decay_rate_per_m", [](auto& p) { p.inflation.decay_rate_per_m = -1.0; },
      [](const offroad::CostMapParams& p) { offroad::CostMap<> c(p, 8, 8); });
  using offroad::DefaultCostParams;
  const auto cost = [](const DefaultCostParams& p) { offroad::DefaultCost c(p); };
  expect_field<DefaultCostParams>(
      "slope_weight", [](auto& p) { p.slope_weight = -1.0f; }, cost);
  expect_field<DefaultCostParams>(
      "lethal_step_height_m", [](auto& p) { p.lethal_step_height_m = 0.1f; }, cost);
  expect_field<offroad::SlopeLimitedCostParams>(
      "lethal_slope", [](auto& p) { p.lethal_slope = 0.0f; },
      [](const offroad::SlopeLimitedCostParams& p) { offroad::SlopeLimitedCost c(p); });

  using offroad::AStarGridParams;
  const auto astar = [](const AStarGridParams& p) { offroad::AStarGrid a(p); };
  expect_field<AStarGridParams>(
      "distance_weight", [](auto& p) { p.distance_weight = 0.0; }, astar);
  expect_field<AStarGridParams>(
      "cost_weight", [&](auto& p) { p.cost_weight = nan; }, astar);
  expect_field<AStarGridParams>(
      "max_start_escape_m", [](auto& p) { p.max_start_escape_m = -1.0; }, astar);

  using offroad::ArcSegmentSamplerParams;
  const auto sampler = [](const ArcSegmentSamplerParams& p) { offroad::ArcSegmentSampler s(p); };
  expect_field<ArcSegmentSamplerParams>(
      "omega_samples", [](auto& p) { p.omega_samples = 0; }, sampler);
  expect_field<ArcSegmentSamplerParams>(
      "t1_samples", [](auto& p) { p.t1_samples = 0; }, sampler);
  expect_field<ArcSegmentSamplerParams>(
      "t2_samples", [](auto& p) { p.t2_samples = 0; }, sampler);
  expect_field<ArcSegmentSamplerParams>(
      "horizon_s", [&](auto& p) { p.horizon_s = nan; }, sampler);
  expect_field<offroad::PurePursuitParams>(
      "lookahead_m", [](auto& p) { p.lookahead_m = 0.0; },
      [](const offroad::PurePursuitParams& p) { offroad::PurePursuit pp(p); });

  expect_field<offroad::EkfParams>(
      "min_variance", [](auto& p) { p.min_variance = -1.0; }, [](const offroad::EkfParams& p) { p.validate(); });
  using offroad::PlanarFusionParams;
  const auto fusion = [](const PlanarFusionParams& p) { offroad::PlanarFusion f(p); };
  expect_field<PlanarFusionParams>(
      "history_size", [](auto& p) { p.history_size = 1; }, fusion);
  expect_field<PlanarFusionParams>(
      "gps_gate_chi2", [](auto& p) { p.gps_gate_chi2 = 0.0; }, fusion);
  expect_field<PlanarFusionParams>(
      "max_future_s", [](auto& p) { p.max_future_s = 0.0; }, fusion);

  using offroad::DiffDriveTrackerParams;
  const auto tracker = [](const DiffDriveTrackerParams& p) { offroad::DiffDriveTracker<double, 30> t(p); };
  expect_field<DiffDriveTrackerParams>(
      "dt_s", [](auto& p) { p.vehicle.dt_s = 0.0; }, tracker);
  expect_field<DiffDriveTrackerParams>(
      "max_speed_mps", [](auto& p) { p.vehicle.max_speed_mps = -1.0; }, tracker);
  expect_field<DiffDriveTrackerParams>(
      "position_weight", [](auto& p) { p.cost.position_weight = -1.0; }, tracker);
  expect_field<DiffDriveTrackerParams>(
      "max_iterations", [](auto& p) { p.solver.max_iterations = 0; }, tracker);
  expect_field<DiffDriveTrackerParams>(
      "line_search_factor", [](auto& p) { p.solver.line_search_factor = 1.0; }, tracker);

  using offroad::WarthogVlp32cPipelineParams;
  const auto warthog = [](const WarthogVlp32cPipelineParams& p) { offroad::WarthogVlp32cPipeline w(p); };
  const auto preset = [](auto mutate) {
    return [mutate](WarthogVlp32cPipelineParams& p) {
      p = offroad::warthog_vlp32c_pipeline_params();
      mutate(p);
    };
  };
  expect_field<WarthogVlp32cPipelineParams>("resolution_m", preset([](auto& p) { p.mapper.grid.resolution_m = 0.0; }),
                                            warthog);
  expect_field<WarthogVlp32cPipelineParams>("lethal_slope", preset([](auto& p) { p.lethal_slope = -1.0f; }), warthog);
  expect_field<WarthogVlp32cPipelineParams>("mapping_rate_hz",
                                            preset([](auto& p) { p.pipeline.mapping_rate_hz = 0.0; }), warthog);
  expect_field<WarthogVlp32cPipelineParams>("slow_down_attempts",
                                            preset([](auto& p) { p.pipeline.slow_down_attempts = -1; }), warthog);
  expect_field<WarthogVlp32cPipelineParams>("omega_samples",
                                            preset([](auto& p) { p.pipeline.sampler.omega_samples = 0; }), warthog);
  expect_field<WarthogVlp32cPipelineParams>(
      "base_from_sensor", preset([&](auto& p) { p.pipeline.base_from_sensor.translation().x() = nan; }), warthog);

  // The simulator's own Params (used by the examples and tests) follow the same rule.
  expect_field<offroad::sim::ScenarioParams>(
      "terrain_resolution_m", [](auto& p) { p.terrain_resolution_m = 0.0; },
      [](const offroad::sim::ScenarioParams& p) { p.validate(); });
  expect_field<offroad::sim::TerrainWorldParams>(
      "block_cells", [](auto& p) { p.block_cells = 0; },
      [](const offroad::sim::TerrainWorldParams& p) { p.validate(); });
  expect_field<offroad::sim::VehicleSimulatorParams>(
      "track_width_m", [](auto& p) { p.track_width_m = 0.0; },
      [](const offroad::sim::VehicleSimulatorParams& p) { p.validate(); });
}

}  // namespace
