// PNG output through libpng's simplified API (png_image_*), which reports errors by return value
// instead of longjmp, so no setjmp crosses C++ frames.
#include "common/png_writer.hpp"

#include <png.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "offroad/core/error.hpp"

namespace offroad::examples {

namespace {

// matplotlib's viridis sampled at t = 0, 0.1, ..., 1 (the published 11-step values, as given by
// e.g. R's viridisLite::viridis(11)); linear interpolation between them stays within a few
// units of the 256-entry table.
constexpr Rgb kViridis[11] = {{0x44, 0x01, 0x54}, {0x48, 0x25, 0x76}, {0x41, 0x44, 0x87}, {0x35, 0x60, 0x8d},
                              {0x2a, 0x78, 0x8e}, {0x21, 0x90, 0x8c}, {0x22, 0xa8, 0x84}, {0x43, 0xbf, 0x71},
                              {0x7a, 0xd1, 0x51}, {0xbb, 0xdf, 0x27}, {0xfd, 0xe7, 0x25}};

std::uint8_t lerp_byte(std::uint8_t a, std::uint8_t b, float f) {
  return static_cast<std::uint8_t>(std::lround(static_cast<float>(a) + (static_cast<float>(b) - a) * f));
}

}  // namespace

Image::Image(int width, int height, Rgb fill) : width_(std::max(width, 0)), height_(std::max(height, 0)) {
  bytes_.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 3);
  for (std::size_t i = 0; i < bytes_.size(); i += 3) {
    bytes_[i] = fill.r;
    bytes_[i + 1] = fill.g;
    bytes_[i + 2] = fill.b;
  }
}

void Image::set(int x, int y, Rgb colour) {
  if (!contains(x, y)) return;
  const std::size_t i =
      (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)) * 3;
  bytes_[i] = colour.r;
  bytes_[i + 1] = colour.g;
  bytes_[i + 2] = colour.b;
}

Rgb Image::at(int x, int y) const {
  if (!contains(x, y)) return {};
  const std::size_t i =
      (static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x)) * 3;
  return {bytes_[i], bytes_[i + 1], bytes_[i + 2]};
}

Rgb colour_of(Colormap map, float t) {
  if (std::isnan(t)) return kUnknownGrey;
  t = std::clamp(t, 0.0f, 1.0f);
  if (map == Colormap::kGray) {
    const auto v = static_cast<std::uint8_t>(std::lround(t * 255.0f));
    return {v, v, v};
  }
  const float s = t * 10.0f;
  const int k = std::min(static_cast<int>(s), 9);
  const float f = s - static_cast<float>(k);
  const Rgb& a = kViridis[k];
  const Rgb& b = kViridis[k + 1];
  return {lerp_byte(a.r, b.r, f), lerp_byte(a.g, b.g, f), lerp_byte(a.b, b.b, f)};
}

std::pair<float, float> finite_range(const GridArray<float>& grid) {
  float lo = 0.0f, hi = 0.0f;
  bool any = false;
  for (Eigen::Index i = 0; i < grid.size(); ++i) {
    const float v = grid.data()[i];
    if (!std::isfinite(v)) continue;
    lo = any ? std::min(lo, v) : v;
    hi = any ? std::max(hi, v) : v;
    any = true;
  }
  return {lo, hi};
}

Image render_grid(const GridArray<float>& grid, const RenderOptions& options) {
  const int scale = std::max(options.scale, 1);
  const auto [auto_lo, auto_hi] = finite_range(grid);
  const float lo = options.min_value.value_or(auto_lo);
  const float hi = options.max_value.value_or(auto_hi);
  const float span = hi > lo ? hi - lo : 1.0f;
  const int rows = static_cast<int>(grid.rows());
  const int cols = static_cast<int>(grid.cols());
  Image image(cols * scale, rows * scale);
  for (int iy = 0; iy < rows; ++iy) {
    const int top = (rows - 1 - iy) * scale;  // +y up
    for (int ix = 0; ix < cols; ++ix) {
      const float v = grid(iy, ix);
      const Rgb c = colour_of(options.colormap, std::isnan(v) ? v : (v - lo) / span);
      for (int dy = 0; dy < scale; ++dy) {
        for (int dx = 0; dx < scale; ++dx) image.set(ix * scale + dx, top + dy, c);
      }
    }
  }
  return image;
}

void overlay_mask(Image& image, const GridArray<float>& mask, Rgb colour, int scale) {
  scale = std::max(scale, 1);
  const int rows = static_cast<int>(mask.rows());
  for (int iy = 0; iy < rows; ++iy) {
    const int top = (rows - 1 - iy) * scale;
    for (int ix = 0; ix < static_cast<int>(mask.cols()); ++ix) {
      const float v = mask(iy, ix);
      if (!(v > 0.5f)) continue;
      for (int dy = 0; dy < scale; ++dy) {
        for (int dx = 0; dx < scale; ++dx) image.set(ix * scale + dx, top + dy, colour);
      }
    }
  }
}

void write_png(const std::string& path, const Image& image) {
  if (image.width() <= 0 || image.height() <= 0) throw Error(path + ": cannot write an empty image as PNG");
  const std::string temp = path + ".partial";
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.width());
  png.height = static_cast<png_uint_32>(image.height());
  png.format = PNG_FORMAT_RGB;
  errno = 0;
  const int ok = png_image_write_to_file(&png, temp.c_str(), 0, image.bytes().data(),
                                         static_cast<png_int_32>(image.width() * 3), nullptr);
  if (ok == 0) {
    const std::string message = png.message[0] != '\0' ? png.message : std::strerror(errno);
    png_image_free(&png);
    std::remove(temp.c_str());
    throw Error(path + ": cannot write PNG: " + message);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const int error_number = errno;
    std::remove(temp.c_str());
    throw Error(path + ": cannot rename the finished PNG into place: " + std::strerror(error_number));
  }
}

Image read_png(const std::string& path) {
  png_image png;
  std::memset(&png, 0, sizeof png);
  png.version = PNG_IMAGE_VERSION;
  if (png_image_begin_read_from_file(&png, path.c_str()) == 0) {
    const std::string message = png.message;
    png_image_free(&png);
    throw Error(path + ": cannot read PNG: " + message);
  }
  png.format = PNG_FORMAT_RGB;
  Image image(static_cast<int>(png.width), static_cast<int>(png.height));
  std::vector<std::uint8_t> bytes(PNG_IMAGE_SIZE(png));
  if (png_image_finish_read(&png, nullptr, bytes.data(), 0, nullptr) == 0) {
    const std::string message = png.message;
    png_image_free(&png);
    throw Error(path + ": cannot decode PNG: " + message);
  }
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      const std::size_t i = (static_cast<std::size_t>(y) * png.width + static_cast<std::size_t>(x)) * 3;
      image.set(x, y, {bytes[i], bytes[i + 1], bytes[i + 2]});
    }
  }
  return image;
}

void draw_line(Image& image, int x0, int y0, int x1, int y1, Rgb colour) {
  // Integer Bresenham over all octants; 64-bit error term so huge clipped lines cannot overflow.
  const std::int64_t dx = std::abs(static_cast<std::int64_t>(x1) - x0);
  const std::int64_t dy = -std::abs(static_cast<std::int64_t>(y1) - y0);
  const int sx = x0 < x1 ? 1 : -1;
  const int sy = y0 < y1 ? 1 : -1;
  std::int64_t err = dx + dy;
  // Lines far outside the image would take long to walk; callers draw map-sized figures, so cap.
  if (dx - dy > (std::int64_t{1} << 24)) return;
  for (;;) {
    image.set(x0, y0, colour);
    if (x0 == x1 && y0 == y1) break;
    const std::int64_t e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

void fill_circle(Image& image, double cx, double cy, double radius_px, Rgb colour) {
  if (!(radius_px >= 0.0) || !std::isfinite(cx) || !std::isfinite(cy)) return;
  const double r2 = radius_px * radius_px;
  const int y_begin = static_cast<int>(std::max(0.0, std::floor(cy - radius_px - 0.5)));
  const int y_end = static_cast<int>(std::min(static_cast<double>(image.height() - 1), std::ceil(cy + radius_px)));
  const int x_begin = static_cast<int>(std::max(0.0, std::floor(cx - radius_px - 0.5)));
  const int x_end = static_cast<int>(std::min(static_cast<double>(image.width() - 1), std::ceil(cx + radius_px)));
  for (int y = y_begin; y <= y_end; ++y) {
    for (int x = x_begin; x <= x_end; ++x) {
      const double ddx = x + 0.5 - cx;
      const double ddy = y + 0.5 - cy;
      if (ddx * ddx + ddy * ddy <= r2) image.set(x, y, colour);
    }
  }
}

WorldCanvas::WorldCanvas(Image& image, const GridGeometry& geometry, int scale)
    : image_(&image), geometry_(geometry), scale_(std::max(scale, 1)) {}

Eigen::Vector2d WorldCanvas::to_pixel_coordinates(double x, double y) const {
  const double per_metre = static_cast<double>(scale_) / geometry_.resolution_m;
  return {(x - geometry_.origin_x_m()) * per_metre,
          static_cast<double>(geometry_.height * scale_) - (y - geometry_.origin_y_m()) * per_metre};
}

Eigen::Vector2i WorldCanvas::to_pixel(double x, double y) const {
  const Eigen::Vector2d p = to_pixel_coordinates(x, y);
  // Clamp before converting so far-away points cannot overflow int.
  const auto to_int = [](double v) { return static_cast<int>(std::floor(std::clamp(v, -1e8, 1e8))); };
  return {to_int(p.x()), to_int(p.y())};
}

void WorldCanvas::point(double x, double y, Rgb colour) {
  const Eigen::Vector2i p = to_pixel(x, y);
  image_->set(p.x(), p.y(), colour);
}

void WorldCanvas::line(double x0, double y0, double x1, double y1, Rgb colour) {
  const Eigen::Vector2i a = to_pixel(x0, y0);
  const Eigen::Vector2i b = to_pixel(x1, y1);
  draw_line(*image_, a.x(), a.y(), b.x(), b.y(), colour);
}

void WorldCanvas::polyline(const std::vector<Eigen::Vector2d>& points, Rgb colour) {
  if (points.size() == 1) point(points[0].x(), points[0].y(), colour);
  for (std::size_t i = 1; i < points.size(); ++i) {
    line(points[i - 1].x(), points[i - 1].y(), points[i].x(), points[i].y(), colour);
  }
}

void WorldCanvas::filled_circle(double x, double y, double radius_m, Rgb colour) {
  const Eigen::Vector2d p = to_pixel_coordinates(x, y);
  fill_circle(*image_, p.x(), p.y(), radius_m * static_cast<double>(scale_) / geometry_.resolution_m, colour);
}

}  // namespace offroad::examples
