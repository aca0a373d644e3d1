// PointCloud2View: the shared real scans laid out as the Velodyne and Ouster ROS drivers publish
// them (both byte orders, organised with NaN for no return) give the same ScanRasterizer layers and
// TerrainMapper layers as the reader's cloud, bit for bit; every PointField datatype against hand
// values; every malformed description rejected naming the field.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/point_cloud2_view.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::PointCloud2View;
using offroad::PointField;

/// A struct with sensor_msgs/msg/PointCloud2's member names (no ROS header needed).
struct Pc2Message {
  std::uint32_t height = 1;
  std::uint32_t width = 0;
  std::vector<PointField> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0;
  std::uint32_t row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = true;
};

/// A driver's field list. Checked against the drivers' code:
/// - velodyne_pointcloud (ros-drivers/velodyne, PointcloudXYZIRT / OrganizedCloudXYZIRT): the fields
///   are appended back to back by sensor_msgs' addPointField, no padding: x 0, y 4, z 8,
///   intensity 12 (FLOAT32), ring 16 (UINT16), time 18 (FLOAT32), point_step 22; the organised
///   cloud has width = lasers, one row per firing, NaN for no return.
/// - PCL's velodyne PointXYZIRT struct through pcl::toROSMsg: x 0, y 4, z 8, intensity 16, ring 20
///   (UINT16), time 24, point_step 32.
/// - ouster-ros (ouster_ros::Point through pcl::toROSMsg): x 0, y 4, z 8, intensity 16, t 20
///   (UINT32), reflectivity 24, ring 26, ambient 28 (UINT16), range 32 (UINT32), point_step 48;
///   organised as height = rings.
struct Pc2DriverLayout {
  const char* name;
  std::vector<PointField> fields;
  std::uint32_t point_step;
};

Pc2DriverLayout pc2_velodyne_driver() {
  return {
      "velodyne_driver_22",
      {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"intensity", 12, 7, 1}, {"ring", 16, 4, 1}, {"time", 18, 7, 1}},
      22};
}

Pc2DriverLayout pc2_velodyne_pcl() {
  return {
      "velodyne_pcl_xyzirt_32",
      {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}, {"intensity", 16, 7, 1}, {"ring", 20, 4, 1}, {"time", 24, 7, 1}},
      32};
}

Pc2DriverLayout pc2_ouster() {
  return {"ouster_ros_48",
          {{"x", 0, 7, 1},
           {"y", 4, 7, 1},
           {"z", 8, 7, 1},
           {"intensity", 16, 7, 1},
           {"t", 20, 6, 1},
           {"reflectivity", 24, 4, 1},
           {"ring", 26, 4, 1},
           {"ambient", 28, 4, 1},
           {"range", 32, 6, 1}},
          48};
}

/// Writes `v` at `at` in the requested byte order.
template <typename T>
void pc2_put(std::vector<std::uint8_t>& d, std::size_t at, T v, bool big_endian) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  if (big_endian) {
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  std::memcpy(d.data() + at, b, sizeof(T));
}

/// One point slot of the message: (x, y, z, intensity), NaN x for an empty (no return) slot.
using Pc2Slot = std::array<float, 4>;

/// The message of `slots` (row-major, `height` rows of `width`) in `layout`, with `row_pad` spare
/// bytes at the end of every row; the other fields get ring / time values (every field is written,
/// so a misplaced offset would corrupt x, y or z).
Pc2Message pc2_message(const std::vector<Pc2Slot>& slots, std::uint32_t height, std::uint32_t width,
                       const Pc2DriverLayout& layout, bool big_endian, std::uint32_t row_pad = 0) {
  Pc2Message m;
  m.height = height;
  m.width = width;
  m.fields = layout.fields;
  m.is_bigendian = big_endian;
  m.point_step = layout.point_step;
  m.row_step = width * layout.point_step + row_pad;
  m.is_dense = false;
  m.data.assign(static_cast<std::size_t>(m.row_step) * height, 0xA5);
  for (std::uint32_t r = 0; r < height; ++r) {
    for (std::uint32_t c = 0; c < width; ++c) {
      const Pc2Slot& s = slots[static_cast<std::size_t>(r) * width + c];
      const std::size_t at = static_cast<std::size_t>(r) * m.row_step + static_cast<std::size_t>(c) * m.point_step;
      for (const PointField& f : layout.fields) {
        const std::size_t p = at + f.offset;
        const std::string& n = f.name;
        if (n == "x" || n == "y" || n == "z" || n == "intensity") {
          pc2_put(m.data, p, s[n == "x" ? 0 : n == "y" ? 1 : n == "z" ? 2 : 3], big_endian);
        } else if (f.datatype == 4) {
          pc2_put(m.data, p, static_cast<std::uint16_t>(r + 7 * c), big_endian);
        } else if (f.datatype == 6) {
          pc2_put(m.data, p, static_cast<std::uint32_t>(1000u * c + r), big_endian);
        } else {
          pc2_put(m.data, p, 1e-5f * static_cast<float>(c), big_endian);
        }
      }
    }
  }
  return m;
}

/// The cloud's points as slots in rows of `width`, the last row padded with no-return NaN slots.
std::vector<Pc2Slot> pc2_slots(const offroad::PointCloud& cloud, std::uint32_t width, std::uint32_t& height) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  height = static_cast<std::uint32_t>((cloud.size() + width - 1) / width);
  std::vector<Pc2Slot> slots(static_cast<std::size_t>(height) * width, Pc2Slot{nan, nan, nan, nan});
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* p = cloud.data() + 4 * i;
    slots[i] = Pc2Slot{p[0], p[1], p[2], p[3]};
  }
  return slots;
}

/// The VLP-32C driver's organised cloud: one column per laser (the ring: the nearest of the 32
/// calibrated elevations), one row per firing, NaN where a laser of a firing has no point.
std::vector<Pc2Slot> pc2_velodyne_organised(const offroad::PointCloud& cloud, std::uint32_t& height) {
  constexpr double kBeams[32] = {-25,   -15.639, -11.31, -8.843, -7.254, -6.148, -5.333, -4.667, -4,     -3.667, -3.333,
                                 -3,    -2.667,  -2.333, -2,     -1.667, -1.333, -1,     -0.667, -0.333, 0,      0.333,
                                 0.667, 1,       1.333,  1.667,  2.333,  3.333,  4.667,  7,      10.333, 15};
  std::vector<std::vector<Pc2Slot>> rings(32);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float* p = cloud.data() + 4 * i;
    const double el = std::atan2(p[2], std::hypot(p[0], p[1])) * 180.0 / M_PI;
    int best = 0;
    for (int b = 1; b < 32; ++b)
      if (std::abs(el - kBeams[b]) < std::abs(el - kBeams[best])) best = b;
    rings[static_cast<std::size_t>(best)].push_back(Pc2Slot{p[0], p[1], p[2], p[3]});
  }
  std::size_t firings = 0;
  for (const auto& r : rings) firings = std::max(firings, r.size());
  height = static_cast<std::uint32_t>(firings);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Pc2Slot> slots(firings * 32, Pc2Slot{nan, nan, nan, nan});
  for (std::size_t ring = 0; ring < 32; ++ring) {
    for (std::size_t k = 0; k < rings[ring].size(); ++k) slots[k * 32 + ring] = rings[ring][k];
  }
  return slots;
}

Eigen::Isometry3f pc2_pose() {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() =
      (Eigen::AngleAxisf(0.7f, Eigen::Vector3f::UnitZ()) * Eigen::AngleAxisf(0.04f, Eigen::Vector3f::UnitY()) *
       Eigen::AngleAxisf(-0.03f, Eigen::Vector3f::UnitX()))
          .toRotationMatrix();
  pose.translation() = Eigen::Vector3f(10.3f, -5.2f, 1.2f);
  return pose;
}

/// Rasterizes `cloud` (the reader's path) and the message's view; every layer's bytes must be equal,
/// and the stats too except the invalid count, which grows by exactly `extra_invalid`.
void pc2_expect_same_layers(const offroad::PointCloud& cloud, const Pc2Message& msg, std::size_t extra_invalid,
                            const std::string& what) {
  const offroad::WrappingGridParams grid;
  offroad::ScanLayers ref_layers(grid), view_layers(grid);
  offroad::ScanRasterizer rasterizer;
  const PointCloud2View view = PointCloud2View::from_message(msg);
  ASSERT_EQ(view.data(), msg.data.data()) << what << ": the view must not copy";
  ASSERT_EQ(offroad::point_count(view), static_cast<std::size_t>(msg.width) * msg.height) << what;
  const offroad::ScanStats ref = rasterizer.rasterize(cloud.points(), pc2_pose(), ref_layers);
  const offroad::ScanStats got = rasterizer.rasterize(view, pc2_pose(), view_layers);
  EXPECT_GT(ref.points_used, 10000u) << what;
  EXPECT_EQ(got.points_in, ref.points_in + extra_invalid) << what;
  EXPECT_EQ(got.points_used, ref.points_used) << what;
  EXPECT_EQ(got.points_invalid, ref.points_invalid + extra_invalid) << what;
  EXPECT_EQ(got.points_outside_roi, ref.points_outside_roi) << what;
  EXPECT_EQ(got.cells_observed, ref.cells_observed) << what;
  EXPECT_EQ(got.obstacle_cells, ref.obstacle_cells) << what;
  for (auto layer : {offroad::ScanLayer::kMaxHeight, offroad::ScanLayer::kMinHeight, offroad::ScanLayer::kCertainty,
                     offroad::ScanLayer::kObstacle}) {
    offroad::GridArray<float> a, b;
    ref_layers.extract(layer, a);
    view_layers.extract(layer, b);
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(float)), 0)
        << what << ", layer " << static_cast<int>(layer);
  }
}

/// The RELLIS-3D VLP-32C scan as the Velodyne driver publishes it (organised: a column per laser,
/// NaN for a missing return; and flat), and in PCL's 32-byte XYZIRT, in both byte orders.
TEST(PointCloud2View, RellisVlp32cAsVelodyneDriversPublishItGivesTheBinLayers) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const offroad::PointCloud cloud = offroad::read_kitti_scan(path.string()).cloud;
  ASSERT_EQ(cloud.size(), 37334u);
  std::uint32_t firings = 0;
  const std::vector<Pc2Slot> organised = pc2_velodyne_organised(cloud, firings);
  const std::size_t no_returns = organised.size() - cloud.size();
  std::printf("[ vlp32c   ] organised 32 x %u, %zu NaN slots\n", firings, no_returns);
  std::uint32_t rows = 0;
  const std::vector<Pc2Slot> flat = pc2_slots(cloud, static_cast<std::uint32_t>(cloud.size()), rows);
  for (const Pc2DriverLayout& layout : {pc2_velodyne_driver(), pc2_velodyne_pcl()}) {
    for (bool big : {false, true}) {
      const std::string what = std::string(layout.name) + (big ? " big-endian" : " little-endian");
      pc2_expect_same_layers(cloud, pc2_message(organised, firings, 32, layout, big), no_returns, what + " organised");
      pc2_expect_same_layers(cloud, pc2_message(flat, rows, static_cast<std::uint32_t>(cloud.size()), layout, big), 0,
                             what + " flat");
    }
  }
}

/// The RELLIS-3D OS1-64 scan as ouster-ros publishes it: 64 rings x 2048 columns, the file's zero
/// records (its no-returns) as NaN and, as the driver leaves them, as zeros; both byte orders; and
/// with 4 spare bytes at the end of every row (row_step > width x point_step).
TEST(PointCloud2View, RellisOs1AsOusterRosPublishesItGivesTheBinLayers) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_os1_000104.bin");
  const offroad::PointCloud cloud = offroad::read_kitti_scan(path.string()).cloud;  // zeros dropped
  ASSERT_EQ(cloud.size(), 77708u);
  std::vector<std::uint8_t> raw;
  {
    std::FILE* f = std::fopen(path.string().c_str(), "rb");
    ASSERT_NE(f, nullptr);
    raw.resize(131072 * 16);
    ASSERT_EQ(std::fread(raw.data(), 1, raw.size(), f), raw.size());
    std::fclose(f);
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::vector<Pc2Slot> as_nan(131072), as_zero(131072);
  std::size_t zeros = 0;
  for (std::size_t i = 0; i < 131072; ++i) {
    std::memcpy(as_zero[i].data(), raw.data() + 16 * i, 16);
    const bool none = as_zero[i][0] == 0.0f && as_zero[i][1] == 0.0f && as_zero[i][2] == 0.0f;
    zeros += none ? 1 : 0;
    as_nan[i] = none ? Pc2Slot{nan, nan, nan, 0.0f} : as_zero[i];
  }
  ASSERT_EQ(zeros, 53364u);
  for (bool big : {false, true}) {
    const std::string what = std::string("ouster-ros") + (big ? " big-endian" : " little-endian");
    pc2_expect_same_layers(cloud, pc2_message(as_nan, 64, 2048, pc2_ouster(), big), zeros, what + " NaN");
    pc2_expect_same_layers(cloud, pc2_message(as_zero, 64, 2048, pc2_ouster(), big), zeros, what + " zeros");
    pc2_expect_same_layers(cloud, pc2_message(as_nan, 64, 2048, pc2_ouster(), big, 4), zeros, what + " row pad");
  }
}

/// KITTI 00 scan 0 (HDL-64E) in the three layouts, organised in rows of 2048 (the tail NaN).
TEST(PointCloud2View, KittiScanInEveryDriverLayoutGivesTheReaderLayers) {
  OFFROAD_REQUIRE_DATA(path, "sequences/kitti00_000000-000015/velodyne/000000.pcd");
  const offroad::PointCloud cloud = offroad::read_pcd(path.string()).cloud;
  ASSERT_GT(cloud.size(), 100000u);
  std::uint32_t rows = 0;
  const std::vector<Pc2Slot> slots = pc2_slots(cloud, 2048, rows);
  for (const Pc2DriverLayout& layout : {pc2_velodyne_driver(), pc2_velodyne_pcl(), pc2_ouster()}) {
    for (bool big : {false, true}) {
      pc2_expect_same_layers(cloud, pc2_message(slots, rows, 2048, layout, big), slots.size() - cloud.size(),
                             std::string("kitti ") + layout.name + (big ? " big" : " little"));
    }
  }
}

/// Tight native layouts, where a point's 16-byte read would pass its point_step (the rasterizer's
/// gather reads the last points of a row 12 bytes at a time): XYZ only (step 12) and x at an odd
/// offset (step 13, byte 0 padding, every float unaligned), organised 32 wide and flat, with and without row pad.
TEST(PointCloud2View, TightUnalignedLayoutsGiveTheBinLayers) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const offroad::PointCloud cloud = offroad::read_kitti_scan(path.string()).cloud;
  std::uint32_t firings = 0;
  const std::vector<Pc2Slot> organised = pc2_velodyne_organised(cloud, firings);
  std::uint32_t rows = 0;
  const std::vector<Pc2Slot> flat = pc2_slots(cloud, static_cast<std::uint32_t>(cloud.size()), rows);
  const Pc2DriverLayout xyz{"xyz_12", {{"x", 0, 7, 1}, {"y", 4, 7, 1}, {"z", 8, 7, 1}}, 12};
  const Pc2DriverLayout odd{"x_at_1_13", {{"x", 1, 7, 1}, {"y", 5, 7, 1}, {"z", 9, 7, 1}}, 13};
  for (const Pc2DriverLayout& layout : {xyz, odd}) {
    for (std::uint32_t pad : {0u, 3u}) {
      const std::string what = std::string(layout.name) + " pad " + std::to_string(pad);
      pc2_expect_same_layers(cloud, pc2_message(organised, firings, 32, layout, false, pad),
                             organised.size() - cloud.size(), what + " organised");
      pc2_expect_same_layers(cloud,
                             pc2_message(flat, rows, static_cast<std::uint32_t>(cloud.size()), layout, false, pad), 0,
                             what + " flat");
    }
  }
}

/// TerrainMapper with the Warthog preset takes the view unchanged: the same layers as the .bin.
TEST(PointCloud2View, WarthogTerrainMapperAcceptsTheViewAndGivesTheBinLayers) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const offroad::PointCloud cloud = offroad::read_kitti_scan(path.string()).cloud;
  std::uint32_t firings = 0;
  const std::vector<Pc2Slot> slots = pc2_velodyne_organised(cloud, firings);  // sets firings
  const Pc2Message msg = pc2_message(slots, firings, 32, pc2_velodyne_driver(), true);
  const offroad::WarthogVlp32cPipelineParams w = offroad::warthog_vlp32c_pipeline_params();
  offroad::WarthogTerrainMapper from_bin(w.mapper, offroad::SlopeLimitedCost(w.cost_params()));
  offroad::WarthogTerrainMapper from_view(w.mapper, offroad::SlopeLimitedCost(w.cost_params()));
  for (int k = 0; k < 2; ++k) {
    Eigen::Isometry3f pose = pc2_pose();
    pose.translation().x() += 0.6f * static_cast<float>(k);
    const offroad::ScanStats bin_scan = from_bin.update(cloud.points(), pose).scan;
    const offroad::ScanStats view_scan = from_view.update(PointCloud2View::from_message(msg), pose).scan;
    EXPECT_EQ(view_scan.points_used, bin_scan.points_used) << "scan " << k;
    EXPECT_EQ(view_scan.points_invalid, bin_scan.points_invalid + (msg.data.size() / 22 - cloud.size())) << k;
    EXPECT_EQ(view_scan.cells_observed, bin_scan.cells_observed) << "scan " << k;
  }
  const auto same = [](const auto& a, const auto& b) {
    using T = typename std::decay_t<decltype(a)>::Scalar;
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(T)) == 0;
  };
  EXPECT_TRUE(same(from_bin.fused().max_height_m, from_view.fused().max_height_m));
  EXPECT_TRUE(same(from_bin.fused().min_height_m, from_view.fused().min_height_m));
  EXPECT_TRUE(same(from_bin.fused().certainty, from_view.fused().certainty));
  EXPECT_TRUE(same(from_bin.fused().obstacle, from_view.fused().obstacle));
  EXPECT_TRUE(same(from_bin.height_filled(), from_view.height_filled()));
  EXPECT_TRUE(same(from_bin.slope(), from_view.slope()));
  EXPECT_TRUE(same(from_bin.step_height(), from_view.step_height()));
  EXPECT_TRUE(same(from_bin.obstacle_mask(), from_view.obstacle_mask()));
  EXPECT_TRUE(same(from_bin.cost(), from_view.cost()));
  EXPECT_GT((from_view.fused().certainty > 0.0f).count(), 5000);
}

/// One point of three coordinates of `datatype`, written from the raw little-endian bytes of each.
Pc2Message pc2_typed(std::uint8_t tx, std::uint8_t ty, std::uint8_t tz, const std::array<std::uint64_t, 3>& bits,
                     bool big) {
  Pc2Message m;
  m.width = 1;
  const std::uint8_t types[3] = {tx, ty, tz};
  std::uint32_t offset = 1;  // an odd start: every read is unaligned
  for (int a = 0; a < 3; ++a) {
    m.fields.push_back(PointField{std::string(1, static_cast<char>('x' + a)), offset, types[a], 1});
    offset += offroad::point_field_size(types[a]);
  }
  m.point_step = m.row_step = offset;
  m.is_bigendian = big;
  m.data.assign(offset, 0);
  for (int a = 0; a < 3; ++a) {
    const std::uint32_t size = offroad::point_field_size(types[a]);
    for (std::uint32_t b = 0; b < size; ++b) {
      const auto byte = static_cast<std::uint8_t>(bits[static_cast<std::size_t>(a)] >> (8 * b));
      m.data[m.fields[static_cast<std::size_t>(a)].offset + (big ? size - 1 - b : b)] = byte;
    }
  }
  return m;
}

std::array<float, 3> pc2_first_point(const Pc2Message& m) {
  std::array<float, 3> out{};
  offroad::for_each_point(PointCloud2View::from_message(m), [&](float x, float y, float z) { out = {x, y, z}; });
  return out;
}

std::uint64_t pc2_bits_of_double(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

/// Every datatype for x, y and z, both byte orders, against hand values (integers exactly; the
/// uint32 / int32 beyond 2^24 and the double round to nearest, as a cast does).
TEST(PointCloud2View, EveryDatatypeConvertsExactly) {
  struct Case {
    std::uint8_t type;
    std::array<std::uint64_t, 3> bits;
    std::array<float, 3> expected;
  };
  const std::uint32_t f_bits = 0xC0490FDBu;  // -3.14159274f
  const Case cases[] = {
      {1, {0x80, 0x7F, 0xF9}, {-128.0f, 127.0f, -7.0f}},
      {2, {0xFF, 0x00, 0x11}, {255.0f, 0.0f, 17.0f}},
      {3, {0x8000, 0x7FFF, 0xFFFE}, {-32768.0f, 32767.0f, -2.0f}},
      {4, {0xFFFF, 0x0102, 0x0000}, {65535.0f, 258.0f, 0.0f}},
      {5, {0x80000000u, 0x01000001u, 0xFFFFFFFFu}, {-2147483648.0f, 16777216.0f, -1.0f}},
      {6, {0xFFFFFFFFu, 0x01000003u, 0x00000005u}, {4294967296.0f, 16777220.0f, 5.0f}},
      {7, {f_bits, 0x3F800000u, 0x7F800000u}, {-3.14159274f, 1.0f, std::numeric_limits<float>::infinity()}},
      {8,
       {pc2_bits_of_double(0.1), pc2_bits_of_double(-1e300), pc2_bits_of_double(2.5)},
       {0.1f, -std::numeric_limits<float>::infinity(), 2.5f}},
  };
  for (const Case& c : cases) {
    for (bool big : {false, true}) {
      const std::array<float, 3> got = pc2_first_point(pc2_typed(c.type, c.type, c.type, c.bits, big));
      for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(got[static_cast<std::size_t>(a)], c.expected[static_cast<std::size_t>(a)])
            << "datatype " << int(c.type) << " axis " << a << (big ? " big" : " little");
      }
    }
  }
  // Mixed: x INT16, y FLOAT64, z UINT8 in one point.
  const std::array<float, 3> mixed = pc2_first_point(pc2_typed(3, 8, 2, {0xFF9C, pc2_bits_of_double(-0.5), 200}, true));
  EXPECT_EQ(mixed[0], -100.0f);
  EXPECT_EQ(mixed[1], -0.5f);
  EXPECT_EQ(mixed[2], 200.0f);
  // NaN is passed on (the rasterizer counts it as invalid).
  EXPECT_TRUE(std::isnan(pc2_first_point(pc2_typed(7, 7, 7, {0x7FC00000u, 0, 0}, false))[0]));
}

/// A valid 2-point message in the Velodyne driver's layout, to break one way at a time.
Pc2Message pc2_valid() {
  Pc2Message m = pc2_message({Pc2Slot{1, 2, 3, 4}, Pc2Slot{5, 6, 7, 8}}, 1, 2, pc2_velodyne_driver(), false);
  EXPECT_NO_THROW(PointCloud2View::from_message(m));
  return m;
}

void pc2_expect_rejected(const Pc2Message& m, const std::string& parameter, const std::string& fragment) {
  try {
    PointCloud2View::from_message(m);
    ADD_FAILURE() << "accepted; expected a rejection of " << parameter;
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_EQ(e.parameter(), parameter) << e.what();
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

/// Every malformed description (docs/robustness.md) throws InvalidParameter naming the field.
TEST(PointCloud2View, MalformedDescriptionsAreRejectedNamingTheField) {
  Pc2Message m = pc2_valid();
  m.fields[5].offset = 19;  // time: 19 + 4 > 22
  pc2_expect_rejected(m, "fields[5] (time)", "past point_step");
  m = pc2_valid();
  m.data.pop_back();
  pc2_expect_rejected(m, "data", "shorter than row_step x height");
  m = pc2_valid();
  m.height = 2;  // row_step x 2 > data
  pc2_expect_rejected(m, "data", "shorter than row_step x height");
  m = pc2_valid();
  m.row_step = 43;
  pc2_expect_rejected(m, "row_step", "smaller than width x point_step");
  for (const char* axis : {"x", "y", "z"}) {
    m = pc2_valid();
    for (PointField& f : m.fields)
      if (f.name == axis) f.name = std::string(axis) + "_";
    pc2_expect_rejected(m, "fields", std::string("no '") + axis + "' field");
  }
  m = pc2_valid();
  m.fields[3].offset = 10;  // intensity over z's last two bytes
  pc2_expect_rejected(m, "fields[3] (intensity)", "overlaps the bytes of fields[2] (z)");
  m = pc2_valid();
  m.fields[4].datatype = 9;
  pc2_expect_rejected(m, "fields[4] (ring)", "unknown datatype");
  m = pc2_valid();
  m.fields[4].datatype = 0;
  pc2_expect_rejected(m, "fields[4] (ring)", "unknown datatype");
  m = pc2_valid();
  m.fields[3].count = 0;
  pc2_expect_rejected(m, "fields[3] (intensity)", "count 0");
  m = pc2_valid();
  m.fields[1].count = 2;  // y over z
  m.fields.erase(m.fields.begin() + 2);
  m.fields.push_back(PointField{"z", 12, 7, 1});
  m.fields.erase(m.fields.begin() + 2);  // drop intensity, which z now takes
  pc2_expect_rejected(m, "fields[1] (y)", "count 1");
  m = pc2_valid();
  m.fields[4].name = "intensity";
  pc2_expect_rejected(m, "fields[4] (intensity)", "duplicates the name of fields[3]");
  m = pc2_valid();
  m.width = 0;
  pc2_expect_rejected(m, "width", "data is not empty");
  m = pc2_valid();
  m.height = 0;
  pc2_expect_rejected(m, "height", "data is not empty");
  m = pc2_valid();
  m.point_step = 0;
  m.row_step = 0;
  pc2_expect_rejected(m, "point_step", "> 0");
}

/// The accepted edge cases: an empty cloud (width 0, no data), extra data after the last row, and
/// the view reading in place (a change of the bytes is seen by the same view).
TEST(PointCloud2View, EmptyCloudsAndInPlaceReading) {
  Pc2Message m = pc2_valid();
  m.width = 0;
  m.row_step = 0;
  m.data.clear();
  const PointCloud2View empty = PointCloud2View::from_message(m);
  EXPECT_EQ(empty.size(), 0u);
  int calls = 0;
  offroad::for_each_point(empty, [&](float, float, float) { ++calls; });
  EXPECT_EQ(calls, 0);
  // Rows of no points over no data (a null pointer, as an empty std::vector may give): nothing
  // is read and no pointer is offset (UBSan, in CI's sanitizer build, checks the latter).
  offroad::PointCloud2Layout rows_of_nothing;
  rows_of_nothing.height = 3;
  rows_of_nothing.width = 0;
  rows_of_nothing.point_step = 22;
  rows_of_nothing.row_step = 44;
  rows_of_nothing.fields = m.fields;
  const PointCloud2View no_points(nullptr, 0, rows_of_nothing);
  EXPECT_EQ(no_points.size(), 0u);
  EXPECT_EQ(no_points.height(), 0u);
  offroad::for_each_point(no_points, [&](float, float, float) { ++calls; });
  EXPECT_EQ(calls, 0);
  offroad::ScanRasterizer rasterizer;
  offroad::ScanLayers layers{offroad::WrappingGridParams()};
  const offroad::ScanStats stats = rasterizer.rasterize(no_points, Eigen::Isometry3f::Identity(), layers);
  EXPECT_EQ(stats.points_in, 0u);
  EXPECT_EQ(stats.points_used, 0u);
  Pc2Message v = pc2_valid();
  v.data.resize(v.data.size() + 5, 0);
  const PointCloud2View view = PointCloud2View::from_message(v);
  std::vector<float> xs;
  offroad::for_each_point(view, [&](float x, float, float) { xs.push_back(x); });
  EXPECT_EQ(xs, (std::vector<float>{1.0f, 5.0f}));
  const float nine = 9.0f;
  std::memcpy(v.data.data() + 22, &nine, sizeof nine);
  xs.clear();
  offroad::for_each_point(view, [&](float x, float, float) { xs.push_back(x); });
  EXPECT_EQ(xs, (std::vector<float>{1.0f, 9.0f}));
  // The same description through PointCloud2Layout and the pointer constructor.
  offroad::PointCloud2Layout layout;
  layout.width = 2;
  layout.point_step = 22;
  layout.row_step = 44;
  layout.fields = v.fields;
  EXPECT_EQ(PointCloud2View(v.data.data(), v.data.size(), layout).size(), 2u);
  EXPECT_THROW(PointCloud2View(nullptr, 0, layout), offroad::InvalidParameter);
}

}  // namespace
