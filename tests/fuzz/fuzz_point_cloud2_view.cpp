/// \file
/// libFuzzer target: offroad::PointCloud2View over a description and data made from the fuzzer's
/// bytes. An independent check of the description (below) decides whether it is valid and which
/// parameter the rejection must name; an accepted view must read every point's x, y, z exactly as
/// an independent byte-by-byte decoding does, never outside the data (the data is an exact-size
/// heap block, so AddressSanitizer sees any over-read), and ScanRasterizer must count every point.
///
/// Input: a header byte (bit 0 big-endian), height (0..3), width (0..15), point_step (0..63), a
/// row_step slack (-4..11), a data-size slack (-8..7), the field count (0..7), 4 bytes a field
/// (name index, offset 0..71, datatype 0..9, count 0..3), then the data bytes (zeros past the end).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "fuzz_check.hpp"
#include "fuzz_input.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/point_cloud2_view.hpp"
#include "offroad/mapping/scan_rasterizer.hpp"

namespace {

const char* const kNames[8] = {"x", "y", "z", "intensity", "ring", "t", "", "X"};

std::uint32_t ref_size(std::uint8_t datatype) {
  static const std::uint32_t sizes[10] = {0, 1, 1, 2, 2, 4, 4, 4, 8, 0};
  return datatype < 10 ? sizes[datatype] : 0;
}

/// The parameter a rejection must name (empty: valid), checked in the view's documented order:
/// the byte extent first, then the fields in order, then the presence of x, y, z.
OFFROAD_FUZZ_REFERENCE std::string expected_rejection(const std::vector<offroad::PointField>& fields,
                                                      const offroad::PointCloud2Layout& l, std::size_t size) {
  const std::uint64_t points = static_cast<std::uint64_t>(l.width) * l.height;
  if (points == 0 && size != 0) return l.width == 0 ? "width" : "height";
  if (points != 0) {
    if (l.point_step == 0) return "point_step";
    if (static_cast<std::uint64_t>(l.row_step) < static_cast<std::uint64_t>(l.width) * l.point_step) return "row_step";
    // row_step x height > 0 here, so an empty (possibly null) data block is short too.
    if (size < static_cast<std::uint64_t>(l.row_step) * l.height) return "data";
  }
  bool found[3] = {false, false, false};
  for (std::size_t i = 0; i < fields.size(); ++i) {
    const offroad::PointField& f = fields[i];
    const std::string label = "fields[" + std::to_string(i) + "] (" + f.name + ")";
    const std::uint64_t end = f.offset + static_cast<std::uint64_t>(f.count) * ref_size(f.datatype);
    if (ref_size(f.datatype) == 0 || f.count == 0 || end > l.point_step) return label;
    for (std::size_t j = 0; j < i; ++j) {
      const offroad::PointField& e = fields[j];
      const std::uint64_t e_end = e.offset + static_cast<std::uint64_t>(e.count) * ref_size(e.datatype);
      if (e.name == f.name || (f.offset < e_end && e.offset < end)) return label;
    }
    const int axis = f.name == "x" ? 0 : f.name == "y" ? 1 : f.name == "z" ? 2 : -1;
    if (axis >= 0 && f.count != 1) return label;
    if (axis >= 0) found[axis] = true;
  }
  return found[0] && found[1] && found[2] ? "" : "fields";
}

/// One coordinate decoded byte by byte (no memcpy of the value, no shared code with the view).
OFFROAD_FUZZ_REFERENCE double ref_decode(const std::uint8_t* p, std::uint8_t datatype, bool big) {
  const std::uint32_t n = ref_size(datatype);
  std::uint64_t u = 0;
  for (std::uint32_t b = 0; b < n; ++b) u |= static_cast<std::uint64_t>(p[big ? n - 1 - b : b]) << (8 * b);
  switch (datatype) {
    case 1:
      return static_cast<double>(static_cast<std::int8_t>(u));
    case 3:
      return static_cast<double>(static_cast<std::int16_t>(u));
    case 5:
      return static_cast<double>(static_cast<std::int32_t>(u));
    case 7: {
      const auto bits = static_cast<std::uint32_t>(u);
      float f;
      std::memcpy(&f, &bits, sizeof f);
      return static_cast<double>(f);
    }
    case 8: {
      double d;
      std::memcpy(&d, &u, sizeof d);
      return d;
    }
    default:
      return static_cast<double>(u);
  }
}

OFFROAD_FUZZ_REFERENCE const offroad::PointField* find_field(const std::vector<offroad::PointField>& fields,
                                                             const char* name) {
  for (const offroad::PointField& f : fields)
    if (f.name == name) return &f;
  return nullptr;
}

/// An accepted view: every point as the reference decodes it, and the rasterizer counts them all.
void check_accepted(const offroad::PointCloud2View& view, const offroad::PointCloud2Layout& l,
                    const std::vector<std::uint8_t>& data) {
  OFFROAD_FUZZ_CHECK(view.size() == static_cast<std::size_t>(l.width) * l.height, "size != width x height");
  const offroad::PointField* axes[3] = {find_field(l.fields, "x"), find_field(l.fields, "y"),
                                        find_field(l.fields, "z")};
  std::size_t k = 0;
  view.for_each_xyz([&](float x, float y, float z) {
    OFFROAD_FUZZ_CHECK(k < view.size(), "more points than width x height");
    const std::size_t at = (k / l.width) * l.row_step + (k % l.width) * l.point_step;
    const float got[3] = {x, y, z};
    for (int a = 0; a < 3; ++a) {
      const float want =
          static_cast<float>(ref_decode(data.data() + at + axes[a]->offset, axes[a]->datatype, l.is_bigendian));
      OFFROAD_FUZZ_CHECK(offroad_fuzz::same_bits(got[a], want) || (std::isnan(got[a]) && std::isnan(want)),
                         "coordinate differs from the byte-by-byte decoding");
    }
    ++k;
  });
  OFFROAD_FUZZ_CHECK(k == view.size(), "fewer points than width x height");
  offroad::WrappingGridParams grid;
  grid.size_cells = 32;
  static offroad::ScanLayers layers(grid);
  static offroad::ScanRasterizer rasterizer;
  const offroad::ScanStats s = rasterizer.rasterize(view, Eigen::Isometry3f::Identity(), layers);
  OFFROAD_FUZZ_CHECK(s.points_in == view.size(), "rasterizer points_in != view size");
  OFFROAD_FUZZ_CHECK(s.points_used + s.points_rejected == s.points_in, "rasterizer counts do not add up");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* bytes, std::size_t size) {
  offroad_fuzz::FuzzInput in(bytes, size);
  offroad::PointCloud2Layout l;
  l.is_bigendian = (in.u8() & 1u) != 0;
  l.height = static_cast<std::uint32_t>(in.range(0, 3));
  l.width = static_cast<std::uint32_t>(in.range(0, 15));
  l.point_step = static_cast<std::uint32_t>(in.range(0, 63));
  const int row_slack = in.range(-4, 11);
  const int size_slack = in.range(-8, 7);
  const int n_fields = in.range(0, 7);
  for (int i = 0; i < n_fields; ++i) {
    offroad::PointField f;
    f.name = kNames[in.u8() & 7u];
    f.offset = static_cast<std::uint32_t>(in.range(0, 71));
    f.datatype = static_cast<std::uint8_t>(in.range(0, 9));
    f.count = static_cast<std::uint32_t>(in.range(0, 3));
    l.fields.push_back(f);
  }
  const long row = static_cast<long>(l.width * l.point_step) + row_slack;
  l.row_step = static_cast<std::uint32_t>(row < 0 ? 0 : row);
  const long bytes_wanted = static_cast<long>(l.row_step) * static_cast<long>(l.height) + size_slack;
  std::vector<std::uint8_t> data(static_cast<std::size_t>(bytes_wanted < 0 ? 0 : bytes_wanted));
  for (std::uint8_t& b : data) b = in.u8();

  const std::string expected = expected_rejection(l.fields, l, data.size());
  try {
    const offroad::PointCloud2View view(data.data(), data.size(), l);
    OFFROAD_FUZZ_CHECK(expected.empty(), "accepted a description the reference rejects");
    check_accepted(view, l, data);
  } catch (const offroad::InvalidParameter& e) {
    OFFROAD_FUZZ_CHECK(!expected.empty(), "rejected a valid description");
    OFFROAD_FUZZ_CHECK(e.parameter() == expected, "the rejection names another parameter than the reference");
  }
  return 0;
}
