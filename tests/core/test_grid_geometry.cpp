#include <gtest/gtest.h>

#include <cmath>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"

namespace {

TEST(GridGeometry, CentredViewFollowsDesignConvention) {
  // Vehicle at (-0.3, 10.1) with 0.2 m cells: floor(-1.5) = -2, floor(50.5) = 50.
  const auto g = offroad::GridGeometry::centred_on(-0.3, 10.1, 512, 0.2);
  EXPECT_EQ(g.origin_gx, -2 - 256);
  EXPECT_EQ(g.origin_gy, 50 - 256);
  // The vehicle sits in view cell (N/2, N/2).
  const Eigen::Vector2i c = g.cell_of(-0.3, 10.1);
  EXPECT_EQ(c.x(), 256);
  EXPECT_EQ(c.y(), 256);
  // Cell centres map back into their own cell.
  for (int i : {0, 1, 255, 256, 511}) {
    const Eigen::Vector2d p = g.cell_center(i, 511 - i);
    EXPECT_EQ(g.cell_of(p.x(), p.y()), Eigen::Vector2i(i, 511 - i));
  }
  EXPECT_TRUE(g.contains(0, 511));
  EXPECT_FALSE(g.contains(-1, 0));
  EXPECT_FALSE(g.contains(0, 512));
}

TEST(GridGeometry, NegativeCoordinatesUseFloor) {
  offroad::GridGeometry g;
  g.width = g.height = 4;
  g.resolution_m = 0.5;
  EXPECT_EQ(g.cell_of(-0.01, -0.49), Eigen::Vector2i(-1, -1));
  EXPECT_EQ(g.cell_of(-0.5, 0.0), Eigen::Vector2i(-1, 0));
  EXPECT_EQ(g.cell_of(0.49, 1.99), Eigen::Vector2i(0, 3));
}

TEST(Lethal, InfinityAndNanAreLethal) {
  EXPECT_TRUE(offroad::is_lethal(offroad::kLethalCost));
  EXPECT_TRUE(offroad::is_lethal(std::nanf("")));
  EXPECT_FALSE(offroad::is_lethal(1e30f));
  EXPECT_FALSE(offroad::is_lethal(0.0f));
}

}  // namespace

namespace {

TEST(GridView, IndexesRowMajorArraysByCell) {
  offroad::GridArray<float> a(3, 4);  // 3 rows (iy), 4 columns (ix)
  for (int iy = 0; iy < 3; ++iy)
    for (int ix = 0; ix < 4; ++ix) a(iy, ix) = static_cast<float>(10 * iy + ix);
  offroad::GridGeometry g;
  g.width = 4;
  g.height = 3;
  g.resolution_m = 0.5;
  const offroad::CostView view(a, g);
  EXPECT_EQ(view(3, 2), 23.0f);
  EXPECT_EQ(view(0, 1), 10.0f);
  EXPECT_EQ(view.row(2)[1], 21.0f);
  EXPECT_EQ(view.stride(), 4);
}

}  // namespace
