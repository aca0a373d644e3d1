// Part "evaluation" of the Python module (python/CMakeLists.txt): the real-drive replay's
// measurements (evaluation/) and the readers that give them their input (io/scan_sequence.hpp,
// io/pose_file_reader.hpp, io/label_reader.hpp), on numpy arrays.
//
// Where the C++ takes a layer struct (ScanLayers, FusedLayers) or a mapper's views, the binding
// takes the layers as arrays placed by a GridGeometry, which is what a Python user holds.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "numpy_interop.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/evaluation/driven_cells.hpp"
#include "offroad/evaluation/height_error.hpp"
#include "offroad/evaluation/label_scoring.hpp"
#include "offroad/io/label_reader.hpp"
#include "offroad/io/pose_file_reader.hpp"
#include "offroad/io/scan_sequence.hpp"
#include "params_class.hpp"

namespace offroad::python {

namespace {

/// Throws ValueError naming `name` unless `g` places a non-empty grid at a positive resolution.
void check_geometry(const GridGeometry& g, const std::string& name) {
  if (g.width < 1 || g.height < 1 || !std::isfinite(g.resolution_m) || !(g.resolution_m > 0.0)) {
    throw py::value_error(name + ": needs width, height >= 1 and a finite resolution_m > 0");
  }
}

/// `array` (exactly T, shape (geometry.height, geometry.width), C order) as the view the library
/// reads, in place. TypeError / ValueError naming `name` or `geometry_name` otherwise.
template <typename T>
GridView<const T> placed_grid(const py::array& array, const char* name, const GridGeometry& geometry,
                              const std::string& geometry_name) {
  check_geometry(geometry, geometry_name);
  const CheckedGrid<T> grid = checked_grid<T>(array, name);
  if (grid.rows != geometry.height || grid.cols != geometry.width) {
    throw py::value_error(std::string(name) + ": shape " + shape_text(array) + " does not match " + geometry_name +
                          " (height " + std::to_string(geometry.height) + ", width " + std::to_string(geometry.width) +
                          ")");
  }
  return GridView<const T>(grid.data, grid.cols, geometry);
}

/// An (M, 2) float64 array of world (x, y) as the vector of points the library takes (a copy:
/// the C++ takes a std::vector). TypeError / ValueError naming `name`.
std::vector<Eigen::Vector2d> xy_points(const py::array& array, const char* name) {
  require_dtype<double>(array, name);
  if (array.ndim() != 2 || array.shape(1) != 2) {
    throw py::value_error(std::string(name) + ": expected shape (M, 2), got " + shape_text(array));
  }
  const auto rows = py::array_t<double>::ensure(array).unchecked<2>();
  std::vector<Eigen::Vector2d> points(static_cast<std::size_t>(rows.shape(0)));
  for (py::ssize_t i = 0; i < rows.shape(0); ++i) points[static_cast<std::size_t>(i)] = {rows(i, 0), rows(i, 1)};
  return points;
}

/// A 1-D array of exactly T (any stride) copied into the vector the library takes.
template <typename T>
std::vector<T> copied_vector(const py::array& array, const char* name) {
  require_dtype<T>(array, name);
  if (array.ndim() != 1) throw py::value_error(std::string(name) + ": expected a 1-D array, got " + shape_text(array));
  const auto values = py::array_t<T>::ensure(array).template unchecked<1>();
  std::vector<T> out(static_cast<std::size_t>(values.shape(0)));
  for (py::ssize_t i = 0; i < values.shape(0); ++i) out[static_cast<std::size_t>(i)] = values(i);
  return out;
}

/// A vector handed to numpy without a copy: the array owns it (through a capsule).
template <typename T>
py::array_t<T> owned_array(std::vector<T>&& values) {
  auto* held = new std::vector<T>(std::move(values));
  const py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(static_cast<py::ssize_t>(held->size()), held->data(), owner);
}

/// Points (x, y) as a new (P, 2) float64 array.
py::array_t<double> xy_array(const std::vector<Eigen::Vector2d>& points) {
  py::array_t<double> out({static_cast<py::ssize_t>(points.size()), py::ssize_t{2}});
  auto rows = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    rows(static_cast<py::ssize_t>(i), 0) = points[i].x();
    rows(static_cast<py::ssize_t>(i), 1) = points[i].y();
  }
  return out;
}

/// A rigid transform as a new 4 x 4 float64 array (row-major, [row, col]).
py::array_t<double> matrix_array(const Eigen::Isometry3d& t) {
  py::array_t<double> out({py::ssize_t{4}, py::ssize_t{4}});
  auto m = out.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = t.matrix()(r, c);
  }
  return out;
}

/// `path` as the C++ readers take it: a str or any os.PathLike.
std::string path_text(const py::object& path) {
  return py::module_::import("os").attr("fspath")(path).cast<std::string>();
}

void make_read_only(py::array& array) {
  py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
}

/// NextScanHeightError over arrays: the scan's max-height layer and the fused max-height layer,
/// each placed by a GridGeometry. The scan array is entered into a ScanLayers (cells in row-major
/// order [iy, ix], NaN = unobserved) and the fused array into a FusedLayers, both kept between
/// calls so that a run of scans of one size allocates once; then the library's add() measures.
class HeightErrorOnArrays {
 public:
  explicit HeightErrorOnArrays(std::size_t reserve_cells) : measure_(reserve_cells) {}

  std::size_t add(const GridView<const float>& scan, const GridView<const float>& fused,
                  const Eigen::Vector2d& sensor_xy, double radius_m) {
    load_scan(scan);
    fused_.geometry = fused.geometry();
    fused_.max_height_m = Eigen::Map<const GridArray<float>>(fused.data(), fused.height(), fused.width());
    return measure_.add(*scan_, fused_, sensor_xy, radius_m);
  }
  NextScanHeightError& measure() { return measure_; }

 private:
  void load_scan(const GridView<const float>& scan) {
    const GridGeometry& g = scan.geometry();
    const int n = std::max(g.width, g.height);
    if (!scan_ || scan_->size() != n || scan_->resolution_m() != g.resolution_m) {
      WrappingGridParams params;
      params.size_cells = n;
      params.resolution_m = g.resolution_m;
      scan_.emplace(params);
    }
    scan_->reset(RoiWindow{g.origin_gx, g.origin_gy, n});
    for (int iy = 0; iy < g.height; ++iy) {
      const float* row = scan.row(iy);
      for (int ix = 0; ix < g.width; ++ix) {
        if (std::isfinite(row[ix])) scan_->add_point(g.origin_gx + ix, g.origin_gy + iy, row[ix]);
      }
    }
  }

  NextScanHeightError measure_;
  std::optional<ScanLayers> scan_;
  FusedLayers fused_;
};

/// The largest grid edge HeightErrorOnArrays enters into a ScanLayers (WrappingGridParams' limit).
constexpr int kMaxScanEdge = 32768;

std::size_t add_height_error(HeightErrorOnArrays& self, const py::array& scan_max_height_m,
                             const GridGeometry& scan_geometry, const py::array& fused_max_height_m,
                             const GridGeometry& fused_geometry, const std::array<double, 2>& sensor_xy,
                             double radius_m) {
  const GridView<const float> scan =
      placed_grid<float>(scan_max_height_m, "scan_max_height_m", scan_geometry, "scan_geometry");
  const GridView<const float> fused =
      placed_grid<float>(fused_max_height_m, "fused_max_height_m", fused_geometry, "fused_geometry");
  if (scan_geometry.resolution_m != fused_geometry.resolution_m) {
    throw py::value_error("scan_geometry: resolution_m must equal fused_geometry.resolution_m");
  }
  if (std::max(scan_geometry.width, scan_geometry.height) > kMaxScanEdge) {
    throw py::value_error("scan_geometry: width and height must be at most 32768");
  }
  const Eigen::Vector2d xy(sensor_xy[0], sensor_xy[1]);
  py::gil_scoped_release release;
  return self.add(scan, fused, xy, radius_m);
}

void bind_driven_cells(py::module_& m) {
  py::class_<DrivenCells>(m, "DrivenCells",
                          "Cells a trajectory crosses and how many of them the cost map calls lethal.")
      .def(py::init<>())
      .def_readonly("cells", &DrivenCells::cells, "distinct map cells the trajectory crosses")
      .def_readonly("lethal", &DrivenCells::lethal, "of those, the cells whose cost is lethal (inf or NaN)")
      .def(
          "__iadd__", [](DrivenCells& self, const DrivenCells& other) { return self += other; }, py::arg("other"),
          "Sums the counts of another frame.")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });

  m.def(
      "trajectory_ahead",
      [](const py::array& positions, std::size_t k, double ahead_m) {
        const std::vector<Eigen::Vector2d> points = xy_points(positions, "positions");
        std::vector<Eigen::Vector2d> out;
        {
          py::gil_scoped_release release;
          trajectory_ahead(points, k, ahead_m, out);
        }
        return xy_array(out);
      },
      py::arg("positions"), py::arg("k"), py::arg("ahead_m"),
      "The recorded trajectory ahead of sample k: positions (M, 2) float64 world x, y in metres; the\n"
      "points from positions[k] while the path length stays within ahead_m metres, the last one\n"
      "interpolated; stops before a non-finite position. Returns a (P, 2) float64 array (P = 0 when\n"
      "k is past the end or positions[k] is not finite).");

  m.def(
      "count_driven_cells",
      [](const py::array& costs, const GridGeometry& geometry, const py::array& polyline,
         bool return_cells) -> py::object {
        const CostView view = placed_grid<float>(costs, "costs", geometry, "geometry");
        const std::vector<Eigen::Vector2d> points = xy_points(polyline, "polyline");
        std::vector<Eigen::Vector2i> cells;
        DrivenCells counted;
        {
          py::gil_scoped_release release;
          counted = count_driven_cells(view, points, return_cells ? &cells : nullptr);
        }
        if (!return_cells) return py::cast(counted);
        py::array_t<std::int32_t> out({static_cast<py::ssize_t>(cells.size()), py::ssize_t{2}});
        auto rows = out.mutable_unchecked<2>();
        for (std::size_t i = 0; i < cells.size(); ++i) {
          rows(static_cast<py::ssize_t>(i), 0) = cells[i].x();
          rows(static_cast<py::ssize_t>(i), 1) = cells[i].y();
        }
        return py::make_tuple(counted, out);
      },
      py::arg("costs"), py::arg("geometry"), py::arg("polyline"), py::arg("return_cells") = false,
      "Every cell of costs ((height, width) float32, [iy, ix], placed by geometry) that the polyline\n"
      "((P, 2) float64 world x, y in metres) crosses, each once (closed-square supercover rule,\n"
      "docs/evaluation.md), and how many are lethal. Returns DrivenCells, or (DrivenCells, cells)\n"
      "with return_cells: cells an (C, 2) int32 array of (ix, iy) in order of first crossing.");
}

void bind_height_error(py::module_& m) {
  m.def(
      "percentile",
      [](const py::array& values, double p) {
        std::vector<double> copy = copied_vector<double>(values, "values");
        py::gil_scoped_release release;
        return percentile(std::move(copy), p);
      },
      py::arg("values"), py::arg("p"),
      "The p-th percentile (p in [0, 100]) of a 1-D float64 array with numpy's default rule (linear\n"
      "interpolation); NaN values are dropped, NaN when none is left. InvalidParameter('p') outside [0, 100].");

  py::class_<HeightErrorOnArrays>(m, "NextScanHeightError",
                                  "Next-scan height error over a run (docs/evaluation.md): add() once per scan k >= 1, "
                                  "then percentile(). Not thread-safe (like a numpy array being written).")
      .def(py::init<std::size_t>(), py::arg("reserve_cells") = 0, "Reserves room for reserve_cells errors.")
      .def("add", &add_height_error, py::arg("scan_max_height_m"), py::arg("scan_geometry"),
           py::arg("fused_max_height_m"), py::arg("fused_geometry"), py::arg("sensor_xy"), py::arg("radius_m"),
           "Adds the errors of scan k: scan_max_height_m ((h, w) float32 metres, NaN = unobserved, placed by\n"
           "scan_geometry: scan k rasterized alone) against fused_max_height_m ((H, W) float32 metres, the fused\n"
           "layer BEFORE scan k, placed by fused_geometry, same resolution). A cell counts when scan k observed\n"
           "it, its centre is within radius_m metres of sensor_xy (world x, y) and the fused height is finite.\n"
           "Cells are visited in row-major order of the scan array. Returns the number of errors added.\n"
           "The fused array is copied into the C++ FusedLayers (the C++ call takes that struct).")
      .def(
          "count", [](HeightErrorOnArrays& self) { return self.measure().count(); }, "Errors added so far.")
      .def(
          "percentile",
          [](HeightErrorOnArrays& self, double p) {
            py::gil_scoped_release release;
            return self.measure().percentile(p);
          },
          py::arg("p"), "The p-th percentile of the errors in metres (numpy's rule); NaN when empty.")
      .def(
          "errors",
          [](HeightErrorOnArrays& self) {
            const std::vector<float>& errors = self.measure().errors();
            return owned_array(std::vector<float>(errors.begin(), errors.end()));
          },
          "Every error in metres, in the order added, as a new (count,) float32 array.")
      .def(
          "clear", [](HeightErrorOnArrays& self) { self.measure().clear(); }, "Forgets the errors.")
      .def(
          "reserve", [](HeightErrorOnArrays& self, std::size_t cells) { self.measure().reserve(cells); },
          py::arg("cells"), "Grows the reservation to cells errors.");
}

void bind_label_classes(py::module_& m) {
  params_class<LabelClasses>(m, "LabelClasses", "Which semantic classes are obstacles and which are ground.")
      .def_readwrite("name", &LabelClasses::name, "name of the class list (e.g. 'rellis3d')")
      .def_readwrite("obstacle", &LabelClasses::obstacle, "non-traversable class ids (list of ints, 0..65535)")
      .def_readwrite("ground", &LabelClasses::ground, "traversable ground class ids (list of ints, 0..65535)")
      .def_static("rellis3d", &LabelClasses::rellis3d,
                  "RELLIS-3D ontology (obstacle 4 5 8 12 15 17 18 27; ground 1 3 10 23 31 33)")
      .def_static("semantic_kitti", &LabelClasses::semantic_kitti, "SemanticKITTI raw ids (semantic-kitti.yaml)");

  params_class<LabelScoringParams>(m, "LabelScoringParams", "Configuration of a LabelScorer.")
      .def_readwrite("min_height_m", &LabelScoringParams::min_height_m,
                     "metres: obstacle-class points count from this height above the local ground")
      .def_readwrite("max_height_m", &LabelScoringParams::max_height_m, "metres: ... up to this height")
      .def_readwrite("ground_radius_m", &LabelScoringParams::ground_radius_m,
                     "metres: local ground = median z of the ground points within this x-y distance")
      .def_readwrite("radius_m", &LabelScoringParams::radius_m,
                     "metres: cells whose centres are within this x-y distance of the sensor are scored")
      .def_readwrite("min_obstacle_points", &LabelScoringParams::min_obstacle_points,
                     "an obstacle cell holds at least this many obstacle-class points in the band");

  py::class_<LabelCounts>(m, "LabelCounts", "Labelled cells and how the map classified them.")
      .def(py::init<>())
      .def_readonly("cells_obstacle", &LabelCounts::cells_obstacle, "obstacle cells within radius_m the map covers")
      .def_readonly("cells_free", &LabelCounts::cells_free, "free cells within radius_m the map covers")
      .def_readonly("lethal_true", &LabelCounts::lethal_true, "lethal cells that are obstacle cells")
      .def_readonly("lethal_false", &LabelCounts::lethal_false, "lethal cells that are free cells")
      .def_readonly("obstacle_true", &LabelCounts::obstacle_true, "obstacle-layer cells that are obstacle cells")
      .def_readonly("obstacle_false", &LabelCounts::obstacle_false, "obstacle-layer cells that are free cells")
      .def_readonly("cells_no_ground", &LabelCounts::cells_no_ground,
                    "cells with enough obstacle points but no ground point within ground_radius_m")
      .def("lethal_recall", &LabelCounts::lethal_recall, "lethal_true / cells_obstacle (NaN: none)")
      .def("lethal_precision", &LabelCounts::lethal_precision, "lethal_true / (lethal_true + lethal_false)")
      .def("obstacle_recall", &LabelCounts::obstacle_recall, "obstacle_true / cells_obstacle (NaN: none)")
      .def("obstacle_precision", &LabelCounts::obstacle_precision, "obstacle_true / (obstacle_true + obstacle_false)")
      .def(
          "__iadd__", [](LabelCounts& self, const LabelCounts& other) { return self += other; }, py::arg("other"),
          "Sums the counts of another frame.")
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });
}

LabelCounts score_labels(LabelScorer& self, const py::array& points, const py::array& labels,
                         const py::array& sensor_to_world, const py::array& costs, const py::array& obstacle,
                         const GridGeometry& geometry, const std::array<double, 2>& sensor_xy) {
  const Eigen::Isometry3f pose = checked_pose<float>(sensor_to_world, "sensor_to_world");
  const CostView cost_view = placed_grid<float>(costs, "costs", geometry, "geometry");
  const GridView<const std::uint8_t> mask = placed_grid<std::uint8_t>(obstacle, "obstacle", geometry, "geometry");
  const std::vector<std::uint16_t> classes = copied_vector<std::uint16_t>(labels, "labels");
  const Eigen::Vector2d xy(sensor_xy[0], sensor_xy[1]);
  return with_points(points, "points", [&](const auto& cloud) {
    py::gil_scoped_release release;
    return self.score(cloud, classes, pose, cost_view, mask, xy);
  });
}

void bind_label_scorer(py::module_& m) {
  py::class_<LabelScorer>(m, "LabelScorer",
                          "Scores one labelled scan against a map (docs/evaluation.md). Keeps scratch between calls: "
                          "not thread-safe.")
      .def(py::init<const LabelScoringParams&, LabelClasses>(), py::arg("params"), py::arg("classes"),
           "InvalidParameter naming the field when params or classes are invalid.")
      .def("params", &LabelScorer::params)
      .def("classes", &LabelScorer::classes)
      .def("score", &score_labels, py::arg("points"), py::arg("labels"), py::arg("sensor_to_world"), py::arg("costs"),
           py::arg("obstacle"), py::arg("geometry"), py::arg("sensor_xy"),
           "points: (N, 3) or (N, 4) float32 in the sensor frame (metres; all-zero and non-finite points skipped);\n"
           "labels: (N,) uint16 class of each point; sensor_to_world: 4 x 4 pose; costs: (H, W) float32 cost map\n"
           "and obstacle: (H, W) uint8 obstacle mask, both [iy, ix] placed by geometry; sensor_xy: sensor world\n"
           "x, y in metres. Returns LabelCounts. InvalidParameter('labels') unless one label per point.");
}

void bind_scan_sequence(py::module_& m) {
  py::enum_<ScanFormat>(m, "ScanFormat", "The file format of the scans of a sequence.")
      .value("kKittiBin", ScanFormat::kKittiBin)
      .value("kPcd", ScanFormat::kPcd);
  m.def(
      "to_string", [](ScanFormat f) { return to_string(f); }, py::arg("format"), "'kitti_bin' or 'pcd'.");
  m.def("natural_less", &natural_less, py::arg("a"), py::arg("b"),
        "Natural order of file names: digit runs compare as numbers ('scan2' < 'scan10').");

  py::class_<ScanSequence>(m, "ScanSequence", "The scans of a recorded drive and the files beside them.")
      .def_readonly("folder", &ScanSequence::folder, "the folder the scans are in")
      .def_readonly("format", &ScanSequence::format)
      .def_readonly("scans", &ScanSequence::scans, "full paths, in natural order of their file names (a list copy)")
      .def_readonly("poses", &ScanSequence::poses, "DIR/poses.txt when present, else None")
      .def_readonly("calib", &ScanSequence::calib, "DIR/calib.txt when present, else None")
      .def("__len__", [](const ScanSequence& s) { return s.scans.size(); })
      .def("__repr__", [](const py::object& s) { return fields_repr(s); });

  m.def(
      "list_scan_sequence",
      [](const py::object& path) {
        const std::string folder = path_text(path);
        py::gil_scoped_release release;
        return list_scan_sequence(folder);
      },
      py::arg("path"),
      "The scans at path: a KITTI odometry folder (path/velodyne/, poses.txt, calib.txt), a folder of .bin\n"
      "or .pcd scans, or one scan file. ParseError naming path when there is no scan or the kinds mix.");
}

/// The optional 4 x 4 Velodyne-to-camera-0 transform (None: identity).
Eigen::Isometry3d optional_transform(const py::object& transform, const char* name) {
  if (transform.is_none()) return Eigen::Isometry3d::Identity();
  return checked_pose<double>(transform.cast<py::array>(), name);
}

void bind_pose_track(py::module_& m) {
  static_assert(sizeof(Eigen::Isometry3d) == 16 * sizeof(double), "a pose is its 4 x 4 column-major matrix");
  py::class_<PoseTrack>(m, "PoseTrack", "The poses of a pose file, one per pose line, in file order.")
      .def_property_readonly(
          "lidar_to_world",
          [](const py::object& self) {
            const auto& poses = self.cast<const PoseTrack&>().lidar_to_world;
            const auto count = static_cast<py::ssize_t>(poses.size());
            if (count == 0) return py::array_t<double>({py::ssize_t{0}, py::ssize_t{4}, py::ssize_t{4}});
            // Each Isometry3d is its column-major 4 x 4 matrix: element [i, row, col] in place.
            constexpr auto item = static_cast<py::ssize_t>(sizeof(double));
            py::array_t<double> view({count, py::ssize_t{4}, py::ssize_t{4}},
                                     {static_cast<py::ssize_t>(sizeof(Eigen::Isometry3d)), item, 4 * item},
                                     poses.front().data(), self);
            make_read_only(view);
            return view;
          },
          "(M, 4, 4) float64 read-only view: p_world = T[i] @ p_lidar (metres)")
      .def_property_readonly(
          "stamps_s",
          [](const py::object& self) {
            const auto& stamps = self.cast<const PoseTrack&>().stamps_s;
            if (stamps.empty()) return py::array_t<double>(py::ssize_t{0});
            py::array_t<double> view(static_cast<py::ssize_t>(stamps.size()), stamps.data(), self);
            make_read_only(view);
            return view;
          },
          "(M,) float64 read-only view of the tum lines' times in seconds (empty for the other formats)")
      .def("__len__", [](const PoseTrack& t) { return t.lidar_to_world.size(); });
}

void bind_pose_files(py::module_& m) {
  py::enum_<PoseFormat>(m, "PoseFormat", "The layout of a pose file's lines.")
      .value("kKitti", PoseFormat::kKitti, "12 numbers: row-major 3x4 camera-0 pose (KITTI poses.txt)")
      .value("kMatrix", PoseFormat::kMatrix, "16 numbers: row-major 4x4 lidar-to-world")
      .value("kTum", PoseFormat::kTum, "8 numbers: t x y z qx qy qz qw");
  m.def(
      "to_string", [](PoseFormat f) { return to_string(f); }, py::arg("format"), "'kitti', 'matrix' or 'tum'.");
  m.def("parse_pose_format", &parse_pose_format, py::arg("text"),
        "PoseFormat named 'kitti', 'matrix' or 'tum'; else None.");
  bind_pose_track(m);

  m.def(
      "read_pose_file",
      [](const py::object& path, PoseFormat format, const py::object& velo_to_cam0) {
        const std::string file = path_text(path);
        const Eigen::Isometry3d tr = optional_transform(velo_to_cam0, "velo_to_cam0");
        py::gil_scoped_release release;
        return read_pose_file(file, format, tr);
      },
      py::arg("path"), py::arg("format") = PoseFormat::kKitti, py::arg("velo_to_cam0") = py::none(),
      "Reads a pose file into a PoseTrack. kitti: the lidar pose is inv(Tr) P Tr with Tr = velo_to_cam0\n"
      "(4 x 4; None: identity). ParseError with .file and .line for a malformed line.");
  m.def(
      "parse_pose_text",
      [](const std::string& text, const std::string& name, PoseFormat format, const py::object& velo_to_cam0) {
        const Eigen::Isometry3d tr = optional_transform(velo_to_cam0, "velo_to_cam0");
        py::gil_scoped_release release;
        return parse_pose_text(text, name, format, tr);
      },
      py::arg("text"), py::arg("name"), py::arg("format") = PoseFormat::kKitti, py::arg("velo_to_cam0") = py::none(),
      "Parses pose text held in memory (see read_pose_file); name is the file name in errors.");
  m.def(
      "read_kitti_calib_tr",
      [](const py::object& path) {
        const std::string file = path_text(path);
        Eigen::Isometry3d tr;
        {
          py::gil_scoped_release release;
          tr = read_kitti_calib_tr(file);
        }
        return matrix_array(tr);
      },
      py::arg("path"), "calib.txt's Tr: line (Velodyne to camera 0) as a 4 x 4 float64 array.");
  m.def(
      "parse_kitti_calib_tr",
      [](const std::string& text, const std::string& name) { return matrix_array(parse_kitti_calib_tr(text, name)); },
      py::arg("text"), py::arg("name"), "The Tr: line of calibration text held in memory, as 4 x 4 float64.");
}

/// The shape of the scan a label file is matched to: its reader's statistics. The cloud's points
/// are placeholders (zeros): parse_semantic_labels reads only their count and the statistics.
PointCloudRead scan_shape(PointCloudReadStats stats) {
  PointCloudRead scan;
  scan.stats = std::move(stats);
  scan.cloud.resize(scan.stats.records - scan.stats.dropped_records.size());
  return scan;
}

/// The statistics of a scan of `records` point records of which `dropped_records` (ascending
/// uint32 indices) were dropped. TypeError / ValueError naming dropped_records.
PointCloudReadStats stats_of(std::size_t records, const py::array& dropped_records) {
  PointCloudReadStats stats;
  stats.dropped_records = copied_vector<std::uint32_t>(dropped_records, "dropped_records");
  if (stats.dropped_records.size() > records) throw py::value_error("dropped_records: more entries than records");
  stats.records = records;
  stats.zero_points_dropped = stats.dropped_records.size();
  return stats;
}

py::array_t<std::uint16_t> read_labels(const py::object& path, const PointCloudReadStats& stats) {
  if (stats.dropped_records.size() > stats.records) throw py::value_error("stats: more dropped records than records");
  const std::string file = path_text(path);
  const PointCloudRead scan = scan_shape(stats);
  std::vector<std::uint16_t> labels;
  {
    py::gil_scoped_release release;
    labels = read_semantic_labels(file, scan);
  }
  return owned_array(std::move(labels));
}

void bind_label_reader(py::module_& m) {
  m.def("read_semantic_labels", &read_labels, py::arg("path"), py::arg("stats"),
        "The class (low 16 bits) of every point a reader kept, as an (N,) uint16 array aligned to its\n"
        "cloud: stats is the reader's PointCloudReadStats (offroad.read_kitti_scan(f).stats).\n"
        "ParseError naming path when the file's size does not match stats.records.");
  m.def(
      "read_semantic_labels",
      [](const py::object& path, std::size_t records, const py::array& dropped_records) {
        return read_labels(path, stats_of(records, dropped_records));
      },
      py::arg("path"), py::arg("records"), py::arg("dropped_records"),
      "The same for a scan of `records` point records whose `dropped_records` (1-D uint32, ascending)\n"
      "were dropped: an (records - len(dropped_records),) uint16 array.");
  m.def(
      "parse_semantic_labels",
      [](const py::bytes& data, const std::string& name, std::size_t records, const py::array& dropped_records) {
        const PointCloudRead scan = scan_shape(stats_of(records, dropped_records));
        const std::string_view bytes(data);
        std::vector<std::uint16_t> labels;
        {
          py::gil_scoped_release release;
          labels = parse_semantic_labels(bytes.data(), bytes.size(), name, scan);
        }
        return owned_array(std::move(labels));
      },
      py::arg("data"), py::arg("name"), py::arg("records"), py::arg("dropped_records"),
      "read_semantic_labels on a .label file's bytes held in memory; name is used in errors.");
}

}  // namespace

void bind_evaluation(py::module_& m) {
  bind_driven_cells(m);
  bind_height_error(m);
  bind_label_classes(m);
  bind_label_scorer(m);
  bind_scan_sequence(m);
  bind_pose_files(m);
  bind_label_reader(m);
}

}  // namespace offroad::python
