// The C++ side of tests/python/test_costmap.py: the ROS exporters (costmap/ros_export.hpp) run in
// C++ on the inputs the Python test gives the bound module, for a bit-for-bit comparison.
//
//   offroad_pyref_costmap costs COSTS.npy ORIGIN_GX ORIGIN_GY RESOLUTION FREE_COST MAX_COST OUT
//     The bare CostView exports of a float32 cost array placed at (ORIGIN_GX, ORIGIN_GY).
//   offroad_pyref_costmap scan SCAN.bin FREE_COST MAX_COST OUT
//     The KITTI-format scan through TerrainMapper<> at offroad_scan2map's defaults (512 cells of
//     0.2 m, n = 1, 0.5 m obstacle threshold and step, 0.6 m robot radius, identity pose), then
//     the mapper exports; also writes OUT.cost.npy (the mapper's cost layer).
//   offroad_pyref_costmap warthog SCAN.bin FREE_COST MAX_COST OUT
//     The same through the Warthog preset's mapper (WarthogTerrainMapper at
//     warthog_vlp32c_pipeline_params()), identity pose.
//   offroad_pyref_costmap layers COSTS.npy HEIGHT.npy CERTAINTY.npy SLOPE.npy STEP.npy OBSTACLE.npy
//                         UNKNOWN_COST FREE_COST MAX_COST OUT
//     The layered exports (DefaultCost at its defaults but unknown_cost) of a cost array placed at
//     global cell (0, 0), 0.2 m; STEP / OBSTACLE may be '-' (absent); OBSTACLE is float32 0 / 1.
// All write OUT.nav2 (uint8) and OUT.occupancy (int8), the raw row-major bytes of the exports,
// and print the geometry: origin_x_m origin_y_m resolution_m width height (%.17g: every bit).
// Exit status 2 with a line on stderr for bad arguments or input.

#include <Eigen/Geometry>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/costmap/cost_map.hpp"
#include "offroad/costmap/default_cost.hpp"
#include "offroad/costmap/ros_export.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/presets/warthog_vlp32c/pipeline.hpp"

namespace {

double number(const char* text) {
  char* end = nullptr;
  const double value = std::strtod(text, &end);
  if (end == text || *end != '\0') throw offroad::Error(std::string("not a number: '") + text + "'");
  return value;
}

offroad::Nav2CostMapping mapping_of(const char* free_cost, const char* max_cost) {
  offroad::Nav2CostMapping mapping;
  mapping.free_cost = static_cast<float>(number(free_cost));
  mapping.max_cost = static_cast<float>(number(max_cost));
  return mapping;
}

template <typename T>
void write_bytes(const std::string& path, const std::vector<T>& values) {
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) throw offroad::Error(path + ": cannot create");
  const bool ok = std::fwrite(values.data(), sizeof(T), values.size(), file) == values.size();
  if (std::fclose(file) != 0 || !ok) throw offroad::Error(path + ": cannot write");
}

void print_geometry(const offroad::RosGridGeometry& g) {
  std::printf("%.17g %.17g %.17g %u %u\n", g.origin_x_m, g.origin_y_m, g.resolution_m, g.width, g.height);
}

/// Both exports of `source` (a CostView or a mapper) written to OUT.nav2 / OUT.occupancy.
template <typename Source>
void export_both(const Source& source, std::size_t cells, const offroad::Nav2CostMapping& mapping,
                 const std::string& out) {
  std::vector<std::uint8_t> nav2(cells);
  std::vector<std::int8_t> occupancy(cells);
  const offroad::RosGridGeometry g = offroad::export_nav2_costmap(source, mapping, nav2.data(), nav2.size());
  const offroad::RosGridGeometry g2 =
      offroad::export_occupancy_grid(source, mapping, occupancy.data(), occupancy.size());
  if (g.cells() != g2.cells()) throw offroad::Error("the two exports disagree on the geometry");
  write_bytes(out + ".nav2", nav2);
  write_bytes(out + ".occupancy", occupancy);
  print_geometry(g);
}

void run_costs(char** argv) {
  const offroad::GridArray<float> costs = offroad::read_npy_float32(argv[2]);
  offroad::GridGeometry geometry;
  geometry.width = static_cast<int>(costs.cols());
  geometry.height = static_cast<int>(costs.rows());
  geometry.origin_gx = static_cast<int>(number(argv[3]));
  geometry.origin_gy = static_cast<int>(number(argv[4]));
  geometry.resolution_m = number(argv[5]);
  const offroad::CostView view(costs, geometry);
  export_both(view, static_cast<std::size_t>(costs.size()), mapping_of(argv[6], argv[7]), argv[8]);
}

void run_layers(char** argv) {
  const offroad::GridArray<float> costs = offroad::read_npy_float32(argv[2]);
  offroad::GridGeometry geometry;
  geometry.width = static_cast<int>(costs.cols());
  geometry.height = static_cast<int>(costs.rows());
  geometry.resolution_m = 0.2;
  const auto read = [](const std::string& path) {
    return path == "-" ? offroad::GridArray<float>() : offroad::read_npy_float32(path);
  };
  const offroad::GridArray<float> height = read(argv[3]), certainty = read(argv[4]), slope = read(argv[5]);
  const offroad::GridArray<float> step = read(argv[6]);
  const offroad::GridArray<std::uint8_t> obstacle = read(argv[7]).cast<std::uint8_t>();
  offroad::CostLayers layers;
  layers.height = offroad::GridView<const float>(height, geometry);
  layers.certainty = offroad::GridView<const float>(certainty, geometry);
  layers.slope = offroad::GridView<const float>(slope, geometry);
  if (step.size() > 0) layers.step_height = offroad::GridView<const float>(step, geometry);
  if (obstacle.size() > 0) layers.obstacle = offroad::GridView<const std::uint8_t>(obstacle, geometry);
  offroad::DefaultCostParams cost_params;
  cost_params.unknown_cost = static_cast<float>(number(argv[8]));
  const offroad::DefaultCost cost_fn(cost_params);
  const offroad::Nav2CostMapping mapping = mapping_of(argv[9], argv[10]);
  const offroad::CostView view(costs, geometry);
  const auto cells = static_cast<std::size_t>(costs.size());
  std::vector<std::uint8_t> nav2(cells);
  std::vector<std::int8_t> occupancy(cells);
  const offroad::RosGridGeometry g =
      offroad::export_nav2_costmap(view, layers, cost_fn, mapping, nav2.data(), nav2.size());
  offroad::export_occupancy_grid(view, layers, cost_fn, mapping, occupancy.data(), occupancy.size());
  write_bytes(std::string(argv[11]) + ".nav2", nav2);
  write_bytes(std::string(argv[11]) + ".occupancy", occupancy);
  print_geometry(g);
}

/// offroad_scan2map's mapper parameters at its defaults (examples/scan2map.cpp).
offroad::TerrainMapperParams scan2map_defaults() {
  offroad::TerrainMapperParams p;
  p.grid.size_cells = 512;
  p.grid.resolution_m = 0.2;
  p.scans = 1;
  p.rasterizer.roi_radius_m = 25.0;
  p.rasterizer.obstacle_threshold_m = 0.5f;
  p.cost_map.inflation.robot_radius_m = 0.6;
  p.cost.obstacle_step_height_m = 0.5f;
  p.cost.lethal_step_height_m = std::max(p.cost.lethal_step_height_m, 0.5f);
  return p;
}

/// The scan of argv[2] through `mapper`, then its exports with the mapping of argv[3], argv[4].
template <typename Mapper>
void run_scan(char** argv, Mapper& mapper) {
  const offroad::PointCloudRead scan = offroad::read_kitti_scan(argv[2]);
  mapper.update(scan.cloud.points(), Eigen::Isometry3f::Identity());
  const std::string out = argv[5];
  offroad::write_npy(out + ".cost.npy", mapper.cost());
  export_both(mapper, static_cast<std::size_t>(mapper.cost().size()), mapping_of(argv[3], argv[4]), out);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  try {
    if (mode == "costs" && argc == 9) {
      run_costs(argv);
    } else if (mode == "scan" && argc == 6) {
      offroad::TerrainMapper<> mapper(scan2map_defaults());
      run_scan(argv, mapper);
    } else if (mode == "warthog" && argc == 6) {
      const offroad::WarthogVlp32cPipelineParams preset = offroad::warthog_vlp32c_pipeline_params();
      offroad::WarthogTerrainMapper mapper(preset.mapper, offroad::SlopeLimitedCost(preset.cost_params()));
      run_scan(argv, mapper);
    } else if (mode == "layers" && argc == 12) {
      run_layers(argv);
    } else {
      std::fprintf(
          stderr,
          "usage: offroad_pyref_costmap costs COSTS.npy ORIGIN_GX ORIGIN_GY RESOLUTION FREE MAX OUT\n"
          "       offroad_pyref_costmap (scan | warthog) SCAN.bin FREE MAX OUT\n"
          "       offroad_pyref_costmap layers COSTS HEIGHT CERTAINTY SLOPE STEP OBSTACLE UNKNOWN FREE MAX OUT\n");
      return 2;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "offroad_pyref_costmap: %s\n", e.what());
    return 2;
  }
  return 0;
}
