#pragma once
/// \file
/// Scoring a map against per-point semantic labels (SemanticKITTI-style `.label` files; RELLIS-3D
/// and SemanticKITTI class lists built in): which cells really hold an obstacle or free ground, and
/// how many of them the cost map calls lethal and the obstacle layer flags (docs/evaluation.md).
///
/// An *obstacle cell* holds at least min_obstacle_points points of obstacle classes whose height
/// above the local ground is in [min_height_m, max_height_m]; the local ground of a cell is the
/// median z of the ground-class points within ground_radius_m (x-y) of its centre. A *free cell*
/// is not an obstacle cell and has more than half of its points in ground classes. Only cells of
/// the map whose centres lie within radius_m of the sensor are scored.

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/grid_view.hpp"
#include "offroad/core/math.hpp"
#include "offroad/core/point_access.hpp"

namespace offroad {

/// Which semantic classes are obstacles and which are traversable ground.
struct LabelClasses {
  std::string name;
  std::vector<std::uint16_t> obstacle;  ///< non-traversable classes
  std::vector<std::uint16_t> ground;    ///< traversable ground classes

  /// RELLIS-3D ontology. Obstacle: tree 4, pole 5, vehicle 8, building 12, log 15, person 17,
  /// fence 18, barrier 27. Ground: dirt 1, grass 3, asphalt 10, concrete 23, puddle 31, mud 33.
  static LabelClasses rellis3d() {
    return LabelClasses{"rellis3d", {4, 5, 8, 12, 15, 17, 18, 27}, {1, 3, 10, 23, 31, 33}};
  }
  /// SemanticKITTI raw ids (semantic-kitti-api config/semantic-kitti.yaml). Obstacle: car 10,
  /// bicycle 11, bus 13, motorcycle 15, on-rails 16, truck 18, other-vehicle 20, person 30,
  /// bicyclist 31, motorcyclist 32, building 50, fence 51, other-structure 52, trunk 71, pole 80,
  /// traffic-sign 81 and the moving classes 252-259. Ground: road 40, parking 44, sidewalk 48,
  /// other-ground 49, lane-marking 60, terrain 72.
  static LabelClasses semantic_kitti() {
    return LabelClasses{
        "semantic_kitti",
        {10, 11, 13, 15, 16, 18, 20, 30, 31, 32, 50, 51, 52, 71, 80, 81, 252, 253, 254, 255, 256, 257, 258, 259},
        {40, 44, 48, 49, 60, 72}};
  }

  /// Throws InvalidParameter naming "ground" when a class is in both lists.
  void validate() const {
    for (const std::uint16_t c : ground) {
      if (std::find(obstacle.begin(), obstacle.end(), c) != obstacle.end()) {
        throw InvalidParameter("ground", "class " + std::to_string(c) + " is also in obstacle");
      }
    }
  }
};

/// Configuration of a LabelScorer.
struct LabelScoringParams {
  /// Obstacle-class points count when their height above the local ground is in [min, max].
  double min_height_m = 0.3;
  double max_height_m = 2.0;
  /// Local ground = median z of the ground-class points within this x-y distance of the cell centre.
  double ground_radius_m = 2.0;
  /// Cells whose centres lie within this x-y distance of the sensor are scored.
  double radius_m = 20.0;
  /// An obstacle cell holds at least this many obstacle-class points in the height band.
  int min_obstacle_points = 2;

  /// Throws InvalidParameter naming the offending field.
  void validate() const {
    require(std::isfinite(min_height_m), "min_height_m", "must be finite");
    require(std::isfinite(max_height_m) && max_height_m > min_height_m, "max_height_m",
            "must be finite and > min_height_m");
    require(std::isfinite(ground_radius_m) && ground_radius_m > 0.0, "ground_radius_m", "must be finite and > 0");
    require(std::isfinite(radius_m) && radius_m > 0.0, "radius_m", "must be finite and > 0");
    require(min_obstacle_points >= 1, "min_obstacle_points", "must be >= 1");
  }
};

/// Labelled cells and how the map classified them (per frame, or summed with +=).
struct LabelCounts {
  long cells_obstacle = 0;  ///< obstacle cells within radius_m that the map covers
  long cells_free = 0;      ///< free cells within radius_m that the map covers
  long lethal_true = 0;     ///< lethal cells that are obstacle cells
  long lethal_false = 0;    ///< lethal cells that are free cells
  long obstacle_true = 0;   ///< obstacle-layer cells that are obstacle cells
  long obstacle_false = 0;  ///< obstacle-layer cells that are free cells
  /// Cells with enough obstacle-class points but no ground-class point within ground_radius_m:
  /// their heights are unknown, so they are neither obstacle nor free.
  long cells_no_ground = 0;

  /// lethal_true / cells_obstacle; NaN when there is no obstacle cell.
  double lethal_recall() const { return ratio(lethal_true, cells_obstacle); }
  /// lethal_true / (lethal_true + lethal_false); NaN when no labelled cell is lethal.
  double lethal_precision() const { return ratio(lethal_true, lethal_true + lethal_false); }
  /// obstacle_true / cells_obstacle; NaN when there is no obstacle cell.
  double obstacle_recall() const { return ratio(obstacle_true, cells_obstacle); }
  /// obstacle_true / (obstacle_true + obstacle_false); NaN when no labelled cell is flagged.
  double obstacle_precision() const { return ratio(obstacle_true, obstacle_true + obstacle_false); }

  LabelCounts& operator+=(const LabelCounts& o) {
    cells_obstacle += o.cells_obstacle;
    cells_free += o.cells_free;
    lethal_true += o.lethal_true;
    lethal_false += o.lethal_false;
    obstacle_true += o.obstacle_true;
    obstacle_false += o.obstacle_false;
    cells_no_ground += o.cells_no_ground;
    return *this;
  }

 private:
  static double ratio(long num, long den) {
    return den == 0 ? std::numeric_limits<double>::quiet_NaN() : static_cast<double>(num) / static_cast<double>(den);
  }
};

/// Scores one labelled scan against a map (see the file comment). Keeps its scratch between
/// calls, so scoring scans of similar size allocates nothing after the first.
class LabelScorer {
 public:
  LabelScorer(const LabelScoringParams& params, LabelClasses classes)
      : params_((params.validate(), params)), classes_((classes.validate(), std::move(classes))), kind_(65536, kOther) {
    for (const std::uint16_t c : classes_.obstacle) kind_[c] = kObstacle;
    for (const std::uint16_t c : classes_.ground) kind_[c] = kGround;
  }

  const LabelScoringParams& params() const { return params_; }
  const LabelClasses& classes() const { return classes_; }

  /// Scores one scan. `points`: the scan in the sensor frame (any layout of core/point_access.hpp,
  /// as TerrainMapper::update takes), `labels[i]` the class of point i (throws
  /// InvalidParameter("labels") unless there is one per point); points that are not finite or
  /// all zero ("no return") are skipped. `costs`: the mapper's cost_view(); `obstacle`: its
  /// obstacle_mask() in the same geometry (GridView<const std::uint8_t>(mapper.obstacle_mask(),
  /// mapper.geometry())); `sensor_xy`: the sensor's world x, y.
  template <typename Points>
  LabelCounts score(const Points& points, const std::vector<std::uint16_t>& labels,
                    const Eigen::Isometry3f& sensor_to_world, const CostView& costs,
                    const GridView<const std::uint8_t>& obstacle, const Eigen::Vector2d& sensor_xy) {
    require(labels.size() == point_count(points), "labels", "must hold one label per point");
    const GridGeometry& g = costs.geometry();
    const GridGeometry& og = obstacle.geometry();
    const bool same = og.width == g.width && og.height == g.height && og.origin_gx == g.origin_gx &&
                      og.origin_gy == g.origin_gy && og.resolution_m == g.resolution_m;
    OFFROAD_ASSERT(same, "the obstacle mask must share the cost view's geometry");
    if (!same) return LabelCounts{};
    cell_points_.clear();
    ground_.clear();
    const Eigen::Matrix3f rot = sensor_to_world.linear();
    const Eigen::Vector3f trans = sensor_to_world.translation();
    std::size_t i = 0;
    for_each_point(points, [&](float x, float y, float z) {
      const std::uint16_t label = labels[i++];
      const bool no_return = x == 0.0f && y == 0.0f && z == 0.0f;
      if (no_return || !std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) return;
      const Eigen::Vector3f w = rot * Eigen::Vector3f(x, y, z) + trans;
      collect(Eigen::Vector3d(w.x(), w.y(), w.z()), kind_[label], g, sensor_xy);
    });
    return classify(costs, obstacle);
  }

 private:
  enum Kind : std::uint8_t { kOther, kObstacle, kGround };
  struct CellPoint {
    std::int64_t cell;  // iy * width + ix in the cost view
    double z;
    Kind kind;
  };
  struct GroundPoint {
    std::int64_t gy, gx;  // global cell, the sort key
    double x, y, z;
  };

  /// Keeps a world point when it can matter: in a scored cell, or a ground point that may lie
  /// within ground_radius_m of a scored cell's centre.
  void collect(const Eigen::Vector3d& w, Kind kind, const GridGeometry& g, const Eigen::Vector2d& sensor_xy) {
    const double reach = params_.radius_m + params_.ground_radius_m + g.resolution_m;
    const Eigen::Vector2d d = w.head<2>() - sensor_xy;
    if (!(d.squaredNorm() <= reach * reach)) return;
    const double res = g.resolution_m;
    if (kind == kGround) {
      ground_.push_back(GroundPoint{floor_to_int<std::int64_t>(w.y() / res), floor_to_int<std::int64_t>(w.x() / res),
                                    w.x(), w.y(), w.z()});
    }
    const Eigen::Vector2i c = g.cell_of(w.x(), w.y());
    if (!g.contains(c.x(), c.y())) return;
    if ((g.cell_center(c.x(), c.y()) - sensor_xy).squaredNorm() > params_.radius_m * params_.radius_m) return;
    cell_points_.push_back(CellPoint{static_cast<std::int64_t>(c.y()) * g.width + c.x(), w.z(), kind});
  }

  /// Walks the collected points cell by cell and counts the labelled cells against the map.
  LabelCounts classify(const CostView& costs, const GridView<const std::uint8_t>& obstacle) {
    const GridGeometry& g = costs.geometry();
    std::sort(cell_points_.begin(), cell_points_.end(),
              [](const CellPoint& a, const CellPoint& b) { return a.cell < b.cell; });
    std::sort(ground_.begin(), ground_.end(),
              [](const GroundPoint& a, const GroundPoint& b) { return a.gy != b.gy ? a.gy < b.gy : a.gx < b.gx; });
    LabelCounts counts;
    for (std::size_t begin = 0; begin < cell_points_.size();) {
      std::size_t end = begin;
      long ground = 0, obstacle_class = 0;
      for (; end < cell_points_.size() && cell_points_[end].cell == cell_points_[begin].cell; ++end) {
        ground += cell_points_[end].kind == kGround ? 1 : 0;
        obstacle_class += cell_points_[end].kind == kObstacle ? 1 : 0;
      }
      const int ix = static_cast<int>(cell_points_[begin].cell % g.width);
      const int iy = static_cast<int>(cell_points_[begin].cell / g.width);
      bool is_obstacle = false;
      if (obstacle_class >= params_.min_obstacle_points) {
        const double floor_z = local_ground(g.cell_center(ix, iy), g.resolution_m);
        if (std::isnan(floor_z)) ++counts.cells_no_ground;
        is_obstacle = !std::isnan(floor_z) && in_band(begin, end, floor_z) >= params_.min_obstacle_points;
      }
      const bool is_free = !is_obstacle && 2 * ground > static_cast<long>(end - begin);
      if (is_obstacle || is_free) {
        const bool lethal = is_lethal(costs(ix, iy));
        const bool flagged = obstacle(ix, iy) != 0;
        (is_obstacle ? counts.cells_obstacle : counts.cells_free) += 1;
        (is_obstacle ? counts.lethal_true : counts.lethal_false) += lethal ? 1 : 0;
        (is_obstacle ? counts.obstacle_true : counts.obstacle_false) += flagged ? 1 : 0;
      }
      begin = end;
    }
    return counts;
  }

  /// Obstacle-class points of cell_points_[begin, end) whose height above `floor_z` is in the band.
  long in_band(std::size_t begin, std::size_t end, double floor_z) const {
    long n = 0;
    for (std::size_t k = begin; k < end; ++k) {
      const double h = cell_points_[k].z - floor_z;
      n += cell_points_[k].kind == kObstacle && h >= params_.min_height_m && h <= params_.max_height_m ? 1 : 0;
    }
    return n;
  }

  /// Median z of the ground points within ground_radius_m of `centre` (the mean of the two middle
  /// values for an even count, as numpy.median); NaN when there is none.
  double local_ground(const Eigen::Vector2d& centre, double res) {
    const double r = params_.ground_radius_m;
    const std::int64_t gx0 = floor_to_int<std::int64_t>((centre.x() - r) / res);
    const std::int64_t gx1 = floor_to_int<std::int64_t>((centre.x() + r) / res);
    const std::int64_t gy0 = floor_to_int<std::int64_t>((centre.y() - r) / res);
    const std::int64_t gy1 = floor_to_int<std::int64_t>((centre.y() + r) / res);
    heights_.clear();
    for (std::int64_t gy = gy0; gy <= gy1; ++gy) {
      auto it = std::lower_bound(ground_.begin(), ground_.end(), std::make_pair(gy, gx0),
                                 [](const GroundPoint& p, const std::pair<std::int64_t, std::int64_t>& key) {
                                   return p.gy != key.first ? p.gy < key.first : p.gx < key.second;
                                 });
      for (; it != ground_.end() && it->gy == gy && it->gx <= gx1; ++it) {
        const double dx = it->x - centre.x(), dy = it->y - centre.y();
        if (dx * dx + dy * dy <= r * r) heights_.push_back(it->z);
      }
    }
    if (heights_.empty()) return std::numeric_limits<double>::quiet_NaN();
    const std::size_t mid = heights_.size() / 2;
    std::nth_element(heights_.begin(), heights_.begin() + static_cast<std::ptrdiff_t>(mid), heights_.end());
    const double upper = heights_[mid];
    if (heights_.size() % 2 == 1) return upper;
    const double lower = *std::max_element(heights_.begin(), heights_.begin() + static_cast<std::ptrdiff_t>(mid));
    return 0.5 * (lower + upper);
  }

  LabelScoringParams params_;
  LabelClasses classes_;
  std::vector<Kind> kind_;  // class id -> kind, all 65536 ids
  std::vector<CellPoint> cell_points_;
  std::vector<GroundPoint> ground_;
  std::vector<double> heights_;
};

}  // namespace offroad
