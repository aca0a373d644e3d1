// offroad_replay's figures (Cairo, examples/common/figure.hpp): one per frame and the overview.
// The cost is shown as log(1 + cost) from 0 to the obstacle cost, so terrain costs (0..~10) and
// obstacle costs (100) both read; lethal cells are red, unknown cells grey.

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "common/figure.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "replay/replay.hpp"

namespace offroad::replay {
namespace {

using examples::Figure;
using examples::LegendEntry;
using examples::LegendMark;
using examples::Rgb;

constexpr Rgb kTrajectoryPink{255, 120, 220};  // pink: visible on the map and on the white panel
constexpr Rgb kPathCyan{0, 200, 255};
constexpr Rgb kChosenOrange{255, 140, 0};
constexpr Rgb kCandidateYellow{215, 200, 40};
constexpr Rgb kVehicleGreen{40, 220, 60};
constexpr Rgb kDrivenLethalMagenta = examples::kObstacleMagenta;

/// The cost map drawn as every figure of the tool shows it: log(1 + cost) with its colour bar,
/// lethal cells red and unknown cells (NaN in `unknown_where_nan`) grey.
void draw_cost(Figure& figure, const GridArray<float>& cost, const GridArray<float>& unknown_where_nan,
               float obstacle_cost) {
  examples::RenderOptions render;
  render.min_value = 0.0f;
  render.max_value = std::log1p(obstacle_cost);
  const GridArray<float> shown = cost.min(obstacle_cost).log1p();
  figure.grid(shown, render);
  figure.mask(unknown_where_nan.isNaN().cast<float>(), examples::kUnknownGrey);
  figure.mask(cost.isInf().cast<float>(), examples::kRed);
  figure.colour_bar(examples::Colormap::kViridis, 0.0f, *render.max_value, "log(1 + cost)");
}

/// The cells of `g` within `half_m` of `centre` (clamped to the map), as a sub-grid.
struct Window {
  GridGeometry geometry;
  int x0 = 0, y0 = 0;
};
Window window_around(const GridGeometry& g, const Eigen::Vector2d& centre, double half_m) {
  const Eigen::Vector2i lo = g.cell_of(centre.x() - half_m, centre.y() - half_m);
  const Eigen::Vector2i hi = g.cell_of(centre.x() + half_m, centre.y() + half_m);
  Window w;
  w.x0 = std::clamp(lo.x(), 0, g.width - 1);
  w.y0 = std::clamp(lo.y(), 0, g.height - 1);
  w.geometry = g;
  w.geometry.origin_gx += w.x0;
  w.geometry.origin_gy += w.y0;
  w.geometry.width = std::clamp(hi.x(), 0, g.width - 1) - w.x0 + 1;
  w.geometry.height = std::clamp(hi.y(), 0, g.height - 1) - w.y0 + 1;
  return w;
}

int scale_for(const GridGeometry& g) { return std::max(1, 768 / std::max(g.width, g.height)); }

}  // namespace

void write_frame_figure(const FrameView& v, const std::string& path) {
  const Window w = window_around(v.geometry, v.base, v.window_m);
  const GridGeometry& g = w.geometry;
  Figure figure(g, scale_for(g));
  draw_cost(figure, v.cost->block(w.y0, w.x0, g.height, g.width), v.height->block(w.y0, w.x0, g.height, g.width),
            v.obstacle_cost);
  for (const auto& candidate : v.candidates) figure.polyline(candidate, kCandidateYellow, 1.0, false, 0.7);
  if (!v.path.empty()) figure.polyline(v.path, kPathCyan, 2.0);
  figure.polyline(v.ahead, kTrajectoryPink, 2.0, true);
  if (!v.chosen.empty()) figure.polyline(v.chosen, kChosenOrange, 3.0);
  figure.dot(v.base.x(), v.base.y(), kVehicleGreen, 5.0);
  figure.dot(v.goal.x(), v.goal.y(), kTrajectoryPink, 4.0);
  for (const std::string& line : v.caption) figure.title(line);
  figure.legend({{"recorded trajectory ahead", kTrajectoryPink, LegendMark::kDashedLine},
                 {"A* path", kPathCyan, LegendMark::kLine},
                 {"chosen trajectory", kChosenOrange, LegendMark::kLine},
                 {"other kept candidates", kCandidateYellow, LegendMark::kLine},
                 {"vehicle", kVehicleGreen, LegendMark::kDot},
                 {"goal (30 m ahead)", kTrajectoryPink, LegendMark::kDot},
                 {"lethal", examples::kRed, LegendMark::kSwatch},
                 {"unknown (no height)", examples::kUnknownGrey, LegendMark::kSwatch}});
  figure.scale_bar();
  figure.write_png(path);
}

Overview::Overview(const std::vector<Eigen::Vector2d>& trajectory, double resolution_m, double margin_m)
    : trajectory_(trajectory) {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector2d hi = -lo;
  for (const Eigen::Vector2d& p : trajectory_) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (trajectory_.empty()) lo = hi = Eigen::Vector2d::Zero();
  lo.array() -= margin_m;
  hi.array() += margin_m;
  // At most 1024 cells a side: long drives get coarser cells.
  const double extent = std::max(hi.x() - lo.x(), hi.y() - lo.y());
  geometry_.resolution_m = std::max(resolution_m, extent / 1024.0);
  geometry_.origin_gx = static_cast<std::int64_t>(std::floor(lo.x() / geometry_.resolution_m));
  geometry_.origin_gy = static_cast<std::int64_t>(std::floor(lo.y() / geometry_.resolution_m));
  geometry_.width = static_cast<int>(std::ceil((hi.x() - lo.x()) / geometry_.resolution_m)) + 1;
  geometry_.height = static_cast<int>(std::ceil((hi.y() - lo.y()) / geometry_.resolution_m)) + 1;
  cost_ = GridArray<float>::Constant(geometry_.height, geometry_.width, std::numeric_limits<float>::quiet_NaN());
}

void Overview::add(const GridArray<float>& costs, const GridArray<float>& height, const GridGeometry& g,
                   const Eigen::Vector2d& centre, double radius_m) {
  // The newest frame's value of each overview cell: its highest cost among the map cells in it.
  std::vector<char> touched(static_cast<std::size_t>(cost_.size()), 0);
  for (int iy = 0; iy < g.height; ++iy) {
    for (int ix = 0; ix < g.width; ++ix) {
      const float c = costs(iy, ix);
      const Eigen::Vector2d xy = g.cell_center(ix, iy);
      if (std::isnan(c) || std::isnan(height(iy, ix)) || (xy - centre).norm() > radius_m) continue;
      const Eigen::Vector2i o = geometry_.cell_of(xy.x(), xy.y());
      if (!geometry_.contains(o.x(), o.y())) continue;
      float& cell = cost_(o.y(), o.x());
      char& fresh = touched[static_cast<std::size_t>(o.y()) * static_cast<std::size_t>(geometry_.width) +
                            static_cast<std::size_t>(o.x())];
      cell = fresh ? std::max(cell, c) : c;
      fresh = 1;
    }
  }
}

void Overview::write(const std::string& path, float obstacle_cost, const std::vector<std::string>& caption) const {
  Figure figure(geometry_, scale_for(geometry_));
  draw_cost(figure, cost_, cost_, obstacle_cost);
  figure.polyline(trajectory_, kTrajectoryPink, 2.0, true);
  for (const Eigen::Vector2d& p : driven_lethal_) figure.dot(p.x(), p.y(), kDrivenLethalMagenta, 3.0);
  if (!trajectory_.empty()) {
    figure.dot(trajectory_.front().x(), trajectory_.front().y(), kVehicleGreen, 5.0);
    figure.dot(trajectory_.back().x(), trajectory_.back().y(), kTrajectoryPink, 5.0);
  }
  for (const std::string& line : caption) figure.title(line);
  figure.legend({{"recorded trajectory", kTrajectoryPink, LegendMark::kDashedLine},
                 {"start", kVehicleGreen, LegendMark::kDot},
                 {"end", kTrajectoryPink, LegendMark::kDot},
                 {"driven cell called lethal", kDrivenLethalMagenta, LegendMark::kDot},
                 {"lethal", examples::kRed, LegendMark::kSwatch},
                 {"never mapped", examples::kUnknownGrey, LegendMark::kSwatch}});
  figure.scale_bar();
  figure.write_png(path);
}

}  // namespace offroad::replay
