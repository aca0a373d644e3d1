// ESRI ASCII grid reader: the real terrain tiles (figures from data/terrain/README.md, rows
// checked against an independent istringstream parse), the north-to-south flip, centre origins,
// NODATA, CRLF, and every malformed case.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "io_test_helpers.hpp"
#include "offroad/io/esri_ascii_reader.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::test::expect_parse_error;
using offroad::test::TempDir;

std::size_t count_nan(const offroad::GridArray<float>& a) { return static_cast<std::size_t>(a.isNaN().count()); }

/// The file's rows in file order (north first), parsed independently after the 6 header lines.
std::vector<std::vector<double>> file_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  for (int i = 0; i < 6; ++i) std::getline(in, line);
  std::vector<std::vector<double>> rows;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::vector<double> row;
    double v;
    while (s >> v) row.push_back(v);
    if (!row.empty()) rows.push_back(row);
  }
  return rows;
}

void check_against_file(const offroad::EsriAsciiGrid& grid, const std::string& path, double nodata) {
  const auto rows = file_rows(path);
  ASSERT_EQ(static_cast<Eigen::Index>(rows.size()), grid.values.rows());
  for (std::size_t r = 0; r < rows.size(); ++r) {
    ASSERT_EQ(static_cast<Eigen::Index>(rows[r].size()), grid.values.cols());
    const auto iy = grid.values.rows() - 1 - static_cast<Eigen::Index>(r);  // file row 0 is north
    for (std::size_t c = 0; c < rows[r].size(); ++c) {
      const float got = grid.values(iy, static_cast<Eigen::Index>(c));
      if (rows[r][c] == nodata) {
        ASSERT_TRUE(std::isnan(got));
      } else {
        ASSERT_EQ(got, static_cast<float>(rows[r][c]));
      }
    }
  }
}

TEST(EsriAsciiReader, RealHugoSite) {
  OFFROAD_REQUIRE_DATA(path, "terrain/hugo_site.asc");
  const auto grid = offroad::read_esri_ascii(path.string());
  EXPECT_EQ(grid.values.cols(), 76);
  EXPECT_EQ(grid.values.rows(), 55);
  EXPECT_EQ(grid.cellsize_m, 10.0);
  EXPECT_EQ(grid.x_lower_left_m, 0.0);
  EXPECT_EQ(grid.y_lower_left_m, 0.0);
  EXPECT_EQ(grid.nodata_value, -9999.0);
  EXPECT_EQ(grid.nodata_cells, 76u * 55u - 2152u);
  EXPECT_EQ(count_nan(grid.values), grid.nodata_cells);
  const auto valid = grid.values.isNaN().select(0.0f, grid.values);
  EXPECT_GE(grid.values.isNaN().select(1e9f, grid.values).minCoeff(), 1659.5f);
  EXPECT_LE(valid.maxCoeff(), 1711.5f);
  check_against_file(grid, path.string(), -9999.0);
}

TEST(EsriAsciiReader, RealWestBijouGully) {
  OFFROAD_REQUIRE_DATA(path, "terrain/west_bijou_gully.asc");
  const auto grid = offroad::read_esri_ascii(path.string());
  EXPECT_EQ(grid.values.cols(), 43);
  EXPECT_EQ(grid.values.rows(), 89);
  EXPECT_EQ(grid.cellsize_m, 3.0);
  EXPECT_EQ(grid.x_lower_left_m, 559705.0);
  EXPECT_EQ(grid.y_lower_left_m, 4380220.0);
  EXPECT_EQ(grid.nodata_value, 0.0);
  EXPECT_EQ(grid.nodata_cells, 43u * 89u - 1088u);
  EXPECT_EQ(count_nan(grid.values), grid.nodata_cells);
  EXPECT_NEAR(grid.values.isNaN().select(1e9f, grid.values).minCoeff(), 1680.8f, 0.05f);
  EXPECT_NEAR(grid.values.isNaN().select(0.0f, grid.values).maxCoeff(), 1725.4f, 0.05f);
  check_against_file(grid, path.string(), 0.0);
}

TEST(EsriAsciiReader, FlipsRowsCentresAndDefaults) {
  // Row 0 of the file is north: after the flip, values(iy=0) is the last file row.
  const std::string text =
      "NCOLS 3\r\nnrows 2\r\nXLLCENTER 10\r\nyllcenter -4\r\ncellsize 2\r\n"
      "1 2 3\r\n4 -9999 6e0\r\n";
  const auto grid = offroad::parse_esri_ascii(text.data(), text.size());
  ASSERT_EQ(grid.values.rows(), 2);
  ASSERT_EQ(grid.values.cols(), 3);
  EXPECT_EQ(grid.values(0, 0), 4.0f);
  EXPECT_TRUE(std::isnan(grid.values(0, 1)));  // the ESRI default NODATA_value is -9999
  EXPECT_EQ(grid.values(0, 2), 6.0f);
  EXPECT_EQ(grid.values(1, 0), 1.0f);
  EXPECT_EQ(grid.values(1, 2), 3.0f);
  EXPECT_EQ(grid.x_lower_left_m, 9.0);
  EXPECT_EQ(grid.y_lower_left_m, -5.0);
  EXPECT_EQ(grid.nodata_cells, 1u);
  // Values may wrap over lines freely.
  const std::string wrapped = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value 2\n1 2\n3 4 5\n6\n";
  const auto w = offroad::parse_esri_ascii(wrapped.data(), wrapped.size());
  EXPECT_EQ(w.values(1, 0), 1.0f);
  EXPECT_TRUE(std::isnan(w.values(1, 1)));
  EXPECT_EQ(w.values(0, 0), 4.0f);
  EXPECT_EQ(w.values(0, 2), 6.0f);
}

TEST(EsriAsciiReader, MalformedFilesNameFileAndLine) {
  TempDir dir;
  const std::string h = "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -1\n";
  struct Bad {
    std::string name, content;
    std::vector<std::string> fragments;
  };
  const std::vector<Bad> cases = {
      {"empty", "", {"empty"}},
      {"no_ncols", "nrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n", {":5:", "no ncols"}},
      {"no_cellsize", "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\n1 2\n3 4\n", {":5:", "no cellsize"}},
      {"header_only", "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n", {":6:", "only 0 found"}},
      {"unknown_keyword",
       "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\ndx 1\n1 2\n3 4\n",
       {":6:", "unknown ESRI ASCII header keyword 'dx'"}},
      {"zero_cellsize",
       "ncols 2\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 0\n1 2\n3 4\n",
       {":5:", "cellsize must be positive"}},
      {"bad_ncols",
       "ncols 2.5\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n3 4\n",
       {":1:", "positive integer"}},
      {"bad_header_value", "ncols 2\nnrows 2\nxllcorner east\n", {":3:", "'east' is not a finite number"}},
      {"repeated", "ncols 2\nnrows 2\nxllcorner 0\nxllcenter 0\n", {":4:", "repeated"}},
      {"garbage_number", h + "1 2\n3 x4\n", {":8:", "'x4' is not a number"}},
      {"truncated", h + "1 2\n3\n", {":9:", "truncated grid", "only 3 found"}},
      {"too_many", h + "1 2\n3 4\n5\n", {":9:", "more values than ncols * nrows = 4"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(c.name + ".asc");
    offroad::test::write_bytes(path, c.content);
    std::vector<std::string> fragments = c.fragments;
    fragments.insert(fragments.begin(), path);
    expect_parse_error([&] { offroad::read_esri_ascii(path); }, fragments);
  }
  const std::string missing = dir.file("absent.asc");
  expect_parse_error([&] { offroad::read_esri_ascii(missing); }, {missing, "cannot open"});
}

TEST(EsriAsciiReader, DataMayStartWithNanOrInf) {
  // Found by fuzz_esri_ascii_reader: a first value "nan" was taken for an unknown keyword.
  const std::string h = "ncols 2\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n";
  const std::string nan_first = h + "nan 3\n";
  const auto a = offroad::parse_esri_ascii(nan_first.data(), nan_first.size());
  EXPECT_TRUE(std::isnan(a.values(0, 0)));
  EXPECT_EQ(a.values(0, 1), 3.0f);
  EXPECT_EQ(a.nodata_cells, 1u);
  const std::string inf_first = h + "-inf Infinity\n";
  const auto b = offroad::parse_esri_ascii(inf_first.data(), inf_first.size());
  EXPECT_EQ(b.values(0, 0), -std::numeric_limits<float>::infinity());
  EXPECT_EQ(b.values(0, 1), std::numeric_limits<float>::infinity());
  EXPECT_EQ(b.nodata_cells, 0u);
}

TEST(EsriAsciiReader, HugeHeaderWithLittleDataIsTruncatedNotAllocated) {
  // 2^20 x 64 = 2^26 cells declared, 2 values present: the same truncation error as any other
  // (the reader no longer allocates 256 MB before finding out).
  const std::string text = "ncols 1048576\nnrows 64\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2\n";
  offroad::test::expect_parse_error([&] { offroad::parse_esri_ascii(text.data(), text.size(), "big.asc"); },
                                    {"big.asc:7:", "truncated grid", "67108864 values declared, only 2 found"});
  // At the bound: 3 values need at least 5 bytes ("1 2 3").
  const std::string tight = "ncols 3\nnrows 1\nxllcorner 0\nyllcorner 0\ncellsize 1\n1 2 3";
  EXPECT_EQ(offroad::parse_esri_ascii(tight.data(), tight.size()).values(0, 2), 3.0f);
}

TEST(EsriAsciiReader, PrefixesNeverCrash) {
  const std::string full = "ncols 3\nnrows 2\nxllcorner 0\nyllcorner 0\ncellsize 1\nNODATA_value -1\n1 2 3\n4 5 6\n";
  for (std::size_t cut = 0; cut <= full.size(); ++cut) {
    std::vector<char> bytes(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut));
    try {
      const auto grid = offroad::parse_esri_ascii(bytes.data(), bytes.size());
      EXPECT_GE(cut, full.size() - 1);
      EXPECT_EQ(grid.values(0, 2), 6.0f);
    } catch (const offroad::ParseError&) {
      EXPECT_LT(cut, full.size() - 1);
    }
  }
}

}  // namespace
