/// \file
/// libFuzzer target: scan ingestion. Bytes become up to four scans of up to 48 points (NaN, ±Inf,
/// all-zero, 1e6, 1e30, denormal and ordinary coordinates) with poses (NaN, 1e30, far jumps,
/// arbitrary quaternions) fed to a small offroad::TerrainMapper (16 to 32 cells, random resolution,
/// ROI, ring size, ROI radius and coordinate limit, and sometimes the replace-the-newest and
/// rise-edge options). After every update:
///  - a non-finite or absurd pose changes nothing (every published layer bit for bit) and counts
///    every point as invalid; a finite pose within 1e12 m is accepted;
///  - the counts add up: points_in = N = used + rejected, rejected = invalid + outside the ROI,
///    and invalid is exactly the points with a NaN/Inf/too large coordinate or all zero (counted
///    here independently); observed cells <= used points, obstacle cells <= observed cells;
///  - no cell is invented: with no usable point ever, every cell is unknown; with one scan in the
///    ring, the known cells are exactly the scan's observed cells; with n, at most the sum of the
///    observed cells of the n scans held (a replacement takes the newest one's place), and the
///    ring holds exactly those;
///  - known cells have finite heights inside the range of the points' world z (computed here in
///    double), min <= max, certainty and obstacle fraction in [0, 1]; unknown cells have NaN
///    heights; the filled height is NaN or inside the same range; slopes are NaN or >= 0;
///  - every cost is finite and >= 0, or +inf (lethal): never NaN or -inf.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <deque>
#include <limits>
#include <vector>

#include "fuzz_check.hpp"
#include "fuzz_input.hpp"
#include "offroad/compose/terrain_mapper.hpp"
#include "offroad/core/error.hpp"

namespace {

using PointMatrix = Eigen::Matrix<float, Eigen::Dynamic, 4, Eigen::RowMajor>;

OFFROAD_FUZZ_REFERENCE bool same_bits(const offroad::GridArray<float>& a, const offroad::GridArray<float>& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(float) * static_cast<std::size_t>(a.size())) == 0;
}

struct Layers {
  offroad::GridArray<float> max_h, min_h, certainty, obstacle, filled, cost;
  explicit Layers(const offroad::TerrainMapper<>& m)
      : max_h(m.fused().max_height_m),
        min_h(m.fused().min_height_m),
        certainty(m.fused().certainty),
        obstacle(m.fused().obstacle),
        filled(m.height_filled()),
        cost(m.cost()) {}
  OFFROAD_FUZZ_REFERENCE bool same(const offroad::TerrainMapper<>& m) const {
    return same_bits(max_h, m.fused().max_height_m) && same_bits(min_h, m.fused().min_height_m) &&
           same_bits(certainty, m.fused().certainty) && same_bits(obstacle, m.fused().obstacle) &&
           same_bits(filled, m.height_filled()) && same_bits(cost, m.cost());
  }
};

OFFROAD_FUZZ_REFERENCE void check_layers(const offroad::TerrainMapper<>& m, double z_lo, double z_hi,
                                         std::size_t max_known) {
  const offroad::FusedLayers& f = m.fused();
  const Eigen::Index n = f.certainty.size();
  std::size_t known = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const float c = f.certainty.data()[i];
    const float hi = f.max_height_m.data()[i];
    const float lo = f.min_height_m.data()[i];
    OFFROAD_FUZZ_CHECK(c >= 0.0f && c <= 1.0f + 1e-5f, "certainty outside [0, 1]");
    const float ob = f.obstacle.data()[i];
    OFFROAD_FUZZ_CHECK(ob >= 0.0f && ob <= 1.0f + 1e-5f, "obstacle fraction outside [0, 1]");
    if (c > 0.0f) {
      ++known;
      OFFROAD_FUZZ_CHECK(std::isfinite(hi) && std::isfinite(lo), "a known cell with a non-finite height");
      const double tol = 1e-5 * (std::abs(z_lo) + std::abs(z_hi)) + 1e-4;
      OFFROAD_FUZZ_CHECK(hi >= z_lo - tol && hi <= z_hi + tol && lo >= z_lo - tol && lo <= z_hi + tol,
                         "a fused height outside the range of the points' z");
      OFFROAD_FUZZ_CHECK(lo <= hi + tol, "fused min above fused max");
    } else {
      OFFROAD_FUZZ_CHECK(std::isnan(hi) && std::isnan(lo), "an unknown cell with a height");
      OFFROAD_FUZZ_CHECK(ob == 0.0f, "an unknown cell with an obstacle fraction");
    }
    const float filled = m.height_filled().data()[i];
    if (!std::isnan(filled)) {
      const double tol = 1e-5 * (std::abs(z_lo) + std::abs(z_hi)) + 1e-4;
      if (!(filled >= z_lo - tol && filled <= z_hi + tol)) {
        std::fprintf(stderr, "cell %ld: filled %.9g, fused max %.9g min %.9g certainty %.9g, z range [%.17g, %.17g]\n",
                     static_cast<long>(i), static_cast<double>(filled), static_cast<double>(hi),
                     static_cast<double>(lo), static_cast<double>(c), z_lo, z_hi);
        for (Eigen::Index j = 0; j < n; ++j) {
          if (f.certainty.data()[j] > 0.0f) {
            std::fprintf(stderr, "  known %ld: max %.9g certainty %.9g\n", static_cast<long>(j),
                         static_cast<double>(f.max_height_m.data()[j]), static_cast<double>(f.certainty.data()[j]));
          }
        }
      }
      OFFROAD_FUZZ_CHECK(filled >= z_lo - tol && filled <= z_hi + tol, "a filled height outside the points' z");
    }
    const float cf = m.certainty_filled().data()[i];
    OFFROAD_FUZZ_CHECK(cf >= 0.0f && cf <= 1.0f + 1e-5f, "filled certainty outside [0, 1]");
    const float slope = m.slope().data()[i];
    // +inf is a fair slope for a 1e30 m step (its square overflows float); NaN means unknown.
    OFFROAD_FUZZ_CHECK(std::isnan(slope) || slope >= 0.0f, "slope negative");
    const float cost = m.cost().data()[i];
    OFFROAD_FUZZ_CHECK((std::isfinite(cost) && cost >= 0.0f) || cost == offroad::kLethalCost,
                       "a cost that is NaN, -inf or negative");
  }
  OFFROAD_FUZZ_CHECK(known <= max_known, "more known cells than the ring's scans observed");
  const offroad::CostView view = m.cost_view();
  OFFROAD_FUZZ_CHECK(view.width() == m.cost().cols() && view.height() == m.cost().rows(), "cost view size");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  offroad_fuzz::FuzzInput in(data, size);
  offroad::TerrainMapperParams params;
  const std::uint8_t setup = in.u8();
  const int sizes[4] = {16, 24, 32, 17};
  const double resolutions[4] = {0.5, 0.2, 1.0, 0.25};
  params.grid.size_cells = sizes[setup & 3u];
  params.grid.resolution_m = resolutions[(setup >> 2) & 3u];
  params.grid.roi_size_cells = (setup & 16u) ? params.grid.size_cells - 3 : 0;
  params.scans = 1 + ((setup >> 5) & 3u);
  const std::uint8_t limits = in.u8();
  const double radii[4] = {25.0, 3.0, 0.4, 1e6};
  const float coordinate_limits[4] = {1000.0f, 40.0f, 1000.0f, 1e30f};
  params.rasterizer.roi_radius_m = radii[limits & 3u];
  params.rasterizer.max_abs_coordinate_m = coordinate_limits[(limits >> 2) & 3u];
  params.rasterizer.obstacle_threshold_m = (limits & 16u) ? 0.0f : 0.5f;
  params.fill.radius_cells = 1 + ((limits >> 5) & 3u);
  // The options (off in the default): scans within 1 m of the last pushed one replace the newest,
  // and the feet of 0.2 m rises are obstacles.
  params.min_push_distance_m = (setup & 128u) ? 1.0 : 0.0;
  params.rise_edge_m = (limits & 128u) ? 0.2f : std::numeric_limits<float>::infinity();
  const float lim = params.rasterizer.max_abs_coordinate_m;

  static offroad::TerrainMapperParams last_params;
  static offroad::TerrainMapper<>* mapper_cache = nullptr;
  // Building a mapper allocates every layer: reuse it while the parameters repeat (clear() gives
  // the state of a fresh one, which the checks below rely on).
  auto same_params = [](const offroad::TerrainMapperParams& a, const offroad::TerrainMapperParams& b) {
    return a.grid.size_cells == b.grid.size_cells && a.grid.resolution_m == b.grid.resolution_m &&
           a.grid.roi_size_cells == b.grid.roi_size_cells && a.scans == b.scans &&
           a.rasterizer.roi_radius_m == b.rasterizer.roi_radius_m &&
           a.rasterizer.max_abs_coordinate_m == b.rasterizer.max_abs_coordinate_m &&
           a.rasterizer.obstacle_threshold_m == b.rasterizer.obstacle_threshold_m &&
           a.fill.radius_cells == b.fill.radius_cells && a.min_push_distance_m == b.min_push_distance_m &&
           a.rise_edge_m == b.rise_edge_m;
  };
  if (mapper_cache == nullptr || !same_params(params, last_params)) {
    delete mapper_cache;
    mapper_cache = new offroad::TerrainMapper<>(params);
    last_params = params;
  } else {
    mapper_cache->clear();
  }
  offroad::TerrainMapper<>& mapper = *mapper_cache;

  double z_lo = std::numeric_limits<double>::infinity();
  double z_hi = -std::numeric_limits<double>::infinity();
  std::deque<std::size_t> observed;  // cells_observed of the scans in the ring, newest last
  check_layers(mapper, z_lo, z_hi, 0);

  PointMatrix points;
  Eigen::Vector3d t_prev(0.0, 0.0, 0.0);
  for (int scan = 0; scan < 4 && !in.empty(); ++scan) {
    // Pose: a step from the previous translation (sometimes a jump or a wild value).
    const std::uint8_t pose_mode = in.u8();
    Eigen::Vector3d t;
    for (int k = 0; k < 3; ++k) t[k] = (pose_mode & 1u) ? in.real(1e3) : t_prev[k] + in.real(3.0);
    Eigen::Quaterniond q(1.0, 0.0, 0.0, 0.0);
    if (pose_mode & 2u) q = Eigen::Quaterniond(in.real(1.0), in.real(1.0), in.real(1.0), in.real(1.0)).normalized();
    Eigen::Isometry3f pose = Eigen::Isometry3f::Identity();
    pose.linear() = q.toRotationMatrix().cast<float>();
    pose.translation() = t.cast<float>();
    const Eigen::Matrix3d rot = pose.linear().cast<double>();
    const Eigen::Vector3d trans = pose.translation().cast<double>();

    const int count = in.range(0, 48);
    points.resize(count, 4);
    for (int i = 0; i < count; ++i) {
      points(i, 0) = in.real_f(20.0);
      points(i, 1) = in.real_f(20.0);
      points(i, 2) = in.real_f(4.0);
      points(i, 3) = 0.0f;
    }
    // Independent count of invalid points, and the z range of the usable ones.
    std::size_t invalid = 0;
    double scan_lo = std::numeric_limits<double>::infinity();
    double scan_hi = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i) {
      const float x = points(i, 0), y = points(i, 1), z = points(i, 2);
      const bool ok =
          std::abs(x) <= lim && std::abs(y) <= lim && std::abs(z) <= lim && !(x == 0.0f && y == 0.0f && z == 0.0f);
      if (!ok) {
        ++invalid;
        continue;
      }
      const double zw = rot.row(2).dot(Eigen::Vector3d(x, y, z)) + trans.z();
      scan_lo = std::min(scan_lo, zw);
      scan_hi = std::max(scan_hi, zw);
    }

    const Layers before(mapper);
    const Eigen::Map<const PointMatrix> view(points.data(), points.rows(), 4);
    const offroad::TerrainMapperStats& st = mapper.update(view, pose);
    const offroad::ScanStats& s = st.scan;
    const auto n = static_cast<std::size_t>(count);
    OFFROAD_FUZZ_CHECK(s.points_in == n, "points_in != N");
    OFFROAD_FUZZ_CHECK(s.points_used + s.points_rejected == s.points_in, "used + rejected != points_in");
    const bool finite_pose = pose.matrix().allFinite();
    if (!finite_pose) OFFROAD_FUZZ_CHECK(!st.pose_valid, "a non-finite pose was accepted");
    // Heights beyond max_abs_pose_height_m are rejected on purpose (they overflowed the hole
    // filling); within that and 1e12 m horizontally a finite pose must be used.
    const bool sane_height = std::abs(pose.translation().z()) <= offroad::ScanRasterizerParams{}.max_abs_pose_height_m;
    if (finite_pose && !sane_height) OFFROAD_FUZZ_CHECK(!st.pose_valid, "an absurd pose height was accepted");
    if (finite_pose && sane_height && std::abs(trans.x()) < 1e12 && std::abs(trans.y()) < 1e12) {
      OFFROAD_FUZZ_CHECK(st.pose_valid, "a finite pose within 1e12 m was rejected");
    }
    OFFROAD_FUZZ_CHECK(st.pose_valid == s.pose_valid, "the two pose_valid flags differ");
    if (!st.pose_valid) {
      OFFROAD_FUZZ_CHECK(s.points_invalid == n && s.points_used == 0 && s.cells_observed == 0,
                         "a rejected pose did not count every point as invalid");
      OFFROAD_FUZZ_CHECK(before.same(mapper), "a rejected pose changed the map");
      continue;
    }
    t_prev = trans;
    OFFROAD_FUZZ_CHECK(s.points_invalid == invalid, "points_invalid != NaN/Inf/huge/all-zero points");
    OFFROAD_FUZZ_CHECK(s.points_invalid + s.points_outside_roi == s.points_rejected,
                       "invalid + outside ROI != rejected");
    OFFROAD_FUZZ_CHECK(s.cells_observed <= s.points_used, "more observed cells than used points");
    OFFROAD_FUZZ_CHECK((s.cells_observed == 0) == (s.points_used == 0), "used points without observed cells");
    OFFROAD_FUZZ_CHECK(s.obstacle_cells <= s.cells_observed, "more obstacle cells than observed cells");
    if (s.points_used > 0) {
      z_lo = std::min(z_lo, scan_lo);
      z_hi = std::max(z_hi, scan_hi);
    }
    // A scan without data changes nothing (the ring does not age): it is not one of the n held.
    OFFROAD_FUZZ_CHECK(st.updated == (s.cells_observed > 0), "updated != the scan observed cells");
    if (!st.updated) {
      OFFROAD_FUZZ_CHECK(before.same(mapper), "a scan without data changed the map");
      continue;
    }
    // A replacement takes the newest scan's place (min_push_distance_m); a push ages the ring.
    OFFROAD_FUZZ_CHECK(!st.replaced_newest || !observed.empty(), "replaced the newest scan of an empty ring");
    if (st.replaced_newest) observed.pop_back();
    observed.push_back(s.cells_observed);
    if (observed.size() > static_cast<std::size_t>(params.scans)) observed.pop_front();
    OFFROAD_FUZZ_CHECK(mapper.ring().scans_held() == static_cast<int>(observed.size()), "scans held != pushes kept");
    std::size_t max_known = 0;
    for (const std::size_t c : observed) max_known += c;
    check_layers(mapper, z_lo, z_hi, max_known);
    if (params.scans == 1) {
      std::size_t known = 0;
      for (Eigen::Index i = 0; i < mapper.fused().certainty.size(); ++i)
        known += mapper.fused().certainty.data()[i] > 0.0f;
      OFFROAD_FUZZ_CHECK(known == s.cells_observed, "one-scan ring: known cells != the scan's observed cells");
    }
  }
  return 0;
}
