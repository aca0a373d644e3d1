/// \file
/// libFuzzer target: offroad::parse_kitti_scan on arbitrary bytes. ParseError is the expected
/// outcome for bad input and must happen exactly when the size is 0 or not a multiple of 16; on
/// success the cloud must equal a direct decoding of the records with the all-zero ones removed.

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "fuzz_check.hpp"
#include "offroad/core/error.hpp"
#include "offroad/io/kitti_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const bool valid_size = size != 0 && size % 16 == 0;
  offroad::PointCloudRead r;
  try {
    r = offroad::parse_kitti_scan(data, size, "fuzz.bin");
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(!valid_size, "ParseError on a buffer of whole 16-byte records");
    OFFROAD_FUZZ_CHECK(e.file() == "fuzz.bin", "ParseError does not name the file");
    return 0;
  }
  OFFROAD_FUZZ_CHECK(valid_size, "accepted an empty or truncated scan");
  OFFROAD_FUZZ_CHECK(r.stats.records == size / 16, "records != size / 16");
  offroad_fuzz::check_cloud_invariants(r);

  // Independent decoding: records in order, all-zero x, y, z (any intensity) dropped.
  std::size_t kept = 0, zeros = 0;
  for (std::size_t i = 0; i < size / 16; ++i) {
    float v[4];
    std::memcpy(v, data + 16 * i, sizeof v);
    if (v[0] == 0.0f && v[1] == 0.0f && v[2] == 0.0f) {
      ++zeros;
      continue;
    }
    OFFROAD_FUZZ_CHECK(kept < r.cloud.size(), "fewer points than non-zero records");
    const float* p = r.cloud.data() + 4 * kept;
    for (int k = 0; k < 4; ++k) OFFROAD_FUZZ_CHECK(offroad_fuzz::same_bits(p[k], v[k]), "point differs from record");
    ++kept;
  }
  OFFROAD_FUZZ_CHECK(kept == r.cloud.size(), "points kept != non-zero records");
  OFFROAD_FUZZ_CHECK(zeros == r.stats.zero_points_dropped, "zero_points_dropped != all-zero records");
  return 0;
}
