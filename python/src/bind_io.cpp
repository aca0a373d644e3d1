// Part "io" of the Python module (python/CMakeLists.txt): the point readers (KITTI .bin, PCD in
// every DATA encoding) returning the points as an (N, 4) float32 array and the read statistics.
//
// Invariant: the points array owns the reader's own buffer (the PointCloud is moved into a
// capsule that numpy holds as the array's base), so reading a scan copies no point after the
// reader wrote it. File errors are offroad.ParseError (translated by bind_core).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "numpy_interop.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad/io/point_cloud.hpp"
#include "result_class.hpp"

namespace offroad::python {

namespace {

/// A reader's result on the Python side: the points as a numpy array and the statistics.
struct PointCloudReadResult {
  py::array cloud;
  PointCloudReadStats stats;
};

/// The cloud as an (N, 4) float32 array [i, (x, y, z, intensity)] that owns its buffer: the
/// PointCloud is moved (not copied) onto the heap and freed with the array.
py::array_t<float> take_cloud(PointCloud&& cloud) {
  auto* owned = new PointCloud(std::move(cloud));
  py::capsule owner(owned, [](void* p) { delete static_cast<PointCloud*>(p); });
  const auto n = static_cast<py::ssize_t>(owned->size());
  const auto item = static_cast<py::ssize_t>(sizeof(float));
  if (n == 0) return py::array_t<float>(std::vector<py::ssize_t>{0, 4});  // no buffer to hand over
  return py::array_t<float>({n, py::ssize_t{4}}, {4 * item, item}, owned->data(), owner);
}

PointCloudReadResult to_python(PointCloudRead&& read) {
  return PointCloudReadResult{take_cloud(std::move(read.cloud)), std::move(read.stats)};
}

/// `path` as the reader takes it: a str or any os.PathLike.
std::string path_text(const py::object& path) {
  return py::module_::import("os").attr("fspath")(path).cast<std::string>();
}

/// Runs a path reader with the GIL released (file I/O and parsing touch no Python object).
template <typename Reader>
PointCloudReadResult read_path(const py::object& path, Reader reader) {
  const std::string file = path_text(path);
  PointCloudRead read;
  {
    py::gil_scoped_release release;
    read = reader(file);
  }
  return to_python(std::move(read));
}

/// Runs a memory parser over the bytes of any contiguous buffer (bytes, bytearray, memoryview,
/// numpy uint8 array); a non-contiguous buffer raises BufferError.
template <typename Parser>
PointCloudReadResult parse_buffer(const py::buffer& data, const std::string& name, Parser parser) {
  Py_buffer view;
  if (PyObject_GetBuffer(data.ptr(), &view, PyBUF_SIMPLE) != 0) throw py::error_already_set();
  PointCloudRead read;
  try {
    py::gil_scoped_release release;
    read = parser(view.buf, static_cast<std::size_t>(view.len), name);
  } catch (...) {
    PyBuffer_Release(&view);
    throw;
  }
  PyBuffer_Release(&view);
  return to_python(std::move(read));
}

void bind_read_types(py::module_& m) {
  result_class<PointCloudReadStats>(m, "PointCloudReadStats", "What a point reader saw besides the points.")
      .def_readonly("records", &PointCloudReadStats::records, "point records in the file, dropped ones included")
      .def_readonly("zero_points_dropped", &PointCloudReadStats::zero_points_dropped,
                    "records with x = y = z = 0 exactly (no return), dropped")
      .def_readonly("non_finite_points", &PointCloudReadStats::non_finite_points,
                    "records kept although x, y or z is NaN or infinite")
      .def_property_readonly(
          "dropped_records",
          [](py::object self) {
            const auto& records = self.cast<const PointCloudReadStats&>().dropped_records;
            const auto item = static_cast<py::ssize_t>(sizeof(std::uint32_t));
            py::array_t<std::uint32_t> view({static_cast<py::ssize_t>(records.size())}, {item}, records.data(), self);
            py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
            return view;
          },
          "0-based indices of the dropped records, ascending (read-only uint32 view): kept point i is the i-th "
          "record not listed");
  py::class_<PointCloudReadResult>(m, "PointCloudRead",
                                   "A reader's result: cloud, the (N, 4) float32 array of x, y, z (metres) and "
                                   "intensity (0 when the file has none), and stats; unpacks as (cloud, stats).")
      .def_readonly("cloud", &PointCloudReadResult::cloud, "(N, 4) float32 array owning the reader's buffer")
      .def_readonly("stats", &PointCloudReadResult::stats, "PointCloudReadStats")
      .def("__iter__", [](py::object self) { return py::iter(py::make_tuple(self.attr("cloud"), self.attr("stats"))); })
      .def("__repr__", [](const PointCloudReadResult& r) {
        return "PointCloudRead(cloud=<" + std::to_string(r.cloud.shape(0)) +
               " x 4 float32>, stats=" + py::repr(py::cast(r.stats)).cast<std::string>() + ")";
      });
}

}  // namespace

void bind_io(py::module_& m) {
  bind_read_types(m);
  m.def(
      "read_kitti_scan", [](const py::object& path) { return read_path(path, read_kitti_scan); }, py::arg("path"),
      "Reads a KITTI-layout .bin scan (little-endian float32 x, y, z, intensity). All-zero points are dropped "
      "and counted. Raises ParseError naming the file (and the incomplete record) when it is missing, empty or "
      "truncated. Releases the GIL.");
  m.def(
      "parse_kitti_scan",
      [](const py::buffer& data, const std::string& name) { return parse_buffer(data, name, parse_kitti_scan); },
      py::arg("data"), py::arg("name") = "<memory>",
      "parse_kitti_scan() over the bytes of a buffer; `name` is used in error messages.");
  m.def(
      "read_pcd", [](const py::object& path) { return read_path(path, read_pcd); }, py::arg("path"),
      "Reads a PCD file (DATA ascii, binary or binary_compressed; x, y, z and optional intensity by field name, "
      "other fields skipped). Raises ParseError naming the file and the line or byte offset. Releases the GIL.");
  m.def(
      "parse_pcd", [](const py::buffer& data, const std::string& name) { return parse_buffer(data, name, parse_pcd); },
      py::arg("data"), py::arg("name") = "<memory>",
      "parse_pcd() over the bytes of a buffer; `name` is used in error messages.");
}

}  // namespace offroad::python
