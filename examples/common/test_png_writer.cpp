// PNG helper of the tools: files read back through libpng pixel for pixel, colour map ends,
// +y-up rendering, and the drawing primitives against brute-force references.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "common/png_writer.hpp"
#include "offroad/core/error.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::examples::Image;
using offroad::examples::Rgb;

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("offroad_png_" + std::to_string(std::random_device{}()) + name);
}

TEST(PngWriter, WritesAValidPngThatReadsBackExactly) {
  const unsigned seed = 8;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  Image image(37, 21);
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) {
      image.set(x, y,
                {static_cast<std::uint8_t>(byte(rng)), static_cast<std::uint8_t>(byte(rng)),
                 static_cast<std::uint8_t>(byte(rng))});
    }
  }
  const auto path = temp_path("a.png");
  offroad::examples::write_png(path.string(), image);
  // Signature and IHDR as the PNG spec lays them out.
  std::ifstream in(path, std::ios::binary);
  unsigned char head[24];
  in.read(reinterpret_cast<char*>(head), 24);
  ASSERT_TRUE(in.good());
  EXPECT_EQ(std::memcmp(head, "\x89PNG\r\n\x1a\n", 8), 0);
  EXPECT_EQ(std::memcmp(head + 12, "IHDR", 4), 0);
  EXPECT_EQ((head[16] << 24) | (head[17] << 16) | (head[18] << 8) | head[19], 37);
  EXPECT_EQ((head[20] << 24) | (head[21] << 16) | (head[22] << 8) | head[23], 21);
  const Image back = offroad::examples::read_png(path.string());
  EXPECT_EQ(back.width(), 37);
  EXPECT_EQ(back.height(), 21);
  EXPECT_EQ(back.bytes(), image.bytes());
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
  std::filesystem::remove(path);
}

TEST(PngWriter, FailureNamesFileAndLeavesNothing) {
  const auto dir = temp_path("dir");
  const std::string path = (dir / "missing" / "x.png").string();
  try {
    offroad::examples::write_png(path, Image(2, 2));
    ADD_FAILURE() << "no error";
  } catch (const offroad::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(Colormap, EndsAndNan) {
  using offroad::examples::Colormap;
  using offroad::examples::colour_of;
  EXPECT_EQ(colour_of(Colormap::kViridis, 0.0f), (Rgb{0x44, 0x01, 0x54}));
  EXPECT_EQ(colour_of(Colormap::kViridis, 1.0f), (Rgb{0xfd, 0xe7, 0x25}));
  EXPECT_EQ(colour_of(Colormap::kViridis, 0.5f), (Rgb{0x21, 0x90, 0x8c}));
  EXPECT_EQ(colour_of(Colormap::kViridis, -3.0f), colour_of(Colormap::kViridis, 0.0f));
  EXPECT_EQ(colour_of(Colormap::kViridis, 7.0f), colour_of(Colormap::kViridis, 1.0f));
  EXPECT_EQ(colour_of(Colormap::kViridis, std::numeric_limits<float>::quiet_NaN()), offroad::examples::kUnknownGrey);
  EXPECT_EQ(colour_of(Colormap::kGray, 1.0f), offroad::examples::kWhite);
  // Viridis rises monotonically in lightness: use the green channel as a proxy.
  int previous = -1;
  for (int i = 0; i <= 100; ++i) {
    const int g = colour_of(Colormap::kViridis, static_cast<float>(i) / 100.0f).g;
    EXPECT_GE(g, previous);
    previous = g;
  }
}

TEST(RenderGrid, PutsRowZeroAtTheBottomAndScales) {
  offroad::GridArray<float> grid(2, 3);
  grid << 0.0f, 1.0f, 2.0f,  // iy = 0 (south)
      3.0f, std::numeric_limits<float>::quiet_NaN(), 4.0f;
  offroad::examples::RenderOptions options;
  options.scale = 2;
  const Image image = offroad::examples::render_grid(grid, options);
  ASSERT_EQ(image.width(), 6);
  ASSERT_EQ(image.height(), 4);
  using offroad::examples::colour_of;
  const auto map = offroad::examples::Colormap::kViridis;
  EXPECT_EQ(image.at(0, 3), colour_of(map, 0.0f));  // bottom-left pixel = cell (0, 0)
  EXPECT_EQ(image.at(1, 2), colour_of(map, 0.0f));
  EXPECT_EQ(image.at(5, 0), colour_of(map, 1.0f));  // top-right = cell (2, 1) = max
  EXPECT_EQ(image.at(2, 0), offroad::examples::kUnknownGrey);
  EXPECT_EQ(image.at(2, 3), colour_of(map, 0.25f));
  // A given range overrides the automatic one.
  options.min_value = 0.0f;
  options.max_value = 8.0f;
  EXPECT_EQ(offroad::examples::render_grid(grid, options).at(5, 0), colour_of(map, 0.5f));
  Image overlaid = image;
  offroad::GridArray<float> mask = offroad::GridArray<float>::Zero(2, 3);
  mask(0, 2) = 1.0f;
  offroad::examples::overlay_mask(overlaid, mask, offroad::examples::kObstacleMagenta, 2);
  EXPECT_EQ(overlaid.at(4, 3), offroad::examples::kObstacleMagenta);
  EXPECT_EQ(overlaid.at(4, 1), image.at(4, 1));
}

// Distance from pixel centre (px, py) to the segment between two pixel centres.
double segment_distance(double px, double py, double ax, double ay, double bx, double by) {
  const double vx = bx - ax, vy = by - ay;
  const double len2 = vx * vx + vy * vy;
  const double t = len2 > 0 ? std::clamp(((px - ax) * vx + (py - ay) * vy) / len2, 0.0, 1.0) : 0.0;
  return std::hypot(px - (ax + t * vx), py - (ay + t * vy));
}

TEST(Drawing, BresenhamLinesAreThinConnectedAndClose) {
  const unsigned seed = 12;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> coord(-10, 50);
  const Rgb ink{255, 0, 0};
  for (int trial = 0; trial < 300; ++trial) {
    const int x0 = coord(rng), y0 = coord(rng), x1 = coord(rng), y1 = coord(rng);
    Image image(40, 40);
    offroad::examples::draw_line(image, x0, y0, x1, y1, ink);
    // Reference: on an unclipped canvas, exactly max(|dx|, |dy|) + 1 pixels, each within half a
    // pixel (along the minor axis) of the ideal segment.
    Image big(200, 200);
    offroad::examples::draw_line(big, x0 + 50, y0 + 50, x1 + 50, y1 + 50, ink);
    int count = 0, inside = 0;
    for (int y = 0; y < 200; ++y) {
      for (int x = 0; x < 200; ++x) {
        if (big.at(x, y) != ink) continue;
        ++count;
        EXPECT_LE(segment_distance(x, y, x0 + 50, y0 + 50, x1 + 50, y1 + 50), 0.5 * std::sqrt(2.0) + 1e-9);
        // The clipped drawing shows the same pixel exactly when it is inside.
        if (image.contains(x - 50, y - 50)) {
          EXPECT_EQ(image.at(x - 50, y - 50), ink);
          ++inside;
        }
      }
    }
    EXPECT_EQ(count, std::max(std::abs(x1 - x0), std::abs(y1 - y0)) + 1);
    int drawn = 0;  // clipping adds nothing
    for (int y = 0; y < 40; ++y) {
      for (int x = 0; x < 40; ++x) drawn += image.at(x, y) == ink ? 1 : 0;
    }
    EXPECT_EQ(drawn, inside);
    EXPECT_EQ(big.at(x0 + 50, y0 + 50), ink);
    EXPECT_EQ(big.at(x1 + 50, y1 + 50), ink);
  }
}

TEST(Drawing, FilledCircleMatchesBruteForce) {
  const Rgb ink{0, 255, 0};
  for (double r : {0.0, 0.4, 1.0, 2.5, 7.3}) {
    for (double cx : {5.0, 5.5, 0.2, 19.9}) {
      Image image(20, 20);
      offroad::examples::fill_circle(image, cx, 10.3, r, ink);
      for (int y = 0; y < 20; ++y) {
        for (int x = 0; x < 20; ++x) {
          const bool inside = std::hypot(x + 0.5 - cx, y + 0.5 - 10.3) <= r;
          EXPECT_EQ(image.at(x, y) == ink, inside) << "r " << r << " cx " << cx << " pixel " << x << "," << y;
        }
      }
    }
  }
}

TEST(Drawing, WorldCanvasUsesTheGridPlacementWithYUp) {
  const auto geometry = offroad::GridGeometry::centred_on(10.0, -5.0, 8, 0.5);  // cells 0.5 m
  Image image(16, 16);                                                          // scale 2
  offroad::examples::WorldCanvas canvas(image, geometry, 2);
  // The centre of view cell (ix, iy) lands in the 2x2 pixel block of that cell, drawn +y up.
  for (int iy = 0; iy < 8; ++iy) {
    for (int ix = 0; ix < 8; ++ix) {
      const Eigen::Vector2d c = geometry.cell_center(ix, iy);
      const Eigen::Vector2i p = canvas.to_pixel(c.x(), c.y());
      EXPECT_EQ(p.x() / 2, ix);
      EXPECT_EQ(p.y() / 2, 7 - iy);
    }
  }
  const Rgb ink{1, 2, 3};
  const Eigen::Vector2d lower_left = geometry.cell_center(0, 0);
  const Eigen::Vector2d upper_right = geometry.cell_center(7, 7);
  canvas.polyline({lower_left, upper_right}, ink);
  EXPECT_EQ(image.at(1, 15), ink);
  EXPECT_EQ(image.at(15, 1), ink);
  canvas.filled_circle(geometry.cell_center(4, 4).x(), geometry.cell_center(4, 4).y(), 0.3, ink);
  EXPECT_EQ(image.at(9, 6), ink);  // cell (4, 4) -> pixels x 8..9, y (7-4)*2 = 6..7
}

}  // namespace
