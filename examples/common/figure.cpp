// Figures through Cairo. The map is an RGB24 image surface exactly the size of the grid area, so
// world drawing is clipped by the surface itself; the panel is laid out and drawn on a copy of it
// when the figure is composed, which keeps write_png() const and every write identical.
#include "common/figure.hpp"

#include <cairo.h>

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

constexpr const char* kFontFace = "DejaVu Sans";
constexpr double kMarginPx = 12.0;
constexpr double kGapPx = 10.0;
constexpr double kTitleSizePx = 16.0;
constexpr double kTextSizePx = 12.0;
constexpr double kTickSizePx = 11.0;
constexpr double kMarkWidthPx = 24.0;
constexpr double kMarkHeightPx = 12.0;
constexpr double kColourBarHeightPx = 14.0;
constexpr double kScaleBarHeightPx = 6.0;
constexpr Rgb kOutlineGrey{90, 90, 90};
/// Cairo's image surfaces are at most 32767 pixels on a side.
constexpr int kMaxSidePx = 32767;
/// Circles larger than this (pixels) are skipped: Cairo's fixed-point coordinates end near 2^23.
constexpr double kMaxRadiusPx = 1e6;
constexpr double kTwoPi = 6.283185307179586;

std::uint8_t lerp_byte(std::uint8_t a, std::uint8_t b, float f) {
  return static_cast<std::uint8_t>(std::lround(static_cast<float>(a) + (static_cast<float>(b) - a) * f));
}

struct SurfaceDeleter {
  void operator()(cairo_surface_t* surface) const { cairo_surface_destroy(surface); }
};
struct ContextDeleter {
  void operator()(cairo_t* context) const { cairo_destroy(context); }
};
using SurfacePtr = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using ContextPtr = std::unique_ptr<cairo_t, ContextDeleter>;

SurfacePtr new_surface(int width, int height) {
  SurfacePtr surface(cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height));
  const cairo_status_t status = cairo_surface_status(surface.get());
  if (status != CAIRO_STATUS_SUCCESS) {
    throw Error("figure: cannot create a " + std::to_string(width) + " x " + std::to_string(height) +
                " image: " + cairo_status_to_string(status));
  }
  return surface;
}

/// A context with fixed font options, so text renders the same whatever fontconfig's settings.
ContextPtr new_context(cairo_surface_t* surface) {
  ContextPtr context(cairo_create(surface));
  if (cairo_status(context.get()) != CAIRO_STATUS_SUCCESS) {
    throw Error(std::string("figure: cannot draw: ") + cairo_status_to_string(cairo_status(context.get())));
  }
  cairo_font_options_t* options = cairo_font_options_create();
  cairo_font_options_set_antialias(options, CAIRO_ANTIALIAS_GRAY);
  cairo_font_options_set_subpixel_order(options, CAIRO_SUBPIXEL_ORDER_RGB);
  cairo_font_options_set_hint_style(options, CAIRO_HINT_STYLE_SLIGHT);
  cairo_font_options_set_hint_metrics(options, CAIRO_HINT_METRICS_ON);
  cairo_set_font_options(context.get(), options);
  cairo_font_options_destroy(options);
  return context;
}

void set_colour(cairo_t* cr, Rgb c, double alpha = 1.0) {
  cairo_set_source_rgba(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0, std::clamp(alpha, 0.0, 1.0));
}

// RGB24 pixels are native-endian 32-bit words 0x00RRGGBB.
Rgb load_pixel(const unsigned char* p) {
  std::uint32_t word = 0;
  std::memcpy(&word, p, sizeof word);
  return {static_cast<std::uint8_t>(word >> 16), static_cast<std::uint8_t>(word >> 8), static_cast<std::uint8_t>(word)};
}

void store_pixel(unsigned char* p, Rgb c) {
  const std::uint32_t word = (std::uint32_t{c.r} << 16) | (std::uint32_t{c.g} << 8) | std::uint32_t{c.b};
  std::memcpy(p, &word, sizeof word);
}

/// Replaces every pixel of every cell's scale x scale block with shade(iy, ix, old colour); cell
/// row iy = 0 is the bottom block row (+y up). The surface is exactly rows*scale x cols*scale.
template <typename Shade>
void shade_cells(cairo_surface_t* surface, int rows, int cols, int scale, Shade shade) {
  cairo_surface_flush(surface);
  unsigned char* data = cairo_image_surface_get_data(surface);
  const auto stride = static_cast<std::size_t>(cairo_image_surface_get_stride(surface));
  for (int iy = 0; iy < rows; ++iy) {
    const auto top = static_cast<std::size_t>((rows - 1 - iy) * scale);
    for (int ix = 0; ix < cols; ++ix) {
      for (std::size_t dy = 0; dy < static_cast<std::size_t>(scale); ++dy) {
        unsigned char* row = data + (top + dy) * stride + static_cast<std::size_t>(ix * scale) * 4;
        for (int dx = 0; dx < scale; ++dx) store_pixel(row + dx * 4, shade(iy, ix, load_pixel(row + dx * 4)));
      }
    }
  }
  cairo_surface_mark_dirty(surface);
}

Image image_of(cairo_surface_t* surface, const std::string& name) {
  cairo_surface_flush(surface);
  const cairo_format_t format = cairo_image_surface_get_format(surface);
  if (format != CAIRO_FORMAT_RGB24 && format != CAIRO_FORMAT_ARGB32) {
    throw Error(name + ": unsupported pixel format (not RGB or RGBA 8-bit)");
  }
  const int width = cairo_image_surface_get_width(surface);
  const int height = cairo_image_surface_get_height(surface);
  const unsigned char* data = cairo_image_surface_get_data(surface);
  const auto stride = static_cast<std::size_t>(cairo_image_surface_get_stride(surface));
  Image image(width, height);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const unsigned char* p = data + static_cast<std::size_t>(y) * stride + static_cast<std::size_t>(x) * 4;
      Rgb c = load_pixel(p);
      std::uint32_t word = 0;
      std::memcpy(&word, p, sizeof word);
      const unsigned alpha = word >> 24;
      if (format == CAIRO_FORMAT_ARGB32 && alpha < 255) {  // premultiplied: undo it
        const auto undo = [alpha](std::uint8_t v) {
          return static_cast<std::uint8_t>(
              alpha == 0 ? 0u : std::min(255u, (static_cast<unsigned>(v) * 255u + alpha / 2) / alpha));
        };
        c = {undo(c.r), undo(c.g), undo(c.b)};
      }
      image.set(x, y, c);
    }
  }
  return image;
}

cairo_status_t write_to_file(void* file, const unsigned char* data, unsigned int length) {
  return std::fwrite(data, 1, length, static_cast<std::FILE*>(file)) == length ? CAIRO_STATUS_SUCCESS
                                                                               : CAIRO_STATUS_WRITE_ERROR;
}

cairo_status_t read_from_file(void* file, unsigned char* data, unsigned int length) {
  return std::fread(data, 1, length, static_cast<std::FILE*>(file)) == length ? CAIRO_STATUS_SUCCESS
                                                                              : CAIRO_STATUS_READ_ERROR;
}

/// Liang-Barsky: cuts segment a-b to the box [lo, hi]; false when nothing of it is inside.
bool clip_segment(Eigen::Vector2d& a, Eigen::Vector2d& b, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  const Eigen::Vector2d d = b - a;
  double t0 = 0.0, t1 = 1.0;
  // Keeps the part of the segment where p * t <= q.
  const auto keep = [&](double p, double q) {
    if (p == 0.0) return q >= 0.0;
    const double r = q / p;
    if (p < 0.0) {
      if (r > t1) return false;
      t0 = std::max(t0, r);
    } else {
      if (r < t0) return false;
      t1 = std::min(t1, r);
    }
    return true;
  };
  if (!keep(-d.x(), a.x() - lo.x()) || !keep(d.x(), hi.x() - a.x()) || !keep(-d.y(), a.y() - lo.y()) ||
      !keep(d.y(), hi.y() - a.y())) {
    return false;
  }
  const Eigen::Vector2d start = a;
  a = start + t0 * d;
  b = start + t1 * d;
  return true;
}

void set_font(cairo_t* cr, double size_px, bool bold) {
  cairo_select_font_face(cr, kFontFace, CAIRO_FONT_SLANT_NORMAL,
                         bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size_px);
}

double text_width(cairo_t* cr, const std::string& text) {
  cairo_text_extents_t extents;
  cairo_text_extents(cr, text.c_str(), &extents);
  return extents.x_advance;
}

/// `text` broken at spaces into lines no wider than max_width (a longer word keeps its own line).
std::vector<std::string> wrap(cairo_t* cr, const std::string& text, double max_width) {
  std::vector<std::string> lines;
  std::string line;
  std::size_t start = 0;
  while (start <= text.size()) {
    const std::size_t space = std::min(text.find(' ', start), text.size());
    const std::string word = text.substr(start, space - start);
    const std::string longer = line.empty() ? word : line + " " + word;
    if (!line.empty() && text_width(cr, longer) > max_width) {
      lines.push_back(line);
      line = word;
    } else {
      line = longer;
    }
    start = space + 1;
  }
  lines.push_back(line);
  return lines;
}

void show_text(cairo_t* cr, double x, double baseline, const std::string& text) {
  cairo_move_to(cr, x, baseline);
  cairo_show_text(cr, text.c_str());
}

std::string format_value(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v == 0.0 ? 0.0 : v);  // no "-0"
  return text;
}

/// The largest 1, 2 or 5 x 10^k not above v (v > 0).
double round_length_below(double v) {
  const double decade = std::pow(10.0, std::floor(std::log10(v)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * decade <= v * (1.0 + 1e-9)) return m * decade;
  }
  return decade;
}

/// The next round length below a round length: 5 -> 2 -> 1 -> 0.5 ...
double next_round_length_down(double length) { return round_length_below(length * (1.0 - 1e-6)); }

}  // namespace

// ---- Image and colours ---------------------------------------------------------------------------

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

Image read_png(const std::string& path) {
  errno = 0;
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) throw Error(path + ": cannot read PNG: " + std::strerror(errno));
  SurfacePtr surface(cairo_image_surface_create_from_png_stream(read_from_file, file));
  std::fclose(file);
  const cairo_status_t status = cairo_surface_status(surface.get());
  if (status != CAIRO_STATUS_SUCCESS) throw Error(path + ": cannot read PNG: " + cairo_status_to_string(status));
  return image_of(surface.get(), path);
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

// ---- the panel ----------------------------------------------------------------------------------

struct Figure::Canvas {
  SurfacePtr map;  ///< the grid area, geometry.width * scale x geometry.height * scale pixels
};

/// Lays out (draw = false: measures) and draws the panel of a figure; a friend of Figure. Every
/// step takes the top of its block and returns the top of the next.
struct FigurePanel {
  const Figure& figure;
  cairo_t* cr;
  bool draw;

  double left() const { return figure.geometry_.width * figure.scale_ + kMarginPx; }
  double inner_width() const { return figure.panel_px_ - 2.0 * kMarginPx; }

  double titles(double y) const {
    set_colour(cr, kBlack);
    for (std::size_t i = 0; i < figure.titles_.size(); ++i) {
      const double size = i == 0 ? kTitleSizePx : kTextSizePx;
      set_font(cr, size, i == 0);
      for (const std::string& line : wrap(cr, figure.titles_[i], inner_width())) {
        if (draw) show_text(cr, left(), y + size, line);
        y += size * 1.35;
      }
    }
    return figure.titles_.empty() ? y : y + kGapPx;
  }

  void mark(const LegendEntry& entry, double x, double y) const {
    const double mid = y + kMarkHeightPx / 2 + 0.5;  // a pixel centre: odd widths cover whole rows
    set_colour(cr, entry.colour);
    if (entry.mark == LegendMark::kSwatch) {
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
      cairo_rectangle(cr, x, y, kMarkWidthPx, kMarkHeightPx);
      cairo_fill(cr);
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
      set_colour(cr, kOutlineGrey);
      cairo_set_line_width(cr, 1.0);
      cairo_rectangle(cr, x - 0.5, y - 0.5, kMarkWidthPx + 1.0, kMarkHeightPx + 1.0);
      cairo_stroke(cr);
    } else if (entry.mark == LegendMark::kDot) {
      cairo_arc(cr, x + kMarkWidthPx / 2, mid, 5.0, 0.0, kTwoPi);
      cairo_fill(cr);
    } else {
      const double dashes[] = {7.0, 4.0};
      if (entry.mark == LegendMark::kDashedLine) cairo_set_dash(cr, dashes, 2, 0.0);
      cairo_set_line_width(cr, 3.0);
      cairo_move_to(cr, x, mid);
      cairo_line_to(cr, x + kMarkWidthPx, mid);
      cairo_stroke(cr);
      cairo_set_dash(cr, nullptr, 0, 0.0);
    }
  }

  double legend(double y) const {
    set_font(cr, kTextSizePx, false);
    const double label_x = left() + kMarkWidthPx + 8.0;
    for (const LegendEntry& entry : figure.legend_) {
      const std::vector<std::string> lines = wrap(cr, entry.label, inner_width() - (label_x - left()));
      if (draw) {
        mark(entry, left(), y + 2.0);
        set_colour(cr, kBlack);
        for (std::size_t i = 0; i < lines.size(); ++i) {
          show_text(cr, label_x, y + 12.0 + 15.0 * static_cast<double>(i), lines[i]);
        }
      }
      y += std::max(18.0, 15.0 * static_cast<double>(lines.size()) + 3.0);
    }
    return figure.legend_.empty() ? y : y + kGapPx;
  }

  double colour_bar(const Figure::ColourBar& bar, double y) const {
    set_font(cr, kTextSizePx, false);
    const std::vector<std::string> lines = wrap(cr, bar.label, inner_width());
    for (const std::string& line : lines) {
      if (draw) show_text(cr, left(), y + kTextSizePx, line);
      y += 15.0;
    }
    const int columns = std::max(1, static_cast<int>(inner_width()));
    if (draw) {
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
      for (int i = 0; i < columns; ++i) {
        set_colour(cr, bar.ramp(columns > 1 ? static_cast<float>(i) / static_cast<float>(columns - 1) : 0.0f));
        cairo_rectangle(cr, left() + i, y, 1.0, kColourBarHeightPx);
        cairo_fill(cr);
      }
      cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
      set_colour(cr, kOutlineGrey);
      cairo_set_line_width(cr, 1.0);
      cairo_rectangle(cr, left() - 0.5, y - 0.5, columns + 1.0, kColourBarHeightPx + 1.0);
      cairo_stroke(cr);
    }
    y += kColourBarHeightPx + 2.0;
    if (draw) ticks(bar, y + kTickSizePx, columns);
    return y + kTickSizePx * 1.4 + kGapPx;
  }

  void ticks(const Figure::ColourBar& bar, double baseline, int columns) const {
    set_colour(cr, kBlack);
    set_font(cr, kTickSizePx, false);
    const std::string low = format_value(bar.min_value);
    const std::string mid = format_value(0.5 * (static_cast<double>(bar.min_value) + bar.max_value));
    const std::string high = format_value(bar.max_value);
    show_text(cr, left(), baseline, low);
    show_text(cr, left() + 0.5 * (columns - text_width(cr, mid)), baseline, mid);
    show_text(cr, left() + columns - text_width(cr, high), baseline, high);
  }

  /// The bottom of the title, legend and colour bars.
  double contents() const {
    double y = kMarginPx;
    y = titles(y);
    y = legend(y);
    for (const Figure::ColourBar& bar : figure.colour_bars_) y = colour_bar(bar, y);
    return y;
  }

  // ---- the scale bar ----

  double grid_width() const { return figure.geometry_.width * figure.scale_; }
  double pixels_of(double length_m) const { return length_m / figure.geometry_.resolution_m * figure.scale_; }
  bool fits_panel(double length_m) const {
    return figure.panel_px_ > 0 && static_cast<double>(std::lround(pixels_of(length_m))) <= inner_width();
  }

  /// The bar's length: as asked, or the largest round length up to a fifth of the map that fits.
  double scale_bar_length_m() const {
    const double asked = figure.scale_bar_m_.value_or(0.0);
    if (asked > 0.0) return asked;
    const double room = figure.panel_px_ > 0 ? inner_width() : grid_width() - 2.0 * kMarginPx;
    double length = round_length_below(figure.geometry_.width * figure.geometry_.resolution_m / 5.0);
    while (pixels_of(length) > room && pixels_of(length) > 2.0) length = next_round_length_down(length);
    return length;
  }

  /// Height the scale bar takes at the bottom of the panel (0 when it is not there).
  double scale_bar_block() const {
    if (!figure.scale_bar_m_ || !fits_panel(scale_bar_length_m())) return 0.0;
    return kTextSizePx + 4.0 + kScaleBarHeightPx + kMarginPx;
  }

  void scale_bar(double figure_height) const {
    if (!figure.scale_bar_m_) return;
    const double length_m = scale_bar_length_m();
    const double length_px = static_cast<double>(std::lround(pixels_of(length_m)));
    const bool in_panel = fits_panel(length_m);
    const double x = in_panel ? left() : kMarginPx;
    const double bar_top =
        (in_panel ? figure_height : figure.geometry_.height * figure.scale_) - kMarginPx - kScaleBarHeightPx;
    char label[48];
    std::snprintf(label, sizeof label, "%g m", length_m);
    set_font(cr, kTextSizePx, false);
    if (!in_panel) {  // a white plate so the bar reads over any map
      set_colour(cr, kWhite, 0.8);
      cairo_rectangle(cr, x - 4.0, bar_top - kTextSizePx - 8.0, std::max(length_px, text_width(cr, label)) + 8.0,
                      kTextSizePx + kScaleBarHeightPx + 12.0);
      cairo_fill(cr);
    }
    set_colour(cr, kBlack);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
    cairo_rectangle(cr, x, bar_top, length_px, kScaleBarHeightPx);
    cairo_fill(cr);
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_DEFAULT);
    show_text(cr, x, bar_top - 4.0, label);
  }

  /// Figure height: the grid's, or what the panel needs.
  static int height_of(const Figure& figure) {
    const int grid_height = figure.geometry_.height * figure.scale_;
    if (figure.panel_px_ == 0) return grid_height;
    SurfacePtr scratch = new_surface(1, 1);
    ContextPtr context = new_context(scratch.get());
    const FigurePanel panel{figure, context.get(), false};
    const double needed = panel.contents() + panel.scale_bar_block() + kMarginPx;
    return std::min(kMaxSidePx, std::max(grid_height, static_cast<int>(std::ceil(needed))));
  }

  /// The map with the panel drawn beside it.
  static SurfacePtr compose(const Figure& figure) {
    const int height = height_of(figure);
    SurfacePtr surface = new_surface(figure.width_px(), height);
    ContextPtr context = new_context(surface.get());
    cairo_t* cr = context.get();
    set_colour(cr, kWhite);
    cairo_paint(cr);
    cairo_set_source_surface(cr, figure.canvas_->map.get(), 0.0, 0.0);
    cairo_paint(cr);
    const FigurePanel panel{figure, cr, true};
    if (figure.panel_px_ > 0) {
      cairo_save(cr);
      cairo_rectangle(cr, panel.grid_width(), 0.0, figure.panel_px_, height);
      cairo_clip(cr);
      panel.contents();
      cairo_restore(cr);
    }
    panel.scale_bar(height);
    cairo_surface_flush(surface.get());
    if (cairo_status(cr) != CAIRO_STATUS_SUCCESS) {
      throw Error(std::string("figure: cannot draw the panel: ") + cairo_status_to_string(cairo_status(cr)));
    }
    return surface;
  }
};

// ---- Figure -------------------------------------------------------------------------------------

Figure::Figure(const GridGeometry& geometry, int scale, int panel_px)
    : geometry_(geometry), scale_(scale), panel_px_(panel_px) {
  require(geometry.width > 0 && geometry.height > 0, "geometry", "a figure needs at least one cell");
  require(std::isfinite(geometry.resolution_m) && geometry.resolution_m > 0.0, "geometry.resolution_m",
          "must be finite and > 0");
  require(scale >= 1 && scale <= kMaxSidePx, "scale", "must be in [1, 32767] pixels per cell");
  require(panel_px >= 0 && panel_px <= kMaxSidePx, "panel_px", "must be in [0, 32767]");
  require(static_cast<long long>(geometry.width) * scale + panel_px <= kMaxSidePx &&
              static_cast<long long>(geometry.height) * scale <= kMaxSidePx,
          "geometry", "the figure would exceed 32767 pixels on a side");
  canvas_ = std::make_unique<Canvas>();
  canvas_->map = new_surface(geometry.width * scale, geometry.height * scale);
  ContextPtr context = new_context(canvas_->map.get());
  set_colour(context.get(), kWhite);
  cairo_paint(context.get());
}

Figure::~Figure() = default;
Figure::Figure(Figure&&) noexcept = default;
Figure& Figure::operator=(Figure&&) noexcept = default;

int Figure::width_px() const { return geometry_.width * scale_ + panel_px_; }

int Figure::height_px() const { return FigurePanel::height_of(*this); }

Eigen::Vector2d Figure::to_pixel(double x, double y) const {
  const double per_metre = static_cast<double>(scale_) / geometry_.resolution_m;
  return {(x - geometry_.origin_x_m()) * per_metre,
          static_cast<double>(geometry_.height * scale_) - (y - geometry_.origin_y_m()) * per_metre};
}

void Figure::grid(const GridArray<float>& values, const RenderOptions& options) {
  const auto [auto_lo, auto_hi] = finite_range(values);
  const float lo = options.min_value.value_or(auto_lo);
  const float hi = options.max_value.value_or(auto_hi);
  const float span = hi > lo ? hi - lo : 1.0f;
  const Colormap map = options.colormap;
  cells(values, [&](float v) { return colour_of(map, std::isnan(v) ? v : (v - lo) / span); });
}

void Figure::cells(const GridArray<float>& values, const std::function<Rgb(float)>& colour_of_value) {
  if (values.rows() != geometry_.height || values.cols() != geometry_.width) {
    throw InvalidParameter("values", "the grid is " + std::to_string(values.rows()) + " x " +
                                         std::to_string(values.cols()) + " cells, the figure's geometry " +
                                         std::to_string(geometry_.height) + " x " + std::to_string(geometry_.width));
  }
  shade_cells(canvas_->map.get(), geometry_.height, geometry_.width, scale_,
              [&](int iy, int ix, Rgb) { return colour_of_value(values(iy, ix)); });
}

void Figure::mask(const GridArray<float>& mask, Rgb colour, double alpha) {
  if (mask.rows() != geometry_.height || mask.cols() != geometry_.width) {
    throw InvalidParameter("mask", "the mask is " + std::to_string(mask.rows()) + " x " + std::to_string(mask.cols()) +
                                       " cells, the figure's geometry " + std::to_string(geometry_.height) + " x " +
                                       std::to_string(geometry_.width));
  }
  const double a = std::isfinite(alpha) ? std::clamp(alpha, 0.0, 1.0) : 1.0;
  const auto blend = [a](std::uint8_t over, std::uint8_t under) {
    return static_cast<std::uint8_t>(std::lround(a * over + (1.0 - a) * under));
  };
  shade_cells(canvas_->map.get(), geometry_.height, geometry_.width, scale_, [&](int iy, int ix, Rgb old) {
    if (!(mask(iy, ix) > 0.5f)) return old;
    return Rgb{blend(colour.r, old.r), blend(colour.g, old.g), blend(colour.b, old.b)};
  });
}

void Figure::polyline(const std::vector<Eigen::Vector2d>& world_xy, Rgb colour, double width_px, bool dashed,
                      double alpha) {
  if (world_xy.empty() || !(width_px > 0.0) || width_px > kMaxRadiusPx) return;
  ContextPtr context = new_context(canvas_->map.get());
  cairo_t* cr = context.get();
  set_colour(cr, colour, alpha);
  cairo_set_line_width(cr, width_px);
  cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
  cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
  if (dashed) {
    const double dashes[] = {4.0 * width_px, 3.0 * width_px};
    cairo_set_dash(cr, dashes, 2, 0.0);
  }
  // Segments are cut to a box a little larger than the map, so Cairo never sees huge numbers.
  const double pad = 2.0 * width_px + 8.0;
  const Eigen::Vector2d lo(-pad, -pad);
  const Eigen::Vector2d hi(geometry_.width * scale_ + pad, geometry_.height * scale_ + pad);
  const auto pixel = [&](const Eigen::Vector2d& p) { return to_pixel(p.x(), p.y()); };
  const std::size_t n = world_xy.size();
  Eigen::Vector2d end(std::nan(""), std::nan(""));
  for (std::size_t i = n == 1 ? 0 : 1; i < n; ++i) {
    Eigen::Vector2d a = pixel(world_xy[n == 1 ? 0 : i - 1]);
    Eigen::Vector2d b = pixel(world_xy[i]);
    if (!a.allFinite() || !b.allFinite()) continue;
    // Far points moved in to 1e15 px keep the visible part's direction to far below a pixel.
    a = a.cwiseMax(-1e15).cwiseMin(1e15);
    b = b.cwiseMax(-1e15).cwiseMin(1e15);
    if (!clip_segment(a, b, lo, hi)) continue;
    if (!(a == end)) cairo_move_to(cr, a.x(), a.y());  // a gap before it: start a new piece
    cairo_line_to(cr, b.x(), b.y());                   // one point: a round dot
    end = b;
  }
  cairo_stroke(cr);
}

void Figure::circle(double x, double y, double radius_m, Rgb colour, bool filled, double width_px) {
  ellipse(x, y, radius_m, radius_m, colour, filled, width_px);
}

void Figure::ellipse(double x, double y, double rx_m, double ry_m, Rgb colour, bool filled, double width_px) {
  const Eigen::Vector2d c = to_pixel(x, y);
  const double per_metre = static_cast<double>(scale_) / geometry_.resolution_m;
  const double rx = rx_m * per_metre, ry = ry_m * per_metre;
  if (!c.allFinite() || !(rx > 0.0) || !(ry > 0.0) || rx > kMaxRadiusPx || ry > kMaxRadiusPx) return;
  if (!filled && !(width_px > 0.0 && width_px < kMaxRadiusPx)) return;
  const double reach = filled ? 1.0 : width_px;
  if (c.x() + rx + reach < 0.0 || c.y() + ry + reach < 0.0 || c.x() - rx - reach > geometry_.width * scale_ ||
      c.y() - ry - reach > geometry_.height * scale_) {
    return;  // entirely off the map
  }
  ContextPtr context = new_context(canvas_->map.get());
  cairo_t* cr = context.get();
  set_colour(cr, colour);
  cairo_save(cr);
  cairo_translate(cr, c.x(), c.y());
  cairo_scale(cr, rx, ry);
  cairo_arc(cr, 0.0, 0.0, 1.0, 0.0, kTwoPi);
  cairo_restore(cr);  // the path stays; the outline's width is in pixels, not scaled
  if (filled) {
    cairo_fill(cr);
  } else {
    cairo_set_line_width(cr, width_px);
    cairo_stroke(cr);
  }
}

void Figure::dot(double x, double y, Rgb colour, double radius_px) {
  const Eigen::Vector2d c = to_pixel(x, y);
  if (!c.allFinite() || !(radius_px > 0.0) || radius_px > kMaxRadiusPx) return;
  if (c.x() < -radius_px || c.y() < -radius_px || c.x() > geometry_.width * scale_ + radius_px ||
      c.y() > geometry_.height * scale_ + radius_px) {
    return;
  }
  ContextPtr context = new_context(canvas_->map.get());
  set_colour(context.get(), colour);
  cairo_arc(context.get(), c.x(), c.y(), radius_px, 0.0, kTwoPi);
  cairo_fill(context.get());
}

void Figure::title(const std::string& text) { titles_.push_back(text); }

void Figure::legend(const std::vector<LegendEntry>& entries) {
  legend_.insert(legend_.end(), entries.begin(), entries.end());
}

void Figure::colour_bar(Colormap map, float min_value, float max_value, const std::string& label) {
  colour_bar([map](float t) { return colour_of(map, t); }, min_value, max_value, label);
}

void Figure::colour_bar(const std::function<Rgb(float)>& ramp, float min_value, float max_value,
                        const std::string& label) {
  colour_bars_.push_back({ramp, min_value, max_value, label});
}

void Figure::scale_bar(double length_m) { scale_bar_m_ = std::isfinite(length_m) && length_m > 0.0 ? length_m : 0.0; }

Image Figure::to_image() const {
  SurfacePtr surface = FigurePanel::compose(*this);
  return image_of(surface.get(), "figure");
}

void Figure::write_png(const std::string& path) const {
  SurfacePtr surface = FigurePanel::compose(*this);
  const std::string temp = path + ".partial";
  errno = 0;
  std::FILE* file = std::fopen(temp.c_str(), "wb");
  if (file == nullptr) throw Error(path + ": cannot write PNG: " + std::strerror(errno));
  const cairo_status_t status = cairo_surface_write_to_png_stream(surface.get(), write_to_file, file);
  std::string why = status != CAIRO_STATUS_SUCCESS
                        ? std::string(cairo_status_to_string(status)) + ": " + std::strerror(errno)
                        : std::string();
  if (std::fclose(file) != 0 && why.empty()) why = std::strerror(errno);
  if (!why.empty()) {
    std::remove(temp.c_str());
    throw Error(path + ": cannot write PNG: " + why);
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    const int error_number = errno;
    std::remove(temp.c_str());
    throw Error(path + ": cannot rename the finished PNG into place: " + std::strerror(error_number));
  }
}

}  // namespace offroad::examples
