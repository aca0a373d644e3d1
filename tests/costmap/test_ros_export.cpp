// Cost-map export for ROS consumers (costmap/ros_export.hpp): Nav2 bytes and OccupancyGrid values
// against hand-computed tables at every boundary, the message geometry on crafted maps, the row
// order on an asymmetric map, the real RELLIS-3D VLP-32C scan's Warthog cost map against a per-cell
// reimplementation of the documented rule, and bad arguments.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "offroad/costmap/default_cost.hpp"
#include "offroad/costmap/ros_export.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"
#include "offroad_test_data.hpp"

// A named namespace: the costmap tests are one translation unit in unity builds.
namespace offroad_ros_export_test {
namespace {

using offroad::CostLayers;
using offroad::CostView;
using offroad::GridArray;
using offroad::GridGeometry;
using offroad::GridView;
using offroad::kLethalCost;
using offroad::Nav2CostMapping;
using offroad::RosGridGeometry;

constexpr float kRosNaN = std::numeric_limits<float>::quiet_NaN();

GridGeometry row_geometry(int width, int height) {
  GridGeometry g;
  g.width = width;
  g.height = height;
  g.resolution_m = 0.2;
  return g;
}

/// Exports one row of costs alone (no layers) and returns the bytes.
std::vector<std::uint8_t> nav2_of_costs(const std::vector<float>& costs, const Nav2CostMapping& mapping) {
  const GridGeometry g = row_geometry(static_cast<int>(costs.size()), 1);
  std::vector<std::uint8_t> out(costs.size(), 77);
  offroad::export_nav2_costmap(CostView(costs.data(), g.width, g), mapping, out.data(), out.size());
  return out;
}

struct CostByte {
  float cost;
  int byte;
};

// free 0, max 100: scale 2.52 bytes per unit; byte k covers costs [(k - 0.5) / 2.52, (k + 0.5) / 2.52).
TEST(RosExportTable, DefaultMappingAtEveryBoundary) {
  const std::vector<CostByte> table = {{-3.0f, 0},         {0.0f, 0},      {0.19f, 0},
                                       {0.21f, 1},         {1.0f, 3},      {1.58f, 4},
                                       {50.0f, 126},       {99.80f, 251},  {99.81f, 252},
                                       {100.0f, 252},      {1000.0f, 252}, {std::numeric_limits<float>::max(), 252},
                                       {kLethalCost, 254}, {kRosNaN, 254}, {-kLethalCost, 0}};
  std::vector<float> costs;
  for (const CostByte& e : table) costs.push_back(e.cost);
  const std::vector<std::uint8_t> out = nav2_of_costs(costs, Nav2CostMapping{});
  for (std::size_t i = 0; i < table.size(); ++i) EXPECT_EQ(out[i], table[i].byte) << "cost " << table[i].cost;
}

// free 1, max 4 (the Warthog's range of finite costs): scale 84.
TEST(RosExportTable, ConfiguredMappingAtEveryBoundary) {
  Nav2CostMapping mapping;
  mapping.free_cost = 1.0f;
  mapping.max_cost = 4.0f;
  const std::vector<CostByte> table = {{0.5f, 0},     {1.0f, 0},   {1.005f, 0}, {1.01f, 1},
                                       {1.0175f, 1},  {1.02f, 2},  {2.5f, 126}, {3.99f, 251},
                                       {3.995f, 252}, {4.0f, 252}, {9.0f, 252}, {kLethalCost, 254}};
  std::vector<float> costs;
  for (const CostByte& e : table) costs.push_back(e.cost);
  const std::vector<std::uint8_t> out = nav2_of_costs(costs, mapping);
  for (std::size_t i = 0; i < table.size(); ++i) EXPECT_EQ(out[i], table[i].byte) << "cost " << table[i].cost;
}

// nav2's translation (Costmap2DPublisher): 0, 1 + 97 (b - 1) / 251 for 1..252, 99, 100, -1.
TEST(RosExportTable, OccupancyValuesOfNav2Bytes) {
  const int table[][2] = {{0, 0},    {1, 1},    {3, 1},    {4, 2},    {6, 2},    {7, 3},     {126, 49},
                          {127, 49}, {128, 50}, {251, 97}, {252, 98}, {253, 99}, {254, 100}, {255, -1}};
  for (const auto& row : table) {
    EXPECT_EQ(offroad::occupancy_value_of(static_cast<std::uint8_t>(row[0])), row[1]) << "byte " << row[0];
  }
  for (int b = 1; b <= 252; ++b) {  // monotone, 1..98
    const int v = offroad::occupancy_value_of(static_cast<std::uint8_t>(b));
    EXPECT_GE(v, 1);
    EXPECT_LE(v, 98);
    if (b > 1) {
      EXPECT_GE(v, offroad::occupancy_value_of(static_cast<std::uint8_t>(b - 1)));
    }
  }
  // Through the export: costs giving bytes 0, 4, 126, 252, 254.
  const std::vector<float> costs = {0.0f, 1.58f, 50.0f, 100.0f, kLethalCost};
  const GridGeometry g = row_geometry(5, 1);
  std::vector<std::int8_t> out(5, 55);
  offroad::export_occupancy_grid(CostView(costs.data(), 5, g), Nav2CostMapping{}, out.data(), out.size());
  EXPECT_EQ(out, (std::vector<std::int8_t>{0, 2, 49, 98, 100}));
}

/// One crafted cell of the layered table: the layers, the published cost, the expected byte.
struct LayeredCase {
  const char* what;
  float height, certainty, slope, step;
  std::uint8_t obstacle;
  float published;
  int byte;
};

// DefaultCost at its defaults (lethal step 1 m, obstacle 100, unknown 5), published costs as the
// inflation could leave them.
TEST(RosExportTable, LayeredKindsLethalInscribedUnknown) {
  const float inf = kLethalCost;
  const std::vector<LayeredCase> cases = {
      {"step above the lethal height: lethal source", 0.3f, 1.0f, 0.1f, 1.5f, 0, inf, 254},
      {"flat known cell made lethal by inflation", 0.0f, 1.0f, 0.0f, 0.1f, 0, inf, 253},
      {"nothing known, unknown cost", kRosNaN, 0.0f, kRosNaN, kRosNaN, 0, 5.0f, 255},
      {"nothing known, within the radius of a lethal cell", kRosNaN, 0.0f, kRosNaN, kRosNaN, 0, inf, 253},
      {"nothing known, raised by obstacle inflation", kRosNaN, 0.0f, kRosNaN, kRosNaN, 0, 100.0f, 255},
      {"no height but flagged: an obstacle, known", kRosNaN, 0.0f, kRosNaN, kRosNaN, 1, 100.0f, 252},
      {"no height, infinite step (remembered lethal)", kRosNaN, 0.0f, kRosNaN, inf, 0, inf, 254},
      {"no height but certainty: known", kRosNaN, 0.3f, kRosNaN, kRosNaN, 0, 5.0f, 13},
      {"known, finite cost 50", 0.0f, 1.0f, 4.9f, 0.0f, 0, 50.0f, 126},
      {"known, zero cost", 0.0f, 1.0f, 0.0f, 0.0f, 0, 0.0f, 0},
  };
  const int n = static_cast<int>(cases.size());
  const GridGeometry g = row_geometry(n, 1);
  std::vector<float> h, c, s, st, cost;
  std::vector<std::uint8_t> ob;
  for (const LayeredCase& e : cases) {
    h.push_back(e.height);
    c.push_back(e.certainty);
    s.push_back(e.slope);
    st.push_back(e.step);
    ob.push_back(e.obstacle);
    cost.push_back(e.published);
  }
  CostLayers layers;
  layers.height = GridView<const float>(h.data(), n, g);
  layers.certainty = GridView<const float>(c.data(), n, g);
  layers.slope = GridView<const float>(s.data(), n, g);
  layers.step_height = GridView<const float>(st.data(), n, g);
  layers.obstacle = GridView<const std::uint8_t>(ob.data(), n, g);
  const CostView view(cost.data(), n, g);
  std::vector<std::uint8_t> bytes(cases.size());
  offroad::export_nav2_costmap(view, layers, offroad::DefaultCost(), Nav2CostMapping{}, bytes.data(), bytes.size());
  std::vector<std::int8_t> values(cases.size());
  offroad::export_occupancy_grid(view, layers, offroad::DefaultCost(), Nav2CostMapping{}, values.data(), values.size());
  for (std::size_t i = 0; i < cases.size(); ++i) {
    EXPECT_EQ(bytes[i], cases[i].byte) << cases[i].what;
    const int expected_value = cases[i].byte == 254   ? 100
                               : cases[i].byte == 253 ? 99
                               : cases[i].byte == 255 ? -1
                               : cases[i].byte == 0   ? 0
                                                      : 1 + 97 * (cases[i].byte - 1) / 251;
    EXPECT_EQ(values[i], expected_value) << cases[i].what;
  }

  // An unknown cost that is itself lethal: the unknown cell is lethal by its own cost, and stays
  // unknown (255) for the consumer's allow_unknown to decide.
  offroad::DefaultCostParams lethal_unknown;
  lethal_unknown.unknown_cost = kLethalCost;
  cost[2] = inf;
  offroad::export_nav2_costmap(view, layers, offroad::DefaultCost(lethal_unknown), Nav2CostMapping{}, bytes.data(),
                               bytes.size());
  EXPECT_EQ(bytes[2], 255);
  EXPECT_EQ(bytes[3], 255);  // now a lethal source too: unknown wins
  EXPECT_EQ(bytes[1], 253);
}

// A 6 x 3 map whose cell (0, 0) is global cell (-7, 12) at 0.25 m: corner (-1.75, 3.0).
TEST(RosExportGeometry, OriginResolutionAndSizeOfACraftedMap) {
  GridGeometry g;
  g.width = 6;
  g.height = 3;
  g.resolution_m = 0.25;
  g.origin_gx = -7;
  g.origin_gy = 12;
  const std::vector<float> costs(18, 1.0f);
  std::vector<std::uint8_t> out(18);
  const RosGridGeometry r = offroad::export_nav2_costmap(CostView(costs.data(), 6, g), {}, out.data(), out.size());
  EXPECT_DOUBLE_EQ(r.origin_x_m, -1.75);
  EXPECT_DOUBLE_EQ(r.origin_y_m, 3.0);
  EXPECT_DOUBLE_EQ(r.resolution_m, 0.25);
  EXPECT_EQ(r.width, 6u);
  EXPECT_EQ(r.height, 3u);
  EXPECT_EQ(r.cells(), 18u);

  // The vehicle-centred placement of TerrainMapper: floor(3.1 / 0.2) - 5 = 10, floor(-7.3 / 0.2) - 5 = -42.
  const RosGridGeometry c = offroad::ros_grid_geometry(GridGeometry::centred_on(3.1, -7.3, 10, 0.2));
  EXPECT_NEAR(c.origin_x_m, 2.0, 1e-12);
  EXPECT_NEAR(c.origin_y_m, -8.4, 1e-12);
  EXPECT_EQ(c.width, 10u);
  EXPECT_EQ(c.height, 10u);
  // A consumer's world -> cell: floor((p - origin) / resolution) is our cell of every cell centre.
  const GridGeometry centred = GridGeometry::centred_on(3.1, -7.3, 10, 0.2);
  for (int iy = 0; iy < 10; ++iy) {
    for (int ix = 0; ix < 10; ++ix) {
      const Eigen::Vector2d p = centred.cell_center(ix, iy);
      EXPECT_EQ(static_cast<int>(std::floor((p.x() - c.origin_x_m) / c.resolution_m)), ix);
      EXPECT_EQ(static_cast<int>(std::floor((p.y() - c.origin_y_m) / c.resolution_m)), iy);
    }
  }
}

// 5 wide, 3 high, with a padded stride: cost 10 iy + ix becomes byte 10 iy + ix (scale 1), so
// element iy * 5 + ix must hold exactly that — row 0 is the lowest y, x runs along a row.
TEST(RosExportGeometry, RowOrderOnAnAsymmetricStridedMap) {
  const int w = 5, h = 3, stride = 8;
  GridGeometry g = row_geometry(w, h);
  g.origin_gx = 100;
  g.origin_gy = -50;
  std::vector<float> costs(static_cast<std::size_t>(stride * h), 999.0f);  // padding: must not be read
  for (int iy = 0; iy < h; ++iy) {
    for (int ix = 0; ix < w; ++ix) costs[static_cast<std::size_t>(iy * stride + ix)] = static_cast<float>(10 * iy + ix);
  }
  Nav2CostMapping identity;
  identity.max_cost = 252.0f;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(w * h));
  const RosGridGeometry r =
      offroad::export_nav2_costmap(CostView(costs.data(), stride, g), identity, out.data(), out.size());
  for (int iy = 0; iy < h; ++iy) {
    for (int ix = 0; ix < w; ++ix) EXPECT_EQ(out[static_cast<std::size_t>(iy * w + ix)], 10 * iy + ix);
  }
  // Element 0 is the cell whose corner is the origin, the lowest y of the map.
  EXPECT_DOUBLE_EQ(r.origin_y_m, g.cell_center(0, 0).y() - 0.1);
  EXPECT_LT(g.cell_center(0, 0).y(), g.cell_center(0, h - 1).y());
}

// ---- the real scan -------------------------------------------------------------------------

using Cloud = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;

bool read_ros_export_scan(const std::filesystem::path& path, Cloud& cloud) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return false;
  const std::streamsize bytes = in.tellg();
  if (bytes <= 0 || bytes % 16 != 0) return false;
  cloud.resize(static_cast<Eigen::Index>(bytes / 16), 4);
  in.seekg(0);
  in.read(reinterpret_cast<char*>(cloud.data()), bytes);
  return in.gcount() == bytes;
}

/// The documented rule, cell by cell, written out independently of the export's two passes.
int reference_nav2_byte(float published, const offroad::CostCell& cell, float composed, const Nav2CostMapping& m) {
  const bool unknown = std::isnan(cell.height_m) && !(cell.certainty > 0.0f) && std::isnan(cell.slope) &&
                       std::isnan(cell.step_height_m) && !cell.obstacle;
  const bool published_lethal = std::isnan(published) || published == kLethalCost;
  const bool source_lethal = std::isnan(composed) || composed == kLethalCost;
  if (published_lethal && !source_lethal) return 253;
  if (unknown) return 255;
  if (published_lethal) return 254;
  const float scale = static_cast<float>(252.0 / (static_cast<double>(m.max_cost) - m.free_cost));
  const float t = std::floor((published - m.free_cost) * scale + 0.5f);
  return t <= 0.0f ? 0 : t >= 252.0f ? 252 : static_cast<int>(t);
}

/// 253 cells of a 512 x 512 export with no 254 cell within `radius_cells` (cell centres).
long inscribed_without_lethal_source(const std::vector<std::uint8_t>& bytes, double radius_cells) {
  const int reach = static_cast<int>(std::ceil(radius_cells));
  long orphans = 0;
  for (int iy = 0; iy < 512; ++iy) {
    for (int ix = 0; ix < 512; ++ix) {
      if (bytes[static_cast<std::size_t>(iy) * 512 + static_cast<std::size_t>(ix)] != 253) continue;
      bool near = false;
      for (int dy = -reach; dy <= reach && !near; ++dy) {
        for (int dx = -reach; dx <= reach && !near; ++dx) {
          const int x = ix + dx, y = iy + dy;
          near = x >= 0 && y >= 0 && x < 512 && y < 512 && dx * dx + dy * dy <= radius_cells * radius_cells + 1e-6 &&
                 bytes[static_cast<std::size_t>(y) * 512 + static_cast<std::size_t>(x)] == 254;
        }
      }
      orphans += near ? 0 : 1;
    }
  }
  return orphans;
}

TEST(RosExportRealScan, WarthogCostMapMatchesThePerCellRule) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  Cloud cloud;
  ASSERT_TRUE(read_ros_export_scan(path, cloud));
  ASSERT_EQ(cloud.rows(), 37334);
  const offroad::WarthogVlp32cPipelineParams preset = offroad::warthog_vlp32c_pipeline_params();
  offroad::WarthogTerrainMapper mapper(preset.mapper, offroad::SlopeLimitedCost(preset.cost_params()));
  const Eigen::Isometry3f sensor_to_world =
      offroad::base_from_sensor(offroad::hardware::kWarthogLidarMount).cast<float>();
  const Eigen::Map<const Cloud> points(cloud.data(), cloud.rows(), 4);
  ASSERT_TRUE(mapper.update(points, sensor_to_world).updated);

  const RosGridGeometry expected = offroad::ros_grid_geometry(mapper.geometry());
  ASSERT_EQ(expected.cells(), 512u * 512u);
  Nav2CostMapping mapping;
  mapping.free_cost = 0.0f;
  mapping.max_cost = 12.0f;  // the Warthog's finite costs: slope up to 1 m/m (10) + uncertainty (1)
  std::vector<std::uint8_t> bytes(expected.cells());
  std::vector<std::int8_t> values(expected.cells());
  const RosGridGeometry g = offroad::export_nav2_costmap(mapper, mapping, bytes.data(), bytes.size());
  offroad::export_occupancy_grid(mapper, mapping, values.data(), values.size());
  EXPECT_DOUBLE_EQ(g.origin_x_m, mapper.geometry().origin_x_m());
  EXPECT_DOUBLE_EQ(g.origin_y_m, mapper.geometry().origin_y_m());
  EXPECT_EQ(g.width, 512u);
  EXPECT_EQ(g.height, 512u);

  long count[256] = {};
  long mismatches = 0, value_mismatches = 0, unknown_layers = 0;
  for (int iy = 0; iy < 512; ++iy) {
    for (int ix = 0; ix < 512; ++ix) {
      offroad::CostCell cell;
      cell.height_m = mapper.height_filled()(iy, ix);
      cell.certainty = mapper.certainty_filled()(iy, ix);
      cell.slope = mapper.slope()(iy, ix);
      cell.step_height_m = mapper.step_height()(iy, ix);
      cell.obstacle = mapper.obstacle_mask()(iy, ix) != 0;
      const float composed = mapper.cost_function()(cell);
      const int want = reference_nav2_byte(mapper.cost()(iy, ix), cell, composed, mapping);
      const std::size_t i = static_cast<std::size_t>(iy) * 512 + static_cast<std::size_t>(ix);
      mismatches += bytes[i] != want ? 1 : 0;
      value_mismatches += values[i] != offroad::occupancy_value_of(bytes[i]) ? 1 : 0;
      ++count[bytes[i]];
      unknown_layers += std::isnan(cell.height_m) && cell.certainty == 0.0f ? 1 : 0;
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(value_mismatches, 0);
  std::printf("[ counts   ] 0: %ld  1..252: %ld  253: %ld  254: %ld  255: %ld\n", count[0],
              512L * 512 - count[0] - count[253] - count[254] - count[255], count[253], count[254], count[255]);
  // Every published lethal cell is 254 or 253 (the Warthog's unknown cost is finite).
  EXPECT_EQ(count[253] + count[254], mapper.stats().cost.lethal);
  // A scan of 25 m radius sees about pi 125^2 = 49,000 of the 262,144 cells; the rest is unknown.
  EXPECT_GT(count[255], 262144L / 2);
  EXPECT_LT(count[255], 262144L * 95 / 100);
  EXPECT_LE(count[255], unknown_layers);
  // Trees, bushes, a fence and people stand in the scan: lethal sources exist, and the footprint
  // radius around them makes more inscribed cells than sources.
  EXPECT_GT(count[254], 50);
  EXPECT_GT(count[253], count[254]);
  // Every inscribed cell lies within the robot radius of a lethal source (the inflation's rule).
  const double radius_cells = preset.mapper.cost_map.inflation.robot_radius_m / preset.mapper.grid.resolution_m;
  EXPECT_EQ(inscribed_without_lethal_source(bytes, radius_cells), 0);
  // The OccupancyGrid: -1 exactly where 255, 100 where 254, 99 where 253.
  long minus_one = 0;
  for (std::int8_t v : values) minus_one += v == -1 ? 1 : 0;
  EXPECT_EQ(minus_one, count[255]);
}

// ---- bad arguments ------------------------------------------------------------------------

template <typename F>
std::string ros_export_failing_parameter(F&& f) {
  try {
    f();
  } catch (const offroad::InvalidParameter& e) {
    return e.parameter();
  }
  return "(no exception)";
}

TEST(RosExportBadArguments, EachIsNamed) {
  const GridGeometry g = row_geometry(4, 2);
  const std::vector<float> costs(8, 1.0f);
  const CostView view(costs.data(), 4, g);
  std::vector<std::uint8_t> out(8);
  std::vector<std::int8_t> values(8);
  const Nav2CostMapping ok;
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, ok, out.data(), 7); }), "out_size");
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, ok, out.data(), 9); }), "out_size");
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_occupancy_grid(view, ok, values.data(), 0); }),
            "out_size");
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, ok, nullptr, 8); }), "out");
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(CostView(), ok, out.data(), 0); }),
            "costs");
  Nav2CostMapping bad = ok;
  bad.max_cost = bad.free_cost;
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, bad, out.data(), 8); }), "max_cost");
  bad = ok;
  bad.free_cost = kRosNaN;
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, bad, out.data(), 8); }), "free_cost");
  bad = ok;
  bad.max_cost = kLethalCost;
  EXPECT_EQ(ros_export_failing_parameter([&] { bad.validate(); }), "max_cost");

  // The wrong size names the expected size.
  try {
    offroad::export_nav2_costmap(view, ok, out.data(), 7);
  } catch (const offroad::InvalidParameter& e) {
    EXPECT_NE(std::string(e.what()).find("8"), std::string::npos) << e.what();
  }

  CostLayers layers;
  layers.height = view;
  layers.certainty = view;
  const offroad::DefaultCost fn;
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, layers, fn, ok, out.data(), 8); }),
            "layers.slope");
  layers.slope = view;
  const std::vector<float> small(4, 0.0f);
  const GridGeometry g_small = row_geometry(4, 1);
  layers.step_height = GridView<const float>(small.data(), 4, g_small);
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, layers, fn, ok, out.data(), 8); }),
            "layers.step_height");
  layers.step_height = GridView<const float>();
  GridGeometry moved = g;
  moved.origin_gx = 1;
  layers.height = GridView<const float>(costs.data(), 4, moved);
  EXPECT_EQ(
      ros_export_failing_parameter([&] { offroad::export_occupancy_grid(view, layers, fn, ok, values.data(), 8); }),
      "layers.height");
  layers.height = view;
  const std::vector<std::uint8_t> flags(8, 0);
  layers.obstacle = GridView<const std::uint8_t>(flags.data(), 4, moved);
  EXPECT_EQ(ros_export_failing_parameter([&] { offroad::export_nav2_costmap(view, layers, fn, ok, out.data(), 8); }),
            "layers.obstacle");
}

}  // namespace
}  // namespace offroad_ros_export_test
