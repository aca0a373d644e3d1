// The tools' figures (Cairo): every check reads the written PNG back and compares pixels with
// what the geometry says they must be: +y-up cells, masks, lines, the scale bar's length, the
// legend's colours; and two writes of the same figure give the same bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>

#include "common/figure.hpp"
#include "offroad/core/error.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::examples::Colormap;
using offroad::examples::colour_of;
using offroad::examples::Figure;
using offroad::examples::Image;
using offroad::examples::LegendEntry;
using offroad::examples::LegendMark;
using offroad::examples::Rgb;

std::filesystem::path temp_path(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("offroad_figure_" + std::to_string(std::random_device{}()) + name);
}

/// Writes the figure as PNG, checks the header's size against width_px/height_px and reads it back.
Image written(const Figure& figure) {
  const auto path = temp_path("figure.png");
  figure.write_png(path.string());
  EXPECT_FALSE(std::filesystem::exists(path.string() + ".partial"));
  std::ifstream in(path, std::ios::binary);
  unsigned char head[24];
  in.read(reinterpret_cast<char*>(head), 24);
  EXPECT_TRUE(in.good());
  EXPECT_EQ(std::memcmp(head, "\x89PNG\r\n\x1a\n", 8), 0);  // signature and IHDR, as the PNG spec lays them out
  EXPECT_EQ(std::memcmp(head + 12, "IHDR", 4), 0);
  EXPECT_EQ((head[16] << 24) | (head[17] << 16) | (head[18] << 8) | head[19], figure.width_px());
  EXPECT_EQ((head[20] << 24) | (head[21] << 16) | (head[22] << 8) | head[23], figure.height_px());
  const Image image = offroad::examples::read_png(path.string());
  std::filesystem::remove(path);
  return image;
}

std::vector<char> file_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// 3 x 2 cells of 0.5 m, cell (0, 0) at world (10, -4).
offroad::GridGeometry small_geometry() {
  offroad::GridGeometry g;
  g.width = 3;
  g.height = 2;
  g.resolution_m = 0.5;
  g.origin_gx = 20;
  g.origin_gy = -8;
  return g;
}

TEST(Colormap, EndsAndNan) {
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

TEST(Figure, GridPutsRowZeroAtTheBottomAndScales) {
  offroad::GridArray<float> grid(2, 3);
  grid << 0.0f, 1.0f, 2.0f,  // iy = 0 (south)
      3.0f, std::numeric_limits<float>::quiet_NaN(), 4.0f;
  Figure figure(small_geometry(), 2, 0);
  figure.grid(grid, offroad::examples::RenderOptions{});
  const Image image = written(figure);
  ASSERT_EQ(image.width(), 6);
  ASSERT_EQ(image.height(), 4);
  const auto map = Colormap::kViridis;
  EXPECT_EQ(image.at(0, 3), colour_of(map, 0.0f));  // bottom-left pixel = cell (0, 0)
  EXPECT_EQ(image.at(1, 2), colour_of(map, 0.0f));
  EXPECT_EQ(image.at(5, 0), colour_of(map, 1.0f));  // top-right = cell (2, 1) = max
  EXPECT_EQ(image.at(2, 0), offroad::examples::kUnknownGrey);
  EXPECT_EQ(image.at(2, 3), colour_of(map, 0.25f));
  // A given range overrides the automatic one.
  offroad::examples::RenderOptions options;
  options.min_value = 0.0f;
  options.max_value = 8.0f;
  figure.grid(grid, options);
  EXPECT_EQ(written(figure).at(5, 0), colour_of(map, 0.5f));
  EXPECT_THROW(figure.grid(offroad::GridArray<float>::Zero(3, 2), options), offroad::InvalidParameter);
}

TEST(Figure, MaskPaintsCellsAboveOneHalfAndBlends) {
  Figure figure(small_geometry(), 2, 0);
  figure.grid(offroad::GridArray<float>::Zero(2, 3), {Colormap::kGray, 0.0f, 1.0f});  // black
  offroad::GridArray<float> mask = offroad::GridArray<float>::Zero(2, 3);
  mask(0, 2) = 1.0f;
  mask(1, 0) = std::numeric_limits<float>::infinity();  // a lethal cost counts
  mask(1, 1) = 0.5f;                                    // not above one half
  figure.mask(mask, offroad::examples::kObstacleMagenta);
  offroad::GridArray<float> half = offroad::GridArray<float>::Zero(2, 3);
  half(0, 0) = 1.0f;
  figure.mask(half, Rgb{200, 100, 50}, 0.5);
  const Image image = written(figure);
  EXPECT_EQ(image.at(4, 3), offroad::examples::kObstacleMagenta);  // cell (ix 2, iy 0)
  EXPECT_EQ(image.at(5, 2), offroad::examples::kObstacleMagenta);
  EXPECT_EQ(image.at(0, 0), offroad::examples::kObstacleMagenta);  // cell (0, 1)
  EXPECT_EQ(image.at(2, 0), offroad::examples::kBlack);            // 0.5: untouched
  EXPECT_EQ(image.at(4, 1), offroad::examples::kBlack);
  EXPECT_EQ(image.at(1, 3), (Rgb{100, 50, 25}));  // half of (200, 100, 50) over black
}

TEST(Figure, PolylinePixelsLieAlongTheWorldLine) {
  // 20 x 10 cells of 0.25 m at scale 2: 8 px per metre; cell (0, 0) at world (0, 0).
  offroad::GridGeometry g;
  g.width = 20;
  g.height = 10;
  g.resolution_m = 0.25;
  Figure figure(g, 2, 0);
  const Rgb ink{10, 200, 30};
  // y = 1.25 m is pixel row boundary 20 - 10 = 10: a 2 px line covers rows 9 and 10 completely.
  figure.polyline({{0.5, 1.25}, {4.5, 1.25}}, ink, 2.0);
  // A vertical line x = 3.0 m (pixel column boundary 24) from y = 0.25 to y = 0.75 m.
  figure.polyline({{3.0, 0.25}, {3.0, 0.75}}, ink, 2.0);
  const Image image = written(figure);
  for (int x = 0; x < 40; ++x) {
    const bool on = x >= 4 && x < 36;  // 0.5 m .. 4.5 m, ends excluded for the round caps
    for (int y = 0; y < 20; ++y) {
      const bool horizontal = on && (y == 9 || y == 10);
      const bool vertical = (x == 23 || x == 24) && y >= 15 && y < 18;  // rows 14..18 minus the caps
      if (horizontal || vertical) {
        EXPECT_EQ(image.at(x, y), ink) << x << "," << y;
      }
      const bool far = std::abs(y - 9.5) > 3.0 && !(x >= 21 && x <= 26 && y >= 12);
      if (far) {
        EXPECT_EQ(image.at(x, y), offroad::examples::kWhite) << x << "," << y;
      }
    }
  }
  // A non-finite point breaks the line instead of drawing to infinity.
  Figure broken(g, 2, 0);
  broken.polyline({{0.5, 0.5}, {std::numeric_limits<double>::quiet_NaN(), 1.0}, {4.5, 0.5}}, ink, 2.0);
  const Image b = written(broken);
  for (int x = 0; x < 40; ++x) EXPECT_NE(b.at(x, 16), ink) << x;
}

TEST(Figure, ScaleBarIsLengthOverResolutionTimesScalePixels) {
  // 300 cells of 0.1 m at scale 1: a fifth of the 30 m map is 6 m, so the automatic bar is 5 m.
  offroad::GridGeometry g;
  g.width = 300;
  g.height = 120;
  g.resolution_m = 0.1;
  for (const double length_m : {0.0, 2.0, 12.0}) {
    for (const int scale : {1, 2}) {
      Figure figure(g, scale, 260);
      figure.scale_bar(length_m);
      const Image image = written(figure);
      const double expected_m = length_m > 0.0 ? length_m : 5.0;
      // Longest run of black pixels on any row: the bar (text is thinner and broken by gaps).
      int longest = 0;
      for (int y = 0; y < image.height(); ++y) {
        int run = 0;
        for (int x = 0; x < image.width(); ++x) {
          run = image.at(x, y) == offroad::examples::kBlack ? run + 1 : 0;
          longest = std::max(longest, run);
        }
      }
      EXPECT_EQ(longest, static_cast<int>(std::lround(expected_m / g.resolution_m * scale)))
          << "length " << length_m << " scale " << scale;
    }
  }
}

bool panel_contains(const Image& image, int panel_left, Rgb colour) {
  for (int y = 0; y < image.height(); ++y) {
    for (int x = panel_left; x < image.width(); ++x) {
      if (image.at(x, y) == colour) return true;
    }
  }
  return false;
}

TEST(Figure, LegendAndColourBarShowTheirColoursInThePanel) {
  offroad::GridGeometry g;
  g.width = 40;
  g.height = 30;
  g.resolution_m = 0.2;
  Figure figure(g, 2, 260);
  const std::vector<LegendEntry> entries = {{"swatch", {12, 34, 56}, LegendMark::kSwatch},
                                            {"line", {200, 10, 10}, LegendMark::kLine},
                                            {"dashed line", {10, 10, 200}, LegendMark::kDashedLine},
                                            {"dot", {10, 180, 10}, LegendMark::kDot}};
  figure.title("A title long enough to wrap onto a second line of the panel");
  figure.title("a second line");
  figure.legend(entries);
  figure.colour_bar(Colormap::kViridis, 0.0f, 2.0f, "height (m)");
  figure.scale_bar();
  const Image image = written(figure);
  EXPECT_EQ(image.width(), 80 + 260);
  const int panel_left = 80;
  for (const LegendEntry& e : entries) EXPECT_TRUE(panel_contains(image, panel_left, e.colour)) << e.label;
  EXPECT_TRUE(panel_contains(image, panel_left, colour_of(Colormap::kViridis, 0.0f)));
  EXPECT_TRUE(panel_contains(image, panel_left, colour_of(Colormap::kViridis, 1.0f)));
  // Nothing of the panel spills onto the map, which stays white.
  for (int y = 0; y < 60; ++y) {
    for (int x = 0; x < panel_left; ++x) ASSERT_EQ(image.at(x, y), offroad::examples::kWhite) << x << "," << y;
  }
  // The panel grew the figure beyond the 60 px grid to hold its contents.
  EXPECT_GT(image.height(), 60);
  // The search finds nothing in a figure without them.
  const Image empty = Figure(g, 2, 260).to_image();
  for (const LegendEntry& e : entries) EXPECT_FALSE(panel_contains(empty, panel_left, e.colour)) << e.label;
}

TEST(Figure, WritingTwiceGivesIdenticalBytes) {
  const unsigned seed = 17;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(0.0f, 3.0f);
  const auto g = offroad::GridGeometry::centred_on(5.0, -2.0, 64, 0.2);
  offroad::GridArray<float> grid(64, 64);
  for (Eigen::Index i = 0; i < grid.size(); ++i) grid(i) = value(rng);
  Figure figure(g, 2, 260);
  figure.grid(grid, offroad::examples::RenderOptions{});
  figure.polyline({{0.0, -5.0}, {5.0, -2.0}, {9.0, 3.0}}, {255, 0, 0}, 3.0, true, 0.7);
  figure.circle(5.0, -2.0, 2.0, {0, 0, 0}, false);
  figure.dot(5.0, -2.0, {0, 0, 255});
  figure.title("determinism");
  figure.legend({{"path", {255, 0, 0}, LegendMark::kDashedLine}});
  figure.colour_bar(Colormap::kViridis, 0.0f, 3.0f, "value (m)");
  figure.scale_bar();
  const auto a = temp_path("a.png");
  const auto b = temp_path("b.png");
  figure.write_png(a.string());
  figure.write_png(b.string());
  const std::vector<char> bytes_a = file_bytes(a);
  EXPECT_GT(bytes_a.size(), 1000u);
  EXPECT_EQ(bytes_a, file_bytes(b));
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(Figure, WriteIntoAMissingFolderThrowsNamingTheFile) {
  const auto dir = temp_path("dir");
  const std::string path = (dir / "missing" / "x.png").string();
  try {
    Figure(small_geometry()).write_png(path);
    ADD_FAILURE() << "no error";
  } catch (const offroad::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
  EXPECT_THROW(offroad::examples::read_png(path), offroad::Error);
}

TEST(Figure, RejectsAnEmptyGeometry) {
  EXPECT_THROW(Figure(offroad::GridGeometry{}), offroad::InvalidParameter);
  EXPECT_THROW(Figure(small_geometry(), 0), offroad::InvalidParameter);
}

}  // namespace
