#pragma once
/// \file
/// The step of parse_pcd() that reads `DATA binary_compressed`, the layout PCL's
/// savePCDFileBinaryCompressed writes: after the DATA line a little-endian uint32 compressed size
/// C and uint32 uncompressed size U, then C bytes of LZF (lzf.hpp) that decode to U bytes holding
/// the fields one after another (all x values, then all y, ...), each field SIZE x COUNT bytes a
/// point.
///
/// Padding fields ("_"): PCL's writer leaves them out of the data (and out of the header), and
/// its reader expects them absent; other writers store them. U tells which: POINTS x the point
/// size with them, or without them. Bytes after the C compressed bytes are ignored, as bytes after
/// the last binary record are (writers may pad a file).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "offroad/core/error.hpp"
#include "offroad/io/detail/lzf.hpp"
#include "offroad/io/detail/pcd_data.hpp"
#include "offroad/io/detail/pcd_header.hpp"
#include "offroad/io/file_bytes.hpp"
#include "offroad/io/point_cloud.hpp"

namespace offroad::detail {

/// The bytes of one point in the decompressed data: every field's SIZE x COUNT, leaving out the
/// "_" padding fields when `padding_stored` is false.
inline std::size_t pcd_stored_point_step(const PcdLayout& layout, bool padding_stored) {
  std::size_t step = 0;
  for (const PcdField& f : layout.fields) {
    if (padding_stored || f.name != "_") step += f.size * f.count;
  }
  return step;
}

/// The two sizes that follow the DATA line, checked against the file and the header.
struct PcdCompressedSizes {
  std::size_t compressed = 0;    // C: LZF bytes after the 8-byte size header
  std::size_t uncompressed = 0;  // U: POINTS x the stored point size
  bool padding_stored = true;    // whether U includes the "_" fields
};

/// Reads and checks C and U: the size header is complete, C fits in the file, U is POINTS x the
/// point size (with or without the padding fields) and some C bytes of LZF could produce it.
inline PcdCompressedSizes read_pcd_compressed_sizes(const unsigned char* bytes, std::size_t size,
                                                    std::size_t data_offset, const PcdLayout& layout,
                                                    const std::string& file) {
  const std::size_t available = size - data_offset;
  const std::string at = " at byte offset " + std::to_string(data_offset);
  if (available < 8) {
    throw ParseError(file, 0,
                     "truncated binary_compressed data: the 8-byte size header (compressed size, uncompressed size)" +
                         at + " has only " + std::to_string(available) + " bytes");
  }
  PcdCompressedSizes s;
  s.compressed = load_le_u32(bytes + data_offset);
  s.uncompressed = load_le_u32(bytes + data_offset + 4);
  if (s.compressed > available - 8) {
    throw ParseError(file, 0,
                     "truncated binary_compressed data: compressed size " + std::to_string(s.compressed) + " (uint32" +
                         at + ") is larger than the " + std::to_string(available - 8) + " bytes after the size header");
  }
  // Saturating: a header may declare more bytes than a size_t holds; U (a uint32) never matches it.
  const auto times_points = [&](std::size_t step) {
    return layout.points > SIZE_MAX / step ? SIZE_MAX : layout.points * step;  // step >= 12: x, y, z
  };
  const std::size_t with_padding = times_points(pcd_stored_point_step(layout, true));
  const std::size_t without_padding = times_points(pcd_stored_point_step(layout, false));
  s.padding_stored = s.uncompressed == with_padding;
  if (!s.padding_stored && s.uncompressed != without_padding) {
    std::string expected = "POINTS " + std::to_string(layout.points) + " x " +
                           std::to_string(pcd_stored_point_step(layout, true)) +
                           " bytes a point = " + std::to_string(with_padding);
    if (without_padding != with_padding) {
      expected += " (or " + std::to_string(without_padding) + " without the '_' padding fields)";
    }
    throw ParseError(file, 0,
                     "binary_compressed: uncompressed size " + std::to_string(s.uncompressed) +
                         " (uint32 at byte offset " + std::to_string(data_offset + 4) +
                         ") disagrees with the header's " + expected);
  }
  if (s.uncompressed > lzf_max_output(s.compressed)) {
    throw ParseError(file, 0,
                     "corrupt binary_compressed data: " + std::to_string(s.compressed) +
                         " compressed bytes cannot hold the " + std::to_string(s.uncompressed) +
                         " bytes the header declares (LZF expands at most 88 times)");
  }
  return s;
}

/// Decodes the C bytes after the size header into `out` (U bytes); a failure names the byte offset
/// in the file of the instruction that failed and how much had been decoded.
inline void decompress_pcd_data(const unsigned char* bytes, std::size_t data_offset, const PcdCompressedSizes& s,
                                unsigned char* out, const std::string& file) {
  const std::size_t start = data_offset + 8;
  const LzfResult r = lzf_decompress(bytes + start, s.compressed, out, s.uncompressed);
  if (r.status == LzfStatus::kOk) return;
  const std::string where = r.status == LzfStatus::kShortOutput ? " (the compressed data ends at byte offset "
                                                                : " (instruction at byte offset ";
  throw ParseError(file, 0,
                   std::string("corrupt binary_compressed data: ") + lzf_status_text(r.status) + where +
                       std::to_string(start + r.in_pos) + ", after " + std::to_string(r.out_pos) + " of " +
                       std::to_string(s.uncompressed) + " uncompressed bytes)");
}

/// Where field `f` of layout.fields starts in the decompressed data, and its bytes a point.
struct PcdFieldBlock {
  std::size_t offset = 0;
  std::size_t stride = 0;
};

inline PcdFieldBlock pcd_field_block(const PcdLayout& layout, std::size_t f, bool padding_stored) {
  std::size_t before = 0;
  for (std::size_t i = 0; i < f; ++i) {
    const PcdField& g = layout.fields[i];
    if (padding_stored || g.name != "_") before += g.size * g.count;
  }
  const PcdField& field = layout.fields[f];
  return {before * layout.points, field.size * field.count};
}

/// The points of the decompressed structure of arrays `soa`. Conversions are those of
/// read_pcd_binary(), so a point gives the same bits in either encoding.
inline PointCloudRead read_pcd_soa_points(const unsigned char* soa, const PcdLayout& layout, bool padding_stored) {
  const std::size_t n = layout.points;
  PointCloudRead out;
  PointAppender append(out, n);  // n x the point size = U, which the file's size bounds
  const bool has_intensity = layout.has(kPcdIntensity);
  const auto block = [&](PcdRole r) { return pcd_field_block(layout, layout.role[r], padding_stored); };
  PcdField fx = layout.field(kPcdX), fy = layout.field(kPcdY), fz = layout.field(kPcdZ);
  const PcdField fi = has_intensity ? layout.field(kPcdIntensity) : PcdField{};
  const PcdFieldBlock bx = block(kPcdX), by = block(kPcdY), bz = block(kPcdZ);
  const PcdFieldBlock bi = has_intensity ? block(kPcdIntensity) : PcdFieldBlock{};
  if (fx.size == 4 && fy.size == 4 && fz.size == 4) {
    // float32 x, y, z read as 4-byte records whose x sits at the x block's offset, and so on.
    fx.offset = bx.offset;
    fy.offset = by.offset;
    fz.offset = bz.offset;
    if (!has_intensity) {
      append_pcd_float32_points(append, soa, n, 4, fx, fy, fz, [](const unsigned char*) { return 0.0f; });
    } else if (fi.type == 'F' && fi.size == 4 && fi.count == 1) {
      const std::size_t oi = bi.offset;
      append_pcd_float32_points(append, soa, n, 4, fx, fy, fz, [oi](const unsigned char* p) {
        return narrow_to_float(static_cast<double>(load_le_f32(p + oi)));
      });
    } else {
      append_pcd_float32_points(append, soa, n, 4, fx, fy, fz, [soa, bi, fi](const unsigned char* p) {
        const auto k = static_cast<std::size_t>(p - soa) / 4;
        return narrow_to_float(load_pcd_value(soa + bi.offset + k * bi.stride, fi));
      });
    }
  } else {
    for (std::size_t k = 0; k < n; ++k) {
      const auto value = [soa, k](const PcdField& f, const PcdFieldBlock& b) {
        return narrow_to_float(load_pcd_value(soa + b.offset + k * b.stride, f));
      };
      append.add(value(fx, bx), value(fy, by), value(fz, bz), has_intensity ? value(fi, bi) : 0.0f);
    }
  }
  append.finish();
  return out;
}

/// DATA binary_compressed: checks the sizes, decompresses, reads the points. Never reads outside
/// [data, data + size) and allocates at most 88 x the file's size for the decompressed data.
inline PointCloudRead read_pcd_binary_compressed(const void* data, std::size_t size, std::size_t data_offset,
                                                 const PcdLayout& layout, const std::string& file) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  const PcdCompressedSizes s = read_pcd_compressed_sizes(bytes, size, data_offset, layout, file);
  // Not value-initialised: lzf_decompress() succeeds only after writing every byte.
  const std::unique_ptr<unsigned char[]> soa(new unsigned char[s.uncompressed > 0 ? s.uncompressed : 1]);
  decompress_pcd_data(bytes, data_offset, s, soa.get(), file);
  return read_pcd_soa_points(soa.get(), layout, s.padding_stored);
}

}  // namespace offroad::detail
