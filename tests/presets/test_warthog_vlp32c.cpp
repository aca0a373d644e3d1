// The hardware constants against the real VLP-32C calibration file and the published numbers.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "offroad/presets/warthog_vlp32c/hardware.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::hardware::kPaper;
using offroad::hardware::kVlp32c;
using offroad::hardware::kWarthog;

struct Laser {
  double vert = NAN;
  double rot = NAN;
};

// Value of `key: <number>` inside a flow-style YAML entry, or NaN when absent.
double field(const std::string& text, const std::string& key) {
  const auto at = text.find(key + ":");
  if (at == std::string::npos) return NAN;
  return std::stod(text.substr(at + key.size() + 1));
}

// Reads the VeloView calibration with plain line handling: every laser entry starts at "- {" and
// ends at "}" (it spans several lines).
std::map<int, Laser> read_calibration(const std::string& path, int& num_lasers, double& distance_resolution) {
  std::ifstream in(path);
  std::map<int, Laser> lasers;
  std::string line, entry;
  bool inside = false;
  while (std::getline(in, line)) {
    if (line.rfind("- {", 0) == 0) {
      inside = true;
      entry.clear();
    }
    if (inside) {
      entry += line + " ";
      if (line.find('}') != std::string::npos) {
        inside = false;
        const int id = static_cast<int>(field(entry, "laser_id"));
        lasers[id] = Laser{field(entry, "vert_correction"), field(entry, "rot_correction")};
      }
      continue;
    }
    if (line.rfind("num_lasers:", 0) == 0) num_lasers = std::stoi(line.substr(11));
    if (line.rfind("distance_resolution:", 0) == 0) distance_resolution = std::stod(line.substr(20));
  }
  return lasers;
}

TEST(WarthogVlp32c, BeamAnglesMatchTheVeloViewCalibration) {
  OFFROAD_REQUIRE_DATA(path, "lidar/VeloView-VLP-32C.yaml");
  int num_lasers = 0;
  double distance_resolution = 0.0;
  const auto lasers = read_calibration(path.string(), num_lasers, distance_resolution);
  ASSERT_EQ(num_lasers, 32);
  ASSERT_EQ(lasers.size(), 32u);
  ASSERT_EQ(offroad::hardware::Vlp32cLidar::kNumBeams, num_lasers);
  for (int id = 0; id < 32; ++id) {
    ASSERT_EQ(lasers.count(id), 1u) << "laser_id " << id;
    const auto& laser = lasers.at(id);
    const auto i = static_cast<std::size_t>(id);
    EXPECT_DOUBLE_EQ(kVlp32c.elevation_rad[i], laser.vert) << "laser_id " << id;
    EXPECT_DOUBLE_EQ(kVlp32c.azimuth_offset_rad[i], laser.rot) << "laser_id " << id;
  }
  EXPECT_DOUBLE_EQ(kVlp32c.distance_resolution_m, distance_resolution);
}

TEST(WarthogVlp32c, BeamFanIsTheDatasheetsMinus25ToPlus15Degrees) {
  double lowest = 1e9, highest = -1e9;
  for (double e : kVlp32c.elevation_rad) {
    lowest = std::min(lowest, e);
    highest = std::max(highest, e);
  }
  EXPECT_NEAR(lowest * 180.0 / 3.14159265358979323846, -25.0, 1e-9);
  EXPECT_NEAR(highest * 180.0 / 3.14159265358979323846, 15.0, 1e-9);
  // 0.2 deg at 10 Hz: 1800 firings of 32 lasers per revolution.
  EXPECT_NEAR(360.0 / kVlp32c.azimuth_step_deg * 32.0, 57600.0, 1e-6);
  EXPECT_DOUBLE_EQ(kVlp32c.rotation_rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(kVlp32c.max_range_m, 200.0);
  EXPECT_LT(kVlp32c.min_range_m, 1.0);
}

TEST(WarthogVlp32c, VehicleAndPaperParameters) {
  // The footprint circle must cover the rectangular body.
  EXPECT_GE(kWarthog.footprint_radius_m, 0.5 * std::hypot(kWarthog.length_m, kWarthog.width_m) - 1e-3);
  EXPECT_LT(kWarthog.footprint_radius_m, 0.5 * std::hypot(kWarthog.length_m, kWarthog.width_m) + 0.01);
  EXPECT_LT(kWarthog.track_width_m, kWarthog.width_m);
  EXPECT_DOUBLE_EQ(kWarthog.max_speed_mps, 4.5);
  EXPECT_EQ(kPaper.map_size_cells, 512);
  EXPECT_DOUBLE_EQ(kPaper.map_resolution_m, 0.2);
  EXPECT_DOUBLE_EQ(kPaper.obstacle_threshold_m, 0.5);
  EXPECT_DOUBLE_EQ(kPaper.astar_rate_hz, 5.0);
  EXPECT_DOUBLE_EQ(kPaper.sampler_rate_hz, 30.0);
  EXPECT_DOUBLE_EQ(kPaper.mapping_rate_hz, kVlp32c.rotation_rate_hz);
  static_assert(kPaper.lookahead_m() == 13.5, "lookahead T * Vmax = 3 s * 4.5 m/s");
  EXPECT_EQ(kPaper.samples_per_dimension, 10);
}

}  // namespace

namespace {

// The real RELLIS-3D VLP-32C scan (recorded from a Warthog): every point's elevation lies on one
// of the 32 constants and every beam is used.
TEST(WarthogVlp32c, RealScanElevationsFallOnTheBeamAngles) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  std::ifstream in(path, std::ios::binary);
  std::vector<float> xyzi(37334 * 4);
  in.read(reinterpret_cast<char*>(xyzi.data()), static_cast<std::streamsize>(xyzi.size() * sizeof(float)));
  ASSERT_EQ(in.gcount(), static_cast<std::streamsize>(xyzi.size() * sizeof(float)));
  std::vector<int> per_beam(32, 0);
  int on_beam = 0;
  for (std::size_t i = 0; i < xyzi.size(); i += 4) {
    const double x = xyzi[i], y = xyzi[i + 1], z = xyzi[i + 2];
    const double e = std::atan2(z, std::hypot(x, y));
    std::size_t best = 0;
    for (std::size_t b = 1; b < 32; ++b) {
      if (std::abs(kVlp32c.elevation_rad[b] - e) < std::abs(kVlp32c.elevation_rad[best] - e)) best = b;
    }
    // 0.02 deg: far below the 1/3 deg spacing of the densest beams.
    if (std::abs(kVlp32c.elevation_rad[best] - e) < 0.02 * 3.14159265358979323846 / 180.0) {
      ++on_beam;
      ++per_beam[best];
    }
  }
  EXPECT_GT(on_beam, 37334 * 99 / 100);
  for (std::size_t b = 0; b < 32; ++b) EXPECT_GT(per_beam[b], 100) << "laser_id " << b;
}

}  // namespace
