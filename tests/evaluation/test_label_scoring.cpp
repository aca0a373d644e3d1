// LabelScorer on a synthetic labelled cloud whose obstacle and free cells are known by
// construction (trunks, a fence, a plateau that raises the local ground, a bush, a hole in the
// ground), scored against a hand-made cost map and obstacle layer with known true and false
// positives; and the parameter checks.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <set>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/evaluation/label_scoring.hpp"

namespace offroad {
namespace {

constexpr double kCellM = 0.2;
constexpr std::uint16_t kGrass = 3, kTree = 4, kFence = 18, kBush = 19;

/// A world-frame labelled cloud under construction.
struct Scene {
  std::vector<Eigen::Vector3d> points;
  std::vector<std::uint16_t> labels;
  std::set<std::pair<int, int>> ground_cells;  // global cells holding a ground point

  void add(double x, double y, double z, std::uint16_t label) {
    points.emplace_back(x, y, z);
    labels.push_back(label);
    if (label == kGrass) {
      ground_cells.insert({static_cast<int>(std::floor(x / kCellM)), static_cast<int>(std::floor(y / kCellM))});
    }
  }
  /// Points of `label` in global cell (gx, gy), at the given heights, each inside the cell.
  void column(int gx, int gy, std::uint16_t label, std::initializer_list<double> heights) {
    int k = 0;
    for (const double z : heights) {
      const double o = 0.04 + 0.03 * (k++ % 4);
      add((gx + 0.5) * kCellM + o - 0.08, gy * kCellM + 0.1 + 0.5 * (o - 0.08), z, label);
    }
  }
};

/// Grass on a 0.1 m lattice (four points per cell, 0.05 m inside it) within 12 m, at z = 0 except on
/// the plateau x in [6, 11], y in [-3, 3] (z = 1), and nothing within 2.5 m of (-6, -6).
Scene synthetic_scene() {
  Scene s;
  for (int j = -120; j < 120; ++j) {
    for (int i = -120; i < 120; ++i) {
      const double x = i * 0.1 + 0.05, y = j * 0.1 + 0.05;
      if (std::hypot(x, y) > 12.0 || std::hypot(x + 6.0, y + 6.0) < 2.5) continue;
      const bool plateau = x >= 6.0 && x <= 11.0 && y >= -3.0 && y <= 3.0;
      s.add(x, y, plateau ? 1.0 : 0.0, kGrass);
    }
  }
  s.column(10, 5, kTree, {0.5, 0.7, 0.9, 1.2, 1.5});  // trunk A: obstacle
  s.column(-12, 20, kTree, {0.1, 0.35, 1.9, 2.5});    // trunk B: 2 in the band, obstacle
  s.column(15, -15, kTree, {1.0, 2.5});               // 1 in the band: not obstacle; 4 of 6 grass: free
  for (int gx = -5; gx <= 5; ++gx) s.column(gx, -10, kFence, {0.4, 0.8, 1.2});  // fence: 11 obstacle cells
  s.column(42, 0, kTree, {1.35, 1.8});                 // on the plateau: 0.35, 0.8 above it, obstacle
  s.column(44, 2, kTree, {0.5, 0.9});                  // below the plateau's band: free (4 of 6 grass)
  s.column(0, -30, kBush, {0.2, 0.4, 0.6, 0.8, 1.0});  // 4 grass of 9 points: neither
  s.column(-30, -30, kTree, {0.5, 1.0, 1.5});          // in the hole: no ground, neither
  s.column(-56, 0, kTree, {0.5, 1.0});                 // centre 11.1 m away: beyond radius_m
  return s;
}

/// The hand-made map: all cells free except those set.
struct Map {
  GridGeometry g = GridGeometry::centred_on(0.0, 0.0, 128, kCellM);
  GridArray<float> cost = GridArray<float>::Zero(128, 128);
  GridArray<std::uint8_t> obstacle = GridArray<std::uint8_t>::Zero(128, 128);
  void lethal(std::int64_t gx, std::int64_t gy) { cost(gy - g.origin_gy, gx - g.origin_gx) = kLethalCost; }
  void flag(std::int64_t gx, std::int64_t gy) { obstacle(gy - g.origin_gy, gx - g.origin_gx) = 1; }
};

LabelScoringParams params_10m() {
  LabelScoringParams p;
  p.radius_m = 10.0;
  return p;
}

TEST(LabelScorer, SyntheticSceneGivesTheConstructedCounts) {
  const Scene scene = synthetic_scene();
  Map map;
  map.lethal(10, 5);                                     // trunk A
  for (int gx = -5; gx <= 0; ++gx) map.lethal(gx, -10);  // 6 of the 11 fence cells
  for (int gx = 0; gx <= 2; ++gx) map.lethal(gx, 0);     // 3 free cells: false positives
  map.lethal(0, -30);                                    // the bush cell: unlabelled, not counted
  map.flag(10, 5), map.flag(-12, 20), map.flag(42, 0), map.flag(-5, -10), map.flag(5, -10);
  map.flag(15, -15);   // a free cell: one false positive
  map.flag(-30, -30);  // no ground: not counted

  // The cloud in a tilted-yaw sensor frame 1.5 m up, so the scorer's transform is exercised.
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(0.3f, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(0.0f, 0.0f, 1.5f);
  std::vector<Eigen::Vector3f> sensor_points;
  const Eigen::Isometry3d to_sensor = pose.cast<double>().inverse();
  for (const Eigen::Vector3d& p : scene.points) sensor_points.push_back((to_sensor * p).cast<float>());

  LabelScorer scorer(params_10m(), LabelClasses::rellis3d());
  const LabelCounts c = scorer.score(sensor_points, scene.labels, pose, CostView(map.cost, map.g),
                                     GridView<const std::uint8_t>(map.obstacle, map.g), Eigen::Vector2d::Zero());
  // Free cells: every grass cell with its centre within 10 m, except the 14 obstacle cells and the
  // bush cell (the hole's trunk cell holds no grass).
  long grass_cells = 0;
  for (const auto& [gx, gy] : scene.ground_cells)
    grass_cells += std::hypot((gx + 0.5) * kCellM, (gy + 0.5) * kCellM) <= 10.0;
  EXPECT_EQ(c.cells_obstacle, 14);
  EXPECT_EQ(c.cells_free, grass_cells - 14 - 1);
  EXPECT_EQ(c.cells_no_ground, 1);
  EXPECT_EQ(c.lethal_true, 7);
  EXPECT_EQ(c.lethal_false, 3);
  EXPECT_EQ(c.obstacle_true, 5);
  EXPECT_EQ(c.obstacle_false, 1);
  EXPECT_DOUBLE_EQ(c.lethal_recall(), 0.5);
  EXPECT_DOUBLE_EQ(c.lethal_precision(), 0.7);
  EXPECT_DOUBLE_EQ(c.obstacle_recall(), 5.0 / 14.0);
  EXPECT_DOUBLE_EQ(c.obstacle_precision(), 5.0 / 6.0);

  // Scoring the same scan again gives the same counts (the scratch is reset), and += sums.
  LabelCounts sum = scorer.score(sensor_points, scene.labels, pose, CostView(map.cost, map.g),
                                 GridView<const std::uint8_t>(map.obstacle, map.g), Eigen::Vector2d::Zero());
  sum += c;
  EXPECT_EQ(sum.cells_obstacle, 28);
  EXPECT_EQ(sum.lethal_false, 6);
}

TEST(LabelScorer, NoLabelledCellGivesNaNRatios) {
  const LabelCounts c;
  EXPECT_TRUE(std::isnan(c.lethal_recall()));
  EXPECT_TRUE(std::isnan(c.lethal_precision()));
  EXPECT_TRUE(std::isnan(c.obstacle_recall()));
  EXPECT_TRUE(std::isnan(c.obstacle_precision()));
}

TEST(LabelScorer, LabelsMustMatchThePoints) {
  Map map;
  LabelScorer scorer(params_10m(), LabelClasses::rellis3d());
  const std::vector<Eigen::Vector3f> points(3, Eigen::Vector3f(1, 1, -1));
  try {
    scorer.score(points, {3, 3}, Eigen::Isometry3f::Identity(), CostView(map.cost, map.g),
                 GridView<const std::uint8_t>(map.obstacle, map.g), Eigen::Vector2d::Zero());
    FAIL() << "expected InvalidParameter";
  } catch (const InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "labels");
  }
}

TEST(LabelScorer, ParametersAndClassesAreValidated) {
  const auto field = [](auto&& make) {
    try {
      make();
    } catch (const InvalidParameter& e) {
      return e.parameter();
    }
    return std::string("(nothing thrown)");
  };
  LabelScoringParams p;
  p.max_height_m = 0.2;
  EXPECT_EQ(field([&] { LabelScorer s(p, LabelClasses::rellis3d()); }), "max_height_m");
  p = {};
  p.ground_radius_m = 0.0;
  EXPECT_EQ(field([&] { p.validate(); }), "ground_radius_m");
  p = {};
  p.radius_m = std::nan("");
  EXPECT_EQ(field([&] { p.validate(); }), "radius_m");
  p = {};
  p.min_obstacle_points = 0;
  EXPECT_EQ(field([&] { p.validate(); }), "min_obstacle_points");
  LabelClasses both = LabelClasses::rellis3d();
  both.ground.push_back(kTree);
  EXPECT_EQ(field([&] { LabelScorer s(LabelScoringParams{}, both); }), "ground");
  EXPECT_NO_THROW(LabelClasses::rellis3d().validate());
  EXPECT_NO_THROW(LabelClasses::semantic_kitti().validate());
  // Spot checks against the ontologies (RELLIS-3D README; semantic-kitti.yaml).
  const auto has = [](const std::vector<std::uint16_t>& v, std::uint16_t c) {
    return std::find(v.begin(), v.end(), c) != v.end();
  };
  const LabelClasses kitti = LabelClasses::semantic_kitti();
  EXPECT_TRUE(has(kitti.obstacle, 10) && has(kitti.obstacle, 71) &&
              has(kitti.obstacle, 254));                           // car, trunk, moving-person
  EXPECT_TRUE(has(kitti.ground, 40) && has(kitti.ground, 72));     // road, terrain
  EXPECT_FALSE(has(kitti.obstacle, 70) || has(kitti.ground, 70));  // vegetation: neither
  EXPECT_FALSE(has(LabelClasses::rellis3d().obstacle, kBush));
}

}  // namespace
}  // namespace offroad
