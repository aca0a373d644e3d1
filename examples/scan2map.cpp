// offroad_scan2map: one lidar scan in, the map layers out (.npy + PNG figures).
//
//   offroad_scan2map (--kitti FILE | --pcd FILE) [--pose x,y,z,roll,pitch,yaw] [--size 512]
//                    [--resolution 0.2] [--roi-radius 25] [--obstacle-threshold 0.5]
//                    [--robot-radius 0.6] --out DIR
//
// The sensor sits at the pose (R = Rz(yaw) Ry(pitch) Rx(roll)); the map is centred on its x, y.
// Layers written (each as LAYER.npy, float32 row-major (iy, ix), and a LAYER.png figure, +y up):
//   max_height, min_height, certainty, obstacle   the scan's own layers (Algorithm 1)
//   height_filled, certainty_filled               the scan through offroad::TerrainMapper (n = 1):
//                                                 normalized-convolution hole filling
//   gradient                                      slope magnitude |grad H| of height_filled, m/m
//   cost                                          default cost + inflation by --robot-radius;
//                                                 lethal cells are +inf
// In the figures unknown cells are grey, obstacle cells magenta, lethal cells red (cost.png); a
// panel beside the map names the layer and the input and holds the legend, a colour bar with the
// layer's units and a scale bar.
// Every file is produced in a staging folder inside DIR and moved into place only when all of
// them are written, so a failure leaves no partial output. The last line printed is
//   points_in=<N> points_used=<N> points_rejected=<N> cells_observed=<N> obstacles=<N> ms=<t>
// Exit status: 0 success, 2 bad arguments or unreadable input (one line naming the problem).

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

#include "common/figure.hpp"
#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/error.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"

namespace {

namespace fs = std::filesystem;
using offroad::GridArray;

struct Options {
  std::string kitti;
  std::string pcd;
  std::array<double, 6> pose{0, 0, 0, 0, 0, 0};
  int size = 512;
  double resolution_m = 0.2;
  double roi_radius_m = 25.0;
  float obstacle_threshold_m = 0.5f;
  double robot_radius_m = 0.6;
  std::string out;
};

[[noreturn]] void fail(const std::string& message) {
  std::fprintf(stderr, "offroad_scan2map: %s\n", message.c_str());
  std::exit(2);
}

void usage_error(const std::string& problem) {
  fail(problem +
       " (usage: offroad_scan2map (--kitti FILE | --pcd FILE) [--pose x,y,z,roll,pitch,yaw] [--size 512] "
       "[--resolution 0.2] [--roi-radius 25] [--obstacle-threshold 0.5] [--robot-radius 0.6] --out DIR)");
}

double parse_number(const std::string& flag, const std::string& text) {
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(value)) {
    usage_error(flag + " expects a finite number, got '" + text + "'");
  }
  return value;
}

Options parse_options(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) usage_error(flag + " needs a value");
      return argv[++i];
    };
    if (flag == "--kitti") {
      o.kitti = value();
    } else if (flag == "--pcd") {
      o.pcd = value();
    } else if (flag == "--out") {
      o.out = value();
    } else if (flag == "--size") {
      const double n = parse_number(flag, value());
      if (n != static_cast<int>(n) || n < 1 || n > 8192) usage_error("--size expects a whole number in [1, 8192]");
      o.size = static_cast<int>(n);
    } else if (flag == "--resolution") {
      o.resolution_m = parse_number(flag, value());
    } else if (flag == "--roi-radius") {
      o.roi_radius_m = parse_number(flag, value());
    } else if (flag == "--obstacle-threshold") {
      o.obstacle_threshold_m = static_cast<float>(parse_number(flag, value()));
    } else if (flag == "--robot-radius") {
      o.robot_radius_m = parse_number(flag, value());
    } else if (flag == "--pose") {
      const std::string text = value();
      std::size_t start = 0;
      for (int k = 0; k < 6; ++k) {
        const std::size_t comma = text.find(',', start);
        if ((k < 5) != (comma != std::string::npos)) usage_error("--pose expects six numbers x,y,z,roll,pitch,yaw");
        o.pose[static_cast<std::size_t>(k)] = parse_number("--pose", text.substr(start, comma - start));
        start = comma + 1;
      }
    } else if (flag == "--help" || flag == "-h") {
      std::printf(
          "offroad_scan2map (--kitti FILE | --pcd FILE) [--pose x,y,z,roll,pitch,yaw] [--size 512]\n"
          "                 [--resolution 0.2] [--roi-radius 25] [--obstacle-threshold 0.5]\n"
          "                 [--robot-radius 0.6] --out DIR\n");
      std::exit(0);
    } else {
      usage_error("unknown argument '" + flag + "'");
    }
  }
  if (o.kitti.empty() == o.pcd.empty()) usage_error("give exactly one of --kitti FILE or --pcd FILE");
  if (o.out.empty()) usage_error("--out DIR is required");
  return o;
}

/// A mask painted over a figure (cells > 0.5) in one colour, named in the legend.
struct Overlay {
  const GridArray<float>* mask = nullptr;
  offroad::examples::Rgb colour;
  std::string label;
};

/// One output layer: its file stem, its values and how its figure is drawn.
struct Layer {
  std::string name;
  std::string description;  ///< the figure's second title line
  std::string units;        ///< the colour bar's label: the quantity and its units
  GridArray<float> values;
  offroad::GridGeometry geometry;  ///< where `values` lie in the map frame
  offroad::examples::RenderOptions render;
  /// When not empty, the figure shows this instead of `values` (e.g. a log-scaled cost).
  GridArray<float> display;
  std::vector<Overlay> overlays;  ///< painted in order over the colour map
};

/// LAYER.png: the colour-mapped layer and its overlays, with title, legend (every colour over
/// the map), colour bar and scale bar. `caption` names the input.
void write_figure(const Layer& layer, const std::string& caption, const std::string& path) {
  const GridArray<float>& shown = layer.display.size() > 0 ? layer.display : layer.values;
  offroad::examples::Figure figure(layer.geometry, layer.values.cols() <= 256 ? 2 : 1);
  figure.grid(shown, layer.render);
  std::vector<offroad::examples::LegendEntry> legend;
  if (shown.isNaN().any()) legend.push_back({"unknown (no points)", offroad::examples::kUnknownGrey});
  for (const Overlay& overlay : layer.overlays) {
    figure.mask(*overlay.mask, overlay.colour);
    legend.push_back({overlay.label, overlay.colour});
  }
  figure.title(layer.name);
  figure.title(layer.description);
  figure.title(caption);
  figure.legend(legend);
  const auto [lo, hi] = offroad::examples::finite_range(shown);
  figure.colour_bar(layer.render.colormap, layer.render.min_value.value_or(lo), layer.render.max_value.value_or(hi),
                    layer.units);
  figure.scale_bar();
  figure.write_png(path);
}

void write_outputs(const std::vector<Layer>& layers, const std::string& caption, const std::string& out_dir) {
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) fail(out_dir + ": cannot create the output folder: " + ec.message());
  const fs::path staging = fs::path(out_dir) / ".offroad_scan2map.partial";
  fs::remove_all(staging, ec);
  fs::create_directories(staging, ec);
  if (ec) fail(staging.string() + ": cannot create the staging folder: " + ec.message());
  try {
    for (const Layer& layer : layers) {
      offroad::write_npy((staging / (layer.name + ".npy")).string(), layer.values);
      write_figure(layer, caption, (staging / (layer.name + ".png")).string());
    }
    for (const Layer& layer : layers) {
      for (const char* ext : {".npy", ".png"}) {
        fs::rename(staging / (layer.name + ext), fs::path(out_dir) / (layer.name + ext));
      }
    }
  } catch (const std::exception& e) {
    fs::remove_all(staging, ec);
    fail(e.what());
  }
  fs::remove_all(staging, ec);
}

/// The mapping half for one scan: the scan alone (n = 1) through TerrainMapper. The cost
/// function's obstacle step follows --obstacle-threshold so that the cost agrees with the obstacle
/// layer. Exits with a usage error naming the parameter when a value is out of range.
offroad::TerrainMapperParams mapper_params_from(const Options& options) {
  offroad::TerrainMapperParams mapper_params;
  mapper_params.grid.size_cells = options.size;
  mapper_params.grid.resolution_m = options.resolution_m;
  mapper_params.scans = 1;
  mapper_params.rasterizer.roi_radius_m = options.roi_radius_m;
  mapper_params.rasterizer.obstacle_threshold_m = options.obstacle_threshold_m;
  mapper_params.cost_map.inflation.robot_radius_m = options.robot_radius_m;
  if (options.obstacle_threshold_m > 0.0f) {
    mapper_params.cost.obstacle_step_height_m = options.obstacle_threshold_m;
    mapper_params.cost.lethal_step_height_m =
        std::max(mapper_params.cost.lethal_step_height_m, options.obstacle_threshold_m);
  }
  try {
    mapper_params.grid.validate();
    mapper_params.rasterizer.validate();
    mapper_params.validate();
  } catch (const offroad::InvalidParameter& e) {
    usage_error(e.what());
  }
  return mapper_params;
}

/// --pose x y z roll pitch yaw as the sensor's pose in the map frame, R = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Isometry3f sensor_to_world_from(const std::array<double, 6>& p) {
  Eigen::Isometry3f sensor_to_world = Eigen::Isometry3f::Identity();
  sensor_to_world.linear() =
      (Eigen::AngleAxisd(p[5], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p[4], Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(p[3], Eigen::Vector3d::UnitX()))
          .toRotationMatrix()
          .cast<float>();
  sensor_to_world.translation() = Eigen::Vector3d(p[0], p[1], p[2]).cast<float>();
  return sensor_to_world;
}

/// The four per-scan layers of the paper's Algorithm 1. Heights share one colour range so the two
/// figures compare directly; certainty and obstacle are grey from 0 to 1.
void add_scan_layers(const offroad::ScanLayers& layers, std::vector<Layer>& out) {
  const char* names[] = {"max_height", "min_height", "certainty", "obstacle"};
  const char* descriptions[] = {"the scan's highest point per cell", "the scan's lowest point per cell",
                                "the scan's certainty per cell", "the scan's obstacle cells (height step)"};
  const char* units[] = {"max height (m)", "min height (m)", "certainty (0 to 1)", "obstacle (1 = obstacle cell)"};
  const offroad::ScanLayer which[] = {offroad::ScanLayer::kMaxHeight, offroad::ScanLayer::kMinHeight,
                                      offroad::ScanLayer::kCertainty, offroad::ScanLayer::kObstacle};
  for (std::size_t k = 0; k < 4; ++k) {
    out[k].name = names[k];
    out[k].description = descriptions[k];
    out[k].units = units[k];
    out[k].geometry = layers.roi_geometry();
    layers.extract(which[k], out[k].values);
  }
  const auto range_max = offroad::examples::finite_range(out[0].values);
  const auto range_min = offroad::examples::finite_range(out[1].values);
  for (std::size_t k = 0; k < 2; ++k) {
    out[k].render.min_value = std::min(range_max.first, range_min.first);
    out[k].render.max_value = std::max(range_max.second, range_min.second);
  }
  for (std::size_t k = 2; k < 4; ++k) {
    out[k].render.colormap = offroad::examples::Colormap::kGray;
    out[k].render.min_value = 0.0f;
    out[k].render.max_value = 1.0f;
  }
}

/// The composed layers; obstacles (the mask the cost function saw) are marked in every preview and
/// lethal cells in red over the cost. The masks must outlive `out` (the overlays point at them).
void add_composed_layers(const offroad::TerrainMapper<>& mapper, const offroad::TerrainMapperParams& mapper_params,
                         const GridArray<float>& obstacle_mask, const GridArray<float>& lethal_mask,
                         std::vector<Layer>& out) {
  out[4].name = "height_filled";
  out[5].name = "certainty_filled";
  out[6].name = "gradient";
  out[7].name = "cost";
  out[4].description = "height after hole filling (TerrainMapper, n = 1)";
  out[5].description = "certainty after hole filling";
  out[6].description = "slope of height_filled";
  out[7].description = "cost: default cost + inflation by --robot-radius";
  out[4].units = "height (m)";
  out[5].units = "certainty (0 to 1)";
  out[6].units = "slope |grad H| (m/m; steeper saturates)";
  char cost_units[96];
  std::snprintf(cost_units, sizeof cost_units, "log(1 + cost); %.3g = obstacle cost %g",
                static_cast<double>(std::log1p(mapper_params.cost.obstacle_cost)),
                static_cast<double>(mapper_params.cost.obstacle_cost));
  out[7].units = cost_units;
  for (std::size_t k = 4; k < 8; ++k) out[k].geometry = mapper.geometry();
  out[4].values = mapper.height_filled();
  out[5].values = mapper.certainty_filled();
  out[6].values = mapper.slope();
  out[7].values = mapper.cost();
  out[4].render = out[0].render;   // the height colour range
  out[5].render = out[2].render;   // grey, 0..1
  out[6].render.min_value = 0.0f;  // 0..1 m/m (45 degrees); steeper saturates
  out[6].render.max_value = 1.0f;
  // Cost figure: log(1 + cost) from 0 to the obstacle cost, so terrain costs (0..~10) and
  // obstacle costs (100) both read; lethal (+inf) cells are painted red over it.
  const float top = std::log1p(mapper_params.cost.obstacle_cost);
  out[7].display = out[7].values.min(mapper_params.cost.obstacle_cost).log1p();
  out[7].render.min_value = 0.0f;
  out[7].render.max_value = top;
  for (std::size_t k = 4; k < 8; ++k) {
    out[k].overlays.push_back({&obstacle_mask, offroad::examples::kObstacleMagenta, "obstacle cell"});
  }
  out[7].overlays.push_back({&lethal_mask, offroad::examples::kRed, "lethal (obstacle + inflation)"});
}

/// The figures' third title line: the input file and the grid.
std::string figure_caption(const Options& options, const offroad::TerrainMapperParams& mapper_params) {
  const std::string input = fs::path(options.kitti.empty() ? options.pcd : options.kitti).filename().string();
  char grid[96];
  const int cells = mapper_params.grid.roi_cells();
  std::snprintf(grid, sizeof grid, ", %d x %d cells of %g m", cells, cells, mapper_params.grid.resolution_m);
  return input + grid;
}

}  // namespace

int main(int argc, char** argv) {
  const Options options = parse_options(argc, argv);
  const offroad::TerrainMapperParams mapper_params = mapper_params_from(options);

  offroad::PointCloudRead scan;
  try {
    scan = options.kitti.empty() ? offroad::read_pcd(options.pcd) : offroad::read_kitti_scan(options.kitti);
  } catch (const offroad::Error& e) {
    fail(e.what());
  }
  const Eigen::Isometry3f sensor_to_world = sensor_to_world_from(options.pose);

  offroad::ScanLayers layers(mapper_params.grid);
  offroad::ScanRasterizer rasterizer(mapper_params.rasterizer);
  const auto start = std::chrono::steady_clock::now();
  const offroad::ScanStats stats = rasterizer.rasterize(scan.cloud.points(), sensor_to_world, layers);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  offroad::TerrainMapper<> mapper(mapper_params);
  const auto mapper_start = std::chrono::steady_clock::now();
  const offroad::TerrainMapperStats& mapped = mapper.update(scan.cloud.points(), sensor_to_world);
  const double mapper_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - mapper_start).count();

  std::vector<Layer> out(8);
  add_scan_layers(layers, out);
  const GridArray<float> obstacle_mask = mapper.obstacle_mask().cast<float>();
  const GridArray<float> lethal_mask = (mapper.cost() == offroad::kLethalCost).cast<float>();
  add_composed_layers(mapper, mapper_params, obstacle_mask, lethal_mask, out);
  write_outputs(out, figure_caption(options, mapper_params), options.out);

  long supported = 0;
  for (Eigen::Index i = 0; i < mapper.certainty_filled().size(); ++i) {
    supported += mapper.certainty_filled()(i) >= mapper_params.fill.min_support ? 1 : 0;
  }
  std::printf("filled=%ld supported=%ld lethal=%ld mapper_ms=%.3f\n", mapped.fill.filled, supported, mapped.cost.lethal,
              mapper_ms);

  const std::size_t rejected = stats.points_rejected + scan.stats.zero_points_dropped;
  std::printf("points_in=%zu points_used=%zu points_rejected=%zu cells_observed=%zu obstacles=%zu ms=%.3f\n",
              scan.stats.records, stats.points_used, rejected, stats.cells_observed, stats.obstacle_cells, ms);
  return 0;
}
