// Part "costmap" of the Python module (python/CMakeLists.txt): the ROS interop exporters of
// costmap/ros_export.hpp — a cost map as Nav2 Costmap2D bytes and as nav_msgs/OccupancyGrid
// values, each a numpy array shaped (height, width) (the message's data reshaped: row 0 at the
// lowest y) with the message's geometry.
//
// Invariants: every argument is checked (dtype, shape, layout, writeability) with the GIL held;
// the export itself runs with the GIL released and touches only the checked buffers. An `out=`
// array is written in place and returned, so a caller exporting every cycle allocates nothing.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>

#include "numpy_interop.hpp"
#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/costmap/default_cost.hpp"
#include "offroad/costmap/ros_export.hpp"
#include "offroad/costmap/slope_limited_cost.hpp"
#include "params_class.hpp"

namespace offroad::python {

namespace {

/// The Warthog preset's mapper (presets/warthog_vlp32c/pipeline.hpp's WarthogTerrainMapper),
/// named here without that header: it would bring the whole pipeline into this file's compile.
using WarthogMapper = TerrainMapper<SlopeLimitedCost>;

/// The array an export writes: a new (rows, cols) array of T when `out` is None, else `out`
/// itself after checking it is a writeable C-contiguous (rows, cols) array of exactly T
/// (TypeError / ValueError naming `out`).
template <typename T>
py::array_t<T> output_grid(const py::object& out, int rows, int cols) {
  if (out.is_none()) return py::array_t<T>({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(cols)});
  if (!py::isinstance<py::array>(out)) {
    throw py::type_error("out: expected a numpy array of dtype " + py::str(py::dtype::of<T>()).cast<std::string>() +
                         " or None, got " + py::str(py::type::of(out).attr("__name__")).cast<std::string>());
  }
  const auto array = py::reinterpret_borrow<py::array>(out);
  require_dtype<T>(array, "out");
  if (array.ndim() != 2 || array.shape(0) != rows || array.shape(1) != cols) {
    throw py::value_error("out: expected shape (" + std::to_string(rows) + ", " + std::to_string(cols) +
                          ") of the cost map, got " + shape_text(array));
  }
  require_c_contiguous(array, "out");
  if (!array.writeable()) throw py::value_error("out: must be writeable");
  return py::reinterpret_borrow<py::array_t<T>>(array);
}

/// Runs `exporter(data, size)` (returning the RosGridGeometry) into output_grid(out, rows, cols)
/// with the GIL released; returns (array, geometry).
template <typename T, typename Exporter>
std::pair<py::array_t<T>, RosGridGeometry> run_export(const py::object& out, int rows, int cols,
                                                      const Exporter& exporter) {
  py::array_t<T> result = output_grid<T>(out, rows, cols);
  T* data = result.mutable_data();
  const std::size_t size = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  RosGridGeometry geometry;
  {
    py::gil_scoped_release release;
    geometry = exporter(data, size);
  }
  return {result, geometry};
}

/// A float32 (height, width) cost array as the CostView placed by `geometry` (no copy);
/// TypeError / ValueError naming `costs`, ValueError naming `geometry` when the sizes differ.
CostView checked_costs(const py::array& costs, const GridGeometry& geometry) {
  const CheckedGrid<float> grid = checked_grid<float>(costs, "costs");
  if (grid.rows != geometry.height || grid.cols != geometry.width) {
    throw py::value_error("geometry: its height x width (" + std::to_string(geometry.height) + ", " +
                          std::to_string(geometry.width) + ") must be the shape of costs, " + shape_text(costs));
  }
  return CostView(grid.data, grid.cols, geometry);
}

/// One layer of `layers` (a dict) as a view placed like `costs`: an array of exactly T of the
/// costs' shape, C-contiguous (TypeError / ValueError naming `layers['name']`). An absent optional
/// layer is an empty view (read as NaN / no obstacle, as CostMap reads it).
template <typename T>
GridView<const T> checked_layer(const py::dict& layers, const char* name, const CostView& costs, bool required) {
  const std::string label = std::string("layers['") + name + "']";
  if (!layers.contains(name)) {
    if (required) throw py::value_error(label + ": required (height, certainty and slope are)");
    return {};
  }
  const py::object value = layers[name];
  if (!py::isinstance<py::array>(value)) throw py::type_error(label + ": expected a numpy array");
  const CheckedGrid<T> grid = checked_grid<T>(py::reinterpret_borrow<py::array>(value), label.c_str());
  if (grid.rows != costs.height() || grid.cols != costs.width()) {
    throw py::value_error(label + ": expected the shape of costs (" + std::to_string(costs.height()) + ", " +
                          std::to_string(costs.width()) + "), got " +
                          shape_text(py::reinterpret_borrow<py::array>(value)));
  }
  return GridView<const T>(grid.data, grid.cols, costs.geometry());
}

/// The CostLayers of a dict {height, certainty, slope[, step_height][, obstacle]} (float32; the
/// obstacle flags uint8); any other key is refused (ValueError naming it), so a misspelt optional
/// layer is never silently absent.
CostLayers checked_layers(const py::dict& layers, const CostView& costs) {
  for (const auto& item : layers) {
    const std::string key = py::str(item.first).cast<std::string>();
    if (key != "height" && key != "certainty" && key != "slope" && key != "step_height" && key != "obstacle") {
      throw py::value_error("layers: unknown layer '" + key + "' (height, certainty, slope, step_height, obstacle)");
    }
  }
  CostLayers out;
  out.height = checked_layer<float>(layers, "height", costs, true);
  out.certainty = checked_layer<float>(layers, "certainty", costs, true);
  out.slope = checked_layer<float>(layers, "slope", costs, true);
  out.step_height = checked_layer<float>(layers, "step_height", costs, false);
  out.obstacle = checked_layer<std::uint8_t>(layers, "obstacle", costs, false);
  return out;
}

constexpr const char* kLayeredDoc =
    "The export of a cost array composed by DefaultCost(cost_params) from `layers` (a dict of arrays of\n"
    "the costs' shape: 'height', 'certainty', 'slope' float32, optional 'step_height' float32 and\n"
    "'obstacle' uint8), so 253 (lethal by inflation only) and 255 (nothing known: height, slope and step\n"
    "NaN, certainty not > 0, no obstacle) are recognised as for a TerrainMapper. Returns (array,\n"
    "RosGridGeometry). Raises InvalidParameter naming a field of cost_params or mapping.";

/// The layered exporters: costs composed by DefaultCost from explicit layers (any CostMap's).
void def_layered_exports(py::module_& m) {
  m.def(
      "export_nav2_costmap",
      [](const py::array& costs, const GridGeometry& geometry, const py::dict& layers,
         const DefaultCostParams& cost_params, const Nav2CostMapping& mapping, const py::object& out) {
        const CostView view = checked_costs(costs, geometry);
        const CostLayers checked = checked_layers(layers, view);
        const DefaultCost cost_fn(cost_params);
        return run_export<std::uint8_t>(out, view.height(), view.width(), [&](std::uint8_t* data, std::size_t size) {
          return export_nav2_costmap(view, checked, cost_fn, mapping, data, size);
        });
      },
      py::arg("costs"), py::arg("geometry"), py::arg("layers"), py::arg("cost_params"),
      py::arg("mapping") = Nav2CostMapping{}, py::kw_only(), py::arg("out") = py::none(), kLayeredDoc);
  m.def(
      "export_occupancy_grid",
      [](const py::array& costs, const GridGeometry& geometry, const py::dict& layers,
         const DefaultCostParams& cost_params, const Nav2CostMapping& mapping, const py::object& out) {
        const CostView view = checked_costs(costs, geometry);
        const CostLayers checked = checked_layers(layers, view);
        const DefaultCost cost_fn(cost_params);
        return run_export<std::int8_t>(out, view.height(), view.width(), [&](std::int8_t* data, std::size_t size) {
          return export_occupancy_grid(view, checked, cost_fn, mapping, data, size);
        });
      },
      py::arg("costs"), py::arg("geometry"), py::arg("layers"), py::arg("cost_params"),
      py::arg("mapping") = Nav2CostMapping{}, py::kw_only(), py::arg("out") = py::none(), kLayeredDoc);
}

constexpr const char* kNav2CostsDoc =
    "Nav2 Costmap2D bytes of a float32 cost array (shape (height, width), element [iy, ix]) placed by\n"
    "`geometry`: lethal (inf or NaN) -> 254, finite costs scaled by `mapping` to 0..252; no 253 or 255\n"
    "(those need the layers: pass a TerrainMapper instead). Returns (uint8 array (height, width), row 0\n"
    "at the lowest y = the message's data reshaped, RosGridGeometry). `out`: a uint8 array of that shape\n"
    "written in place and returned. Raises InvalidParameter naming the mapping's field.";
constexpr const char* kNav2MapperDoc =
    "Nav2 Costmap2D bytes of a TerrainMapper's published cost map, with its layers and cost function:\n"
    "254 a lethal source, 253 lethal through inflation only, 255 nothing known of the cell, else the\n"
    "scaled cost 0..252 (docs/costmap.md). Valid until the mapper's next update(); do not update the\n"
    "mapper from another thread meanwhile. Returns (uint8 array (height, width), RosGridGeometry).";
constexpr const char* kOccupancyCostsDoc =
    "nav_msgs/OccupancyGrid values (int8: 0..100, -1 unknown) of a float32 cost array placed by\n"
    "`geometry`: export_nav2_costmap's bytes translated as nav2 publishes them (0 -> 0, 1..252 ->\n"
    "1 + 97 (b - 1) // 251, 253 -> 99, 254 -> 100, 255 -> -1). Returns (int8 array (height, width),\n"
    "RosGridGeometry). `out`: an int8 array of that shape written in place and returned.";
constexpr const char* kOccupancyMapperDoc =
    "nav_msgs/OccupancyGrid values of a TerrainMapper's cost map, with 99 (inscribed) and -1 (unknown)\n"
    "from its layers. Returns (int8 array (height, width), RosGridGeometry).";

/// The two exporters of a TerrainMapper-like `Mapper` (its lethal-before-inflation and unknown
/// cells recognised from its layers), as overloads of the array exporters.
template <typename Mapper>
void def_mapper_exports(py::module_& m) {
  m.def(
      "export_nav2_costmap",
      [](const Mapper& mapper, const Nav2CostMapping& mapping, const py::object& out) {
        const GridGeometry& g = mapper.geometry();
        return run_export<std::uint8_t>(out, g.height, g.width, [&](std::uint8_t* data, std::size_t size) {
          return export_nav2_costmap(mapper, mapping, data, size);
        });
      },
      py::arg("mapper"), py::arg("mapping") = Nav2CostMapping{}, py::kw_only(), py::arg("out") = py::none(),
      kNav2MapperDoc);
  m.def(
      "export_occupancy_grid",
      [](const Mapper& mapper, const Nav2CostMapping& mapping, const py::object& out) {
        const GridGeometry& g = mapper.geometry();
        return run_export<std::int8_t>(out, g.height, g.width, [&](std::int8_t* data, std::size_t size) {
          return export_occupancy_grid(mapper, mapping, data, size);
        });
      },
      py::arg("mapper"), py::arg("mapping") = Nav2CostMapping{}, py::kw_only(), py::arg("out") = py::none(),
      kOccupancyMapperDoc);
}

/// The exporters of a bare cost array (the CostView overloads).
void def_array_exports(py::module_& m) {
  m.def(
      "export_nav2_costmap",
      [](const py::array& costs, const GridGeometry& geometry, const Nav2CostMapping& mapping, const py::object& out) {
        const CostView view = checked_costs(costs, geometry);
        return run_export<std::uint8_t>(out, view.height(), view.width(), [&](std::uint8_t* data, std::size_t size) {
          return export_nav2_costmap(view, mapping, data, size);
        });
      },
      py::arg("costs"), py::arg("geometry"), py::arg("mapping") = Nav2CostMapping{}, py::kw_only(),
      py::arg("out") = py::none(), kNav2CostsDoc);
  m.def(
      "export_occupancy_grid",
      [](const py::array& costs, const GridGeometry& geometry, const Nav2CostMapping& mapping, const py::object& out) {
        const CostView view = checked_costs(costs, geometry);
        return run_export<std::int8_t>(out, view.height(), view.width(), [&](std::int8_t* data, std::size_t size) {
          return export_occupancy_grid(view, mapping, data, size);
        });
      },
      py::arg("costs"), py::arg("geometry"), py::arg("mapping") = Nav2CostMapping{}, py::kw_only(),
      py::arg("out") = py::none(), kOccupancyCostsDoc);
}

/// Nav2CostMapping, RosGridGeometry, ros_grid_geometry() and occupancy_value_of().
void def_export_types(py::module_& m) {
  params_class<Nav2CostMapping>(m, "Nav2CostMapping",
                                "How finite costs become Nav2 bytes 0..252: free_cost -> 0, max_cost -> 252, linear, "
                                "rounded to the nearest byte and clamped.")
      .def_readwrite("free_cost", &Nav2CostMapping::free_cost,
                     "costs at or below it are FREE_SPACE (0); finite, >= 0 (cost units, default 0)")
      .def_readwrite("max_cost", &Nav2CostMapping::max_cost,
                     "finite costs at or above it are MAX_NON_OBSTACLE (252); finite, > free_cost (default 100)")
      .def("scale", &Nav2CostMapping::scale, "bytes per unit of cost: float32(252 / (max_cost - free_cost))");

  py::class_<RosGridGeometry>(m, "RosGridGeometry",
                              "nav_msgs/MapMetaData of an export: the map-frame corner of cell (0, 0) (its lowest x "
                              "and y, metres; orientation identity), the cell edge (metres) and the size in cells. "
                              "Data are row-major, element iy * width + ix, row 0 at the lowest y.")
      .def_readonly("origin_x_m", &RosGridGeometry::origin_x_m, "x of the corner of cell (0, 0), metres")
      .def_readonly("origin_y_m", &RosGridGeometry::origin_y_m, "y of the corner of cell (0, 0), metres")
      .def_readonly("resolution_m", &RosGridGeometry::resolution_m, "cell edge, metres")
      .def_readonly("width", &RosGridGeometry::width, "cells along x")
      .def_readonly("height", &RosGridGeometry::height, "rows (cells along y)")
      .def("cells", &RosGridGeometry::cells, "width x height: the size of the message's data")
      .def("__eq__",
           [](const RosGridGeometry& a, const RosGridGeometry& b) {
             return a.origin_x_m == b.origin_x_m && a.origin_y_m == b.origin_y_m && a.resolution_m == b.resolution_m &&
                    a.width == b.width && a.height == b.height;
           })
      .def("__repr__", [](const py::object& self) { return fields_repr(self); });

  m.def("ros_grid_geometry", &ros_grid_geometry, py::arg("geometry"),
        "The RosGridGeometry of a grid placed by a GridGeometry (corner of cell (0, 0) = origin_g * resolution).");
  m.def(
      "occupancy_value_of",
      [](int nav2_cost) {
        if (nav2_cost < 0 || nav2_cost > 255) {
          throw py::value_error("nav2_cost: must be a byte in [0, 255], got " + std::to_string(nav2_cost));
        }
        return static_cast<int>(occupancy_value_of(static_cast<std::uint8_t>(nav2_cost)));
      },
      py::arg("nav2_cost"), "nav2's OccupancyGrid value (-1..100) of one Costmap2D byte.");
}

}  // namespace

void bind_costmap(py::module_& m) {
  def_export_types(m);
  m.attr("kNav2FreeSpace") = kNav2FreeSpace;
  m.attr("kNav2MaxNonObstacle") = kNav2MaxNonObstacle;
  m.attr("kNav2InscribedInflatedObstacle") = kNav2InscribedInflatedObstacle;
  m.attr("kNav2LethalObstacle") = kNav2LethalObstacle;
  m.attr("kNav2NoInformation") = kNav2NoInformation;
  m.attr("kOccupancyFree") = kOccupancyFree;
  m.attr("kOccupancyInscribed") = kOccupancyInscribed;
  m.attr("kOccupancyLethal") = kOccupancyLethal;
  m.attr("kOccupancyUnknown") = kOccupancyUnknown;
  def_array_exports(m);
  // DefaultCostParams is registered by the mapping part.
  def_layered_exports(m);
  // TerrainMapper<> and the Warthog's mapper are registered by the mapping (and pipeline) parts;
  // an overload whose type is not registered in this build is never chosen.
  def_mapper_exports<TerrainMapper<>>(m);
  def_mapper_exports<WarthogMapper>(m);
}

}  // namespace offroad::python
