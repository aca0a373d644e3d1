// PCD reader: ascii and binary round trips with fields in any order and of several types,
// 0.6 headers, CRLF, organised clouds with NaN, every malformed header and body, arbitrary bytes.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <sstream>

#include "io_test_helpers.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::test::append_le_f32;
using offroad::test::append_le_f64;
using offroad::test::expect_parse_error;
using offroad::test::TempDir;

/// A field of the test's own PCD writer.
struct FieldSpec {
  std::string name;
  int size;
  char type;
  int count;
};

/// One point: a value per field element, in declaration order.
using PointValues = std::vector<double>;

void append_binary(std::string& out, const FieldSpec& f, double v) {
  if (f.type == 'F' && f.size == 4) return append_le_f32(out, static_cast<float>(v));
  if (f.type == 'F') return append_le_f64(out, v);
  // Integers: two's complement little-endian of the rounded value.
  const auto bits = static_cast<std::uint64_t>(static_cast<std::int64_t>(v));
  for (int k = 0; k < f.size; ++k) out += static_cast<char>((bits >> (8 * k)) & 0xffu);
}

std::string make_pcd(const std::vector<FieldSpec>& fields, const std::vector<PointValues>& points, bool binary,
                     const std::string& eol = "\n", int width = -1, int height = 1) {
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format" << eol << "VERSION 0.7" << eol << "FIELDS";
  for (const auto& f : fields) h << ' ' << f.name;
  h << eol << "SIZE";
  for (const auto& f : fields) h << ' ' << f.size;
  h << eol << "TYPE";
  for (const auto& f : fields) h << ' ' << f.type;
  h << eol << "COUNT";
  for (const auto& f : fields) h << ' ' << f.count;
  if (width < 0) width = static_cast<int>(points.size());
  h << eol << "WIDTH " << width << eol << "HEIGHT " << height << eol << "VIEWPOINT 0 0 0 1 0 0 0" << eol << "POINTS "
    << points.size() << eol << "DATA " << (binary ? "binary" : "ascii") << eol;
  std::string out = h.str();
  for (const auto& p : points) {
    std::size_t k = 0;
    for (std::size_t fi = 0; fi < fields.size(); ++fi) {
      for (int c = 0; c < fields[fi].count; ++c, ++k) {
        if (binary) {
          append_binary(out, fields[fi], p[k]);
        } else {
          char buf[64];
          if (fields[fi].type == 'F') {
            std::snprintf(buf, sizeof buf, "%.17g", p[k]);
          } else {
            std::snprintf(buf, sizeof buf, "%lld", static_cast<long long>(p[k]));
          }
          out += (k == 0 ? "" : " ");
          out += buf;
        }
      }
    }
    if (!binary) out += eol;
  }
  return out;
}

struct Case {
  std::vector<FieldSpec> fields;
  std::vector<PointValues> points;
  // Where x, y, z, intensity sit in a PointValues (-1: no intensity).
  int at[4];
};

Case random_case(std::mt19937& rng, bool double_xyz, bool with_intensity) {
  Case c;
  const int fs = double_xyz ? 8 : 4;
  // A deliberately scrambled order with padding-like extra fields of every kind.
  c.fields = {{"rgb", 4, 'U', 1},  {"z", fs, 'F', 1}, {"normal", 8, 'F', 3}, {"x", fs, 'F', 1},
              {"ring", 2, 'U', 1}, {"t", 1, 'I', 1},  {"y", fs, 'F', 1}};
  if (with_intensity) c.fields.insert(c.fields.begin() + 2, {"intensity", 4, 'F', 1});
  // Element positions: rgb 0, z 1, [intensity 2], normal +3, x, ring, t, y.
  const int s = with_intensity ? 1 : 0;
  c.at[0] = 5 + s;
  c.at[1] = 8 + s;
  c.at[2] = 1;
  c.at[3] = with_intensity ? 2 : -1;
  std::uniform_real_distribution<double> coord(-80.0, 80.0);
  std::uniform_int_distribution<int> small(-100, 100);
  for (int n = 0; n < 300; ++n) {
    PointValues p;
    p.push_back(std::abs(small(rng)) * 1000.0);  // rgb
    p.push_back(coord(rng));                     // z
    if (with_intensity) p.push_back(std::abs(coord(rng)));
    for (int k = 0; k < 3; ++k) p.push_back(coord(rng));
    p.push_back(coord(rng));            // x
    p.push_back(std::abs(small(rng)));  // ring
    p.push_back(small(rng));            // t
    p.push_back(coord(rng));            // y
    c.points.push_back(p);
  }
  return c;
}

void expect_matches(const offroad::PointCloudRead& read, const Case& c) {
  ASSERT_EQ(read.cloud.size(), c.points.size());
  EXPECT_EQ(read.stats.records, c.points.size());
  EXPECT_EQ(read.stats.zero_points_dropped, 0u);
  const auto m = read.cloud.points();
  for (std::size_t i = 0; i < c.points.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(i);
    for (int k = 0; k < 3; ++k) ASSERT_EQ(m(r, k), static_cast<float>(c.points[i][static_cast<std::size_t>(c.at[k])]));
    const float intensity = c.at[3] < 0 ? 0.0f : static_cast<float>(c.points[i][static_cast<std::size_t>(c.at[3])]);
    ASSERT_EQ(m(r, 3), intensity);
  }
}

TEST(PcdReader, RoundTripAsciiAndBinaryAnyFieldOrderAndType) {
  const unsigned seed = 4242;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  TempDir dir;
  for (bool binary : {false, true}) {
    for (bool double_xyz : {false, true}) {
      for (bool with_intensity : {false, true}) {
        SCOPED_TRACE(::testing::Message()
                     << "binary " << binary << " double " << double_xyz << " intensity " << with_intensity);
        const Case c = random_case(rng, double_xyz, with_intensity);
        const std::string bytes = make_pcd(c.fields, c.points, binary);
        const std::string path = dir.file("cloud.pcd");
        offroad::test::write_bytes(path, bytes);
        expect_matches(offroad::read_pcd(path), c);
        expect_matches(offroad::parse_pcd(bytes.data(), bytes.size()), c);
      }
    }
  }
}

TEST(PcdReader, CrlfHeaderAndAsciiData) {
  std::mt19937 rng(5);
  const Case c = random_case(rng, false, true);
  for (bool binary : {false, true}) {
    const std::string bytes = make_pcd(c.fields, c.points, binary, "\r\n");
    expect_matches(offroad::parse_pcd(bytes.data(), bytes.size()), c);
  }
}

TEST(PcdReader, Version06HeaderWithoutCountViewpointOrPoints) {
  const std::string text =
      "VERSION .6\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1 2 3\n-4.5 +5e1 6\n";
  const auto read = offroad::parse_pcd(text.data(), text.size());
  ASSERT_EQ(read.cloud.size(), 2u);
  EXPECT_EQ(read.cloud.xyz(1), Eigen::Vector3f(-4.5f, 50.0f, 6.0f));
  EXPECT_EQ(read.cloud.intensity(0), 0.0f);
}

TEST(PcdReader, OrganisedCloudKeepsNanAndDropsZeroPoints) {
  const std::string text =
      "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH 3\nHEIGHT 2\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 6\nDATA ascii\n"
      "1 2 3 4\nnan nan nan 0\n0 0 0 7\n\n5 6 7 8\n9 inf 1 2\n-1 -2 -3 -4\n";
  const auto read = offroad::parse_pcd(text.data(), text.size());
  EXPECT_EQ(read.stats.records, 6u);
  EXPECT_EQ(read.stats.zero_points_dropped, 1u);
  EXPECT_EQ(read.stats.non_finite_points, 2u);
  ASSERT_EQ(read.cloud.size(), 5u);
  EXPECT_TRUE(std::isnan(read.cloud.points()(1, 0)));
  EXPECT_EQ(read.cloud.points()(3, 1), std::numeric_limits<float>::infinity());
  EXPECT_EQ(read.cloud.points()(4, 3), -4.0f);
}

TEST(PcdReader, BinaryIntegerIntensityAndDoubleXyz) {
  // intensity I2 (sign-extended), x/y/z float64, a 3-element U1 field in between.
  std::string bytes =
      "FIELDS intensity x pad y z\nSIZE 2 8 1 8 8\nTYPE I F U F F\nCOUNT 1 1 3 1 1\nWIDTH 2\nDATA binary\n";
  const auto point = [&](std::int16_t i, double x, double y, double z) {
    bytes += static_cast<char>(static_cast<std::uint16_t>(i) & 0xff);
    bytes += static_cast<char>(static_cast<std::uint16_t>(i) >> 8);
    append_le_f64(bytes, x);
    bytes += std::string("\xff\xfe\xfd", 3);
    append_le_f64(bytes, y);
    append_le_f64(bytes, z);
  };
  point(-300, 1.25, -2.5, 1e300);  // z beyond float range becomes +inf (kept, counted)
  point(12, 0.1, 0.2, 0.3);
  const auto read = offroad::parse_pcd(bytes.data(), bytes.size());
  ASSERT_EQ(read.cloud.size(), 2u);
  EXPECT_EQ(read.cloud.intensity(0), -300.0f);
  EXPECT_EQ(read.cloud.points()(0, 0), 1.25f);
  EXPECT_EQ(read.cloud.points()(0, 1), -2.5f);
  EXPECT_EQ(read.cloud.points()(0, 2), std::numeric_limits<float>::infinity());
  EXPECT_EQ(read.stats.non_finite_points, 1u);
  EXPECT_EQ(read.cloud.xyz(1), Eigen::Vector3f(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(read.cloud.intensity(1), 12.0f);
}

TEST(PcdReader, FloatMaxTextAndDoublesRoundToNearestFloat) {
  // Found by fuzz_pcd_reader: "3.40282347e+38" (FLT_MAX printed with %.9g) read back as -inf.
  // Doubles below FLT_MAX + half an ulp (2^128 - 2^103) round to FLT_MAX; from there on, inf.
  const float kMax = std::numeric_limits<float>::max();
  const float kInf = std::numeric_limits<float>::infinity();
  const std::string text =
      "FIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nWIDTH 3\nDATA ascii\n"
      "3.40282347e+38 -3.40282347e+38 3.4028235677973362e38 -3.4028235677973362e38\n"
      "3.4028235677973366e38 -3.4028235677973366e38 1e39 -1e39\n"
      "1 2 3 3.4028234663852886e38\n";
  const auto read = offroad::parse_pcd(text.data(), text.size());
  ASSERT_EQ(read.cloud.size(), 3u);
  const float expected[3][4] = {{kMax, -kMax, kMax, -kMax}, {kInf, -kInf, kInf, -kInf}, {1, 2, 3, kMax}};
  for (Eigen::Index i = 0; i < 3; ++i) {
    for (Eigen::Index k = 0; k < 4; ++k) EXPECT_EQ(read.cloud.points()(i, k), expected[i][k]) << i << ", " << k;
  }
  EXPECT_EQ(read.stats.non_finite_points, 1u);
}

TEST(PcdReader, PlusMinusIsNotANumber) {
  // Found by fuzz_esri_ascii_reader (same number parser): "+-5" was read as -5.
  for (const char* value : {"+-5", "++5", "+-inf", "+-nan", "+"}) {
    SCOPED_TRACE(value);
    const std::string text =
        std::string("FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 ") + value + "\n";
    offroad::test::expect_parse_error([&] { offroad::parse_pcd(text.data(), text.size(), "pm.pcd"); },
                                      {"pm.pcd:6:", "is not a number"});
  }
  const std::string minus_zero = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH -0\nDATA ascii\n";
  offroad::test::expect_parse_error([&] { offroad::parse_pcd(minus_zero.data(), minus_zero.size(), "mz.pcd"); },
                                    {"mz.pcd:4:", "WIDTH must be a non-negative integer"});
}

TEST(PcdReader, EmptyCloudIsValid) {
  const std::string text = "FIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 0\nHEIGHT 1\nPOINTS 0\nDATA binary\n";
  EXPECT_TRUE(offroad::parse_pcd(text.data(), text.size()).cloud.empty());
}

// Header lines 1..10 of a minimal valid file; the malformed cases edit one line.
const char* const kHeader[] = {"VERSION 0.7", "FIELDS x y z", "SIZE 4 4 4", "TYPE F F F",
                               "COUNT 1 1 1", "WIDTH 2",      "HEIGHT 1",   "VIEWPOINT 0 0 0 1 0 0 0",
                               "POINTS 2",    "DATA ascii"};

std::string header_with(int line, const std::string& replacement) {
  std::string out;
  for (int i = 0; i < 10; ++i) out += (i + 1 == line ? replacement : std::string(kHeader[i])) + "\n";
  return out;
}

TEST(PcdReader, MalformedFilesNameFileAndLine) {
  TempDir dir;
  struct Bad {
    std::string name;
    std::string content;
    std::vector<std::string> fragments;  // besides the file name
  };
  const std::string good_data = "1 2 3\n4 5 6\n";
  const std::vector<Bad> cases = {
      {"empty", "", {"empty"}},
      {"no_data_line", "VERSION 0.7\nFIELDS x y z\n", {":2:", "without a DATA line"}},
      {"garbage", "\x01\x02\x03 garbage\n", {":1:", "unknown PCD header keyword"}},
      {"bad_version", header_with(1, "VERSION 2.0") + good_data, {":1:", "VERSION"}},
      {"unknown_keyword", header_with(8, "VIEWPORT 0 0 0 1 0 0 0") + good_data, {":8:", "VIEWPORT"}},
      {"repeated_keyword", header_with(7, "WIDTH 2") + good_data, {":7:", "repeated"}},
      {"size_count_mismatch", header_with(3, "SIZE 4 4") + good_data, {":3:", "SIZE has 2 entries but FIELDS has 3"}},
      {"type_count_mismatch", header_with(4, "TYPE F F F F") + good_data, {":4:", "TYPE has 4"}},
      {"count_mismatch", header_with(5, "COUNT 1 1") + good_data, {":5:", "COUNT has 2"}},
      {"bad_size", header_with(3, "SIZE 4 3 4") + good_data, {":3:", "SIZE of field 'y'"}},
      {"bad_type", header_with(4, "TYPE F Q F") + good_data, {":4:", "TYPE of field 'y'"}},
      {"float_of_size_2", header_with(3, "SIZE 4 2 4") + good_data, {":4:", "only 4 and 8"}},
      {"bad_count", header_with(5, "COUNT 1 0 1") + good_data, {":5:", "COUNT of field 'y'"}},
      {"missing_z", header_with(2, "FIELDS x y w") + good_data, {":2:", "no 'z' field"}},
      {"integer_x", header_with(4, "TYPE U F F") + good_data, {":2:", "field 'x' must be a single float"}},
      {"bad_width", header_with(6, "WIDTH two") + good_data, {":6:", "WIDTH must be a non-negative integer"}},
      {"negative_points", header_with(9, "POINTS -2") + good_data, {":9:", "POINTS must be"}},
      {"points_not_width_height",
       header_with(9, "POINTS 3") + good_data + "7 8 9\n",
       {":9:", "POINTS 3 does not equal WIDTH * HEIGHT"}},
      {"bad_viewpoint", header_with(8, "VIEWPOINT 0 0 zero 1 0 0 0") + good_data, {":8:", "VIEWPOINT value"}},
      {"short_viewpoint", header_with(8, "VIEWPOINT 0 0 0") + good_data, {":8:", "takes 7 value(s), got 3"}},
      {"binary_compressed_cut",
       header_with(10, "DATA binary_compressed") + "xxxx",
       {"truncated binary_compressed data", "only 4 bytes"}},
      {"unknown_data_kind",
       header_with(10, "DATA zip") + good_data,
       {":10:", "unknown DATA kind", "expected ascii, binary or binary_compressed"}},
      {"garbage_number", header_with(0, "") + "1 2 3\n4 5x 6\n", {":12:", "value 2 '5x' is not a number"}},
      {"too_few_values", header_with(0, "") + "1 2 3\n4 5\n", {":12:", "too few values"}},
      {"too_many_values", header_with(0, "") + "1 2 3 4\n4 5 6\n", {":11:", "too many values"}},
      {"truncated_ascii", header_with(0, "") + "1 2 3\n", {":12:", "truncated ascii data", "only 1 found"}},
      {"extra_points", header_with(0, "") + good_data + "7 8 9\n", {":13:", "more data than POINTS 2"}},
      {"crlf_garbage",
       "VERSION 0.7\r\nFIELDS x y z\r\nSIZE 4 4 4\r\nTYPE F F F\r\nWIDTH 1\r\nDATA ascii\r\n1 2 bad\r\n",
       {":7:", "'bad' is not a number"}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(c.name + ".pcd");
    offroad::test::write_bytes(path, c.content);
    std::vector<std::string> fragments = c.fragments;
    fragments.insert(fragments.begin(), path);
    expect_parse_error([&] { offroad::read_pcd(path); }, fragments);
  }
}

TEST(PcdReader, TruncatedBinaryNamesByteOffset) {
  std::string header = header_with(10, "DATA binary");
  std::string body;
  for (float v : {1.f, 2.f, 3.f, 4.f, 5.f, 6.f}) append_le_f32(body, v);
  // Full file parses.
  const std::string full = header + body;
  EXPECT_EQ(offroad::parse_pcd(full.data(), full.size()).cloud.size(), 2u);
  TempDir dir;
  const std::string path = dir.file("cut.pcd");
  offroad::test::write_bytes(path, header + body.substr(0, 20));
  const std::string offset = std::to_string(header.size());
  expect_parse_error([&] { offroad::read_pcd(path); },
                     {path + ": ", "truncated binary data", "byte offset " + offset, "only 20 bytes present",
                      "point 2 at byte offset " + std::to_string(header.size() + 12)});
}

TEST(PcdReader, MissingFileIsAnError) {
  TempDir dir;
  const std::string missing = dir.file("absent.pcd");
  expect_parse_error([&] { offroad::read_pcd(missing); }, {missing, "cannot open"});
}

// Every prefix and random corruption of valid files either parses or throws ParseError; run under
// ASan this also proves no out-of-bounds read.
TEST(PcdReader, PrefixesAndCorruptionsNeverCrash) {
  const unsigned seed = 99;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  Case c = random_case(rng, false, true);
  c.points.resize(3);
  for (bool binary : {false, true}) {
    const std::string full = make_pcd(c.fields, c.points, binary);
    // A prefix may parse only when it is the whole file or, in ascii, when the cut falls inside
    // the last number of the last line (a shorter number is still a number).
    const std::size_t last_token = full.find_last_of(' ') + 1;
    for (std::size_t cut = 0; cut <= full.size(); ++cut) {
      // Copy into an exact-size heap block so ASan sees any read past the end.
      std::vector<char> bytes(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut));
      try {
        const auto read = offroad::parse_pcd(bytes.data(), bytes.size());
        EXPECT_TRUE(cut == full.size() || (!binary && cut > last_token)) << "prefix of " << cut << " bytes parsed";
        EXPECT_EQ(read.cloud.size(), 3u);
      } catch (const offroad::ParseError&) {
        EXPECT_NE(cut, full.size());
      }
    }
    std::uniform_int_distribution<std::size_t> where(0, full.size() - 1);
    std::uniform_int_distribution<int> byte(0, 255);
    for (int trial = 0; trial < 3000; ++trial) {
      std::vector<char> bytes(full.begin(), full.end());
      for (int k = 0; k < 4; ++k) bytes[where(rng)] = static_cast<char>(byte(rng));
      try {
        const auto read = offroad::parse_pcd(bytes.data(), bytes.size());
        EXPECT_EQ(read.cloud.size() + read.stats.zero_points_dropped, read.stats.records);
      } catch (const offroad::ParseError&) {
      }
    }
  }
}

}  // namespace
