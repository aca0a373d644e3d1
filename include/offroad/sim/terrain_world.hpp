#pragma once
/// \file
/// A simulated off-road world: a height field plus solid obstacles, with the queries the lidar
/// and vehicle simulators need (ray intersection, ground height and slope, clearance).
///
/// Ray casting is the hot path (57,600 rays per VLP-32C revolution). The height field is traversed
/// with a three-level 2D DDA: superblocks (8 x 8 blocks) and blocks of `block_cells` x
/// `block_cells` cells carry their maximum height, so a ray skips everything it passes above;
/// inside a block each cell's bilinear patch is intersected exactly (a quadratic along the ray). Obstacles sit in a
/// uniform grid of `obstacle_cell_m` buckets with the highest top per bucket, walked with the same DDA; the walk stops
/// at the terrain hit. The ray is first clipped to the z slab that holds any terrain or obstacle, so rays that leave
/// upward or run parallel above the ground cost almost nothing.

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <utility>
#include <vector>

#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/core/math.hpp"
#include "offroad/sim/obstacle.hpp"

namespace offroad::sim {

/// Parameters of the world's acceleration structures.
struct TerrainWorldParams {
  /// Side of a height-field block, in cells (the coarse level of the ray march).
  int block_cells = 16;
  /// Side of an obstacle bucket.
  double obstacle_cell_m = 2.0;
  /// A rock (an ellipsoid obstacle) counts for collisions only where it stands more than this
  /// above the ground: a lower rim is driven over (the Warthog's wheels have a 0.3 m radius, and
  /// the paper's planner treats any step below 0.5 m as terrain, not as an obstacle). Frustums
  /// (cones, trunks, posts, brush) always count with their whole base circle. 0 counts any part
  /// above the ground.
  double drive_over_height_m = 0.1;

  void validate() const {
    require(block_cells >= 1 && block_cells <= 1024, "block_cells", "must be in [1, 1024]");
    require(obstacle_cell_m > 0.0 && std::isfinite(obstacle_cell_m), "obstacle_cell_m", "must be > 0");
    require(drive_over_height_m >= 0.0 && std::isfinite(drive_over_height_m), "drive_over_height_m",
            "must be finite and >= 0");
  }
};

/// Height field + obstacles. Immutable after construction except through add_obstacles().
class TerrainWorld {
 public:
  /// `heights(iy, ix)` is the ground height at the grid corner (origin_x_m + ix * res,
  /// origin_y_m + iy * res) of `nodes`; between samples the ground is bilinear. Outside the grid
  /// the ground is undefined: rays stop at its border (no return) and height queries clamp.
  /// Non-finite heights are rejected (a real elevation grid must be filled first).
  TerrainWorld(GridArray<float> heights, const GridGeometry& nodes, const TerrainWorldParams& params = {})
      : params_(params), heights_(std::move(heights)), nodes_(nodes) {
    params_.validate();
    require(nodes_.width >= 2 && nodes_.height >= 2, "nodes", "need at least 2 x 2 height samples");
    require(heights_.rows() == nodes_.height && heights_.cols() == nodes_.width, "heights",
            "size must match the node geometry");
    require(nodes_.resolution_m > 0.0, "nodes.resolution_m", "must be > 0");
    require(heights_.allFinite(), "heights", "must all be finite");
    x0_ = nodes_.origin_x_m();
    y0_ = nodes_.origin_y_m();
    inv_res_ = 1.0 / nodes_.resolution_m;
    build_blocks();
    build_obstacle_index();
  }

  // ---- the world ---------------------------------------------------------------------------
  const GridArray<float>& heights() const { return heights_; }
  const GridGeometry& nodes() const { return nodes_; }
  const std::vector<Obstacle>& obstacles() const { return obstacles_; }
  double x_min_m() const { return x0_; }
  double y_min_m() const { return y0_; }
  double x_max_m() const { return x0_ + (nodes_.width - 1) * nodes_.resolution_m; }
  double y_max_m() const { return y0_ + (nodes_.height - 1) * nodes_.resolution_m; }
  double min_height_m() const { return height_min_; }
  double max_height_m() const { return height_max_; }

  /// Adds obstacles (absolute coordinates) and rebuilds the obstacle index. Throws
  /// InvalidParameter for degenerate shapes.
  void add_obstacles(const std::vector<Obstacle>& obstacles) {
    for (const auto& o : obstacles) {
      require(o.position_m.allFinite(), "obstacle.position_m", "must be finite");
      if (o.shape == ObstacleShape::kFrustum) {
        require(o.height_m > 0.0 && o.radius_bottom_m >= 0.0 && o.radius_top_m >= 0.0 &&
                    std::max(o.radius_bottom_m, o.radius_top_m) > 0.0,
                "obstacle", "a frustum needs height > 0 and radii >= 0, not both 0");
      } else {
        require((o.semi_axes_m.array() > 0.0).all(), "obstacle.semi_axes_m", "must be > 0");
      }
      obstacles_.push_back(o);
    }
    build_obstacle_index();
    build_outlines();
  }

  /// Rays per outline of the part of an ellipsoid obstacle above the ground (see clearance()).
  static constexpr int kOutlinePoints = 32;

  /// True when ellipsoid `o` counts for collisions at (x, y): (x, y) lies inside its horizontal
  /// footprint and its top surface there is more than `drive_over_height_m` above the ground.
  bool ellipsoid_above_ground(const Obstacle& o, double x, double y) const {
    const double u = (x - o.position_m.x()) / o.semi_axes_m.x();
    const double v = (y - o.position_m.y()) / o.semi_axes_m.y();
    const double q = 1.0 - u * u - v * v;
    return q > 0.0 &&
           o.position_m.z() + o.semi_axes_m.z() * std::sqrt(q) > ground_height(x, y) + params_.drive_over_height_m;
  }

  // ---- ground ------------------------------------------------------------------------------
  /// Bilinear ground height at (x, y); clamped to the border outside the grid.
  double ground_height(double x, double y) const {
    int ix, iy;
    double s, r;
    locate(x, y, ix, iy, s, r);
    const double h00 = h(ix, iy), h10 = h(ix + 1, iy), h01 = h(ix, iy + 1), h11 = h(ix + 1, iy + 1);
    return h00 + s * (h10 - h00) + r * (h01 - h00) + s * r * (h00 - h10 - h01 + h11);
  }

  /// Gradient (dh/dx, dh/dy) of the bilinear ground at (x, y).
  Eigen::Vector2d ground_gradient(double x, double y) const {
    int ix, iy;
    double s, r;
    locate(x, y, ix, iy, s, r);
    const double h00 = h(ix, iy), h10 = h(ix + 1, iy), h01 = h(ix, iy + 1), h11 = h(ix + 1, iy + 1);
    const double c = h00 - h10 - h01 + h11;
    return {((h10 - h00) + r * c) * inv_res_, ((h01 - h00) + s * c) * inv_res_};
  }

  /// Lowest ground height on the circle's bounding square (for seating obstacles on slopes).
  double min_ground_around(double x, double y, double radius_m) const {
    double lowest = std::numeric_limits<double>::infinity();
    for (int j = -2; j <= 2; ++j) {
      for (int i = -2; i <= 2; ++i)
        lowest = std::min(lowest, ground_height(x + i * radius_m / 2, y + j * radius_m / 2));
    }
    return lowest;
  }

  bool inside(double x, double y) const { return x >= x0_ && y >= y0_ && x <= x_max_m() && y <= y_max_m(); }

  // ---- clearance ---------------------------------------------------------------------------
  /// Horizontal distance from (x, y) to the nearest part of an obstacle that collides and stands
  /// above the ground, negative inside one, capped at `max_distance_m` (nothing nearer). A frustum
  /// (cone, trunk, post, brush) counts with its whole base circle: it is sunk a few centimetres into
  /// the lowest ground under it, so every side of it stands out. An ellipsoid (a rock) counts only
  /// where its top is more than `drive_over_height_m` above the ground: a rock seated on a slope is
  /// buried on its uphill side, and its footprint circle there is underground, where nothing can
  /// touch it. That part is the outline computed by add_obstacles() (kOutlinePoints rays from the
  /// centre, each cut where the rock sinks below that height; a few millimetres at rock sizes).
  double clearance(double x, double y, double max_distance_m = 5.0) const {
    double best = max_distance_m;
    if (obstacles_.empty()) return best;
    const int cx0 = bucket_x(x - max_distance_m), cx1 = bucket_x(x + max_distance_m);
    const int cy0 = bucket_y(y - max_distance_m), cy1 = bucket_y(y + max_distance_m);
    for (int cy = cy0; cy <= cy1; ++cy) {
      for (int cx = cx0; cx <= cx1; ++cx) {
        const auto cell = static_cast<std::size_t>(cy * buckets_x_ + cx);
        for (std::uint32_t k = bucket_start_[cell]; k < bucket_start_[cell + 1]; ++k) {
          const Obstacle& o = obstacles_[bucket_items_[k]];
          if (!o.collides) continue;
          const double circle = std::hypot(x - o.position_m.x(), y - o.position_m.y()) - o.footprint_radius_m();
          if (circle >= best) continue;  // the part above ground lies inside the footprint circle
          best = std::min(best, o.shape == ObstacleShape::kFrustum ? circle : outline_distance(bucket_items_[k], x, y));
        }
      }
    }
    return best;
  }

  // ---- rays --------------------------------------------------------------------------------
  /// Distance along the unit vector `direction` from `origin` to the first terrain or obstacle
  /// surface within `max_range_m`; nullopt for no return.
  std::optional<double> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                  double max_range_m) const {
    const auto terrain = intersect_terrain(origin, direction, max_range_m);
    const double limit = terrain ? *terrain : max_range_m;
    const auto obstacle = intersect_obstacles(origin, direction, limit);
    return obstacle ? obstacle : terrain;
  }

  /// The ground alone (see intersect()).
  std::optional<double> intersect_terrain(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                          double max_range_m) const {
    double t0 = 0.0, t1 = max_range_m;
    if (!clip_to_box(origin, direction, x0_, y0_, x_max_m(), y_max_m(), t0, t1)) return std::nullopt;
    // Before the ray reaches the highest ground it cannot hit; after it passes below the lowest
    // it must already have hit (or the origin is under ground: report the entry).
    if (!clip_to_slab(origin.z(), direction.z(), height_min_, height_max_, t0, t1)) return std::nullopt;
    if (inside(origin.x(), origin.y()) && origin.z() < ground_height(origin.x(), origin.y())) return 0.0;

    const double du = direction.x() * inv_res_, dv = direction.y() * inv_res_;
    const double u0 = (origin.x() - x0_) * inv_res_, v0 = (origin.y() - y0_) * inv_res_;
    const int cells_x = nodes_.width - 1, cells_y = nodes_.height - 1;
    const double oz = origin.z(), dz = direction.z();

    // Three levels: superblocks of kSuperBlocks x kSuperBlocks blocks, blocks, cells. A level's
    // cell is entered only when the ray dips to its maximum height somewhere inside it.
    const double block_size = static_cast<double>(params_.block_cells);
    Dda supers;
    supers.init(u0 + t0 * du, v0 + t0 * dv, du, dv, t0, block_size * kSuperBlocks, supers_x_, supers_y_);
    double t_super = t0;
    while (t_super < t1) {
      const double t_super_exit = std::min(supers.t_exit(), t1);
      if (oz + dz * (dz < 0.0 ? t_super_exit : t_super) <=
          super_max_[static_cast<std::size_t>(supers.iy * supers_x_ + supers.ix)]) {
        Dda blocks;
        blocks.init(u0 + t_super * du, v0 + t_super * dv, du, dv, t_super, block_size, blocks_x_, blocks_y_);
        double t_block = t_super;
        while (t_block < t_super_exit) {
          const double t_block_exit = std::min(blocks.t_exit(), t_super_exit);
          if (oz + dz * (dz < 0.0 ? t_block_exit : t_block) <=
              block_max_[static_cast<std::size_t>(blocks.iy * blocks_x_ + blocks.ix)]) {
            Dda cells;
            cells.init(u0 + t_block * du, v0 + t_block * dv, du, dv, t_block, 1.0, cells_x, cells_y);
            double t_cell = t_block;
            while (t_cell < t_block_exit) {
              const double t_cell_exit = std::min(cells.t_exit(), t_block_exit);
              if (const auto hit = intersect_cell(cells.ix, cells.iy, u0, v0, du, dv, oz, dz, t_cell, t_cell_exit)) {
                return hit;
              }
              t_cell = t_cell_exit;
              if (!cells.step(cells_x, cells_y)) break;
            }
          }
          t_block = t_block_exit;
          if (!blocks.step(blocks_x_, blocks_y_)) break;
        }
      }
      t_super = t_super_exit;
      if (!supers.step(supers_x_, supers_y_)) break;
    }
    return std::nullopt;
  }

  /// The obstacles alone (see intersect()).
  std::optional<double> intersect_obstacles(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                            double max_range_m) const {
    if (obstacles_.empty()) return std::nullopt;
    double t0 = 0.0, t1 = max_range_m;
    if (!clip_to_box(origin, direction, bx0_, by0_, bx0_ + buckets_x_ * bucket_m_, by0_ + buckets_y_ * bucket_m_, t0,
                     t1)) {
      return std::nullopt;
    }
    if (!clip_to_slab(origin.z(), direction.z(), obstacle_z_min_, obstacle_z_max_, t0, t1)) return std::nullopt;
    const double inv = 1.0 / bucket_m_;
    const double du = direction.x() * inv, dv = direction.y() * inv;
    const double u0 = (origin.x() - bx0_) * inv, v0 = (origin.y() - by0_) * inv;
    const double oz = origin.z(), dz = direction.z();
    Dda walk;
    walk.init(u0 + t0 * du, v0 + t0 * dv, du, dv, t0, 1.0, buckets_x_, buckets_y_);
    double best = std::numeric_limits<double>::infinity();
    double t = t0;
    while (t < t1 && t < best) {
      const double t_exit = std::min(walk.t_exit(), t1);
      const auto cell = static_cast<std::size_t>(walk.iy * buckets_x_ + walk.ix);
      const double z_low = oz + dz * (dz < 0.0 ? t_exit : t);
      const double z_high = oz + dz * (dz < 0.0 ? t : t_exit);
      if (z_low <= bucket_top_[cell] && z_high >= bucket_bottom_[cell]) {
        for (std::uint32_t k = bucket_start_[cell]; k < bucket_start_[cell + 1]; ++k) {
          if (const auto hit = obstacles_[bucket_items_[k]].intersect(origin, direction, t0, std::min(best, t1))) {
            best = *hit;
          }
        }
        if (best <= t_exit) break;
      }
      t = t_exit;
      if (!walk.step(buckets_x_, buckets_y_)) break;
    }
    if (best <= t1) return best;
    return std::nullopt;
  }

 private:
  // Amanatides-Woo traversal of a grid of `size`-unit cells in grid coordinates (u, v).
  struct Dda {
    int ix = 0, iy = 0, step_x = 0, step_y = 0;
    double next_x = 0.0, next_y = 0.0, delta_x = 0.0, delta_y = 0.0;

    void init(double u, double v, double du, double dv, double t_now, double size, int nx, int ny) {
      ix = std::clamp(floor_to_int(u / size), 0, nx - 1);
      iy = std::clamp(floor_to_int(v / size), 0, ny - 1);
      set_axis(u, du, t_now, size, ix, step_x, next_x, delta_x);
      set_axis(v, dv, t_now, size, iy, step_y, next_y, delta_y);
    }
    double t_exit() const { return std::min(next_x, next_y); }
    // Moves to the next cell; false when it leaves the grid.
    bool step(int nx, int ny) {
      if (next_x < next_y) {
        ix += step_x;
        next_x += delta_x;
        return ix >= 0 && ix < nx;
      }
      iy += step_y;
      next_y += delta_y;
      return iy >= 0 && iy < ny;
    }

   private:
    static void set_axis(double p, double dp, double t_now, double size, int i, int& out_step, double& out_next,
                         double& out_delta) {
      constexpr double kInf = std::numeric_limits<double>::infinity();
      if (dp > 0.0) {
        out_step = 1;
        out_next = t_now + ((i + 1) * size - p) / dp;
        out_delta = size / dp;
      } else if (dp < 0.0) {
        out_step = -1;
        out_next = t_now + (i * size - p) / dp;
        out_delta = -size / dp;
      } else {
        out_step = 0;
        out_next = kInf;
        out_delta = kInf;
      }
    }
  };

  static bool clip_to_box(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double xa, double ya, double xb,
                          double yb, double& t0, double& t1) {
    for (int a = 0; a < 2; ++a) {
      const double lo = a == 0 ? xa : ya, hi = a == 0 ? xb : yb;
      if (d[a] == 0.0) {
        if (o[a] < lo || o[a] > hi) return false;
        continue;
      }
      double ta = (lo - o[a]) / d[a], tb = (hi - o[a]) / d[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    return t0 <= t1;
  }

  static bool clip_to_slab(double oz, double dz, double z_lo, double z_hi, double& t0, double& t1) {
    constexpr double kMargin = 1e-6;
    if (dz == 0.0) return oz >= z_lo - kMargin && oz <= z_hi + kMargin && t0 <= t1;
    double ta = (z_lo - kMargin - oz) / dz, tb = (z_hi + kMargin - oz) / dz;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
    return t0 <= t1;
  }

  double h(int ix, int iy) const { return static_cast<double>(heights_(iy, ix)); }

  // Cell (ix, iy) containing (x, y) (clamped) and the fractions (s, r) inside it.
  void locate(double x, double y, int& ix, int& iy, double& s, double& r) const {
    const double u = std::clamp((x - x0_) * inv_res_, 0.0, static_cast<double>(nodes_.width - 1));
    const double v = std::clamp((y - y0_) * inv_res_, 0.0, static_cast<double>(nodes_.height - 1));
    ix = std::min(static_cast<int>(u), nodes_.width - 2);
    iy = std::min(static_cast<int>(v), nodes_.height - 2);
    s = u - ix;
    r = v - iy;
  }

  // Exact first crossing of the ray with the bilinear patch of cell (ix, iy) for t in [ta, tb].
  std::optional<double> intersect_cell(int ix, int iy, double u0, double v0, double du, double dv, double oz, double dz,
                                       double ta, double tb) const {
    const double h00 = h(ix, iy), h10 = h(ix + 1, iy), h01 = h(ix, iy + 1), h11 = h(ix + 1, iy + 1);
    const double za = oz + dz * ta, zb = oz + dz * tb;
    const double patch_max = std::max(std::max(h00, h10), std::max(h01, h11));
    if (std::min(za, zb) > patch_max) return std::nullopt;
    // Local parameter w = t - ta keeps the numbers small: s = sa + du w, r = ra + dv w.
    const double sa = u0 + du * ta - ix, ra = v0 + dv * ta - iy;
    const double a = h10 - h00, b = h01 - h00, c = h00 - h10 - h01 + h11;
    const double g0 = h00 + a * sa + b * ra + c * sa * ra;
    const double g1 = a * du + b * dv + c * (sa * dv + ra * du);
    const double g2 = c * du * dv;
    // f(w) = z(w) - ground(w) = q0 + q1 w + q2 w^2; the ray is above the ground where f > 0.
    const double q0 = za - g0, q1 = dz - g1, q2 = -g2;
    if (q0 <= 0.0) return ta;
    const double length = tb - ta;
    double root = std::numeric_limits<double>::infinity();
    if (std::abs(q2) < 1e-12) {
      if (q1 < 0.0) root = -q0 / q1;
    } else {
      const double disc = q1 * q1 - 4.0 * q2 * q0;
      if (disc >= 0.0) {
        const double q = -0.5 * (q1 + std::copysign(std::sqrt(disc), q1));
        double w0 = q / q2, w1 = q != 0.0 ? q0 / q : w0;
        if (w0 > w1) std::swap(w0, w1);
        root = w0 >= 0.0 ? w0 : w1;
        if (root < 0.0) root = std::numeric_limits<double>::infinity();
      }
    }
    if (root <= length) return ta + root;
    return std::nullopt;
  }

  void build_blocks() {
    const int cells_x = nodes_.width - 1, cells_y = nodes_.height - 1, b = params_.block_cells;
    blocks_x_ = (cells_x + b - 1) / b;
    blocks_y_ = (cells_y + b - 1) / b;
    block_max_.assign(static_cast<std::size_t>(blocks_x_ * blocks_y_), -std::numeric_limits<double>::infinity());
    for (int by = 0; by < blocks_y_; ++by) {
      for (int bx = 0; bx < blocks_x_; ++bx) {
        // A block's cells use the corner samples [b*bx, b*bx + b] (inclusive).
        const int x_end = std::min(b * bx + b, cells_x), y_end = std::min(b * by + b, cells_y);
        double m = -std::numeric_limits<double>::infinity();
        for (int iy = b * by; iy <= y_end; ++iy) {
          for (int ix = b * bx; ix <= x_end; ++ix) m = std::max(m, h(ix, iy));
        }
        block_max_[static_cast<std::size_t>(by * blocks_x_ + bx)] = m;
      }
    }
    supers_x_ = (blocks_x_ + kSuperBlocks - 1) / kSuperBlocks;
    supers_y_ = (blocks_y_ + kSuperBlocks - 1) / kSuperBlocks;
    super_max_.assign(static_cast<std::size_t>(supers_x_ * supers_y_), -std::numeric_limits<double>::infinity());
    for (int by = 0; by < blocks_y_; ++by) {
      for (int bx = 0; bx < blocks_x_; ++bx) {
        double& m = super_max_[static_cast<std::size_t>((by / kSuperBlocks) * supers_x_ + bx / kSuperBlocks)];
        m = std::max(m, block_max_[static_cast<std::size_t>(by * blocks_x_ + bx)]);
      }
    }
    height_min_ = static_cast<double>(heights_.minCoeff());
    height_max_ = static_cast<double>(heights_.maxCoeff());
  }

  int bucket_x(double x) const { return std::clamp(floor_to_int((x - bx0_) / bucket_m_), 0, buckets_x_ - 1); }
  int bucket_y(double y) const { return std::clamp(floor_to_int((y - by0_) / bucket_m_), 0, buckets_y_ - 1); }

  void build_obstacle_index() {
    bucket_m_ = params_.obstacle_cell_m;
    // Buckets cover the obstacles only: a ray is first clipped to their bounding box.
    double xa = std::numeric_limits<double>::infinity(), ya = xa, xb = -xa, yb = -xa;
    if (obstacles_.empty()) xa = ya = xb = yb = 0.0;
    obstacle_z_min_ = std::numeric_limits<double>::infinity();
    obstacle_z_max_ = -std::numeric_limits<double>::infinity();
    for (const auto& o : obstacles_) {
      const double r = o.footprint_radius_m();
      xa = std::min(xa, o.position_m.x() - r);
      ya = std::min(ya, o.position_m.y() - r);
      xb = std::max(xb, o.position_m.x() + r);
      yb = std::max(yb, o.position_m.y() + r);
      obstacle_z_min_ = std::min(obstacle_z_min_, o.bottom_z_m());
      obstacle_z_max_ = std::max(obstacle_z_max_, o.top_z_m());
    }
    bx0_ = xa;
    by0_ = ya;
    buckets_x_ = std::max(1, static_cast<int>(std::ceil((xb - xa) / bucket_m_)));
    buckets_y_ = std::max(1, static_cast<int>(std::ceil((yb - ya) / bucket_m_)));
    const auto n = static_cast<std::size_t>(buckets_x_ * buckets_y_);
    bucket_start_.assign(n + 1, 0);
    bucket_top_.assign(n, -std::numeric_limits<double>::infinity());
    bucket_bottom_.assign(n, std::numeric_limits<double>::infinity());
    // Counting sort into compressed rows: each obstacle goes into every bucket its footprint
    // square overlaps.
    const auto for_each_bucket = [this](const Obstacle& o, auto&& fn) {
      const double r = o.footprint_radius_m();
      for (int cy = bucket_y(o.position_m.y() - r); cy <= bucket_y(o.position_m.y() + r); ++cy) {
        for (int cx = bucket_x(o.position_m.x() - r); cx <= bucket_x(o.position_m.x() + r); ++cx) {
          fn(static_cast<std::size_t>(cy * buckets_x_ + cx));
        }
      }
    };
    for (const auto& o : obstacles_) for_each_bucket(o, [this](std::size_t c) { ++bucket_start_[c + 1]; });
    for (std::size_t c = 0; c < n; ++c) bucket_start_[c + 1] += bucket_start_[c];
    bucket_items_.assign(bucket_start_[n], 0);
    std::vector<std::uint32_t> fill(bucket_start_.begin(), bucket_start_.end() - 1);
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      const Obstacle& o = obstacles_[i];
      for_each_bucket(o, [&](std::size_t c) {
        bucket_items_[fill[c]++] = static_cast<std::uint32_t>(i);
        bucket_top_[c] = std::max(bucket_top_[c], o.top_z_m());
        bucket_bottom_[c] = std::min(bucket_bottom_[c], o.bottom_z_m());
      });
    }
  }

  // For every ellipsoid that collides: along kOutlinePoints rays from its centre, the outermost
  // point where it counts (ellipsoid_above_ground; NaN where it does not on that ray). Scanned inward in
  // 64 steps, then bisected: a region that comes and goes along a ray (a rock on a ridge) keeps its
  // outermost part, which is the one a vehicle approaching from outside meets first.
  void build_outlines() {
    constexpr int kSteps = 64;
    const double nan = std::numeric_limits<double>::quiet_NaN();
    outlines_.assign(obstacles_.size() * kOutlinePoints, Eigen::Vector2d(nan, nan));
    for (std::size_t i = 0; i < obstacles_.size(); ++i) {
      const Obstacle& o = obstacles_[i];
      if (o.shape != ObstacleShape::kEllipsoid || !o.collides) continue;
      for (int k = 0; k < kOutlinePoints; ++k) {
        const double a = 2.0 * kPi<double> * k / kOutlinePoints;
        const Eigen::Vector2d dir(std::cos(a), std::sin(a));
        const double reach = 1.0 / std::hypot(dir.x() / o.semi_axes_m.x(), dir.y() / o.semi_axes_m.y());
        const auto above = [&](double d) {
          return ellipsoid_above_ground(o, o.position_m.x() + d * dir.x(), o.position_m.y() + d * dir.y());
        };
        int j = kSteps - 1;  // step kSteps is the rim, never above ground (q = 0)
        while (j >= 0 && !above(reach * j / kSteps)) --j;
        if (j < 0) continue;
        double lo = reach * j / kSteps, hi = reach * (j + 1) / kSteps;
        for (int it = 0; it < 30; ++it) {
          const double mid = 0.5 * (lo + hi);
          (above(mid) ? lo : hi) = mid;
        }
        outlines_[i * kOutlinePoints + static_cast<std::size_t>(k)] =
            Eigen::Vector2d(o.position_m.x() + lo * dir.x(), o.position_m.y() + lo * dir.y());
      }
    }
  }

  // Distance from (x, y) to the outline of ellipsoid `i` (its points and the segments between
  // neighbouring points), negative where the rock counts at (x, y); +inf when no part of it does.
  double outline_distance(std::size_t i, double x, double y) const {
    const Eigen::Vector2d q(x, y);
    const Eigen::Vector2d* pts = outlines_.data() + i * kOutlinePoints;
    double best = std::numeric_limits<double>::infinity();
    for (int k = 0; k < kOutlinePoints; ++k) {
      const Eigen::Vector2d& a = pts[k];
      if (!std::isfinite(a.x())) continue;
      best = std::min(best, (q - a).norm());
      const Eigen::Vector2d& b = pts[(k + 1) % kOutlinePoints];
      if (!std::isfinite(b.x())) continue;
      const Eigen::Vector2d ab = b - a;
      const double len2 = ab.squaredNorm();
      if (len2 > 0.0) {
        const double t = std::clamp((q - a).dot(ab) / len2, 0.0, 1.0);
        best = std::min(best, (q - (a + t * ab)).norm());
      }
    }
    if (std::isfinite(best) && ellipsoid_above_ground(obstacles_[i], x, y)) return -best;
    return best;
  }

  TerrainWorldParams params_;
  GridArray<float> heights_;
  GridGeometry nodes_;
  double x0_ = 0.0, y0_ = 0.0, inv_res_ = 1.0;
  double height_min_ = 0.0, height_max_ = 0.0;
  static constexpr int kSuperBlocks = 8;
  int blocks_x_ = 0, blocks_y_ = 0, supers_x_ = 0, supers_y_ = 0;
  std::vector<double> block_max_, super_max_;

  std::vector<Obstacle> obstacles_;
  double bucket_m_ = 1.0, bx0_ = 0.0, by0_ = 0.0;
  int buckets_x_ = 1, buckets_y_ = 1;
  double obstacle_z_min_ = 0.0, obstacle_z_max_ = 0.0;
  std::vector<std::uint32_t> bucket_start_, bucket_items_;
  std::vector<double> bucket_top_, bucket_bottom_;
  std::vector<Eigen::Vector2d> outlines_;
};

}  // namespace offroad::sim
