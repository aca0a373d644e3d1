// offroad_pyref_io: the C++ side of tests/python/test_io.py. Reads one scan with the library's
// reader and writes what it returned, for the pytest to compare bit for bit with the Python call:
//
//   offroad_pyref_io (kitti|pcd) FILE OUT.npy
//
// writes the points as OUT.npy ((N, 4) float32) and prints
//   records=<n> zero_points_dropped=<n> non_finite_points=<n>
//   dropped <i> <i> ...
// A file the reader refuses prints one line "error<TAB>file<TAB>line<TAB>message" (exit 0), so
// the test compares the Python exception with the C++ one.

#include <cstdio>
#include <string>

#include "offroad/core/error.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/io/pcd_reader.hpp"

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: offroad_pyref_io (kitti|pcd) FILE OUT.npy\n");
    return 2;
  }
  const std::string format = argv[1];
  offroad::PointCloudRead read;
  try {
    read = format == "kitti" ? offroad::read_kitti_scan(argv[2]) : offroad::read_pcd(argv[2]);
  } catch (const offroad::ParseError& e) {
    std::printf("error\t%s\t%ld\t%s\n", e.file().c_str(), e.line(), e.what());
    return 0;
  }
  offroad::write_npy(argv[3], read.cloud.data(), read.cloud.size(), 4);
  const offroad::PointCloudReadStats& s = read.stats;
  std::printf("records=%zu zero_points_dropped=%zu non_finite_points=%zu\ndropped", s.records, s.zero_points_dropped,
              s.non_finite_points);
  for (const auto i : s.dropped_records) std::printf(" %u", static_cast<unsigned>(i));
  std::printf("\n");
  return 0;
}
