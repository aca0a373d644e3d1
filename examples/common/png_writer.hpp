#pragma once
// PNG output for the offroad tools and examples (not part of the header-only library, which needs
// only Eigen): an RGB image, colour maps, rendering of grids with +y up, and drawing primitives
// in pixel or world coordinates. Written through libpng.

#include <Eigen/Core>
#include <cstdint>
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

/// An RGB8 image, row 0 at the top.
class Image {
 public:
  Image() = default;
  Image(int width, int height, Rgb fill = kBlack);

  int width() const { return width_; }
  int height() const { return height_; }
  bool contains(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  /// Sets pixel (x, y), x to the right and y down; pixels outside the image are ignored, so
  /// drawings are clipped for free.
  void set(int x, int y, Rgb colour);
  Rgb at(int x, int y) const;
  /// Interleaved R, G, B bytes, row-major from the top row.
  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  int width_ = 0;
  int height_ = 0;
  std::vector<std::uint8_t> bytes_;
};

enum class Colormap {
  kViridis,  ///< perceptually uniform, dark purple (low) to yellow (high)
  kGray,     ///< black (low) to white (high)
};

/// Colour of `t` in [0, 1] (clamped); NaN gives kUnknownGrey.
Rgb colour_of(Colormap map, float t);

struct RenderOptions {
  Colormap colormap = Colormap::kViridis;
  /// Value range mapped to [0, 1]; when absent, the finite minimum / maximum of the grid.
  std::optional<float> min_value;
  std::optional<float> max_value;
  /// Pixels per cell side.
  int scale = 1;
};

/// Finite minimum and maximum of a grid; (0, 0) when no cell is finite.
std::pair<float, float> finite_range(const GridArray<float>& grid);

/// Renders grid(iy, ix) with +y up: cell row iy = 0 becomes the bottom of the image. NaN cells
/// are kUnknownGrey; +-inf cells take the end colours.
Image render_grid(const GridArray<float>& grid, const RenderOptions& options = {});

/// Paints every cell whose value is > 0.5 (an obstacle layer; +inf, a lethal cost, included)
/// in `colour`, with the same placement as render_grid(grid, {.scale = scale}).
void overlay_mask(Image& image, const GridArray<float>& mask, Rgb colour, int scale = 1);

/// Writes `image` to `path` as an 8-bit RGB PNG; the bytes go to `path + ".partial"` first and
/// are renamed into place only when complete. Throws offroad::Error naming the file on failure.
void write_png(const std::string& path, const Image& image);

/// Reads an 8-bit RGB PNG (any PNG libpng can convert); throws offroad::Error naming the file.
Image read_png(const std::string& path);

// ---- drawing in pixel coordinates (x right, y down); everything is clipped ----------------------

/// Bresenham line from (x0, y0) to (x1, y1), both ends included. Lines longer than 2^24 pixels
/// (far outside any figure) are not drawn.
void draw_line(Image& image, int x0, int y0, int x1, int y1, Rgb colour);
/// Every pixel whose centre lies within `radius_px` of (cx, cy) (pixel centres at integer + 0.5).
void fill_circle(Image& image, double cx, double cy, double radius_px, Rgb colour);

/// Drawing in world coordinates over an image rendered from a grid with `geometry` and `scale`
/// pixels per cell (+y up, as render_grid()).
class WorldCanvas {
 public:
  WorldCanvas(Image& image, const GridGeometry& geometry, int scale = 1);

  /// Continuous pixel coordinates (x right, y down, in pixel units) of world point (x, y).
  Eigen::Vector2d to_pixel_coordinates(double x, double y) const;
  /// The pixel containing world point (x, y).
  Eigen::Vector2i to_pixel(double x, double y) const;

  void point(double x, double y, Rgb colour);
  void line(double x0, double y0, double x1, double y1, Rgb colour);
  void polyline(const std::vector<Eigen::Vector2d>& points, Rgb colour);
  void filled_circle(double x, double y, double radius_m, Rgb colour);

 private:
  Image* image_;
  GridGeometry geometry_;
  int scale_;
};

}  // namespace offroad::examples
