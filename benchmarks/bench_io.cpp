// File readers and the .npy writer: parsing from memory (the part the library controls) and
// one .npy map layer written to disk.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "offroad/io/kitti_reader.hpp"
#include "offroad/io/npy_writer.hpp"
#include "offroad/io/pcd_reader.hpp"
// The tests' LZF encoder (not the reader's code) makes the binary_compressed files.
#include "../tests/io/lzf_test_compressor.hpp"

namespace {

constexpr int kPoints = 60000;

std::string synthetic_pcd(bool binary) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<float> coord(-50.0f, 50.0f);
  std::string out = "VERSION 0.7\nFIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\nCOUNT 1 1 1 1\nWIDTH " +
                    std::to_string(kPoints) + "\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS " + std::to_string(kPoints) +
                    "\nDATA " + (binary ? "binary\n" : "ascii\n");
  char line[128];
  for (int i = 0; i < kPoints; ++i) {
    const float v[4] = {coord(rng), coord(rng), coord(rng) * 0.1f, coord(rng) + 50.0f};
    if (binary) {
      out.append(reinterpret_cast<const char*>(v), sizeof v);  // x86-64: little-endian
    } else {
      std::snprintf(line, sizeof line, "%.6g %.6g %.6g %.6g\n", v[0], v[1], v[2], v[3]);
      out += line;
    }
  }
  return out;
}

void BM_ParseKittiRellis(benchmark::State& state) {
  const std::filesystem::path path =
      std::filesystem::path(OFFROAD_DATA_DIR_DEFAULT) / "lidar" / "rellis3d_vlp32c_000104.bin";
  if (std::string(OFFROAD_DATA_DIR_DEFAULT).empty() || !std::filesystem::exists(path)) {
    state.SkipWithError("shared data lidar/rellis3d_vlp32c_000104.bin not found");
    return;
  }
  const auto bytes = offroad::detail::read_file_bytes(path.string());
  for (auto _ : state) {
    auto read = offroad::parse_kitti_scan(bytes.data(), bytes.size());
    benchmark::DoNotOptimize(read.cloud.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<long>(bytes.size() / 16));
}
BENCHMARK(BM_ParseKittiRellis)->Name("IoParse/kitti_rellis_vlp32c")->Unit(benchmark::kMicrosecond);

void parse_pcd_loop(benchmark::State& state, bool binary) {
  const std::string bytes = synthetic_pcd(binary);
  for (auto _ : state) {
    auto read = offroad::parse_pcd(bytes.data(), bytes.size());
    benchmark::DoNotOptimize(read.cloud.data());
  }
  state.SetItemsProcessed(state.iterations() * kPoints);
}
void BM_ParsePcdBinary(benchmark::State& state) { parse_pcd_loop(state, true); }
void BM_ParsePcdAscii(benchmark::State& state) { parse_pcd_loop(state, false); }
BENCHMARK(BM_ParsePcdBinary)->Name("IoParse/pcd_binary_60k")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ParsePcdAscii)->Name("IoParse/pcd_ascii_60k")->Unit(benchmark::kMicrosecond);

/// The shared data folder: $OFFROAD_DATA_DIR when set, else the CMake default; empty when unknown.
std::filesystem::path bench_data_dir() {
  if (const char* env = std::getenv("OFFROAD_DATA_DIR"); env != nullptr && *env != '\0') return env;
  return OFFROAD_DATA_DIR_DEFAULT;
}

/// The 16 binary PCD scans of KITTI 00 (124k points of 8 float32 fields each, about 4 MB a file),
/// read into memory; empty (the benchmark skipped) when the shared data is absent.
std::vector<std::string> kitti00_pcd_files(benchmark::State& state) {
  const std::filesystem::path dir = bench_data_dir() / "sequences" / "kitti00_000000-000015" / "velodyne";
  std::vector<std::string> files;
  for (int i = 0; i < 16; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "%06d.pcd", i);
    const std::filesystem::path path = dir / name;
    if (bench_data_dir().empty() || !std::filesystem::exists(path)) {
      state.SkipWithError("shared data sequences/kitti00_000000-000015/velodyne/*.pcd not found");
      return {};
    }
    const auto raw = offroad::detail::read_file_bytes(path.string());
    files.emplace_back(raw.begin(), raw.end());
  }
  return files;
}

/// Parses `files` round-robin (held in memory, so the number is the parser's, not the disk's);
/// bytes processed = the files' sizes.
void parse_pcd_round_robin(benchmark::State& state, const std::vector<std::string>& files) {
  if (files.empty()) return;
  std::size_t next = 0;
  long bytes = 0;
  for (auto _ : state) {
    const std::string& file = files[next];
    auto read = offroad::parse_pcd(file.data(), file.size());
    benchmark::DoNotOptimize(read.cloud.data());
    bytes += static_cast<long>(file.size());
    next = (next + 1) % files.size();
  }
  state.SetBytesProcessed(bytes);
}

void BM_ParsePcdKitti00(benchmark::State& state) { parse_pcd_round_robin(state, kitti00_pcd_files(state)); }
BENCHMARK(BM_ParsePcdKitti00)->Name("IoParse/pcd_kitti00")->Unit(benchmark::kMicrosecond);

/// The same 16 KITTI 00 scans rewritten as DATA binary_compressed (fields one after another, LZF
/// by the tests' greedy encoder); bytes = the compressed files.
void BM_ParsePcdCompressedKitti00(benchmark::State& state) {
  std::vector<std::string> files = kitti00_pcd_files(state);
  const std::string data_line = "DATA binary\n";
  for (std::string& file : files) {
    const std::size_t at = file.find(data_line);
    const std::size_t points = (file.size() - at - data_line.size()) / 32;  // 8 float32 fields
    const std::string soa = offroad::test::pcd_records_to_fields(
        file.substr(at + data_line.size()), points, std::vector<std::size_t>(8, 4), std::vector<bool>(8, true));
    offroad::test::LzfTestCompressor compressor(offroad::test::LzfMode::kGreedy);
    file = file.substr(0, at) + "DATA binary_compressed\n" +
           offroad::test::pcd_compressed_block(compressor.compress(soa), soa.size());
  }
  parse_pcd_round_robin(state, files);
}
BENCHMARK(BM_ParsePcdCompressedKitti00)->Name("IoParse/pcd_compressed_kitti00")->Unit(benchmark::kMicrosecond);

void BM_WriteNpy(benchmark::State& state) {
  const offroad::GridArray<float> layer = offroad::GridArray<float>::Random(512, 512);
  const std::string path = (std::filesystem::temp_directory_path() / "offroad_bench_layer.npy").string();
  for (auto _ : state) offroad::write_npy(path, layer);
  std::remove(path.c_str());
  state.SetBytesProcessed(state.iterations() * 512 * 512 * 4);
}
BENCHMARK(BM_WriteNpy)->Name("IoWrite/npy_512")->Unit(benchmark::kMicrosecond);

}  // namespace
