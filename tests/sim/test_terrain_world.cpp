// TerrainWorld: ray intersection against analytic answers and brute-force marching, clearance
// against a brute-force scan, and parameter validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "offroad/sim/height_field.hpp"
#include "offroad/sim/sim_random.hpp"
#include "offroad/sim/terrain_world.hpp"
#include "offroad_test_data.hpp"
#include "sim_test_worlds.hpp"

namespace {

using offroad::sim::Obstacle;
using offroad::sim::ObstacleKind;
using offroad::sim::SimRandom;
using offroad::sim::TerrainWorld;
using offroad::sim::test::plane_world;
using offroad::sim::test::square_nodes;

Eigen::Vector3d direction(double azimuth, double elevation) {
  return {std::cos(elevation) * std::cos(azimuth), std::cos(elevation) * std::sin(azimuth), std::sin(elevation)};
}

TEST(TerrainWorld, FlatGroundRangeIsHeightOverSineOfDepression) {
  const TerrainWorld world = plane_world(80.0, 0.2, 0.0, 0.0, 0.0);
  const double h = 1.08;
  for (double elev_deg : {-25.0, -15.639, -8.843, -4.0, -2.0, -1.0}) {
    for (double az = 0.05; az < 6.28; az += 0.37) {
      const double e = elev_deg * offroad::kPi<double> / 180.0;
      const auto t = world.intersect(Eigen::Vector3d(0.3, -0.2, h), direction(az, e), 200.0);
      ASSERT_TRUE(t.has_value()) << elev_deg;
      EXPECT_NEAR(*t, h / std::sin(-e), 1e-6 * *t) << elev_deg << " " << az;
    }
  }
  // Level or upward rays never return; nor does a ray that would land beyond the grid.
  EXPECT_FALSE(world.intersect(Eigen::Vector3d(0, 0, h), direction(0.3, 0.0), 200.0));
  EXPECT_FALSE(world.intersect(Eigen::Vector3d(0, 0, h), direction(0.3, 0.1), 200.0));
  EXPECT_FALSE(world.intersect(Eigen::Vector3d(0, 0, h), direction(0.3, -0.01), 200.0));  // lands at 108 m
  // Max range cuts a hit off.
  EXPECT_FALSE(world.intersect(Eigen::Vector3d(0, 0, h), direction(0.3, -0.1), 5.0));
}

TEST(TerrainWorld, TiltedPlaneMatchesClosedForm) {
  const double a = 0.12, b = -0.07, c = 0.4;
  const TerrainWorld world = plane_world(50.0, 0.25, a, b, c);
  const auto seed = 7u;
  OFFROAD_PRINT_SEED(seed);
  SimRandom rng(seed);
  int hits = 0;
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d o(rng.uniform(-20, 20), rng.uniform(-20, 20), 0.0);
    const Eigen::Vector3d origin(o.x(), o.y(), a * o.x() + b * o.y() + c + rng.uniform(0.2, 3.0));
    const Eigen::Vector3d d = direction(rng.uniform(0, 6.283), rng.uniform(-1.2, 0.3));
    // z0 + t dz = a (x0 + t dx) + b (y0 + t dy) + c
    const double denom = d.z() - a * d.x() - b * d.y();
    const double expected = (a * origin.x() + b * origin.y() + c - origin.z()) / denom;
    const Eigen::Vector3d end = origin + expected * d;
    const bool reachable = denom < 0.0 && expected <= 100.0 && std::abs(end.x()) < 50.0 && std::abs(end.y()) < 50.0;
    const auto t = world.intersect(origin, d, 100.0);
    ASSERT_EQ(t.has_value(), reachable) << i;
    if (t) {
      ++hits;
      EXPECT_NEAR(*t, expected, 2e-4 * std::max(1.0, expected)) << i;
    }
  }
  EXPECT_GT(hits, 1000);
}

// Reference: march along the ray in 2 mm steps with the bilinear ground query.
std::optional<double> marched(const TerrainWorld& world, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                              double max_range) {
  for (double t = 0.0; t <= max_range; t += 0.002) {
    const Eigen::Vector3d p = o + t * d;
    if (!world.inside(p.x(), p.y())) return std::nullopt;
    if (p.z() <= world.ground_height(p.x(), p.y())) return t;
  }
  return std::nullopt;
}

TEST(TerrainWorld, RoughTerrainMatchesBruteForceMarching) {
  const auto nodes = square_nodes(20.0, 0.1);
  offroad::sim::HeightFieldParams field;
  field.hill_amplitude_m = 0.8;
  field.hill_wavelength_m = 8.0;
  field.roughness_amplitude_m = 0.1;
  field.roughness_wavelength_m = 0.3;
  field.seed = 3;
  TerrainWorld world(offroad::sim::generate_height_field(field, nodes), nodes, {8, 2.0});
  const auto seed = 11u;
  OFFROAD_PRINT_SEED(seed);
  SimRandom rng(seed);
  int hits = 0;
  for (int i = 0; i < 300; ++i) {
    const double x = rng.uniform(-10, 10), y = rng.uniform(-10, 10);
    const Eigen::Vector3d o(x, y, world.ground_height(x, y) + rng.uniform(0.3, 2.0));
    const Eigen::Vector3d d = direction(rng.uniform(0, 6.283), rng.uniform(-0.6, 0.05));
    const auto fast = world.intersect_terrain(o, d, 25.0);
    const auto slow = marched(world, o, d, 25.0);
    ASSERT_EQ(fast.has_value(), slow.has_value()) << i;
    if (fast) {
      ++hits;
      // The march overshoots by at most one step.
      EXPECT_LE(*fast, *slow + 1e-9) << i;
      EXPECT_GE(*fast, *slow - 0.0021) << i;
    }
  }
  EXPECT_GT(hits, 150);
}

TEST(TerrainWorld, SingleCylinderHitDistance) {
  TerrainWorld world = plane_world(30.0, 0.2, 0.0, 0.0, 0.0);
  const double cx = 8.0, cy = 1.0, r = 0.4;
  world.add_obstacles({Obstacle::frustum(ObstacleKind::kTree, Eigen::Vector3d(cx, cy, 0.0), r, r, 6.0)});
  for (double az = -0.03; az <= 0.25; az += 0.01) {
    for (double elev : {-0.05, 0.0, 0.1, 0.3}) {
      const Eigen::Vector3d o(0.0, 0.0, 1.0);
      const Eigen::Vector3d d = direction(az, elev);
      // Horizontal circle intersection: |(o + s u) - c| = r with u the unit horizontal direction.
      const Eigen::Vector2d u(std::cos(az), std::sin(az)), oc(-cx, -cy);
      const double bq = oc.dot(u), cq = oc.squaredNorm() - r * r, disc = bq * bq - cq;
      std::optional<double> expected;
      if (disc >= 0.0) {
        const double s = -bq - std::sqrt(disc);
        const double t = s / std::cos(elev);
        const double z = o.z() + t * d.z();
        if (z >= 0.0 && z <= 6.0) expected = t;
      }
      const auto got = world.intersect_obstacles(o, d, 100.0);
      ASSERT_EQ(got.has_value(), expected.has_value()) << az << " " << elev;
      if (got) {
        EXPECT_NEAR(*got, *expected, 1e-9) << az << " " << elev;
      }
      // The combined query returns the nearer of trunk and ground.
      const double ground_t = elev < 0.0 ? o.z() / std::sin(-elev) : 1e9;
      const auto both = world.intersect(o, d, 100.0);
      if (expected || ground_t < 100.0) {
        ASSERT_TRUE(both);
        const double nearest = std::min(expected.value_or(1e9), ground_t);
        EXPECT_NEAR(*both, nearest, 1e-6 * nearest);
      } else {
        EXPECT_FALSE(both);
      }
    }
  }
}

TEST(TerrainWorld, ConeAndSphereHitDistances) {
  TerrainWorld world = plane_world(30.0, 0.2, 0.0, 0.0, 0.0);
  // A traffic cone: radius 0.17 at the base, 0.03 at 0.71 m.
  world.add_obstacles(
      {Obstacle::frustum(ObstacleKind::kCone, Eigen::Vector3d(5.0, 0.0, 0.0), 0.17, 0.03, 0.71),
       Obstacle::ellipsoid(ObstacleKind::kRock, Eigen::Vector3d(0.0, 6.0, 0.2), Eigen::Vector3d(0.5, 0.5, 0.5))});
  for (double z : {0.05, 0.3, 0.6, 0.7}) {
    const auto t = world.intersect(Eigen::Vector3d(0.0, 0.0, z), Eigen::Vector3d::UnitX(), 50.0);
    ASSERT_TRUE(t);
    EXPECT_NEAR(*t, 5.0 - (0.17 + (0.03 - 0.17) * z / 0.71), 1e-9) << z;
  }
  EXPECT_FALSE(world.intersect(Eigen::Vector3d(0.0, 0.0, 0.8), Eigen::Vector3d::UnitX(), 50.0));
  // Straight down onto the cone's top disc.
  const auto top = world.intersect(Eigen::Vector3d(5.01, 0.0, 2.0), -Eigen::Vector3d::UnitZ(), 50.0);
  ASSERT_TRUE(top);
  EXPECT_NEAR(*top, 2.0 - 0.71, 1e-9);
  // Sphere: horizontal ray at height 0.2 + 0.3 hits at 6 - sqrt(0.25 - 0.09) = 5.6.
  const auto rock = world.intersect(Eigen::Vector3d(0.0, 0.0, 0.5), Eigen::Vector3d::UnitY(), 50.0);
  ASSERT_TRUE(rock);
  EXPECT_NEAR(*rock, 5.6, 1e-9);
}

// Reference inside-test per primitive, written independently of Obstacle::intersect.
bool inside(const Obstacle& o, const Eigen::Vector3d& p) {
  if (o.shape == offroad::sim::ObstacleShape::kEllipsoid) {
    return ((p - o.position_m).cwiseQuotient(o.semi_axes_m)).squaredNorm() <= 1.0;
  }
  const double z = p.z() - o.position_m.z();
  if (z < 0.0 || z > o.height_m) return false;
  const double r = o.radius_bottom_m + (o.radius_top_m - o.radius_bottom_m) * z / o.height_m;
  return std::hypot(p.x() - o.position_m.x(), p.y() - o.position_m.y()) <= r;
}

TEST(TerrainWorld, ManyObstaclesMatchBruteForceMarchingAndClearance) {
  TerrainWorld world = plane_world(30.0, 0.2, 0.0, 0.0, -5.0);  // ground far below
  const auto seed = 21u;
  OFFROAD_PRINT_SEED(seed);
  SimRandom rng(seed);
  std::vector<Obstacle> obstacles;
  for (int i = 0; i < 60; ++i) {
    const double x = rng.uniform(-20, 20), y = rng.uniform(-20, 20);
    if (i % 3 == 0) {
      obstacles.push_back(
          Obstacle::ellipsoid(ObstacleKind::kRock, Eigen::Vector3d(x, y, rng.uniform(-1, 1)),
                              Eigen::Vector3d(rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.5))));
    } else {
      obstacles.push_back(Obstacle::frustum(ObstacleKind::kTree, Eigen::Vector3d(x, y, rng.uniform(-2, 0)),
                                            rng.uniform(0.1, 1.5), rng.uniform(0.0, 1.5), rng.uniform(0.5, 4)));
    }
  }
  world.add_obstacles(obstacles);
  int hits = 0;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d o(rng.uniform(-25, 25), rng.uniform(-25, 25), rng.uniform(-1, 2));
    const Eigen::Vector3d d = direction(rng.uniform(0, 6.283), rng.uniform(-0.4, 0.4));
    const double range = 30.0;
    // Candidates: obstacles whose footprint circle comes near the ray's horizontal segment.
    std::vector<const Obstacle*> near;
    const Eigen::Vector2d a = o.head<2>(), b = (o + range * d).head<2>();
    for (const auto& ob : obstacles) {
      const Eigen::Vector2d c = ob.position_m.head<2>();
      const double s = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      if ((a + s * (b - a) - c).norm() <= ob.footprint_radius_m() + 0.01) near.push_back(&ob);
    }
    std::optional<double> slow;
    for (double t = 0.0; t <= range && !slow; t += 0.002) {
      for (const Obstacle* ob : near) {
        if (inside(*ob, o + t * d)) {
          slow = t;
          break;
        }
      }
    }
    const auto fast = world.intersect_obstacles(o, d, range);
    ASSERT_EQ(fast.has_value(), slow.has_value()) << i;
    if (fast) {
      ++hits;
      EXPECT_LE(*fast, *slow + 1e-9) << i;
      EXPECT_GE(*fast, *slow - 0.00201) << i;
    }
  }
  EXPECT_GT(hits, 40);
  // Clearance against a scan of every obstacle footprint: a frustum's base circle (exact), an
  // ellipsoid's horizontal ellipse (the ground is far below, so all of it stands above the ground),
  // here sampled at 4000 points; clearance() uses a 32-point outline, a few millimetres off.
  std::vector<std::vector<Eigen::Vector2d>> ellipses(obstacles.size());
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& ob = obstacles[k];
    if (ob.shape != offroad::sim::ObstacleShape::kEllipsoid) continue;
    for (int j = 0; j < 4000; ++j) {
      const double a = 2.0 * 3.141592653589793 * j / 4000;
      ellipses[k].emplace_back(ob.position_m.x() + ob.semi_axes_m.x() * std::cos(a),
                               ob.position_m.y() + ob.semi_axes_m.y() * std::sin(a));
    }
  }
  for (int i = 0; i < 500; ++i) {
    const double x = rng.uniform(-25, 25), y = rng.uniform(-25, 25);
    double expected = 3.0;
    bool exact = true;
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
      const Obstacle& ob = obstacles[k];
      double d = std::hypot(x - ob.position_m.x(), y - ob.position_m.y()) - ob.footprint_radius_m();
      if (!ellipses[k].empty()) {
        d = 1e9;
        for (const auto& p : ellipses[k]) d = std::min(d, std::hypot(x - p.x(), y - p.y()));
        const double u = (x - ob.position_m.x()) / ob.semi_axes_m.x(), v = (y - ob.position_m.y()) / ob.semi_axes_m.y();
        if (u * u + v * v < 1.0) d = -d;
      }
      if (d < expected) {
        expected = d;
        exact = ellipses[k].empty();
      }
    }
    EXPECT_NEAR(world.clearance(x, y, 3.0), expected, exact ? 1e-12 : 0.03) << x << " " << y;
  }
}

// A rock seated on a steep slope the way the scenarios seat rocks (its centre at the lowest ground
// under it) is buried on its uphill side: only the part whose top is more than
// drive_over_height_m above the ground counts. Reference: a 5 mm grid over the rock's footprint,
// marking the points where its top is that high above the plane, and the distance to the nearest
// marked point.
TEST(TerrainWorld, ClearanceOfARockOnASlopeCountsOnlyItsPartAboveTheGround) {
  const double slope = 0.5, r = 0.8, semi_z = 0.55;
  const double drive_over = offroad::sim::TerrainWorldParams{}.drive_over_height_m;
  EXPECT_EQ(drive_over, 0.1);
  TerrainWorld world = plane_world(10.0, 0.1, slope, 0.0, 0.0);  // z = 0.5 x: uphill towards +x
  const double cz = world.min_ground_around(0.0, 0.0, r);
  EXPECT_NEAR(cz, -slope * r, 1e-6);
  world.add_obstacles(
      {Obstacle::ellipsoid(ObstacleKind::kRock, Eigen::Vector3d(0.0, 0.0, cz), Eigen::Vector3d(r, r, semi_z))});
  std::vector<Eigen::Vector2d> above;
  const double step = 0.005;
  for (double y = -r; y <= r; y += step) {
    for (double x = -r; x <= r; x += step) {
      const double q = 1.0 - (x * x + y * y) / (r * r);
      if (q > 0.0 && cz + semi_z * std::sqrt(q) > slope * x + drive_over) above.emplace_back(x, y);
    }
  }
  ASSERT_GT(above.size(), 1000u);
  double uphill_reach = 0.0;
  for (const auto& p : above) uphill_reach = std::max(uphill_reach, p.x());
  EXPECT_LT(uphill_reach, 0.5 * r);  // buried well inside its footprint circle on the uphill side
  for (int i = 0; i < 72; ++i) {
    for (const double dist : {1.0, 1.5, 2.5}) {
      const double a = 2.0 * 3.141592653589793 * i / 72;
      const double x = dist * std::cos(a), y = dist * std::sin(a);
      double expected = 1e9;
      for (const auto& p : above) expected = std::min(expected, std::hypot(x - p.x(), y - p.y()));
      EXPECT_NEAR(world.clearance(x, y, 5.0), expected, 0.01) << x << " " << y;
    }
  }
  // Uphill, one metre from the centre, the old footprint-circle answer (0.2 m) is far too small.
  EXPECT_GT(world.clearance(1.0, 0.0, 5.0), 1.0 - uphill_reach - 0.01);
  EXPECT_GT(world.clearance(1.0, 0.0, 5.0), 0.2 + 0.3);
  // Inside the part above the ground the clearance is negative; over the buried part positive.
  EXPECT_LT(world.clearance(-0.3, 0.0, 5.0), 0.0);
  EXPECT_GT(world.clearance(0.7, 0.0, 5.0), 0.0);
  // A rock whose top stays within drive_over_height_m of the ground everywhere does not count at
  // all; with the height set to 0, every part above the ground counts.
  const auto flat_rock = [&](double ground_z, double drive_over_m) {
    const auto g = offroad::sim::test::square_nodes(10.0, 0.1);
    offroad::sim::TerrainWorldParams p;
    p.drive_over_height_m = drive_over_m;
    TerrainWorld flat(offroad::sim::test::sample(g, [=](double, double) { return ground_z; }), g, p);
    flat.add_obstacles(
        {Obstacle::ellipsoid(ObstacleKind::kRock, Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(r, r, semi_z))});
    return flat.clearance(2.0, 0.0, 5.0);
  };
  EXPECT_EQ(flat_rock(0.5, 0.1), 5.0);  // 5 cm above the ground at its highest
  EXPECT_EQ(flat_rock(0.6, 0.0), 5.0);  // buried
  // 5 cm above the ground with the height at 0: the part where the top is above z = 0.5, a disk of
  // radius r sqrt(1 - (0.5 / 0.55)^2).
  EXPECT_NEAR(flat_rock(0.5, 0.0), 2.0 - r * std::sqrt(1.0 - (0.5 / semi_z) * (0.5 / semi_z)), 0.005);
  EXPECT_NEAR(flat_rock(-1.0, 0.1), 2.0 - r, 0.005);  // a rock standing free: its footprint ellipse
}

TEST(TerrainWorld, GroundQueriesMatchTheSamples) {
  const auto nodes = square_nodes(5.0, 0.5);
  offroad::sim::HeightFieldParams field;
  field.seed = 5;
  field.hill_amplitude_m = 1.0;
  field.hill_wavelength_m = 6.0;
  const auto heights = offroad::sim::generate_height_field(field, nodes);
  const TerrainWorld world(heights, nodes);
  // At the nodes the ground is the sample.
  for (int iy = 0; iy < nodes.height; iy += 3) {
    for (int ix = 0; ix < nodes.width; ix += 3) {
      EXPECT_NEAR(world.ground_height(-5.0 + 0.5 * ix, -5.0 + 0.5 * iy), heights(iy, ix), 1e-6);
    }
  }
  // The gradient is the derivative of the interpolant (central differences inside a cell).
  for (double x = -4.1; x < 4.0; x += 0.73) {
    for (double y = -4.2; y < 4.0; y += 0.61) {
      const double e = 1e-5;
      const Eigen::Vector2d g = world.ground_gradient(x, y);
      EXPECT_NEAR(g.x(), (world.ground_height(x + e, y) - world.ground_height(x - e, y)) / (2 * e), 1e-4);
      EXPECT_NEAR(g.y(), (world.ground_height(x, y + e) - world.ground_height(x, y - e)) / (2 * e), 1e-4);
    }
  }
}

TEST(TerrainWorld, RejectsBadInput) {
  const auto nodes = square_nodes(2.0, 0.5);
  offroad::GridArray<float> h = offroad::GridArray<float>::Zero(nodes.height, nodes.width);
  h(2, 3) = std::numeric_limits<float>::quiet_NaN();
  try {
    TerrainWorld bad(h, nodes);
    FAIL() << "NaN heights accepted";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "heights");
  }
  try {
    TerrainWorld bad(offroad::GridArray<float>::Zero(nodes.height, nodes.width), nodes, {0, 2.0});
    FAIL() << "block_cells 0 accepted";
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), "block_cells");
  }
  TerrainWorld world(offroad::GridArray<float>::Zero(nodes.height, nodes.width), nodes);
  EXPECT_THROW(world.add_obstacles({Obstacle::frustum(ObstacleKind::kPost, Eigen::Vector3d::Zero(), 0.2, 0.2, 0.0)}),
               offroad::InvalidParameter);
}

}  // namespace
