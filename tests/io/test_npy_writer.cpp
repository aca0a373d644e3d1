// .npy writer: header bytes exactly as the NumPy format 1.0 spec gives them, bit-exact round
// trips, storage-order independence, no partial file on failure, and the checking reader.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>

#include "io_test_helpers.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad_test_data.hpp"

namespace {

using offroad::test::expect_parse_error;
using offroad::test::TempDir;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(NpyWriter, HeaderBytesFollowTheSpec) {
  // numpy.save of a (3, 4) float32 array writes exactly these 128 bytes of header: magic,
  // version 1.0, HEADER_LEN = 118 little-endian, the dict, space padding, '\n'.
  const std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': (3, 4), }";
  std::string expected = std::string("\x93NUMPY\x01\x00\x76\x00", 10) + dict;
  expected += std::string(128 - 1 - expected.size(), ' ') + "\n";
  ASSERT_EQ(expected.size(), 128u);
  EXPECT_EQ(offroad::npy_header_float32(3, 4), expected);

  for (std::size_t rows : {1u, 7u, 512u, 100000u}) {
    for (std::size_t cols : {1u, 64u, 512u, 1234567u}) {
      const std::string h = offroad::npy_header_float32(rows, cols);
      EXPECT_EQ(h.size() % 64, 0u);
      EXPECT_EQ(h.back(), '\n');
      const auto header_len =
          static_cast<std::size_t>(static_cast<unsigned char>(h[8]) | (static_cast<unsigned char>(h[9]) << 8));
      EXPECT_EQ(header_len + 10, h.size());
      EXPECT_NE(h.find("'shape': (" + std::to_string(rows) + ", " + std::to_string(cols) + "), }"), std::string::npos);
    }
  }
}

TEST(NpyWriter, FileIsHeaderThenLittleEndianRowMajorFloats) {
  TempDir dir;
  offroad::GridArray<float> a(2, 3);
  a << 1.0f, -2.0f, 0.5f, 3.0f, std::numeric_limits<float>::quiet_NaN(), -0.0f;
  const std::string path = dir.file("a.npy");
  offroad::write_npy(path, a);
  const std::string bytes = slurp(path);
  ASSERT_EQ(bytes.size(), 128u + 6 * 4);
  EXPECT_EQ(bytes.substr(0, 128), offroad::npy_header_float32(2, 3));
  // 1.0f = 0x3f800000 -> 00 00 80 3f; -2.0f = 0xc0000000; element order [0,0], [0,1], ...
  EXPECT_EQ(bytes.substr(128, 8), std::string("\x00\x00\x80\x3f\x00\x00\x00\xc0", 8));
  EXPECT_EQ(bytes.substr(128 + 20, 4), std::string("\x00\x00\x00\x80", 4));  // -0.0f
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(NpyWriter, RoundTripIsBitExact) {
  const unsigned seed = 31337;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> value(-1e4f, 1e4f);
  TempDir dir;
  for (Eigen::Index rows : {1, 5, 64}) {
    for (Eigen::Index cols : {1, 3, 100}) {
      offroad::GridArray<float> a(rows, cols);
      for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = value(rng);
      a(0, 0) = std::numeric_limits<float>::quiet_NaN();
      a(rows - 1, cols - 1) = std::numeric_limits<float>::infinity();
      const std::string path = dir.file("r.npy");
      offroad::write_npy(path, a);
      const auto b = offroad::read_npy_float32(path);
      ASSERT_EQ(b.rows(), rows);
      ASSERT_EQ(b.cols(), cols);
      EXPECT_EQ(std::memcmp(a.data(), b.data(), static_cast<std::size_t>(a.size()) * sizeof(float)), 0);
    }
  }
}

TEST(NpyWriter, ColumnMajorAndBlockInputsKeepElementOrder) {
  TempDir dir;
  Eigen::ArrayXXf col_major(3, 4);  // column-major storage
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) col_major(r, c) = static_cast<float>(10 * r + c);
  }
  const std::string path = dir.file("c.npy");
  offroad::write_npy(path, col_major);
  auto back = offroad::read_npy_float32(path);
  ASSERT_EQ(back.rows(), 3);
  ASSERT_EQ(back.cols(), 4);
  EXPECT_TRUE((back == col_major).all());

  offroad::GridArray<float> big = offroad::GridArray<float>::Zero(6, 6);
  big(2, 3) = 7.0f;
  offroad::write_npy(path, big.block(1, 2, 3, 2));  // a strided row-major block
  back = offroad::read_npy_float32(path);
  ASSERT_EQ(back.rows(), 3);
  ASSERT_EQ(back.cols(), 2);
  EXPECT_EQ(back(1, 1), 7.0f);
  EXPECT_EQ(back.sum(), 7.0f);

  const float raw[6] = {1, 2, 3, 4, 5, 6};
  offroad::write_npy(path, raw, 2, 3);
  back = offroad::read_npy_float32(path);
  EXPECT_EQ(back(1, 0), 4.0f);
}

TEST(NpyWriter, FailureNamesFileAndLeavesNothing) {
  TempDir dir;
  const std::string path = dir.file("no_such_dir/out.npy");
  offroad::GridArray<float> a = offroad::GridArray<float>::Ones(2, 2);
  try {
    offroad::write_npy(path, a);
    ADD_FAILURE() << "no error";
  } catch (const offroad::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  EXPECT_TRUE(std::filesystem::is_empty(dir.path()));
}

TEST(NpyWriter, ReplacesAnExistingFileWhole) {
  TempDir dir;
  const std::string path = dir.file("x.npy");
  offroad::write_npy(path, offroad::GridArray<float>::Constant(50, 50, 1.0f).eval());
  offroad::write_npy(path, offroad::GridArray<float>::Constant(2, 2, 2.0f).eval());
  EXPECT_EQ(slurp(path).size(), 128u + 16u);
  EXPECT_EQ(offroad::read_npy_float32(path).sum(), 8.0f);
}

TEST(NpyReader, RejectsOtherFilesWithPosition) {
  TempDir dir;
  const std::string good = offroad::npy_header_float32(2, 2) + std::string(16, '\0');
  const auto check = [&](const std::string& name, const std::string& bytes, const std::string& fragment) {
    const std::string path = dir.file(name);
    offroad::test::write_bytes(path, bytes);
    expect_parse_error([&] { offroad::read_npy_float32(path); }, {path, "byte offset", fragment});
  };
  check("magic.npy", "PK\x03\x04 not numpy", "bad magic");
  check("short_data.npy", good.substr(0, good.size() - 1), "data has 15 bytes, shape needs 4 x 4");
  std::string f8 = good;
  f8.replace(f8.find("<f4"), 3, "<f8");
  check("f8.npy", f8, "'<f4'");
  std::string fortran = good;
  fortran.replace(fortran.find("False"), 5, "True ");
  check("fortran.npy", fortran, "fortran_order");
  check("cut_header.npy", good.substr(0, 40), "truncated header");
  std::string version = good;
  version[6] = '\x09';
  check("version.npy", version, "version 9");
}

TEST(NpyReader, PrefixesAndCorruptionsNeverCrash) {
  const unsigned seed = 5150;
  OFFROAD_PRINT_SEED(seed);
  std::mt19937 rng(seed);
  const std::string full = offroad::npy_header_float32(3, 2) + std::string(24, '\x01');
  for (std::size_t cut = 0; cut <= full.size(); ++cut) {
    std::vector<char> bytes(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(cut));
    try {
      offroad::parse_npy_float32(bytes.data(), bytes.size());
      EXPECT_EQ(cut, full.size());
    } catch (const offroad::ParseError&) {
      EXPECT_LT(cut, full.size());
    }
  }
  std::uniform_int_distribution<std::size_t> where(0, 127);  // corrupt the header
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 3000; ++trial) {
    std::vector<char> bytes(full.begin(), full.end());
    for (int k = 0; k < 3; ++k) bytes[where(rng)] = static_cast<char>(byte(rng));
    try {
      const auto a = offroad::parse_npy_float32(bytes.data(), bytes.size());
      EXPECT_EQ(static_cast<std::size_t>(a.size()) * 4, full.size() - 128);
    } catch (const offroad::ParseError&) {
    }
  }
}

}  // namespace
