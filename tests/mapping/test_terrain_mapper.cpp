// TerrainMapper: the composed mapping half against a naive recomputation written here (fusion of
// the per-scan layers, a direct 2D normalized convolution, the gradient rule, the default cost
// cascade and a brute-force inflation), on the real RELLIS-3D VLP-32C scan.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad_test_data.hpp"

namespace offroad {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

Eigen::Isometry3f sensor_pose(float x, float y, float z, float yaw = 0.0f) {
  Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
  pose.linear() = Eigen::AngleAxisf(yaw, Eigen::Vector3f::UnitZ()).toRotationMatrix();
  pose.translation() = Eigen::Vector3f(x, y, z);
  return pose;
}

/// A dense double layer over a geometry, element (iy, ix).
using Grid = Eigen::Array<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

/// One scan as the naive reference sees it: its dense layers and their placement.
struct NaiveScan {
  GridArray<float> max_h, min_h, certainty, obstacle;
  GridGeometry geometry;
};

NaiveScan rasterize_alone(const TerrainMapperParams& p, const PointCloud& cloud, const Eigen::Isometry3f& pose) {
  ScanLayers layers(p.grid);
  ScanRasterizer rasterizer(p.rasterizer);
  rasterizer.rasterize(cloud.points(), pose, layers);
  NaiveScan s;
  s.geometry = layers.extract(ScanLayer::kMaxHeight, s.max_h);
  layers.extract(ScanLayer::kMinHeight, s.min_h);
  layers.extract(ScanLayer::kCertainty, s.certainty);
  layers.extract(ScanLayer::kObstacle, s.obstacle);
  return s;
}

/// The paper's fusion written directly: H = Σ w c h / Σ w c, w = n - age (age 0 = newest),
/// certainty = Σ w c / Σ w, over the last n scans, on the view `g` (global cells).
struct NaiveFused {
  Grid max_h, min_h, certainty, obstacle;
};

NaiveFused fuse_naive(const std::vector<NaiveScan>& scans, int n, const GridGeometry& g) {
  NaiveFused f;
  for (Grid* a : {&f.max_h, &f.min_h, &f.certainty, &f.obstacle}) a->setZero(g.height, g.width);
  const int t = static_cast<int>(scans.size()) - 1;
  const int first = std::max(0, t - n + 1);
  double total = 0.0;
  for (int k = first; k <= t; ++k) total += n - (t - k);
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      const std::int64_t gx = g.origin_gx + ix;
      const std::int64_t gy = g.origin_gy + iy;
      double wc = 0, hi = 0, lo = 0, ob = 0;
      for (int k = first; k <= t; ++k) {
        const NaiveScan& s = scans[static_cast<std::size_t>(k)];
        const std::int64_t sx = gx - s.geometry.origin_gx;
        const std::int64_t sy = gy - s.geometry.origin_gy;
        if (sx < 0 || sy < 0 || sx >= s.geometry.width || sy >= s.geometry.height) continue;
        const double c = s.certainty(sy, sx);
        if (c <= 0) continue;
        const double w = n - (t - k);
        wc += w * c;
        hi += w * c * s.max_h(sy, sx);
        lo += w * c * s.min_h(sy, sx);
        ob += w * c * s.obstacle(sy, sx);
      }
      const double nan = std::numeric_limits<double>::quiet_NaN();
      f.max_h(iy, ix) = wc > 0 ? hi / wc : nan;
      f.min_h(iy, ix) = wc > 0 ? lo / wc : nan;
      f.obstacle(iy, ix) = wc > 0 ? ob / wc : 0.0;
      f.certainty(iy, ix) = wc / total;
    }
  }
  return f;
}

/// Direct 2D normalized convolution (not separable), double, with the documented output rule.
/// `support` returns S = G * c' for every cell.
void fill_naive(const GridArray<float>& h, const GridArray<float>& c, const NormalizedConvolutionParams& p, Grid& hf,
                Grid& cf, Grid& support) {
  const int r = p.radius_cells;
  std::vector<double> g(static_cast<std::size_t>(2 * r + 1));
  double sum = 0;
  for (int k = -r; k <= r; ++k)
    sum += g[static_cast<std::size_t>(k + r)] = std::exp(-0.5 * k * k / (p.sigma_cells * p.sigma_cells));
  for (double& v : g) v /= sum;
  const auto rows = h.rows();
  const auto cols = h.cols();
  hf.resize(rows, cols);
  cf.resize(rows, cols);
  support.resize(rows, cols);
  auto weight = [&](Eigen::Index y, Eigen::Index x) {
    const double cc = c(y, x);
    return std::isfinite(h(y, x)) && cc > 0 ? cc : 0.0;
  };
  for (Eigen::Index y = 0; y < rows; ++y) {
    for (Eigen::Index x = 0; x < cols; ++x) {
      double s = 0, sh = 0;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const Eigen::Index yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= rows || xx >= cols) continue;
          const double w = weight(yy, xx);
          if (w == 0) continue;
          const double G = g[static_cast<std::size_t>(dx + r)] * g[static_cast<std::size_t>(dy + r)];
          s += G * w;
          sh += G * w * h(yy, xx);
        }
      }
      support(y, x) = s;
      if (std::isfinite(h(y, x)) && c(y, x) > p.observed_min_certainty) {
        hf(y, x) = h(y, x);
        cf(y, x) = c(y, x);
      } else if (s >= p.min_support) {
        hf(y, x) = sh / s;
        cf(y, x) = s;
      } else {
        hf(y, x) = std::numeric_limits<double>::quiet_NaN();
        cf(y, x) = 0;
      }
    }
  }
}

/// The documented gradient rule, slope magnitude only.
Grid slope_naive(const Grid& h, double res) {
  const auto rows = h.rows(), cols = h.cols();
  Grid s(rows, cols);
  auto known = [&](Eigen::Index y, Eigen::Index x) {
    return y >= 0 && x >= 0 && y < rows && x < cols && std::isfinite(h(y, x));
  };
  auto axis = [&](bool km, double zm, double z0, bool kp, double zp) {
    if (km && kp) return (zp - zm) / (2 * res);
    if (kp) return (zp - z0) / res;
    if (km) return (z0 - zm) / res;
    return std::numeric_limits<double>::quiet_NaN();
  };
  for (Eigen::Index y = 0; y < rows; ++y) {
    for (Eigen::Index x = 0; x < cols; ++x) {
      if (!known(y, x)) {
        s(y, x) = std::numeric_limits<double>::quiet_NaN();
        continue;
      }
      const double gx = axis(known(y, x - 1), known(y, x - 1) ? h(y, x - 1) : 0, h(y, x), known(y, x + 1),
                             known(y, x + 1) ? h(y, x + 1) : 0);
      const double gy = axis(known(y - 1, x), known(y - 1, x) ? h(y - 1, x) : 0, h(y, x), known(y + 1, x),
                             known(y + 1, x) ? h(y + 1, x) : 0);
      s(y, x) = std::sqrt(gx * gx + gy * gy);
    }
  }
  return s;
}

/// DefaultCost's cascade as plain if / else.
double default_cost_naive(const DefaultCostParams& p, double height, double certainty, double slope, double step,
                          bool obstacle) {
  if (step > p.lethal_step_height_m) return std::numeric_limits<double>::infinity();
  if (obstacle || step > p.obstacle_step_height_m) return p.obstacle_cost;
  if (!std::isfinite(height) || !std::isfinite(slope)) return p.unknown_cost;
  const double c = std::min(1.0, std::max(0.0, certainty));
  return p.slope_weight * slope + p.uncertainty_weight * (1.0 - c);
}

/// Brute-force inflation (decay off): lethal within r -> inf; obstacle source within r -> max(cost, inflated).
Grid inflate_naive(const Grid& cost, const InflationParams& p) {
  const auto rows = cost.rows(), cols = cost.cols();
  const double r = p.robot_radius_m / p.resolution_m;
  const int reach = static_cast<int>(std::ceil(r));
  Grid out = cost;
  for (Eigen::Index y = 0; y < rows; ++y) {
    for (Eigen::Index x = 0; x < cols; ++x) {
      bool near_lethal = false, near_obstacle = false;
      for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
          const Eigen::Index yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= rows || xx >= cols) continue;
          if (std::sqrt(double(dx * dx + dy * dy)) > r * (1 + 1e-9)) continue;
          const double c = cost(yy, xx);
          near_lethal |= !(c < std::numeric_limits<double>::infinity());
          near_obstacle |= !(c < p.obstacle_min_cost);
        }
      }
      if (near_lethal) {
        out(y, x) = std::numeric_limits<double>::infinity();
      } else if (near_obstacle) {
        out(y, x) = std::max(out(y, x), static_cast<double>(p.inflated_cost));
      }
    }
  }
  return out;
}

/// Relative/absolute closeness, with inf == inf and NaN == NaN.
bool close(double a, double b, double tol) {
  if (std::isnan(a) || std::isnan(b)) return std::isnan(a) && std::isnan(b);
  if (std::isinf(a) || std::isinf(b)) return a == b;
  return std::abs(a - b) <= tol * (1.0 + std::abs(b));
}

PointCloud load_rellis(const std::filesystem::path& path) { return read_kitti_scan(path.string()).cloud; }

// ---------------------------------------------------------------------------------------------

TEST(TerrainMapperParams, ValidateNamesTheField) {
  auto field_of = [](const TerrainMapperParams& p) -> std::string {
    try {
      p.validate();
    } catch (const InvalidParameter& e) {
      return e.what();
    }
    return "";
  };
  TerrainMapperParams p;
  EXPECT_EQ(field_of(p), "");
  p.obstacle_fraction = 1.0f;
  EXPECT_NE(field_of(p).find("obstacle_fraction"), std::string::npos);
  p = {};
  p.scans = 0;
  EXPECT_NE(field_of(p).find("scans"), std::string::npos);
  p = {};
  p.fill.min_support = 0.0;
  EXPECT_NE(field_of(p).find("min_support"), std::string::npos);
  p = {};
  p.cost_map.inflation.robot_radius_m = -1.0;
  EXPECT_NE(field_of(p).find("robot_radius_m"), std::string::npos);
  p = {};
  p.lethal_memory_radius_m = -1.0;
  EXPECT_NE(field_of(p).find("lethal_memory_radius_m"), std::string::npos);
  p = {};
  p.obstacle_fraction = kNaNf;
  EXPECT_THROW(TerrainMapper<>{p}, InvalidParameter);
}

TEST(TerrainMapper, EmptyMapIsUnknownEverywhere) {
  TerrainMapperParams p;
  p.grid.size_cells = 64;
  TerrainMapper<> mapper(p);
  EXPECT_TRUE(mapper.height_filled().isNaN().all());
  EXPECT_TRUE((mapper.certainty_filled() == 0.0f).all());
  EXPECT_TRUE((mapper.cost() == p.cost.unknown_cost).all());
  EXPECT_EQ(mapper.cost_view().width(), 64);
  EXPECT_EQ(mapper.geometry().width, 64);
}

TEST(TerrainMapper, NonFinitePoseChangesNothing) {
  TerrainMapperParams p;
  p.grid.size_cells = 64;
  TerrainMapper<> mapper(p);
  std::vector<Eigen::Vector3f> points{{1.0f, 0.0f, -1.0f}, {2.0f, 1.0f, -1.0f}};
  mapper.update(points, sensor_pose(0, 0, 1));
  const GridArray<float> before = mapper.cost();
  const GridGeometry g = mapper.geometry();
  const TerrainMapperStats& s = mapper.update(points, sensor_pose(std::nanf(""), 0, 1));
  EXPECT_FALSE(s.pose_valid);
  EXPECT_EQ(s.scan.points_invalid, 2u);
  EXPECT_TRUE((mapper.cost() == before).all());
  EXPECT_EQ(mapper.geometry().origin_gx, g.origin_gx);
  mapper.clear();
  EXPECT_TRUE(mapper.height_filled().isNaN().all());
}

/// Every layer a TerrainMapper publishes, copied, and compared bit for bit (NaN payloads included).
struct Snapshot {
  std::vector<GridArray<float>> floats;
  GridArray<std::uint8_t> mask;
  GridGeometry geometry;
};

Snapshot snapshot(const TerrainMapper<>& m) {
  Snapshot s;
  s.floats = {m.fused().max_height_m,
              m.fused().min_height_m,
              m.fused().certainty,
              m.fused().obstacle,
              m.height_filled(),
              m.certainty_filled(),
              m.slope(),
              m.gradient_x(),
              m.gradient_y(),
              m.step_height(),
              m.cost()};
  s.mask = m.obstacle_mask();
  s.geometry = m.geometry();
  return s;
}

template <typename T>
bool same_bits(const GridArray<T>& a, const GridArray<T>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(T)) == 0;
}

void expect_same(const Snapshot& a, const Snapshot& b, const char* what) {
  ASSERT_EQ(a.floats.size(), b.floats.size());
  for (std::size_t k = 0; k < a.floats.size(); ++k)
    EXPECT_TRUE(same_bits(a.floats[k], b.floats[k])) << what << ", layer " << k;
  EXPECT_TRUE(same_bits(a.mask, b.mask)) << what;
  EXPECT_EQ(a.geometry.origin_gx, b.geometry.origin_gx) << what;
  EXPECT_EQ(a.geometry.origin_gy, b.geometry.origin_gy) << what;
  EXPECT_EQ(a.geometry.width, b.geometry.width) << what;
}

/// A pose jump longer than the map (12.8 m here, the jump 1 km): every cell is cleared, the map is
/// unknown except for what the new scan sees; an absurd pose (1e30 m) is rejected, nothing changes.
TEST(TerrainMapper, PoseJumpLargerThanTheMapClearsEverything) {
  TerrainMapperParams p;
  p.grid.size_cells = 64;
  p.scans = 10;
  TerrainMapper<> mapper(p);
  std::vector<Eigen::Vector3f> points;
  for (int i = -20; i <= 20; ++i) {
    for (int j = -20; j <= 20; ++j)
      points.emplace_back(0.15f * static_cast<float>(i), 0.15f * static_cast<float>(j), -1.0f);
  }
  for (int k = 0; k < 3; ++k) mapper.update(points, sensor_pose(0.1f * static_cast<float>(k), 0, 1));
  ASSERT_GT((mapper.fused().certainty > 0.0f).count(), 500);

  // A scan after the jump sees only itself: the observed cells are exactly the new scan's, with the
  // heights a fresh mapper given only that scan has (the certainty differs: the ring still counts
  // the weights of the three cleared scans).
  const TerrainMapperStats& after = mapper.update(points, sensor_pose(1000.0f, -1000.0f, 1));
  EXPECT_TRUE(after.pose_valid);
  EXPECT_EQ(mapper.geometry().origin_gx, static_cast<std::int64_t>(std::floor(1000.0 / 0.2)) - 32);
  TerrainMapper<> fresh(p);
  fresh.update(points, sensor_pose(1000.0f, -1000.0f, 1));
  EXPECT_TRUE(same_bits(fresh.fused().max_height_m, mapper.fused().max_height_m));
  EXPECT_TRUE(same_bits(fresh.fused().min_height_m, mapper.fused().min_height_m));
  EXPECT_TRUE(((fresh.fused().certainty > 0.0f) == (mapper.fused().certainty > 0.0f)).all());
  EXPECT_EQ((mapper.fused().certainty > 0.0f).count(), static_cast<Eigen::Index>(after.scan.cells_observed));
  EXPECT_TRUE((mapper.fused().max_height_m.isNaN() == (mapper.fused().certainty == 0.0f)).all());

  const GridArray<float> before = mapper.cost();
  const TerrainMapperStats& absurd = mapper.update(points, sensor_pose(1e30f, 0, 1));
  EXPECT_FALSE(absurd.pose_valid);
  EXPECT_EQ(absurd.scan.points_invalid, points.size());
  EXPECT_TRUE((mapper.cost() == before).all());
}

/// A scan without data (issue #10: "empty scan -> no change"): an empty scan, and scans whose every
/// point is rejected (NaN / Inf, all-zero "no return", beyond the ROI radius), at the same pose and
/// at a moved one, change no layer, bit for bit, do not move the ROI and do not age the ring: the
/// next real scan gives exactly what it gives without them.
TEST(TerrainMapper, ScanWithoutDataChangesNothing) {
  const float inf = std::numeric_limits<float>::infinity();
  std::vector<Eigen::Vector3f> points;
  for (int i = -10; i <= 10; ++i) {
    for (int j = -3; j <= 3; ++j)
      points.emplace_back(0.2f * static_cast<float>(i) + 0.1f, 0.2f * static_cast<float>(j) + 0.1f,
                          -1.0f + 0.05f * static_cast<float>(i));
  }
  points.emplace_back(0.5f, 0.5f, 0.0f);  // a 1 m step: an obstacle cell, so the cost has structure
  const std::vector<Eigen::Vector3f> none;
  const std::vector<Eigen::Vector3f> invalid{{kNaNf, 0.0f, -1.0f}, {1.0f, inf, -1.0f}, {0.0f, 0.0f, 0.0f}};
  const std::vector<Eigen::Vector3f> far_away{{40.0f, 0.0f, -1.0f}, {0.0f, -30.0f, -1.0f}};  // > 25 m
  for (const int n : {1, 2}) {
    TerrainMapperParams p;
    p.grid.size_cells = 64;
    p.scans = n;
    TerrainMapper<> mapper(p);
    TerrainMapper<> reference(p);  // never sees the scans without data
    mapper.update(points, sensor_pose(0, 0, 1));
    reference.update(points, sensor_pose(0, 0, 1));
    ASSERT_EQ((mapper.fused().certainty == 1.0f).count(), 21 * 7);
    ASSERT_GT((mapper.cost() >= p.cost.obstacle_cost).count(), 0);
    const Snapshot before = snapshot(mapper);
    const TerrainMapperStats fill_and_cost = mapper.stats();

    struct Case {
      const std::vector<Eigen::Vector3f>* points;
      float x;
      std::size_t invalid, outside;
      const char* what;
    };
    for (const Case& c : {Case{&none, 0.0f, 0, 0, "empty scan"}, Case{&none, 3.0f, 0, 0, "empty scan, moved pose"},
                          Case{&invalid, 0.0f, 3, 0, "NaN / Inf / all-zero points"},
                          Case{&far_away, 1.0f, 0, 2, "points beyond the ROI radius"}}) {
      const TerrainMapperStats& s = mapper.update(*c.points, sensor_pose(c.x, 0, 1));
      EXPECT_TRUE(s.pose_valid) << c.what;
      EXPECT_FALSE(s.updated) << c.what;
      EXPECT_FALSE(s.push.accepted) << c.what;
      EXPECT_EQ(s.scan.points_in, c.points->size()) << c.what;
      EXPECT_EQ(s.scan.points_invalid, c.invalid) << c.what;
      EXPECT_EQ(s.scan.points_outside_roi, c.outside) << c.what;
      EXPECT_EQ(s.scan.cells_observed, 0u) << c.what;
      EXPECT_EQ(s.fill.observed, fill_and_cost.fill.observed) << c.what;
      EXPECT_EQ(s.cost.lethal, fill_and_cost.cost.lethal) << c.what;
      expect_same(before, snapshot(mapper), c.what);
    }
    // Not aged: the next scan with data gives what it gives in a mapper that never saw the others.
    const TerrainMapperStats& s = mapper.update(points, sensor_pose(0.3f, 0, 1));
    EXPECT_TRUE(s.updated);
    reference.update(points, sensor_pose(0.3f, 0, 1));
    expect_same(snapshot(reference), snapshot(mapper), "the scan after");
  }
}

/// The mapper fills and differentiates only the bounding box of its data (grown by the kernel
/// radius): every published layer equals the components run on the whole fused grid, bit for bit,
/// while the data move, shrink (old scans expire) and vanish (clear()).
TEST(TerrainMapper, SupportBoxEqualsWholeGrid) {
  TerrainMapperParams p;
  p.grid.size_cells = 128;
  p.grid.roi_size_cells = 100;
  p.scans = 2;
  p.rasterizer.roi_radius_m = 6.0;
  TerrainMapper<> mapper(p);
  NormalizedConvolution<float> fill(p.fill, 100, 100);
  Gradient<float> gradient(GradientParams{p.grid.resolution_m}, 100, 100);
  CostMapParams cp = p.cost_map;
  cp.inflation.resolution_m = p.grid.resolution_m;
  CostMap<> cost_map(cp, 100, 100, DefaultCost(p.cost));
  std::mt19937 rng(77);
  OFFROAD_PRINT_SEED(77);
  std::uniform_real_distribution<float> uni(-8.0f, 8.0f);
  std::vector<Eigen::Vector3f> points;
  const auto check = [&](const char* what) {
    GridArray<float> hf, cf, s, gx, gy;
    fill.apply(mapper.fused().max_height_m, mapper.fused().certainty, hf, cf);
    gradient.compute(hf, s, gx, gy);
    CostLayers layers;
    const GridGeometry& g = mapper.geometry();
    layers.height = GridView<const float>(hf, g);
    layers.certainty = GridView<const float>(cf, g);
    layers.slope = GridView<const float>(s, g);
    layers.step_height = GridView<const float>(mapper.step_height(), g);
    layers.obstacle = GridView<const std::uint8_t>(mapper.obstacle_mask(), g);
    cost_map.update(layers);
    EXPECT_TRUE(same_bits(hf, mapper.height_filled())) << what;
    EXPECT_TRUE(same_bits(cf, mapper.certainty_filled())) << what;
    EXPECT_TRUE(same_bits(s, mapper.slope())) << what;
    EXPECT_TRUE(same_bits(gx, mapper.gradient_x())) << what;
    EXPECT_TRUE(same_bits(gy, mapper.gradient_y())) << what;
    EXPECT_TRUE(same_bits(cost_map.costs(), mapper.cost())) << what;
  };
  check("empty map");
  // A drive with a jump: the box moves, grows, then shrinks when the scans before the jump expire.
  const float xs[] = {0.0f, 0.4f, 0.8f, 1.2f, 7.0f, 7.3f, 7.6f, -3.0f};
  for (const float x : xs) {
    points.clear();
    for (int i = 0; i < 3000; ++i) {
      const float px = uni(rng), py = uni(rng);
      points.emplace_back(px, py, -1.0f + 0.1f * std::sin(px) + (i % 97 == 0 ? 0.8f : 0.0f));
    }
    const TerrainMapperStats& st = mapper.update(points, sensor_pose(x, 0.5f * x, 1.0f));
    ASSERT_TRUE(st.updated);
    ASSERT_GT((mapper.certainty_filled() > 0.0f).count(), 1000);
    ASSERT_GT((mapper.certainty_filled() == 0.0f).count(), 1000) << "the data must not cover the map";
    check("after a scan");
  }
  mapper.clear();
  check("after clear()");
}

/// min_push_distance_m: scans nearer than it to the last pushed one replace the newest. A mapper
/// with 1 m fed scans at x = 0, 0.3, 0.6 (each replacing the one before), then 1.2 and 1.5 (a push,
/// then a replacement) equals, bit for bit, a mapper that pushes every scan fed only the scans at
/// x = 0.6 and 1.5: its ring holds the same two scans with the same ages. Then max_replacements.
TEST(TerrainMapper, ScansNearerThanMinPushDistanceReplaceTheNewest) {
  TerrainMapperParams p;
  p.grid.size_cells = 96;
  p.scans = 4;
  p.rasterizer.roi_radius_m = 6.0;
  TerrainMapperParams q = p;
  p.min_push_distance_m = 1.0;
  TerrainMapper<> replacing(p), pushing(q);
  std::mt19937 rng(78);
  OFFROAD_PRINT_SEED(78);
  std::uniform_real_distribution<float> uni(-6.0f, 6.0f);
  const auto scan_at = [&](float x) {
    std::vector<Eigen::Vector3f> points;
    for (int i = 0; i < 2000; ++i) {
      const float px = uni(rng), py = uni(rng);
      points.emplace_back(px, py, -1.0f + 0.2f * std::sin(px + x) + (i % 89 == 0 ? 0.9f : 0.0f));
    }
    return points;
  };
  struct Step {
    float x;
    bool replaced;
    bool also_pushing;
  };
  const Step steps[] = {
      {0.0f, false, false}, {0.3f, true, false}, {0.6f, true, true}, {1.2f, false, false}, {1.5f, true, true}};
  for (const Step& s : steps) {
    const std::vector<Eigen::Vector3f> points = scan_at(s.x);
    const TerrainMapperStats& st = replacing.update(points, sensor_pose(s.x, 0.0f, 1.0f));
    ASSERT_TRUE(st.updated);
    EXPECT_EQ(st.replaced_newest, s.replaced) << "x = " << s.x;
    if (s.also_pushing) {
      EXPECT_FALSE(pushing.update(points, sensor_pose(s.x, 0.0f, 1.0f)).replaced_newest);
    }
  }
  EXPECT_EQ(replacing.ring().scans_held(), 2);
  EXPECT_EQ(pushing.ring().scans_held(), 2);
  expect_same(snapshot(replacing), snapshot(pushing), "replacing vs pushing the kept scans");
  // The distance is from the last *pushed* scan: 0.3 m steps push every fourth scan.
  replacing.clear();
  int pushes = 0;
  for (int k = 0; k < 12; ++k) {
    pushes +=
        replacing.update(scan_at(0.3f * static_cast<float>(k)), sensor_pose(0.3f * static_cast<float>(k), 0.0f, 1.0f))
                .replaced_newest
            ? 0
            : 1;
  }
  EXPECT_EQ(pushes, 3);  // x = 0, 1.2, 2.4

  // Standing still: at most max_replacements scans in a row replace the newest, then one is
  // pushed, so the ring still ages and fills.
  TerrainMapperParams r = p;
  r.max_replacements = 2;
  TerrainMapper<> standing(r);
  std::string pattern;
  for (int k = 0; k < 10; ++k) {
    pattern += standing.update(scan_at(0.0f), sensor_pose(0.0f, 0.0f, 1.0f)).replaced_newest ? 'r' : 'P';
  }
  EXPECT_EQ(pattern, "PrrPrrPrrP");
  EXPECT_EQ(standing.ring().scans_held(), 4);
}

// lethal_memory_radius_m: a post seen once stays lethal while the scans that follow leave its
// cell unobserved (a blind zone around the sensor), unlike the paper's ring, which forgets it
// once the scans that saw it leave; a scan that sees the cell as flat ground clears it; and a
// cell beyond the radius is forgotten as before.
TEST(TerrainMapper, LethalMemoryKeepsAnUnobservedObstacleUntilItIsSeenAgain) {
  TerrainMapperParams q;
  q.grid.size_cells = 96;
  q.scans = 2;
  q.rasterizer.roi_radius_m = 9.0;
  TerrainMapperParams p = q;
  p.lethal_memory_radius_m = 4.0;
  TerrainMapper<> remembering(p), forgetting(q);
  // Ground on a 0.1 m lattice over [-8, 8]^2 (sensor 1 m up), except within `blind` of the
  // sensor; posts 1.2 m tall at (2.1, 0.1) and (5.1, 0.1) when `posts`.
  const auto scan = [](double blind, bool posts) {
    std::vector<Eigen::Vector3f> points;
    for (int iy = -80; iy <= 80; ++iy) {
      for (int ix = -80; ix <= 80; ++ix) {
        const float x = 0.1f * static_cast<float>(ix) + 0.05f, y = 0.1f * static_cast<float>(iy) + 0.05f;
        if (std::hypot(x, y) < blind) continue;
        points.emplace_back(x, y, -1.0f);
      }
    }
    if (posts) {
      for (const float px : {2.1f, 5.1f}) points.emplace_back(px, 0.1f, 0.2f);
    }
    return points;
  };
  const auto lethal_at = [](const TerrainMapper<>& m, double x, double y) {
    const Eigen::Vector2i c = m.geometry().cell_of(x, y);
    return offroad::is_lethal(m.cost()(c.y(), c.x()));
  };
  const Eigen::Isometry3f pose = sensor_pose(0.0f, 0.0f, 1.0f);
  for (TerrainMapper<>* m : {&remembering, &forgetting}) m->update(scan(0.0, true), pose);
  ASSERT_TRUE(lethal_at(remembering, 2.1, 0.1));
  ASSERT_TRUE(lethal_at(forgetting, 2.1, 0.1));
  // Three scans that do not observe the posts' cells (a 5.5 m blind disk): the ring of two holds
  // none of the scans that saw them.
  for (int k = 0; k < 3; ++k) {
    for (TerrainMapper<>* m : {&remembering, &forgetting}) m->update(scan(5.5, false), pose);
  }
  EXPECT_FALSE(lethal_at(forgetting, 2.1, 0.1));
  EXPECT_TRUE(lethal_at(remembering, 2.1, 0.1));
  EXPECT_GE(remembering.stats().lethal_remembered, 1);
  EXPECT_EQ(forgetting.stats().lethal_remembered, 0);
  EXPECT_FALSE(lethal_at(remembering, 5.1, 0.1));  // beyond the 4 m radius: forgotten as before
  EXPECT_FALSE(lethal_at(forgetting, 5.1, 0.1));
  // Seen again, as flat ground: passable, and no longer remembered once unobserved again.
  remembering.update(scan(0.0, false), pose);
  EXPECT_FALSE(lethal_at(remembering, 2.1, 0.1));
  for (int k = 0; k < 3; ++k) remembering.update(scan(5.5, false), pose);
  EXPECT_FALSE(lethal_at(remembering, 2.1, 0.1));
  EXPECT_EQ(remembering.stats().lethal_remembered, 0);
  // clear() forgets the memory too.
  remembering.update(scan(0.0, true), pose);
  remembering.clear();
  remembering.update(scan(5.5, false), pose);
  EXPECT_FALSE(lethal_at(remembering, 2.1, 0.1));
}

/// A user cost function (a lambda) is used per cell.
TEST(TerrainMapper, CustomCostFunction) {
  TerrainMapperParams p;
  p.grid.size_cells = 64;
  p.cost_map.inflate = false;
  auto fn = [](const CostCell& c) { return c.certainty > 0.0f ? 1.0f : 7.0f; };
  TerrainMapper<decltype(fn)> mapper(p, fn);
  std::vector<Eigen::Vector3f> points;  // a 5 x 5 patch of cells 2-3 m ahead
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 5; ++j)
      points.emplace_back(2.0f + 0.2f * static_cast<float>(i), 0.2f * static_cast<float>(j), -1.0f);
  }
  mapper.update(points, sensor_pose(0.1f, 0.1f, 1));
  const GridArray<float>& cost = mapper.cost();
  const GridArray<float>& c = mapper.certainty_filled();
  for (Eigen::Index i = 0; i < cost.size(); ++i) EXPECT_EQ(cost(i), c(i) > 0 ? 1.0f : 7.0f);
  EXPECT_EQ((c == 1.0f).count(), 25);
  EXPECT_GT((c > 0).count(), 25);  // the patch and its filled rim
}

/// The real scan through the default mapper (512², 0.2 m, n = 10): no NaN inside the supported
/// region, every obstacle cell at least obstacle cost, the cost equal to the default cost + a
/// brute-force inflation of the library's filled layers.
TEST(TerrainMapperRellis, SupportedRegionAndCost) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const PointCloud cloud = load_rellis(path);
  TerrainMapperParams p;  // defaults: 512 x 512, 0.2 m, n = 10, robot radius 0.6 m
  TerrainMapper<> mapper(p);
  const TerrainMapperStats& s = mapper.update(cloud.points(), sensor_pose(3.0f, -2.0f, 1.1f));
  ASSERT_TRUE(s.pose_valid);
  EXPECT_EQ(s.scan.points_in, 37334u);
  EXPECT_GT(s.scan.cells_observed, 5000u);
  EXPECT_GT(s.scan.obstacle_cells, 50u);
  EXPECT_TRUE(s.push.accepted);
  EXPECT_EQ(static_cast<std::size_t>(s.fill.observed), s.scan.cells_observed);
  EXPECT_GT(s.fill.filled, 1000);

  const GridGeometry& g = mapper.geometry();
  EXPECT_EQ(g.width, 512);
  const GridGeometry expect_g = GridGeometry::centred_on(3.0, -2.0, 512, 0.2);
  EXPECT_EQ(g.origin_gx, expect_g.origin_gx);
  EXPECT_EQ(g.origin_gy, expect_g.origin_gy);

  const GridArray<float>& hf = mapper.height_filled();
  const GridArray<float>& cf = mapper.certainty_filled();
  const GridArray<float>& cost = mapper.cost();
  const FusedLayers& fused = mapper.fused();
  // Supported region: filled certainty >= min_support (observed cells have certainty 1).
  long supported = 0, obstacles = 0;
  for (Eigen::Index i = 0; i < hf.size(); ++i) {
    const bool in = cf(i) >= p.fill.min_support;
    if (in) {
      ++supported;
      ASSERT_TRUE(std::isfinite(hf(i))) << "NaN height inside the supported region at " << i;
      ASSERT_FALSE(std::isnan(cost(i)));
    } else {
      ASSERT_EQ(cf(i), 0.0f);
      ASSERT_TRUE(std::isnan(hf(i)));
    }
    if (fused.obstacle(i) > p.obstacle_fraction) {
      ++obstacles;
      ASSERT_GE(cost(i), p.cost.obstacle_cost) << "obstacle cell " << i << " below obstacle cost";
    }
    ASSERT_GE(cost(i), 0.0f);
  }
  EXPECT_EQ(static_cast<std::size_t>(obstacles), s.scan.obstacle_cells);
  EXPECT_EQ(supported, s.fill.observed + s.fill.filled);

  // Independent cost: default cascade + brute-force inflation from the filled layers and the
  // fused step height / obstacle flag.
  const Grid slope = slope_naive(hf.cast<double>(), p.grid.resolution_m);
  Grid raw(g.height, g.width);
  for (Eigen::Index i = 0; i < raw.size(); ++i) {
    const double step = static_cast<double>(fused.max_height_m(i)) - fused.min_height_m(i);
    raw(i) = default_cost_naive(p.cost, hf(i), cf(i), slope(i), step, fused.obstacle(i) > p.obstacle_fraction);
  }
  InflationParams ip = p.cost_map.inflation;
  ip.resolution_m = p.grid.resolution_m;
  const Grid expected = inflate_naive(raw, ip);
  long lethal = 0, finite_supported = 0, mismatches = 0;
  for (Eigen::Index i = 0; i < raw.size(); ++i) {
    if (!close(cost(i), expected(i), 1e-4)) {
      if (++mismatches < 5) ADD_FAILURE() << "cell " << i << ": " << cost(i) << " vs naive " << expected(i);
    }
    lethal += std::isinf(cost(i)) ? 1 : 0;
    // Elsewhere in the supported region (no lethal cell within the robot radius) the cost is finite.
    if (cf(i) >= p.fill.min_support && std::isfinite(expected(i))) ++finite_supported;
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_EQ(lethal, s.cost.lethal);
  EXPECT_GT(lethal, 0) << "the RELLIS scan has trees: some steps exceed 1 m";
  EXPECT_GT(finite_supported, supported / 2);
}

/// rise_edge_m on the real scan: the obstacle flags given to the cost are the fused flags plus
/// exactly the cells with a 4-neighbour (filled heights) more than 0.2 m higher, recomputed here
/// from the definition; the feet of rises are found at all, and some are not fused obstacles.
TEST(TerrainMapperRellis, RiseEdgesJoinTheObstacleFlags) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const PointCloud cloud = load_rellis(path);
  TerrainMapperParams p;
  p.rise_edge_m = 0.2f;
  TerrainMapper<> mapper(p);
  const TerrainMapperStats& s = mapper.update(cloud.points(), sensor_pose(3.0f, -2.0f, 1.1f));
  ASSERT_TRUE(s.updated);
  const GridArray<float>& h = mapper.height_filled();
  const FusedLayers& fused = mapper.fused();
  const GridArray<std::uint8_t>& mask = mapper.obstacle_mask();
  long rises = 0, new_flags = 0;
  for (int y = 0; y < static_cast<int>(h.rows()); ++y) {
    for (int x = 0; x < static_cast<int>(h.cols()); ++x) {
      bool rise = false;
      if (std::isfinite(h(y, x))) {
        const int dy[4] = {-1, 1, 0, 0}, dx[4] = {0, 0, -1, 1};
        for (int k = 0; k < 4; ++k) {
          const int ny = y + dy[k], nx = x + dx[k];
          if (ny < 0 || nx < 0 || ny >= h.rows() || nx >= h.cols()) continue;
          rise = rise || h(ny, nx) > h(y, x) + p.rise_edge_m;  // NaN compares false
        }
      }
      const bool flagged = fused.obstacle(y, x) > p.obstacle_fraction;
      rises += rise ? 1 : 0;
      new_flags += (rise && !flagged) ? 1 : 0;
      ASSERT_EQ(mask(y, x), (flagged || rise) ? 1 : 0) << y << "," << x;
    }
  }
  EXPECT_EQ(s.rise_edges, rises);
  EXPECT_GT(new_flags, 0);
  std::printf("rise edges: %ld cells, %ld of them not fused obstacles; slope > 1: %ld\n", rises, new_flags,
              static_cast<long>((mapper.slope() > 1.0f).count()));
}

/// Several scans with motion: the same real scan at shifted poses (0.3 m per scan, some yaw), n = 3
/// so scans expire, on a 256² map. The whole map equals the naive recomputation from the per-scan
/// layers: fusion, direct 2D normalized convolution, gradient, default cost and inflation.
TEST(TerrainMapperRellis, MovingScansEqualNaiveRecomputation) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_vlp32c_000104.bin");
  const PointCloud cloud = load_rellis(path);
  TerrainMapperParams p;
  p.grid.size_cells = 256;
  p.grid.roi_size_cells = 200;  // the ROI moves inside the wrapping map
  p.scans = 3;
  p.cost_map.inflation.robot_radius_m = 0.5;
  TerrainMapper<> mapper(p);
  std::vector<NaiveScan> scans;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Isometry3f pose =
        sensor_pose(10.0f + 0.3f * static_cast<float>(k), -4.0f + 0.13f * static_cast<float>(k),
                    1.1f + 0.02f * static_cast<float>(k), 0.05f * static_cast<float>(k));
    const TerrainMapperStats& s = mapper.update(cloud.points(), pose);
    ASSERT_TRUE(s.pose_valid);
    scans.push_back(rasterize_alone(p, cloud, pose));
  }
  const GridGeometry& g = mapper.geometry();
  ASSERT_EQ(g.width, 200);
  const NaiveFused f = fuse_naive(scans, p.scans, g);
  const FusedLayers& fused = mapper.fused();
  for (Eigen::Index i = 0; i < f.max_h.size(); ++i) {
    ASSERT_TRUE(close(fused.max_height_m(i), f.max_h(i), 2e-6))
        << i << ": " << fused.max_height_m(i) << " vs " << f.max_h(i);
    ASSERT_TRUE(close(fused.min_height_m(i), f.min_h(i), 2e-6)) << i;
    ASSERT_TRUE(close(fused.certainty(i), f.certainty(i), 2e-6)) << i;
    ASSERT_TRUE(close(fused.obstacle(i), f.obstacle(i), 2e-6)) << i;
  }
  // Filling from the naive fused layers (rounded to float as the library publishes them).
  const GridArray<float> fh = f.max_h.cast<float>(), fc = f.certainty.cast<float>();
  Grid hf, cf, support;
  fill_naive(fh, fc, p.fill, hf, cf, support);
  const Grid slope = slope_naive(hf, p.grid.resolution_m);
  Grid raw(g.height, g.width);
  for (Eigen::Index i = 0; i < raw.size(); ++i) {
    raw(i) = default_cost_naive(p.cost, hf(i), cf(i), slope(i), f.max_h(i) - f.min_h(i),
                                f.obstacle(i) > p.obstacle_fraction);
  }
  InflationParams ip = p.cost_map.inflation;
  ip.resolution_m = p.grid.resolution_m;
  const Grid expected = inflate_naive(raw, ip);

  long compared = 0, borderline = 0;
  for (Eigen::Index y = 0; y < g.height; ++y) {
    for (Eigen::Index x = 0; x < g.width; ++x) {
      // A cell whose support is within rounding of min_support may go either way, and so may the
      // slope / cost of its neighbours: skip the 5 x 5 around such cells.
      bool near_threshold = false;
      for (Eigen::Index dy = -2; dy <= 2 && !near_threshold; ++dy) {
        for (Eigen::Index dx = -2; dx <= 2; ++dx) {
          const Eigen::Index yy = y + dy, xx = x + dx;
          if (yy < 0 || xx < 0 || yy >= g.height || xx >= g.width) continue;
          if (std::abs(support(yy, xx) - p.fill.min_support) < 1e-5) near_threshold = true;
        }
      }
      if (near_threshold) {
        ++borderline;
        continue;
      }
      ++compared;
      ASSERT_TRUE(close(mapper.height_filled()(y, x), hf(y, x), 1e-4)) << x << "," << y;
      ASSERT_TRUE(close(mapper.certainty_filled()(y, x), cf(y, x), 1e-4)) << x << "," << y;
      ASSERT_TRUE(close(mapper.slope()(y, x), slope(y, x), 2e-3))
          << x << "," << y << ": " << mapper.slope()(y, x) << " vs " << slope(y, x);
      ASSERT_TRUE(close(mapper.cost()(y, x), expected(y, x), 2e-3))
          << x << "," << y << ": " << mapper.cost()(y, x) << " vs " << expected(y, x);
    }
  }
  std::printf("compared %ld cells, %ld near the support threshold skipped\n", compared, borderline);
  EXPECT_LT(borderline, compared / 100);
  EXPECT_GT((mapper.fused().obstacle > 0).count(), 50);
}

}  // namespace
}  // namespace offroad
