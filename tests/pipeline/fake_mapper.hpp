#pragma once
// A mapper whose cost map a test writes by hand, for the pipeline tests: 200 x 200 cells of
// 0.2 m centred on (0, 0); update() only records the pose it was given.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"

namespace offroad::testing {

struct FakeMapper {
  GridGeometry geometry = GridGeometry::centred_on(0.0, 0.0, 200, 0.2);
  GridArray<float> cost = GridArray<float>::Constant(200, 200, 0.1f);
  int updates = 0;
  Eigen::Isometry3f last_pose = Eigen::Isometry3f::Identity();

  template <typename Points>
  void update(const Points& /*points*/, const Eigen::Isometry3f& sensor_to_world) {
    ++updates;
    last_pose = sensor_to_world;
  }
  CostView cost_view() const { return CostView(cost.data(), cost.cols(), geometry); }
  void clear() { updates = 0; }
  void set_world(double x, double y, float c) {
    const Eigen::Vector2i i = geometry.cell_of(x, y);
    cost(i.y(), i.x()) = c;
  }
};

}  // namespace offroad::testing
