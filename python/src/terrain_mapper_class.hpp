#pragma once
// What every TerrainMapper<CostFn> shares in Python — update(), its copies of params / stats /
// geometry, the layers as read-only views, clear() — defined once for TerrainMapper<DefaultCost>
// (part mapping) and the Warthog's TerrainMapper<SlopeLimitedCost> (part pipeline), which differ
// only in their constructors.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>

#include "numpy_interop.hpp"
#include "offroad/compose/terrain_mapper.hpp"

namespace offroad::python {

namespace py = pybind11;

/// A method returning one layer of the mapper as a read-only (N, N) view that keeps it alive.
template <typename Mapper, typename T>
void def_mapper_layer(py::class_<Mapper>& cls, const char* name, const GridArray<T>& (Mapper::*layer)() const,
                      const char* doc) {
  cls.def(
      name, [layer](py::object self) { return grid_view((self.cast<const Mapper&>().*layer)(), self); }, doc);
}

/// Defines on `cls` every method of a TerrainMapper but its constructor.
template <typename Mapper>
void def_terrain_mapper_methods(py::class_<Mapper>& cls) {
  cls.def(
      "update",
      [](Mapper& self, const py::array& points, const py::array& sensor_to_world) {
        return with_points(points, "points", [&](const auto& xyz) -> TerrainMapperStats {
          const Eigen::Isometry3f pose = checked_pose<float>(sensor_to_world, "sensor_to_world");
          py::gil_scoped_release release;
          return self.update(xyz, pose);
        });
      },
      py::arg("points"), py::arg("sensor_to_world"),
      "One scan: points (N, 3) or (N, 4) float32 C-contiguous (metres, sensor frame; a 4th column is "
      "ignored) and the 4 x 4 sensor-to-world pose. Returns a copy of TerrainMapperStats. Releases the GIL.");
  cls.def(
      "params", [](const Mapper& self) { return self.params(); }, "a copy of the TerrainMapperParams in use");
  cls.def(
      "stats", [](const Mapper& self) { return self.stats(); }, "a copy of what the last update() did");
  cls.def(
      "geometry", [](const Mapper& self) { return self.geometry(); }, "GridGeometry placing every layer (a copy)");
  cls.def(
      "scans_held", [](const Mapper& self) { return self.ring().scans_held(); },
      "scans in the ring (ring().scans_held())");
  cls.def("fused", &Mapper::fused, py::return_value_policy::reference_internal,
          "FusedLayers: fused max / min height, certainty, obstacle (views)");
  def_mapper_layer(cls, "height_filled", &Mapper::height_filled,
                   "filled max height, m (NaN unsupported), float32 view");
  def_mapper_layer(cls, "certainty_filled", &Mapper::certainty_filled,
                   "filled certainty (0 unsupported), float32 view");
  def_mapper_layer(cls, "slope", &Mapper::slope, "|grad H| of height_filled, m/m (NaN unknown), float32 view");
  def_mapper_layer(cls, "gradient_x", &Mapper::gradient_x, "dH/dx (towards increasing ix), m/m, float32 view");
  def_mapper_layer(cls, "gradient_y", &Mapper::gradient_y,
                   "dH/dy (towards increasing iy, world +y), m/m, float32 view");
  def_mapper_layer(cls, "step_height", &Mapper::step_height,
                   "fused max - min height, m (NaN unobserved), float32 view");
  def_mapper_layer(cls, "obstacle_mask", &Mapper::obstacle_mask,
                   "obstacle flags given to the cost function, uint8 view");
  def_mapper_layer(cls, "cost", &Mapper::cost, "inflated cost (inf = lethal), float32 view");
  cls.def("clear", &Mapper::clear, "Forgets every scan; the layers become unknown.");
}

}  // namespace offroad::python
