#pragma once
// Figures for the offroad tools and examples (not part of the header-only library, which needs
// only Eigen): a map drawn as a colour-mapped grid with overlays in world coordinates, beside a
// panel of text (title, legend, colour bar, scale bar). Drawn with Cairo, which writes the PNG.

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "offroad/core/grid_geometry.hpp"

namespace offroad::examples {

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  friend bool operator==(const Rgb& p, const Rgb& q) { return p.r == q.r && p.g == q.g && p.b == q.b; }
  friend bool operator!=(const Rgb& p, const Rgb& q) { return !(p == q); }
};

/// Colour of unknown (NaN) cells: a neutral grey that neither colour map produces.
inline constexpr Rgb kUnknownGrey{128, 128, 128};
/// Colour for obstacle overlays: magenta, absent from viridis.
inline constexpr Rgb kObstacleMagenta{255, 0, 200};
inline constexpr Rgb kBlack{0, 0, 0};
inline constexpr Rgb kWhite{255, 255, 255};
inline constexpr Rgb kRed{230, 25, 25};

/// An RGB8 image, row 0 at the top (what read_png() and Figure::to_image() return).
class Image {
 public:
  Image() = default;
  Image(int width, int height, Rgb fill = kBlack);

  int width() const { return width_; }
  int height() const { return height_; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  /// Sets pixel (x, y), x to the right and y down; pixels outside the image are ignored.
  void set(int x, int y, Rgb colour);
  /// Pixel (x, y); black outside the image.
  Rgb at(int x, int y) const;
  /// Interleaved R, G, B bytes, row-major from the top row.
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<std::uint8_t> bytes_;
};

/// Reads a PNG (any PNG Cairo reads) as RGB; throws offroad::Error naming the file.
Image read_png(const std::string& path);

enum class Colormap {
  kViridis,  ///< perceptually uniform, dark purple (low) to yellow (high)
  kGray,     ///< black (low) to white (high)
};

/// Colour of `t` in [0, 1] (clamped); NaN gives kUnknownGrey.
Rgb colour_of(Colormap map, float t);

/// How Figure::grid() maps values to colours.
struct RenderOptions {
  Colormap colormap = Colormap::kViridis;
  /// Value range mapped to [0, 1]; when absent, the finite minimum / maximum of the grid.
  std::optional<float> min_value;
  std::optional<float> max_value;
};

/// Finite minimum and maximum of a grid; (0, 0) when no cell is finite.
std::pair<float, float> finite_range(const GridArray<float>& grid);

enum class LegendMark { kLine, kDashedLine, kSwatch, kDot };

/// One row of a legend: a mark in `colour` and its label.
struct LegendEntry {
  std::string label;
  Rgb colour;
  LegendMark mark = LegendMark::kSwatch;
};

/// A figure of a map: the grid area (geometry.width x geometry.height cells at `scale` px per
/// cell, +y up: cell row iy = 0 at the bottom) at the top left, and a side panel `panel_px` wide on
/// the right for the title, legend, colour bars and scale bar. Drawing in world coordinates (metres
/// in the geometry's frame) is clipped to the grid area and happens in call order (later on top).
/// The panel is laid out when the figure is written, always in the order title, legend, colour
/// bars, with the scale bar at its bottom; the figure is as tall as the grid or as the panel's
/// contents need, whichever is more. Without a panel (panel_px = 0) only the scale bar is drawn,
/// in the grid's corner. Text is DejaVu Sans (Debian's fonts-dejavu-core) through
/// Cairo's toy text API, with fixed font options, so the same calls give the same bytes.
class Figure {
 public:
  /// Throws offroad::InvalidParameter for an empty geometry, scale < 1 or panel_px < 0.
  Figure(const GridGeometry& geometry, int scale = 1, int panel_px = 260);
  ~Figure();
  Figure(Figure&&) noexcept;
  Figure& operator=(Figure&&) noexcept;
  Figure(const Figure&) = delete;
  Figure& operator=(const Figure&) = delete;

  int width_px() const;
  /// The grid's height or the panel's, whichever is more (it grows as the panel is filled).
  int height_px() const;
  const GridGeometry& geometry() const { return geometry_; }
  int scale() const { return scale_; }

  /// Continuous pixel coordinates (x right, y down) of world point (x, y).
  Eigen::Vector2d to_pixel(double x, double y) const;

  /// Paints every cell of `values` (geometry.height x geometry.width, [iy, ix]) through the colour
  /// map over the options' range; NaN cells are kUnknownGrey and +-inf cells the end colours.
  /// Throws offroad::InvalidParameter when the grid's size is not the geometry's.
  void grid(const GridArray<float>& values, const RenderOptions& options);
  /// Paints every cell in the colour `colour_of_value(value)` (NaN included), for colourings no
  /// colour map gives (the demo's cost shades); the same size check as grid().
  void cells(const GridArray<float>& values, const std::function<Rgb(float)>& colour_of_value);
  /// Paints the cells whose value is > 0.5 (an obstacle layer; +inf, a lethal cost, included) in
  /// `colour`, blended with what is there by `alpha` in [0, 1].
  void mask(const GridArray<float>& mask, Rgb colour, double alpha = 1.0);

  /// A line through the points (world metres) with round joins; a non-finite point breaks it.
  void polyline(const std::vector<Eigen::Vector2d>& world_xy, Rgb colour, double width_px = 2.0, bool dashed = false,
                double alpha = 1.0);
  /// A circle of radius_m around (x, y): filled, or its outline `width_px` wide.
  void circle(double x, double y, double radius_m, Rgb colour, bool filled, double width_px = 1.5);
  /// An axis-aligned ellipse with semi-axes rx_m, ry_m around (x, y); as circle() otherwise.
  void ellipse(double x, double y, double rx_m, double ry_m, Rgb colour, bool filled, double width_px = 1.5);
  /// A filled disc `radius_px` pixels in radius at world point (x, y) (start, goal, vehicle).
  void dot(double x, double y, Rgb colour, double radius_px = 4.0);

  /// A line of text at the top of the panel; the first is bold and larger. Long lines wrap.
  void title(const std::string& text);
  /// Adds rows to the legend (below the title).
  void legend(const std::vector<LegendEntry>& entries);
  /// A horizontal colour bar of the colour map from min_value to max_value, labelled `label`
  /// (name and units, e.g. "height (m)"), with the ends and the middle value under it.
  void colour_bar(Colormap map, float min_value, float max_value, const std::string& label);
  /// The same with any ramp: `ramp(t)` for t in [0, 1] gives the colour of min + t (max - min).
  void colour_bar(const std::function<Rgb(float)>& ramp, float min_value, float max_value, const std::string& label);
  /// A black bar of length_m (when 0: the largest 1, 2 or 5 x 10^k m up to a fifth of the map's
  /// width that fits), exactly round(length_m / resolution * scale) pixels long, labelled e.g.
  /// "10 m": at the bottom of the panel when it fits there, else in the grid's bottom-left corner.
  void scale_bar(double length_m = 0.0);

  /// The whole figure, panel included, as it would be written.
  Image to_image() const;
  /// Writes the PNG to path + ".partial", renamed into place when complete; throws offroad::Error
  /// naming the file.
  void write_png(const std::string& path) const;

 private:
  /// The map's drawing surface (defined in figure.cpp, so Cairo stays out of this header).
  struct Canvas;
  struct ColourBar {
    std::function<Rgb(float)> ramp;
    float min_value = 0.0f;
    float max_value = 0.0f;
    std::string label;
  };

  GridGeometry geometry_;
  int scale_ = 1;
  int panel_px_ = 0;
  std::unique_ptr<Canvas> canvas_;
  std::vector<std::string> titles_;
  std::vector<LegendEntry> legend_;
  std::vector<ColourBar> colour_bars_;
  std::optional<double> scale_bar_m_;

  friend struct FigurePanel;
};

}  // namespace offroad::examples
