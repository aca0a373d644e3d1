// Part "mapping" of the Python module (python/CMakeLists.txt): ScanRasterizer and its ScanLayers,
// TerrainMapper<> (DefaultCost) with every parameter struct it composes, and BodyFilter.
//
// Invariants: every layer a mapper returns is a read-only view of the mapper's own buffer (sized
// at construction and never reallocated, so the view stays valid for the mapper's lifetime, which
// it extends); the GIL is released around rasterize() and update() only after every argument has
// been checked and converted.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "numpy_interop.hpp"
#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/mapping/body_filter.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"
#include "params_class.hpp"
#include "result_class.hpp"
#include "terrain_mapper_class.hpp"

namespace offroad::python {

namespace {

using Mapper = TerrainMapper<DefaultCost>;

void bind_grid_params(py::module_& m) {
  params_class<WrappingGridParams>(m, "WrappingGridParams", "Size, resolution and ROI of a wrapping N x N map.")
      .def_readwrite("size_cells", &WrappingGridParams::size_cells, "N: the map holds N x N cells, in [1, 32768]")
      .def_readwrite("resolution_m", &WrappingGridParams::resolution_m, "edge of one cell, metres (> 0)")
      .def_readwrite("roi_size_cells", &WrappingGridParams::roi_size_cells,
                     "edge of the square ROI in cells, in [0, size_cells]; 0 means size_cells")
      .def("roi_cells", &WrappingGridParams::roi_cells, "the ROI edge in cells with 0 resolved to size_cells");

  params_class<ScanRasterizerParams>(m, "ScanRasterizerParams", "Configuration of a ScanRasterizer (Algorithm 1).")
      .def_readwrite("roi_radius_m", &ScanRasterizerParams::roi_radius_m,
                     "points farther than this horizontally from the sensor are not used, metres (> 0)")
      .def_readwrite("obstacle_threshold_m", &ScanRasterizerParams::obstacle_threshold_m,
                     "a cell is an obstacle when max - min height > this, metres (>= 0)")
      .def_readwrite("max_abs_coordinate_m", &ScanRasterizerParams::max_abs_coordinate_m,
                     "sensor-frame coordinates beyond +-this are absurd and skipped, metres (> 0)")
      .def_readwrite("use_avx2_if_available", &ScanRasterizerParams::use_avx2_if_available,
                     "run the per-point loops in the AVX2 build when the CPU has it (same bits)")
      .def_readwrite("use_avx512_if_available", &ScanRasterizerParams::use_avx512_if_available,
                     "the same with the AVX-512 build (needs use_avx2_if_available too; same bits)")
      .def_readwrite("max_abs_pose_height_m", &ScanRasterizerParams::max_abs_pose_height_m,
                     "a sensor pose with |world z| above this is rejected, metres (> 0)");

  params_class<NormalizedConvolutionParams>(m, "NormalizedConvolutionParams",
                                            "Hole filling by normalized convolution (certainty-weighted Gaussian).")
      .def_readwrite("sigma_cells", &NormalizedConvolutionParams::sigma_cells,
                     "standard deviation of the Gaussian applicability, cells (> 0)")
      .def_readwrite("radius_cells", &NormalizedConvolutionParams::radius_cells,
                     "half-width of the (2r+1) x (2r+1) kernel, cells, in [1, 64]")
      .def_readwrite("min_support", &NormalizedConvolutionParams::min_support,
                     "a hole is filled only where the weighted certainty around it is >= this, in (0, 1]")
      .def_readwrite("observed_min_certainty", &NormalizedConvolutionParams::observed_min_certainty,
                     "cells with certainty above this keep their values exactly, in [0, 1)")
      .def_readwrite("use_avx512_if_available", &NormalizedConvolutionParams::use_avx512_if_available,
                     "run the convolutions in the AVX-512 build when the CPU has it (same bits)");
}

void bind_cost_params(py::module_& m) {
  params_class<DefaultCostParams>(m, "DefaultCostParams", "The default cost function's weights (costs per cell).")
      .def_readwrite("slope_weight", &DefaultCostParams::slope_weight, "cost per m/m of slope |grad H| (>= 0)")
      .def_readwrite("uncertainty_weight", &DefaultCostParams::uncertainty_weight,
                     "cost per unit of uncertainty 1 - certainty (>= 0)")
      .def_readwrite("obstacle_cost", &DefaultCostParams::obstacle_cost, "cost of an obstacle cell (finite, > 0)")
      .def_readwrite("obstacle_step_height_m", &DefaultCostParams::obstacle_step_height_m,
                     "a step (max - min) above this makes an obstacle, metres (> 0)")
      .def_readwrite("lethal_step_height_m", &DefaultCostParams::lethal_step_height_m,
                     "a step above this is lethal, metres (>= obstacle_step_height_m; inf: never)")
      .def_readwrite("unknown_cost", &DefaultCostParams::unknown_cost,
                     "cost of a cell of unknown height or slope (>= 0; inf: lethal)");

  params_class<InflationParams>(m, "InflationParams", "Inflation of a cost grid by the robot's radius.")
      .def_readwrite("resolution_m", &InflationParams::resolution_m,
                     "cell size, metres (TerrainMapper overwrites it with grid.resolution_m)")
      .def_readwrite("robot_radius_m", &InflationParams::robot_radius_m, "radius of the robot's footprint, metres")
      .def_readwrite("obstacle_min_cost", &InflationParams::obstacle_min_cost,
                     "cells costing at least this (or lethal) are obstacle sources (> 0)")
      .def_readwrite("inflated_cost", &InflationParams::inflated_cost,
                     "least cost within robot_radius_m of a non-lethal obstacle source (finite, >= 0)")
      .def_readwrite("decay_distance_m", &InflationParams::decay_distance_m,
                     "decaying cost beyond the radius over this distance, metres (0: off)")
      .def_readwrite("decay_rate_per_m", &InflationParams::decay_rate_per_m, "decay rate beyond the radius, 1/m");

  params_class<CostMapParams>(m, "CostMapParams", "Cost composition and inflation.")
      .def_readwrite("inflation", &CostMapParams::inflation, "InflationParams (changed in place)")
      .def_readwrite("inflate", &CostMapParams::inflate, "false: the composed costs are published uninflated");
}

void bind_mapper_params(py::module_& m) {
  using P = TerrainMapperParams;
  params_class<P>(m, "TerrainMapperParams", "Configuration of a TerrainMapper: every component's parameters.")
      .def_readwrite("grid", &P::grid, "WrappingGridParams: map size, resolution, ROI (changed in place)")
      .def_readwrite("scans", &P::scans, "n: the number of scans fused, in [1, 1000]")
      .def_readwrite("rasterizer", &P::rasterizer, "ScanRasterizerParams (changed in place)")
      .def_readwrite("fill", &P::fill, "NormalizedConvolutionParams of the hole filling (changed in place)")
      .def_readwrite("cost", &P::cost, "DefaultCostParams (changed in place)")
      .def_readwrite("cost_map", &P::cost_map, "CostMapParams; its inflation.resolution_m follows grid")
      .def_readwrite("obstacle_fraction", &P::obstacle_fraction,
                     "a cell is an obstacle when its fused obstacle value is above this, in [0, 1)")
      .def_readwrite("rise_edge_m", &P::rise_edge_m,
                     "a cell with a 4-neighbour more than this higher is an obstacle, metres (inf: off)")
      .def_readwrite("min_push_distance_m", &P::min_push_distance_m,
                     "a scan closer than this to the last pushed one replaces the newest, metres (0: off)")
      .def_readwrite("max_replacements", &P::max_replacements, "at most this many replacements in a row, in [1, 1000]")
      .def_readwrite("lethal_memory_radius_m", &P::lethal_memory_radius_m,
                     "lethal cells within this distance stay lethal while unobserved, metres (0: off)");
}

void bind_stats(py::module_& m) {
  result_class<ScanStats>(m, "ScanStats", "What one rasterization did (point and cell counts).")
      .def_readonly("points_in", &ScanStats::points_in)
      .def_readonly("points_used", &ScanStats::points_used)
      .def_readonly("points_rejected", &ScanStats::points_rejected, "invalid + outside the ROI")
      .def_readonly("points_invalid", &ScanStats::points_invalid, "NaN, Inf, all-zero or absurd coordinates")
      .def_readonly("points_outside_roi", &ScanStats::points_outside_roi)
      .def_readonly("cells_observed", &ScanStats::cells_observed)
      .def_readonly("obstacle_cells", &ScanStats::obstacle_cells)
      .def_readonly("pose_valid", &ScanStats::pose_valid, "false: the pose was not finite; nothing rasterized");
  result_class<PushStats>(m, "PushStats", "What one push into the ring of scans did (cell counts).")
      .def_readonly("accepted", &PushStats::accepted)
      .def_readonly("cells_added", &PushStats::cells_added)
      .def_readonly("cells_outside_roi", &PushStats::cells_outside_roi)
      .def_readonly("cells_expired", &PushStats::cells_expired);
  result_class<NormalizedConvolutionStats>(m, "NormalizedConvolutionStats", "What one hole filling did (cells).")
      .def_readonly("observed", &NormalizedConvolutionStats::observed)
      .def_readonly("filled", &NormalizedConvolutionStats::filled)
      .def_readonly("unknown", &NormalizedConvolutionStats::unknown)
      .def_readonly("invalid", &NormalizedConvolutionStats::invalid);
  result_class<InflationStats>(m, "InflationStats", "What one inflation saw and did (cells).")
      .def_readonly("obstacle_sources", &InflationStats::obstacle_sources)
      .def_readonly("lethal_sources", &InflationStats::lethal_sources)
      .def_readonly("lethal", &InflationStats::lethal);
  result_class<CostMapStats>(m, "CostMapStats", "What one cost map update did.")
      .def_readonly("inflation", &CostMapStats::inflation)
      .def_readonly("lethal", &CostMapStats::lethal, "lethal cells in the published map");
  using S = TerrainMapperStats;
  result_class<S>(m, "TerrainMapperStats", "What the last TerrainMapper.update() did (a copy).")
      .def_readonly("scan", &S::scan, "ScanStats of the rasterization")
      .def_readonly("push", &S::push, "PushStats of the ring push (or replacement)")
      .def_readonly("replaced_newest", &S::replaced_newest)
      .def_readonly("fill", &S::fill, "NormalizedConvolutionStats of the hole filling")
      .def_readonly("cost", &S::cost, "CostMapStats of cost composition and inflation")
      .def_readonly("rise_edges", &S::rise_edges)
      .def_readonly("lethal_remembered", &S::lethal_remembered)
      .def_readonly("pose_valid", &S::pose_valid, "false: non-finite or absurd pose, nothing changed")
      .def_readonly("updated", &S::updated, "false: this update changed nothing (bad pose or no usable point)");
}

/// A read-only (N, N) view of one float field of a ScanLayers' wrapping storage (16-byte cells),
/// element [sy, sx] = storage cell (gx mod N, gy mod N); keeps `owner` alive.
py::array_t<float> storage_view(const ScanLayers& layers, ScanLayer layer, py::handle owner) {
  const ScanCell& first = layers.at_storage(0);
  const float* fields[] = {&first.max_height_m, &first.min_height_m, &first.certainty, &first.obstacle};
  const auto n = static_cast<py::ssize_t>(layers.size());
  const auto cell = static_cast<py::ssize_t>(sizeof(ScanCell));
  py::array_t<float> view({n, n}, {n * cell, cell}, fields[static_cast<int>(layer)], owner);
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

void bind_scan_layers(py::module_& m) {
  py::enum_<ScanLayer>(m, "ScanLayer", "Which layer of a ScanLayers to extract.")
      .value("kMaxHeight", ScanLayer::kMaxHeight)
      .value("kMinHeight", ScanLayer::kMinHeight)
      .value("kCertainty", ScanLayer::kCertainty)
      .value("kObstacle", ScanLayer::kObstacle);
  py::class_<ScanLayers>(m, "ScanLayers",
                         "One scan's max / min height, certainty and obstacle over an N x N wrapping map, as "
                         "ScanRasterizer.rasterize() writes them. Not thread-safe.")
      .def(py::init<const WrappingGridParams&>(), py::arg("params") = WrappingGridParams{})
      .def("size", &ScanLayers::size, "N, cells")
      .def("resolution_m", &ScanLayers::resolution_m, "cell edge, metres")
      .def("roi_geometry", &ScanLayers::roi_geometry, "GridGeometry of the scan's ROI (what extract() returns)")
      .def("finalized", &ScanLayers::finalized)
      .def("obstacle_cells", &ScanLayers::obstacle_cells)
      .def(
          "observed_cells",
          [](const ScanLayers& self) {
            const CellList cells = self.observed_cells();
            return py::array_t<std::int32_t>(static_cast<py::ssize_t>(cells.size()), cells.data);
          },
          "storage indices (sy * N + sx) of the observed cells, ordered by row (int32, a copy)")
      .def(
          "extract",
          [](const ScanLayers& self, ScanLayer layer) {
            GridArray<float> out;
            self.extract(layer, out);
            return py::array_t<float>({static_cast<py::ssize_t>(out.rows()), static_cast<py::ssize_t>(out.cols())},
                                      out.data());
          },
          py::arg("layer"),
          "The ROI of one layer as a new (roi, roi) float32 array [iy, ix] placed by roi_geometry(): unknown "
          "height NaN, unknown certainty / obstacle 0 (a copy, as in C++)")
      .def(
          "storage_view",
          [](py::object self, ScanLayer layer) { return storage_view(self.cast<const ScanLayers&>(), layer, self); },
          py::arg("layer"),
          "Read-only zero-copy (N, N) float32 view of one field of the wrapping storage, [sy, sx] = global cell "
          "(gx mod N, gy mod N); empty cells hold max -inf, min +inf, certainty 0, obstacle 0. Aliases the "
          "buffer: the next rasterize() changes it.");
}

void bind_rasterizer(py::module_& m) {
  py::class_<ScanRasterizer>(m, "ScanRasterizer",
                             "Algorithm 1: points in the sensor frame and a sensor-to-world pose in, a fresh "
                             "ScanLayers out. Not thread-safe.")
      .def(py::init<const ScanRasterizerParams&>(), py::arg("params") = ScanRasterizerParams{})
      .def(
          "params", [](const ScanRasterizer& self) { return self.params(); }, "a copy of the parameters")
      .def("uses_avx2", &ScanRasterizer::uses_avx2)
      .def("uses_avx512", &ScanRasterizer::uses_avx512)
      .def(
          "rasterize",
          [](ScanRasterizer& self, const py::array& points, const py::array& sensor_to_world, ScanLayers& out) {
            return with_points(points, "points", [&](const auto& xyz) -> ScanStats {
              const Eigen::Isometry3f pose = checked_pose<float>(sensor_to_world, "sensor_to_world");
              py::gil_scoped_release release;
              return self.rasterize(xyz, pose, out);
            });
          },
          py::arg("points"), py::arg("sensor_to_world"), py::arg("out"),
          "Resets `out` to a fresh scan centred on the sensor's x, y and rasterizes `points` ((N, 3) or (N, 4) "
          "float32 C-contiguous, metres, sensor frame) with the 4 x 4 sensor-to-world pose. Returns ScanStats. "
          "Releases the GIL.");
}

void bind_fused_layers(py::module_& m) {
  auto layer = [](GridArray<float> FusedLayers::*field) {
    return [field](py::object self) { return grid_view(self.cast<const FusedLayers&>().*field, self); };
  };
  py::class_<FusedLayers>(m, "FusedLayers",
                          "The fused layers of a TerrainMapper (a reference into it that keeps it alive); each is a "
                          "read-only (N, N) float32 view [iy, ix] that the next update() changes.")
      .def_property_readonly("max_height_m", layer(&FusedLayers::max_height_m), "fused max height, m (NaN unknown)")
      .def_property_readonly("min_height_m", layer(&FusedLayers::min_height_m), "fused min height, m (NaN unknown)")
      .def_property_readonly("certainty", layer(&FusedLayers::certainty), "weighted fraction of scans that saw it")
      .def_property_readonly("obstacle", layer(&FusedLayers::obstacle), "weighted fraction that marked it obstacle")
      .def_property_readonly(
          "geometry", [](const FusedLayers& self) { return self.geometry; }, "GridGeometry (a copy)");
}

void bind_mapper(py::module_& m) {
  py::class_<Mapper> cls(m, "TerrainMapper",
                         "The mapping half, one update() per scan: rasterize, ring of n scans, fuse, fill holes, "
                         "gradient, DefaultCost + inflation. Layers are read-only (N, N) views [iy, ix] of the "
                         "mapper's buffers, placed by geometry(), changed by the next update(). Not thread-safe.");
  cls.def(py::init<const TerrainMapperParams&>(), py::arg("params") = TerrainMapperParams{},
          "Raises InvalidParameter naming the field of a bad value.");
  def_terrain_mapper_methods(cls);
}

/// Vector3f fields of BodyFilterParams as (x, y, z) tuples of floats.
void def_vector3(py::class_<BodyFilterParams>& cls, const char* name, Eigen::Vector3f BodyFilterParams::*field,
                 const char* doc) {
  cls.def_property(
      name,
      [field](const BodyFilterParams& p) { return py::make_tuple((p.*field).x(), (p.*field).y(), (p.*field).z()); },
      [field, name](BodyFilterParams& p, const py::sequence& xyz) {
        if (xyz.size() != 3) throw py::value_error(std::string(name) + ": expected 3 numbers (x, y, z)");
        p.*field = Eigen::Vector3f(xyz[0].cast<float>(), xyz[1].cast<float>(), xyz[2].cast<float>());
      },
      doc);
}

void bind_body_filter(py::module_& m) {
  auto params = params_class<BodyFilterParams>(m, "BodyFilterParams",
                                               "The vehicle's body as an axis-aligned box in the sensor frame.");
  def_vector3(params, "min_m", &BodyFilterParams::min_m, "lower corner (x, y, z), metres; default +inf (empty box)");
  def_vector3(params, "max_m", &BodyFilterParams::max_m, "upper corner (x, y, z), metres; default -inf (empty box)");
  params.def("empty", &BodyFilterParams::empty, "true when the box holds no point (min > max on an axis)");
  py::class_<BodyFilter>(m, "BodyFilter", "Drops the returns of the vehicle's own body. Not thread-safe.")
      .def(py::init<const BodyFilterParams&, std::size_t>(), py::arg("params") = BodyFilterParams{},
           py::arg("reserve_points") = 0)
      .def(
          "params", [](const BodyFilter& self) { return self.params(); }, "a copy of the parameters")
      .def("dropped", &BodyFilter::dropped, "points dropped by the last apply()")
      .def(
          "apply",
          [](BodyFilter& self, const py::array& points) {
            const BodyFilter::Points kept = with_points(points, "points", [&](const auto& xyz) {
              py::gil_scoped_release release;
              return self.apply(xyz);
            });
            // A copy: the filter's buffer is reallocated by a larger scan, so a view could dangle.
            return py::array_t<float>({static_cast<py::ssize_t>(kept.rows()), py::ssize_t{3}}, kept.data());
          },
          py::arg("points"), "The points outside the body, in order, as a new (K, 3) float32 array.");
}

}  // namespace

void bind_mapping(py::module_& m) {
  bind_grid_params(m);
  bind_cost_params(m);
  bind_mapper_params(m);
  bind_stats(m);
  bind_scan_layers(m);
  bind_rasterizer(m);
  bind_fused_layers(m);
  bind_mapper(m);
  bind_body_filter(m);
}

}  // namespace offroad::python
