#pragma once
// Small worlds with analytic answers, shared by the simulator tests.
#include <gtest/gtest.h>

#include <functional>
#include <initializer_list>
#include <string>
#include <utility>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/sim/terrain_world.hpp"
#include "offroad/sim/unset_parameter.hpp"

namespace offroad::sim::test {

/// Nodes covering [-half, half]^2 at `res`.
inline GridGeometry square_nodes(double half_m, double res_m) {
  GridGeometry g;
  g.resolution_m = res_m;
  g.origin_gx = static_cast<std::int64_t>(std::lround(-half_m / res_m));
  g.origin_gy = g.origin_gx;
  g.width = static_cast<int>(std::lround(2.0 * half_m / res_m)) + 1;
  g.height = g.width;
  return g;
}

/// Heights sampled from f(x, y) at the nodes.
inline GridArray<float> sample(const GridGeometry& g, const std::function<double(double, double)>& f) {
  GridArray<float> h(g.height, g.width);
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      h(iy, ix) = static_cast<float>(f(g.origin_x_m() + ix * g.resolution_m, g.origin_y_m() + iy * g.resolution_m));
    }
  }
  return h;
}

/// A world whose ground is the plane z = a x + b y + c (exact under bilinear interpolation when
/// the heights are representable).
inline TerrainWorld plane_world(double half_m, double res_m, double a, double b, double c) {
  const auto g = square_nodes(half_m, res_m);
  return TerrainWorld(sample(g, [=](double x, double y) { return a * x + b * y + c; }), g);
}

/// The parameter validate() names when it rejects `params` ("(accepted)" when it accepts them);
/// a rejection whose message does not say "unset" fails the test.
template <typename Params>
std::string rejected_unset_field(const Params& params) {
  try {
    params.validate();
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("unset"), std::string::npos) << e.what();
    return e.parameter();
  }
  return "(accepted)";
}

/// Unsets each field of the complete `params` in turn: validate() must name exactly that field.
template <typename Params>
void expect_each_unset_field_named(const Params& params,
                                   std::initializer_list<std::pair<double Params::*, const char*>> fields) {
  for (const auto& [field, name] : fields) {
    Params p = params;
    p.*field = kUnset;
    EXPECT_EQ(rejected_unset_field(p), name);
  }
}

}  // namespace offroad::sim::test
