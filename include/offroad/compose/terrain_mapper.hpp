#pragma once
/// \file
/// `TerrainMapper`: the mapping half of the paper composed into one call per scan —
///
///     rasterize (Algorithm 1) → move the ROI → push into the ring of n scans → fuse, centred
///     → normalized-convolution hole filling → gradient → cost (CostFn) + inflation
///
/// with every buffer sized at construction, so update() allocates nothing. The layers it
/// publishes are dense, vehicle-centred arrays (element (iy, ix)) placed by geometry().
///
/// Placement in the data flow: TerrainMapper composes grid/, mapping/, filters/ and costmap/, so it
/// lives in compose/, the layer allowed to include them all (docs/architecture.md).

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <type_traits>
#include <utility>
#include <vector>

#include "offroad/core/bit_select.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/costmap/cost_map.hpp"
#include "offroad/costmap/default_cost.hpp"
#include "offroad/filters/cell_rect.hpp"
#include "offroad/filters/gradient.hpp"
#include "offroad/filters/normalized_convolution.hpp"
#include "offroad/filters/rise_edges.hpp"
#include "offroad/grid/circular_map_buffer.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/grid/wrapping_grid_map.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"

namespace offroad {

/// Configuration of a TerrainMapper: the parameters of every component it composes.
struct TerrainMapperParams {
  /// Map size (N), resolution and ROI edge; the published layers are ROI x ROI cells.
  WrappingGridParams grid{};
  /// n: the number of scans fused (ring size), in [1, 1000].
  int scans = 10;
  /// Algorithm 1: ROI radius (25 m) and obstacle threshold (max - min > 0.5 m).
  ScanRasterizerParams rasterizer{};
  /// Hole filling: Gaussian sigma / radius and the minimum support that bounds how far it fills.
  NormalizedConvolutionParams fill{};
  /// Parameters of the default cost function (used when CostFn is DefaultCost and no cost
  /// function object is passed to the constructor).
  DefaultCostParams cost{};
  /// Inflation by the robot radius; its resolution_m is overwritten with grid.resolution_m.
  CostMapParams cost_map{};
  /// A cell counts as an obstacle for the cost function when its fused obstacle value (weighted
  /// fraction of the observing scans that marked it) is strictly above this, in [0, 1).
  float obstacle_fraction = 0.5f;
  /// A cell with a 4-neighbour more than this higher (filled heights, metres) is also flagged as
  /// an obstacle: the foot of a steep face, which the gradient's central differences put a cell
  /// too far inside (filters/rise_edges.hpp). +inf: off. A lethal slope times the resolution
  /// (0.2 m: 45 degrees across one cell) is the natural value.
  float rise_edge_m = std::numeric_limits<float>::infinity();
  /// A scan taken less than this far (metres, sensor x-y) from where the last *pushed* scan was
  /// replaces the newest scan of the ring instead of pushing (CircularMapBuffer::replace_newest):
  /// the ring then spans at least (n - 1) times this distance of travel. Why: at walking speed n
  /// scans cover less ground than the lidar's blind zone around the vehicle, and the foot of a
  /// rock seen on the way in would leave the window while the vehicle stands next to it. 0: every
  /// scan is pushed (the paper). The price: older scans stay placed with older pose estimates
  /// (docs/terrain_mapper.md, "Which scans the ring keeps").
  double min_push_distance_m = 0.0;
  /// At most this many scans in a row replace the newest; the next is pushed however little the
  /// sensor moved, so that a standing vehicle's ring still ages (a pedestrian who walked away
  /// leaves the map within n * (max_replacements + 1) scans instead of never). In [1, 1000].
  int max_replacements = 10;
  /// Within this distance of the sensor (metres, x-y), a cell the cost function made lethal stays
  /// lethal while no newer scan observes it: a memory in global cells, cleared for a cell when a
  /// scan observes it and the cost function no longer finds it lethal, and forgotten where the
  /// map's ROI leaves it. Why: the lidar does not see the ground within about 2.3 m of the
  /// vehicle, so a standing or creeping vehicle's new scans leave the near flank of a rock it
  /// stopped for unobserved; the fill then interpolates it smoothly and the rock stops being
  /// lethal (docs/terrain_mapper.md, "A lethal cell is kept while nobody looks"). A remembered
  /// cell is given an infinite step height, which DefaultCost
  /// (and any cost function that forbids a step above some height) makes lethal; it must lie in
  /// the cost map's composed region, which holds the cells around the sensor. 0: off (the paper).
  double lethal_memory_radius_m = 0.0;

  /// Throws InvalidParameter naming the offending field (nested fields are named by the
  /// component's own validate()).
  void validate() const {
    grid.validate();
    require(scans >= 1 && scans <= 1000, "scans", "must be in [1, 1000]");
    rasterizer.validate();
    fill.validate();
    cost.validate();
    CostMapParams cm = cost_map;
    cm.inflation.resolution_m = grid.resolution_m;
    cm.validate();
    require(obstacle_fraction >= 0.0f && obstacle_fraction < 1.0f, "obstacle_fraction", "must be in [0, 1)");
    require(rise_edge_m > 0.0f, "rise_edge_m", "must be > 0 (infinity: off)");
    require(std::isfinite(min_push_distance_m) && min_push_distance_m >= 0.0, "min_push_distance_m",
            "must be finite and >= 0");
    require(max_replacements >= 1 && max_replacements <= 1000, "max_replacements", "must be in [1, 1000]");
    require(std::isfinite(lethal_memory_radius_m) && lethal_memory_radius_m >= 0.0, "lethal_memory_radius_m",
            "must be finite and >= 0 (0: off)");
  }
};

/// What the last TerrainMapper::update() did.
struct TerrainMapperStats {
  ScanStats scan{};                   ///< rasterization of the points
  PushStats push{};                   ///< the ring push (or replacement)
  bool replaced_newest = false;       ///< the scan replaced the newest one (min_push_distance_m)
  NormalizedConvolutionStats fill{};  ///< hole filling of the fused max height
  CostMapStats cost{};                ///< cost composition + inflation
  long rise_edges = 0;                ///< cells at the foot of a rise above rise_edge_m (some may be flagged already)
  long lethal_remembered = 0;         ///< cells kept lethal by lethal_memory_radius_m (not lethal by this scan's map)
  bool pose_valid = true;             ///< false: non-finite or absurd pose, nothing changed
  /// false: this update() changed nothing, because the pose was rejected (pose_valid = false) or
  /// the scan held no usable point (empty, or every point rejected: `scan` says why). `push` is
  /// then empty, and `fill` and `cost` still describe the published layers.
  bool updated = true;
};

/// The mapping half, one update() per scan (see the file comment).
///
/// Layers published (all ROI x ROI, element (iy, ix), placement geometry()):
///  - fused(): max / min height (NaN unknown), certainty (0 unknown), obstacle fraction;
///  - height_filled() / certainty_filled(): the fused *max* height and certainty after
///    normalized convolution (NaN / 0 where the support is below fill.min_support);
///  - slope() = |grad H| (m/m) and gradient_x() / gradient_y() of height_filled();
///  - cost(): CostFn of (filled height, filled certainty, slope, step height = fused max - min,
///    obstacle flag = fused obstacle > obstacle_fraction or the foot of a rise above rise_edge_m),
///    inflated; lethal = kLethalCost.
///
/// `CostFn` is any `float(const CostCell&)` callable (see CostMap); it is inlined per cell.
template <typename CostFn = DefaultCost>
class TerrainMapper {
 public:
  /// Builds every component for params (throws InvalidParameter). The cost function is
  /// DefaultCost(params.cost) when CostFn is DefaultCost, else a default-constructed CostFn.
  explicit TerrainMapper(const TerrainMapperParams& params = {})
      : TerrainMapper(params, default_cost_function(params)) {}

  /// Builds every component for params with the given cost function object.
  TerrainMapper(const TerrainMapperParams& params, CostFn cost_fn)
      : params_(checked(params)),
        rasterizer_(params_.rasterizer),
        scan_(params_.grid),
        ring_(ring_params(params_)),
        lethal_memory_(params_.grid, std::uint8_t{0}),
        size_(params_.grid.roi_cells()),
        fill_(params_.fill, size_, size_),
        gradient_(GradientParams{params_.grid.resolution_m}, size_, size_),
        cost_map_(params_.cost_map, size_, size_, std::move(cost_fn)) {
    for (GridArray<float>* a : {&fused_.max_height_m, &fused_.min_height_m, &fused_.certainty, &fused_.obstacle,
                                &height_filled_, &certainty_filled_, &slope_, &gradient_x_, &gradient_y_, &step_}) {
      a->resize(size_, size_);
    }
    obstacle_mask_.resize(size_, size_);
    support_columns_.assign(static_cast<std::size_t>(size_), 0u);
    filled_region_ = CellRect::all(size_, size_);  // every cell gets its unknown value in process()
    process();
  }

  /// One scan: rasterize `points` (sensor frame, any layout core/point_access.hpp accepts) with
  /// the full 3D `sensor_to_world` pose, move the ROI to the sensor's x, y, push into the ring,
  /// fuse centred on the sensor's x, y, fill holes, gradient, cost + inflation. No allocation.
  ///
  /// "No data" changes nothing: a non-finite or absurdly far pose (stats().pose_valid = false),
  /// and a scan that observes no cell — an empty scan, or one whose every point is rejected (NaN,
  /// Inf, all-zero "no return", beyond the ROI radius) — leave the ring, the ROI and every layer
  /// exactly as they were (stats().updated = false; stats().scan counts the points). In
  /// particular a sensor drop-out does not age the ring: the scans fused before it keep their
  /// weights, instead of losing certainty to scans that saw nothing.
  template <typename Points>
  const TerrainMapperStats& update(const Points& points, const Eigen::Isometry3f& sensor_to_world) {
    stats_.push = PushStats{};
    stats_.updated = false;
    stats_.replaced_newest = false;
    const Eigen::Vector3f t = sensor_to_world.translation();
    const double x = static_cast<double>(t.x());
    const double y = static_cast<double>(t.y());
    if (!sensor_to_world.linear().allFinite() || !t.allFinite() || !ring_.index().accepts(x) ||
        !ring_.index().accepts(y) || !(std::abs(t.z()) <= params_.rasterizer.max_abs_pose_height_m)) {
      stats_.pose_valid = false;
      stats_.scan = ScanStats{};
      stats_.scan.pose_valid = false;
      stats_.scan.points_in = point_count(points);
      stats_.scan.points_rejected = stats_.scan.points_in;
      stats_.scan.points_invalid = stats_.scan.points_in;
      return stats_;
    }
    stats_.pose_valid = true;
    // The scan layers are the mapper's scratch (centred on the sensor, independent of the ring's
    // ROI), so rasterizing first lets a scan without data leave the ring untouched.
    stats_.scan = rasterizer_.rasterize(points, sensor_to_world, scan_);
    if (stats_.scan.cells_observed == 0) return stats_;
    stats_.updated = true;
    ring_.move_roi_to(x, y);
    lethal_memory_.move_roi_to(x, y);  // the same grid and ROI as the ring's: leaving cells forget
    sensor_xy_ = Eigen::Vector2d(x, y);
    const Eigen::Vector2d at(x, y);
    const bool push = ring_.scans_held() == 0 || replacements_ >= params_.max_replacements ||
                      (at - last_push_xy_).norm() >= params_.min_push_distance_m;
    if (push) {
      stats_.push = ring_.push(scan_);
      last_push_xy_ = at;
      replacements_ = 0;
    } else {
      stats_.push = ring_.replace_newest(scan_);
      stats_.replaced_newest = true;
      ++replacements_;
    }
    process();
    return stats_;
  }

  const TerrainMapperParams& params() const { return params_; }
  /// What the last update() did.
  const TerrainMapperStats& stats() const { return stats_; }
  /// Vehicle-centred placement of every layer below (GridGeometry::centred_on(sensor x, y, ROI, res)).
  const GridGeometry& geometry() const { return fused_.geometry; }
  /// The ring of scans (scans_held(), newest_scan(), ...).
  const CircularMapBuffer& ring() const { return ring_; }
  /// Fused max / min height, certainty and obstacle fraction, centred.
  const FusedLayers& fused() const { return fused_; }
  /// Normalized-convolution-filled max height (NaN where unsupported).
  const GridArray<float>& height_filled() const { return height_filled_; }
  /// Filled certainty (0 where unsupported).
  const GridArray<float>& certainty_filled() const { return certainty_filled_; }
  /// |grad H| of height_filled(), m/m (NaN where unknown).
  const GridArray<float>& slope() const { return slope_; }
  /// dH/dx (towards increasing ix), m/m.
  const GridArray<float>& gradient_x() const { return gradient_x_; }
  /// dH/dy (towards increasing iy, world +y), m/m.
  const GridArray<float>& gradient_y() const { return gradient_y_; }
  /// Fused max - min height per cell, m (NaN where unobserved): the cost function's step height.
  const GridArray<float>& step_height() const { return step_; }
  /// The obstacle flags given to the cost function (1: fused obstacle > obstacle_fraction, or the
  /// foot of a rise above rise_edge_m).
  const GridArray<std::uint8_t>& obstacle_mask() const { return obstacle_mask_; }
  /// Inflated cost, element (iy, ix); lethal cells are kLethalCost (+inf).
  const GridArray<float>& cost() const { return cost_map_.costs(); }
  /// What AStarGrid and ArcSegmentSampler read. Valid until the next update() / clear().
  CostView cost_view() const { return CostView(cost_map_.costs(), fused_.geometry); }
  /// The cost function in use.
  const CostFn& cost_function() const { return cost_map_.cost_function(); }

  /// Forgets every scan; the layers become unknown (cost = the cost function of unknown cells).
  void clear() {
    ring_.clear();
    lethal_memory_.clear();
    stats_ = TerrainMapperStats{};
    process();
  }

 private:
  static TerrainMapperParams checked(const TerrainMapperParams& params) {
    params.validate();
    TerrainMapperParams p = params;
    p.cost_map.inflation.resolution_m = p.grid.resolution_m;
    return p;
  }
  static CircularMapBufferParams ring_params(const TerrainMapperParams& p) {
    CircularMapBufferParams r;
    r.grid = p.grid;
    r.scans = p.scans;
    return r;
  }
  static CostFn default_cost_function(const TerrainMapperParams& params) {
    if constexpr (std::is_same_v<CostFn, DefaultCost>) {
      return DefaultCost(params.cost);
    } else {
      static_cast<void>(params);
      return CostFn();
    }
  }

  /// Fuse, fill, gradient, cost: everything after the push.
  void process() {
    ring_.fuse_centred(fused_);
    const CellRect support = step_mask_and_support();
    // The fused map has data only near the recent sensor positions (within the rasterizer's ROI
    // radius): outside the support box every fused cell is unknown, so filling and the gradient
    // run on the box grown by the kernel radius, and the cells left outside it keep the unknown
    // values (NaN height and gradient, certainty 0) they were given when they last left it. The
    // cost map composes that region and inflates it grown by the inflation reach; elsewhere the
    // cost is the cost function's cost of an unknown cell. The result is bit for bit that of the
    // whole grid (tests/mapping: SupportBoxEqualsWholeGrid).
    const CellRect region = fill_.output_region(support);
    constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
    for_each_segment_outside(filled_region_, region, [&](int iy, int x0, int x1) {
      const Eigen::Index n = x1 - x0;
      height_filled_.row(iy).segment(x0, n).setConstant(kNaN);
      certainty_filled_.row(iy).segment(x0, n).setZero();
      slope_.row(iy).segment(x0, n).setConstant(kNaN);
      gradient_x_.row(iy).segment(x0, n).setConstant(kNaN);
      gradient_y_.row(iy).segment(x0, n).setConstant(kNaN);
    });
    filled_region_ = region;
    stats_.fill = fill_.apply(fused_.max_height_m, fused_.certainty, height_filled_, certainty_filled_, support);
    gradient_.compute(height_filled_, slope_, gradient_x_, gradient_y_, region);
    // Heights are NaN outside `region`, so no cell outside it rises: the whole grid's result.
    stats_.rise_edges = mark_rise_edges(height_filled_, params_.rise_edge_m, region, obstacle_mask_);
    stats_.lethal_remembered = params_.lethal_memory_radius_m > 0.0 && ring_.scans_held() > 0 ? remember_lethal() : 0;
    const GridGeometry& g = fused_.geometry;
    CostLayers layers;
    layers.height = GridView<const float>(height_filled_, g);
    layers.certainty = GridView<const float>(certainty_filled_, g);
    layers.slope = GridView<const float>(slope_, g);
    layers.step_height = GridView<const float>(step_, g);
    layers.obstacle = GridView<const std::uint8_t>(obstacle_mask_, g);
    stats_.cost = cost_map_.update(layers, region);  // region and its inflation reach only
  }

  /// lethal_memory_radius_m: updates the memory from this scan's inputs to the cost function
  /// around the sensor and gives the remembered cells an infinite step height. Returns how many.
  long remember_lethal() {
    const GridGeometry& g = fused_.geometry;
    const double res = g.resolution_m;
    const int reach = static_cast<int>(std::ceil(params_.lethal_memory_radius_m / res));
    const Eigen::Vector2i centre = g.cell_of(sensor_xy_.x(), sensor_xy_.y());
    const double r2 = params_.lethal_memory_radius_m * params_.lethal_memory_radius_m;
    const CostFn& cost_fn = cost_map_.cost_function();
    long remembered = 0;
    for (int iy = std::max(0, centre.y() - reach); iy <= std::min(size_ - 1, centre.y() + reach); ++iy) {
      for (int ix = std::max(0, centre.x() - reach); ix <= std::min(size_ - 1, centre.x() + reach); ++ix) {
        const Eigen::Vector2d c = g.cell_center(ix, iy);
        if ((c - sensor_xy_).squaredNorm() > r2) continue;
        const std::int64_t gx = g.origin_gx + ix, gy = g.origin_gy + iy;
        std::uint8_t* memory = lethal_memory_.find(gx, gy);
        if (memory == nullptr) continue;
        CostCell cell;
        cell.height_m = height_filled_(iy, ix);
        cell.certainty = certainty_filled_(iy, ix);
        cell.slope = slope_(iy, ix);
        cell.step_height_m = step_(iy, ix);
        cell.obstacle = obstacle_mask_(iy, ix) != 0;
        const bool lethal = !(static_cast<float>(cost_fn(cell)) < kLethalCost);
        if (lethal) {
          *memory = 1;
          continue;
        }
        const std::optional<ScanCell> seen = scan_.cell(gx, gy);
        if (seen && seen->certainty > 0.0f) {
          *memory = 0;  // observed again, and passable
        } else if (*memory != 0) {
          step_(iy, ix) = std::numeric_limits<float>::infinity();
          ++remembered;
        }
      }
    }
    return remembered;
  }

  /// Step height and obstacle mask over the whole fused grid, and the bounding box of the cells
  /// with any data: nonzero (or NaN) certainty, a finite step or an obstacle flag.
  CellRect step_mask_and_support() {
    const std::ptrdiff_t w = size_;
    const float threshold = params_.obstacle_fraction;
    std::uint32_t* OFFROAD_RESTRICT columns = support_columns_.data();
    for (std::ptrdiff_t ix = 0; ix < w; ++ix) columns[ix] = 0;
    int y0 = size_;
    int y1 = 0;
    for (int iy = 0; iy < size_; ++iy) {
      const std::ptrdiff_t o = iy * w;
      const float* OFFROAD_RESTRICT hi = fused_.max_height_m.data() + o;
      const float* OFFROAD_RESTRICT lo = fused_.min_height_m.data() + o;
      const float* OFFROAD_RESTRICT ob = fused_.obstacle.data() + o;
      const float* OFFROAD_RESTRICT ce = fused_.certainty.data() + o;
      float* OFFROAD_RESTRICT step = step_.data() + o;
      std::uint8_t* OFFROAD_RESTRICT mask = obstacle_mask_.data() + o;
      // Two loops: with the float -> byte mask in the same loop GCC leaves it scalar.
      std::uint32_t any = 0;
      for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
        const float s = hi[ix] - lo[ix];  // NaN - NaN = NaN where unobserved: "no step information"
        step[ix] = s;
        const std::uint32_t has = static_cast<std::uint32_t>(!(ce[ix] == 0.0f)) | static_cast<std::uint32_t>(s == s);
        columns[ix] |= has;
        any |= has;
      }
      for (std::ptrdiff_t ix = 0; ix < w; ++ix) {
        const bool m = ob[ix] > threshold;
        mask[ix] = static_cast<std::uint8_t>(m);
        columns[ix] |= static_cast<std::uint32_t>(m);
        any |= static_cast<std::uint32_t>(m);
      }
      if (any != 0) {
        y0 = std::min(y0, iy);
        y1 = iy + 1;
      }
    }
    if (y1 <= y0) return CellRect{};
    int x0 = 0;
    while (columns[x0] == 0) ++x0;
    int x1 = size_;
    while (columns[x1 - 1] == 0) --x1;
    return CellRect{x0, y0, x1, y1};
  }

  TerrainMapperParams params_;
  ScanRasterizer rasterizer_;
  ScanLayers scan_;
  CircularMapBuffer ring_;
  WrappingGridMap<std::uint8_t> lethal_memory_;  // lethal_memory_radius_m: 1 = lethal until observed again
  int size_;
  NormalizedConvolution<float> fill_;
  Gradient<float> gradient_;
  CostMap<CostFn> cost_map_;
  FusedLayers fused_;
  GridArray<float> height_filled_;
  GridArray<float> certainty_filled_;
  GridArray<float> slope_;
  GridArray<float> gradient_x_;
  GridArray<float> gradient_y_;
  GridArray<float> step_;
  GridArray<std::uint8_t> obstacle_mask_;
  std::vector<std::uint32_t> support_columns_;              // per column: any data in the fused layers
  Eigen::Vector2d last_push_xy_ = Eigen::Vector2d::Zero();  // sensor x, y of the last pushed scan
  Eigen::Vector2d sensor_xy_ = Eigen::Vector2d::Zero();     // sensor x, y of the last scan with data
  int replacements_ = 0;                                    // scans in a row that replaced the newest
  CellRect filled_region_;                                  // where the filled / gradient layers may hold data
  TerrainMapperStats stats_;
};

}  // namespace offroad
