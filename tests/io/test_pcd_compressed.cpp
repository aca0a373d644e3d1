// PCD DATA binary_compressed: the LZF decompressor on hand-written and malformed streams, and
// compressed PCDs written by the test's own LZF compressor (lzf_test_compressor.hpp, no code shared
// with the reader) reading back bit for bit equal to the binary file: the real RELLIS-3D and KITTI
// scans, COUNT > 1 and padding fields (stored and left out), and every malformed file.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <sstream>

#include "io_test_helpers.hpp"
#include "lzf_test_compressor.hpp"
#include "offroad/io/detail/lzf.hpp"
#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/pcd_reader.hpp"
#include "offroad_test_data.hpp"

namespace pcd_compressed_test {

using offroad::detail::LzfStatus;
using offroad::test::LzfMode;
using offroad::test::LzfTestCompressor;

std::string bytes_of(std::initializer_list<int> values) {
  std::string out;
  for (const int v : values) out += static_cast<char>(v);
  return out;
}

offroad::detail::LzfResult decode(const std::string& in, std::string& out) {
  return offroad::detail::lzf_decompress(reinterpret_cast<const unsigned char*>(in.data()), in.size(),
                                         reinterpret_cast<unsigned char*>(out.data()), out.size());
}

TEST(LzfDecompress, HandWrittenInstructions) {
  // Literal run of 3, then a 3-byte back reference at distance 3 (ctrl 1 << 5, offset byte 2).
  std::string out(6, '?');
  ASSERT_EQ(decode(bytes_of({2, 'a', 'b', 'c', 1 << 5, 2}), out).status, LzfStatus::kOk);
  EXPECT_EQ(out, "abcabc");
  // A run: one literal then an overlapping copy of 8 at distance 1 (ctrl 6 << 5, offset 0).
  out.assign(9, '?');
  ASSERT_EQ(decode(bytes_of({0, 'z', 6 << 5, 0}), out).status, LzfStatus::kOk);
  EXPECT_EQ(out, std::string(9, 'z'));
  // The longest reference: 7 + 255 + 2 = 264 bytes of a 2-byte pattern at distance 2.
  out.assign(266, '?');
  ASSERT_EQ(decode(bytes_of({1, 'x', 'y', 7 << 5, 255, 1}), out).status, LzfStatus::kOk);
  for (std::size_t i = 0; i < out.size(); ++i) ASSERT_EQ(out[i], i % 2 == 0 ? 'x' : 'y') << i;
  // The farthest reference: distance 8192 (13 bits all set), copying the first 3 bytes.
  std::string in;
  std::string expected;
  for (int k = 0; k < 256; ++k) {  // 256 literal runs of 32 = 8192 bytes
    in += static_cast<char>(31);
    for (int j = 0; j < 32; ++j) {
      const char c = static_cast<char>((k * 32 + j) * 7 % 251);
      in += c;
      expected += c;
    }
  }
  in += bytes_of({1 << 5 | 31, 255});
  expected += expected.substr(0, 3);
  out.assign(expected.size(), '?');
  ASSERT_EQ(decode(in, out).status, LzfStatus::kOk);
  EXPECT_EQ(out, expected);
  // Empty input, empty output.
  out.clear();
  EXPECT_EQ(decode("", out).status, LzfStatus::kOk);
}

TEST(LzfDecompress, MalformedStreamsReportStatusAndPosition) {
  struct Bad {
    const char* name;
    std::string in;
    std::size_t out_size;
    LzfStatus status;
    std::size_t in_pos, out_pos;
  };
  const std::vector<Bad> cases = {
      {"literal cut", bytes_of({0, 'a', 4, 'b', 'c'}), 8, LzfStatus::kTruncatedInput, 2, 1},
      {"reference without offset", bytes_of({2, 'a', 'b', 'c', 1 << 5}), 8, LzfStatus::kTruncatedInput, 4, 3},
      {"long reference without length", bytes_of({2, 'a', 'b', 'c', 7 << 5}), 20, LzfStatus::kTruncatedInput, 4, 3},
      {"long reference without offset", bytes_of({2, 'a', 'b', 'c', 7 << 5, 1}), 20, LzfStatus::kTruncatedInput, 4, 3},
      {"reference at output start", bytes_of({1 << 5, 0}), 3, LzfStatus::kReferenceBeforeStart, 0, 0},
      {"reference one before start", bytes_of({1, 'a', 'b', 1 << 5, 2}), 5, LzfStatus::kReferenceBeforeStart, 3, 2},
      {"literal overruns", bytes_of({3, 'a', 'b', 'c', 'd'}), 3, LzfStatus::kOutputOverrun, 0, 0},
      {"reference overruns", bytes_of({0, 'a', 2 << 5, 0}), 4, LzfStatus::kOutputOverrun, 2, 1},
      {"input left once output full", bytes_of({0, 'a', 0, 'b'}), 1, LzfStatus::kOutputOverrun, 2, 1},
      {"output short", bytes_of({1, 'a', 'b'}), 3, LzfStatus::kShortOutput, 3, 2},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    std::string out(c.out_size, '?');
    const auto r = decode(c.in, out);
    EXPECT_EQ(r.status, c.status);
    EXPECT_EQ(r.in_pos, c.in_pos);
    EXPECT_EQ(r.out_pos, c.out_pos);
    EXPECT_STRNE(offroad::detail::lzf_status_text(r.status), "ok");
  }
}

// Inputs of every shape the compressor should meet: noise, runs, periodic patterns, floats.
std::string lzf_sample(std::mt19937& rng, int kind, std::size_t size) {
  std::uniform_int_distribution<int> byte(0, 255);
  std::string s;
  while (s.size() < size) {
    if (kind == 0) s += static_cast<char>(byte(rng));
    if (kind == 1) s.append(static_cast<std::size_t>(byte(rng) * 3 + 1), static_cast<char>(byte(rng) % 4));
    if (kind == 2) s += "pattern-" + std::to_string(byte(rng) % 5);
    if (kind == 3) offroad::test::append_le_f32(s, static_cast<float>(byte(rng) % 64) * 0.25f);
  }
  s.resize(size);
  return s;
}

TEST(LzfDecompress, RoundTripsTheTestCompressorOnRandomInputs) {
  const unsigned seed = 2121;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  offroad::test::LzfCompressStats total;
  for (int trial = 0; trial < 40; ++trial) {
    const int kind = trial % 4;
    const std::string input = lzf_sample(rng, kind, 1 + static_cast<std::size_t>(rng() % 30000));
    for (const LzfMode mode : {LzfMode::kGreedy, LzfMode::kLiteralOnly}) {
      SCOPED_TRACE(::testing::Message() << "trial " << trial << " kind " << kind << " size " << input.size()
                                        << " greedy " << (mode == LzfMode::kGreedy));
      LzfTestCompressor compressor(mode);
      const std::string packed = compressor.compress(input);
      std::string out(input.size(), '?');
      const auto r = decode(packed, out);
      ASSERT_EQ(r.status, LzfStatus::kOk) << offroad::detail::lzf_status_text(r.status) << " at " << r.in_pos;
      ASSERT_EQ(out, input);
      const auto& s = compressor.stats();
      if (mode == LzfMode::kLiteralOnly) {
        EXPECT_EQ(s.short_references + s.long_references, 0u);
      }
      total.long_references += s.long_references;
      total.short_references += s.short_references;
      total.overlapping_copies += s.overlapping_copies;
      total.longest_reference = std::max(total.longest_reference, s.longest_reference);
      total.farthest_distance = std::max(total.farthest_distance, s.farthest_distance);
    }
  }
  // The streams exercised every kind of instruction, up to the format's limits.
  EXPECT_GT(total.short_references, 100u);
  EXPECT_GT(total.long_references, 100u);
  EXPECT_GT(total.overlapping_copies, 100u);
  EXPECT_EQ(total.longest_reference, LzfTestCompressor::kMaxLength);
  EXPECT_GT(total.farthest_distance, 4096u);
}

/// A field of the test's PCD writer: name, SIZE, TYPE, COUNT.
struct CompressedField {
  std::string name;
  std::size_t size;
  char type;
  std::size_t count;
};

std::string compressed_test_header(const std::vector<CompressedField>& fields, std::size_t points,
                                   const std::string& kind) {
  std::ostringstream h;
  h << "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS";
  for (const auto& f : fields) h << ' ' << f.name;
  h << "\nSIZE";
  for (const auto& f : fields) h << ' ' << f.size;
  h << "\nTYPE";
  for (const auto& f : fields) h << ' ' << f.type;
  h << "\nCOUNT";
  for (const auto& f : fields) h << ' ' << f.count;
  h << "\nWIDTH " << points << "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " << points << "\nDATA " << kind << "\n";
  return h.str();
}

/// The binary_compressed PCD of the binary records `aos`: padding fields ("_") stored or left
/// out (as PCL's writer does, which then also leaves them out of the header).
std::string compressed_pcd(const std::vector<CompressedField>& fields, const std::string& aos, std::size_t points,
                           LzfMode mode, bool store_padding) {
  std::vector<std::size_t> bytes;
  std::vector<bool> keep;
  std::vector<CompressedField> declared;
  for (const auto& f : fields) {
    bytes.push_back(f.size * f.count);
    keep.push_back(store_padding || f.name != "_");
    if (keep.back()) declared.push_back(f);
  }
  const std::string soa = offroad::test::pcd_records_to_fields(aos, points, bytes, keep);
  LzfTestCompressor compressor(mode);
  return compressed_test_header(declared, points, "binary_compressed") +
         offroad::test::pcd_compressed_block(compressor.compress(soa), soa.size());
}

void expect_same_read(const offroad::PointCloudRead& a, const offroad::PointCloudRead& b) {
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  EXPECT_EQ(a.stats.records, b.stats.records);
  EXPECT_EQ(a.stats.zero_points_dropped, b.stats.zero_points_dropped);
  EXPECT_EQ(a.stats.non_finite_points, b.stats.non_finite_points);
  EXPECT_EQ(a.stats.dropped_records, b.stats.dropped_records);
  // Bit for bit, NaN payloads included.
  EXPECT_EQ(std::memcmp(a.cloud.data(), b.cloud.data(), a.cloud.size() * 4 * sizeof(float)), 0);
}

offroad::PointCloudRead parse_string(const std::string& bytes, const std::string& name = "<memory>") {
  return offroad::parse_pcd(bytes.data(), bytes.size(), name);
}

TEST(PcdCompressed, RellisOusterScanReadsAsTheBinaryFileAndTheBin) {
  OFFROAD_REQUIRE_DATA(path, "lidar/rellis3d_os1_000104.bin");
  const auto raw = offroad::detail::read_file_bytes(path.string());
  const std::string records(raw.begin(), raw.end());
  const std::size_t points = records.size() / 16;
  ASSERT_EQ(points, 131072u);
  const offroad::PointCloudRead from_bin = offroad::read_kitti_scan(path.string());
  EXPECT_EQ(from_bin.stats.zero_points_dropped, 53364u);
  const std::vector<CompressedField> xyzi = {
      {"x", 4, 'F', 1}, {"y", 4, 'F', 1}, {"z", 4, 'F', 1}, {"intensity", 4, 'F', 1}};
  const auto binary = parse_string(compressed_test_header(xyzi, points, "binary") + records);
  expect_same_read(binary, from_bin);
  for (const LzfMode mode : {LzfMode::kGreedy, LzfMode::kLiteralOnly}) {
    SCOPED_TRACE(mode == LzfMode::kGreedy ? "greedy" : "literal only");
    const std::string file = compressed_pcd(xyzi, records, points, mode, true);
    if (mode == LzfMode::kGreedy) {
      EXPECT_LT(file.size(), records.size() * 3 / 4);  // the 53k all-zero records compress
    }
    expect_same_read(parse_string(file), binary);
  }
}

TEST(PcdCompressed, Kitti00ScanReadsAsTheBinaryFile) {
  OFFROAD_REQUIRE_DATA(path, "sequences/kitti00_000000-000015/velodyne/000000.pcd");
  const auto raw = offroad::detail::read_file_bytes(path.string());
  const std::string file(raw.begin(), raw.end());
  const std::string data_line = "DATA binary\n";
  const std::size_t at = file.find(data_line);
  ASSERT_NE(at, std::string::npos);
  const std::string records = file.substr(at + data_line.size());
  // The shared file's layout (its README): 8 float32 fields, 32 bytes a point.
  const std::vector<CompressedField> fields = {
      {"x", 4, 'F', 1},        {"y", 4, 'F', 1},        {"z", 4, 'F', 1},        {"intensity", 4, 'F', 1},
      {"normal_x", 4, 'F', 1}, {"normal_y", 4, 'F', 1}, {"normal_z", 4, 'F', 1}, {"curvature", 4, 'F', 1}};
  const std::size_t points = records.size() / 32;
  ASSERT_EQ(points, 124668u);
  const auto binary = parse_string(file);
  ASSERT_EQ(binary.stats.records, points);
  const std::string compressed = compressed_pcd(fields, records, points, LzfMode::kGreedy, true);
  expect_same_read(parse_string(compressed), binary);
}

// Records of mixed fields: x/y/z of float32 or float64, a COUNT 3 normal, padding fields, and an
// intensity of the given type; some all-zero and non-finite points.
std::string mixed_records(std::mt19937& rng, const std::vector<CompressedField>& fields, std::size_t points) {
  std::uniform_real_distribution<double> coord(-60.0, 60.0);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string out;
  for (std::size_t k = 0; k < points; ++k) {
    const bool zero = k % 17 == 3, nan = k % 23 == 5;
    for (const auto& f : fields) {
      for (std::size_t c = 0; c < f.count; ++c) {
        const bool xyz = f.name == "x" || f.name == "y" || f.name == "z";
        const double v = zero && xyz ? 0.0 : nan && f.name == "y" ? std::nan("") : coord(rng);
        if (f.type == 'F' && f.size == 4) {
          offroad::test::append_le_f32(out, static_cast<float>(v));
        } else if (f.type == 'F') {
          offroad::test::append_le_f64(out, v);
        } else {
          for (std::size_t b = 0; b < f.size; ++b) out += static_cast<char>(byte(rng));
        }
      }
    }
  }
  return out;
}

TEST(PcdCompressed, CountAndPaddingFieldsStoredOrLeftOutReadAsBinary) {
  const unsigned seed = 777;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  const std::vector<std::vector<CompressedField>> layouts = {
      {{"z", 4, 'F', 1},
       {"_", 1, 'U', 4},
       {"normal", 4, 'F', 3},
       {"x", 4, 'F', 1},
       {"intensity", 2, 'U', 1},
       {"y", 4, 'F', 1},
       {"_", 1, 'U', 2}},
      {{"x", 4, 'F', 1},
       {"y", 4, 'F', 1},
       {"z", 4, 'F', 1},
       {"_", 1, 'U', 4},
       {"intensity", 4, 'F', 1},
       {"t", 4, 'U', 1},
       {"reflectivity", 2, 'U', 1},
       {"ring", 1, 'U', 1},
       {"_", 1, 'U', 9}},
      {{"intensity", 8, 'F', 2}, {"y", 8, 'F', 1}, {"_", 1, 'U', 3}, {"x", 8, 'F', 1}, {"z", 8, 'F', 1}},
      {{"x", 4, 'F', 1}, {"y", 4, 'F', 1}, {"z", 8, 'F', 1}, {"intensity", 1, 'I', 1}},
      {{"x", 4, 'F', 1}, {"y", 4, 'F', 1}, {"z", 4, 'F', 1}},
  };
  for (std::size_t l = 0; l < layouts.size(); ++l) {
    const std::size_t points = 500 + l * 37;
    const std::string records = mixed_records(rng, layouts[l], points);
    const auto binary = parse_string(compressed_test_header(layouts[l], points, "binary") + records);
    EXPECT_GT(binary.stats.zero_points_dropped, 0u);
    EXPECT_GT(binary.stats.non_finite_points, 0u);
    for (const bool store_padding : {true, false}) {
      for (const LzfMode mode : {LzfMode::kGreedy, LzfMode::kLiteralOnly}) {
        SCOPED_TRACE(::testing::Message() << "layout " << l << " padding stored " << store_padding << " greedy "
                                          << (mode == LzfMode::kGreedy));
        expect_same_read(parse_string(compressed_pcd(layouts[l], records, points, mode, store_padding)), binary);
      }
    }
  }
}

TEST(PcdCompressed, EmptyCloudAsPclWritesIt) {
  // PCL writes compressed and uncompressed size 0 for a cloud without points.
  const std::vector<CompressedField> xyz = {{"x", 4, 'F', 1}, {"y", 4, 'F', 1}, {"z", 4, 'F', 1}};
  const std::string file = compressed_test_header(xyz, 0, "binary_compressed") + std::string(8, '\0');
  const auto read = parse_string(file);
  EXPECT_TRUE(read.cloud.empty());
  EXPECT_EQ(read.stats.records, 0u);
}

// A valid 4-point file and its pieces; the malformed cases edit one piece.
struct CompressedPieces {
  std::string header;
  std::string stream;  // LZF bytes
  std::size_t uncompressed = 48;
  std::string assemble() const { return header + offroad::test::pcd_compressed_block(stream, uncompressed); }
};

CompressedPieces compressed_pieces() {
  const std::vector<CompressedField> xyz = {{"x", 4, 'F', 1}, {"y", 4, 'F', 1}, {"z", 4, 'F', 1}};
  std::string soa;
  for (float v : {1.f, 2.f, 3.f, 4.f, 1.f, 2.f, 3.f, 4.f, 1.f, 2.f, 3.f, 4.f}) offroad::test::append_le_f32(soa, v);
  CompressedPieces p;
  p.header = compressed_test_header(xyz, 4, "binary_compressed");
  p.stream = LzfTestCompressor(LzfMode::kGreedy).compress(soa);
  return p;
}

TEST(PcdCompressed, TheFourPointFileIsValidAndTrailingBytesAreIgnored) {
  const CompressedPieces p = compressed_pieces();
  const auto read = parse_string(p.assemble());
  ASSERT_EQ(read.cloud.size(), 4u);
  EXPECT_EQ(read.cloud.xyz(2), Eigen::Vector3f(3.0f, 3.0f, 3.0f));
  // Decided: bytes after the compressed block are ignored, as after binary records (PCL ignores them).
  expect_same_read(parse_string(p.assemble() + "trailing padding"), read);
}

TEST(PcdCompressed, MalformedFilesNameFileAndByteOffset) {
  offroad::test::TempDir dir;
  const CompressedPieces good = compressed_pieces();
  const std::string data_at = std::to_string(good.header.size());
  const std::string stream_at = std::to_string(good.header.size() + 8);
  struct Bad {
    std::string name;
    std::string content;
    std::vector<std::string> fragments;
  };
  CompressedPieces wrong_size = good, tiny = good, before_start = good, overrun = good, cut = good, short_out = good;
  wrong_size.uncompressed = 44;
  tiny.header =
      compressed_test_header({{"x", 4, 'F', 1}, {"y", 4, 'F', 1}, {"z", 4, 'F', 1}}, 1000, "binary_compressed");
  tiny.stream = bytes_of({0, 1});  // 2 bytes of LZF make at most 176 bytes, not 12000
  tiny.uncompressed = 12000;
  before_start.stream = bytes_of({3, 1, 2, 3, 4, 1 << 5, 4});  // distance 5 after 4 bytes
  overrun.stream = good.stream + bytes_of({0, 9});
  cut.stream = good.stream.substr(0, good.stream.size() - 1);
  short_out.stream = bytes_of({11, 0, 0, 128, 63, 0, 0, 128, 63, 0, 0, 128, 63});  // 12 of 48 bytes
  std::string huge_compressed = good.assemble();
  huge_compressed[good.header.size() + 3] = '\x01';  // C += 2^24: beyond the file
  const std::vector<Bad> cases = {
      {"size_header_cut",
       good.header + std::string("\x10\x00\x00", 3),
       {"truncated binary_compressed data", "byte offset " + data_at, "only 3 bytes"}},
      {"no_size_header", good.header, {"truncated binary_compressed data", "only 0 bytes"}},
      {"compressed_beyond_file",
       huge_compressed,
       {"compressed size 167772", "is larger than the", "byte offset " + data_at}},
      {"uncompressed_disagrees",
       wrong_size.assemble(),
       {"uncompressed size 44", "POINTS 4 x 12 bytes a point = 48",
        "byte offset " + std::to_string(good.header.size() + 4)}},
      {"uncompressed_beyond_lzf",
       tiny.assemble(),
       {"2 compressed bytes cannot hold the 12000 bytes", "at most 88 times"}},
      {"reference_before_start",
       before_start.assemble(),
       {"corrupt binary_compressed data", "before the start of the output",
        "byte offset " + std::to_string(good.header.size() + 8 + 5), "after 4 of 48"}},
      {"output_overrun",
       overrun.assemble(),
       {"writes past the declared uncompressed size",
        "byte offset " + std::to_string(good.header.size() + 8 + good.stream.size()), "after 48 of 48"}},
      {"truncated_stream", cut.assemble(), {"corrupt binary_compressed data", "ends inside an instruction"}},
      {"short_output",
       short_out.assemble(),
       {"ends before the declared uncompressed size", "after 12 of 48",
        "byte offset " + std::to_string(good.header.size() + 8 + 13)}},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = dir.file(c.name + ".pcd");
    offroad::test::write_bytes(path, c.content);
    std::vector<std::string> fragments = c.fragments;
    fragments.insert(fragments.begin(), path + ": ");
    offroad::test::expect_parse_error([&] { offroad::read_pcd(path); }, fragments);
  }
}

// Every prefix and random corruption of a compressed file either parses or throws ParseError;
// under ASan this also shows the decompressor stays inside its buffers.
TEST(PcdCompressed, PrefixesAndCorruptionsNeverCrash) {
  const unsigned seed = 4321;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  const std::vector<CompressedField> fields = {
      {"x", 4, 'F', 1}, {"_", 1, 'U', 2}, {"y", 4, 'F', 1}, {"z", 4, 'F', 1}, {"intensity", 2, 'U', 1}};
  const std::string records = mixed_records(rng, fields, 60);
  const std::string full = compressed_pcd(fields, records, 60, LzfMode::kGreedy, true);
  const auto expected = parse_string(full);
  for (std::size_t cut = 0; cut < full.size(); ++cut) {
    const std::vector<char> bytes(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut));
    EXPECT_THROW(offroad::parse_pcd(bytes.data(), bytes.size()), offroad::ParseError) << "prefix of " << cut;
  }
  std::uniform_int_distribution<std::size_t> where(0, full.size() - 1);
  std::uniform_int_distribution<int> byte(0, 255);
  int parsed = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<char> bytes(full.begin(), full.end());
    for (int k = 0; k < 3; ++k) bytes[where(rng)] = static_cast<char>(byte(rng));
    try {
      const auto read = offroad::parse_pcd(bytes.data(), bytes.size());
      EXPECT_EQ(read.cloud.size() + read.stats.zero_points_dropped, read.stats.records);
      ++parsed;
    } catch (const offroad::ParseError&) {
    }
  }
  EXPECT_GT(parsed, 0);
  EXPECT_EQ(expected.stats.records, 60u);
}

}  // namespace pcd_compressed_test
