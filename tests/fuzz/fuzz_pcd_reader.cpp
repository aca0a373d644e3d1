/// \file
/// libFuzzer target: offroad::parse_pcd on arbitrary bytes. ParseError is the expected outcome
/// for bad input. On success: the reader invariants hold, the record count is the one the header
/// declares (found here by an independent scan of the header) and, for ascii data, the number of
/// non-blank data lines; and the cloud survives a round trip through a binary PCD with another
/// field order, padding and a different intensity type, through a binary_compressed PCD (literal
/// LZF runs written here, padding stored) and through an ascii PCD.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>
#include <vector>

#include "fuzz_check.hpp"
#include "offroad/core/error.hpp"
#include "offroad/io/pcd_reader.hpp"

namespace {

struct HeaderFacts {
  long long width = -1, height = 1, points = -1;
  std::string_view kind;
  std::size_t data_offset = 0;  // first byte after the DATA line
};

bool upper_equals(std::string_view a, const char* b) {
  if (a.size() != std::strlen(b)) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const char c = (a[i] >= 'a' && a[i] <= 'z') ? static_cast<char>(a[i] - 'a' + 'A') : a[i];
    if (c != b[i]) return false;
  }
  return true;
}

std::vector<std::string_view> words(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && offroad_fuzz::is_blank(line[i])) ++i;
    const std::size_t start = i;
    while (i < line.size() && !offroad_fuzz::is_blank(line[i])) ++i;
    if (i > start) out.push_back(line.substr(start, i - start));
  }
  return out;
}

long long to_ll(std::string_view token) { return std::strtoll(std::string(token).c_str(), nullptr, 10); }

// Only called on input the reader accepted, so the header is well formed.
HeaderFacts scan_header(std::string_view text) {
  HeaderFacts h;
  std::size_t pos = 0;
  while (pos < text.size()) {
    std::size_t end = text.find('\n', pos);
    const std::size_t next = end == std::string_view::npos ? text.size() : end + 1;
    if (end == std::string_view::npos) end = text.size();
    const auto w = words(text.substr(pos, end - pos));
    pos = next;
    if (w.empty() || w[0].front() == '#') continue;
    if (upper_equals(w[0], "WIDTH")) h.width = to_ll(w[1]);
    if (upper_equals(w[0], "HEIGHT")) h.height = to_ll(w[1]);
    if (upper_equals(w[0], "POINTS")) h.points = to_ll(w[1]);
    if (upper_equals(w[0], "DATA")) {
      h.kind = w[1];
      h.data_offset = pos;
      break;
    }
  }
  return h;
}

std::size_t non_blank_lines(std::string_view text) {
  std::size_t n = 0;
  bool blank = true;
  for (const char c : text) {
    if (c == '\n') {
      n += blank ? 0 : 1;
      blank = true;
    } else if (!offroad_fuzz::is_blank(c)) {
      blank = false;
    }
  }
  return n + (blank ? 0 : 1);
}

void append_u16(std::string& s, std::uint16_t v) {
  s += static_cast<char>(v & 0xff);
  s += static_cast<char>(v >> 8);
}
void append_f32(std::string& s, float v) {
  char b[4];
  std::memcpy(b, &v, 4);
  s.append(b, 4);
}

/// `raw` as LZF literal runs of up to 32 bytes: the simplest valid stream, written independently
/// of the reader's decompressor.
std::string lzf_literals(const std::string& raw) {
  std::string out;
  for (std::size_t i = 0; i < raw.size(); i += 32) {
    const std::size_t run = raw.size() - i < 32 ? raw.size() - i : 32;
    out += static_cast<char>(run - 1);
    out.append(raw, i, run);
  }
  return out;
}

void append_u32(std::string& s, std::uint32_t v) {
  for (int k = 0; k < 4; ++k) s += static_cast<char>((v >> (8 * k)) & 0xff);
}

/// Round trip through DATA binary_compressed: fields z, _ (3 padding bytes, stored), x, intensity,
/// y one after another. x, y, z must come back bit for bit, intensity as a value.
void check_compressed_round_trip(const offroad::PointCloudRead& r, const std::string& counts) {
  const std::size_t n = r.cloud.size();
  const float* p = r.cloud.data();
  std::string soa;
  for (const int k : {2, -1, 0, 3, 1}) {
    for (std::size_t i = 0; i < n; ++i) {
      if (k < 0) {
        soa.append("\x01\x02\x03", 3);
      } else {
        append_f32(soa, p[4 * i + static_cast<std::size_t>(k)]);
      }
    }
  }
  const std::string lzf = lzf_literals(soa);
  std::string file = "FIELDS z _ x intensity y\nSIZE 4 1 4 4 4\nTYPE F U F F F\nCOUNT 1 3 1 1 1\n" + counts +
                     "DATA binary_compressed\n";
  append_u32(file, static_cast<std::uint32_t>(lzf.size()));
  append_u32(file, static_cast<std::uint32_t>(soa.size()));
  file += lzf;
  offroad::PointCloudRead c;
  try {
    c = offroad::parse_pcd(file.data(), file.size(), "roundtrip.pcd");
  } catch (const offroad::ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    OFFROAD_FUZZ_CHECK(false, "binary_compressed round trip rejected");
  }
  OFFROAD_FUZZ_CHECK(c.cloud.size() == n && c.stats.records == n, "binary_compressed round trip changed the count");
  for (std::size_t i = 0; i < 4 * n; ++i) {
    const bool ok = i % 4 == 3 ? offroad_fuzz::same_value(c.cloud.data()[i], p[i])
                               : offroad_fuzz::same_bits(c.cloud.data()[i], p[i]);
    OFFROAD_FUZZ_CHECK(ok, "binary_compressed round trip changed a value");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  offroad::PointCloudRead r;
  try {
    r = offroad::parse_pcd(data, size, "fuzz.pcd");
  } catch (const offroad::ParseError& e) {
    OFFROAD_FUZZ_CHECK(e.file() == "fuzz.pcd", "ParseError does not name the file");
    return 0;
  }
  offroad_fuzz::check_cloud_invariants(r);
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const HeaderFacts h = scan_header(text);
  OFFROAD_FUZZ_CHECK(h.kind == "ascii" || h.kind == "binary" || h.kind == "binary_compressed",
                     "accepted without DATA ascii/binary/binary_compressed");
  const long long declared = h.points >= 0 ? h.points : h.width * h.height;
  OFFROAD_FUZZ_CHECK(h.points < 0 || h.width < 0 || h.points == h.width * h.height, "POINTS != WIDTH * HEIGHT");
  OFFROAD_FUZZ_CHECK(declared >= 0 && r.stats.records == static_cast<std::size_t>(declared),
                     "records != the point count the header declares");
  if (h.kind == "ascii") {
    OFFROAD_FUZZ_CHECK(non_blank_lines(text.substr(h.data_offset)) == r.stats.records,
                       "records != non-blank ascii data lines");
  }

  const std::size_t n = r.cloud.size();
  const float* p = r.cloud.data();
  const std::string counts = "WIDTH " + std::to_string(n) + "\nHEIGHT 1\nPOINTS " + std::to_string(n) + "\n";

  // Binary round trip: y, 6 bytes of padding, intensity, x, z. x, y, z must come back bit for bit.
  std::string bin =
      "# round trip\nVERSION 0.7\nFIELDS y pad intensity x z\nSIZE 4 2 4 4 4\nTYPE F U F F F\n"
      "COUNT 1 3 1 1 1\n" +
      counts + "DATA binary\n";
  for (std::size_t i = 0; i < n; ++i) {
    const float* q = p + 4 * i;
    append_f32(bin, q[1]);
    for (int k = 0; k < 3; ++k) append_u16(bin, 0xbeef);
    append_f32(bin, q[3]);
    append_f32(bin, q[0]);
    append_f32(bin, q[2]);
  }
  offroad::PointCloudRead b;
  try {
    b = offroad::parse_pcd(bin.data(), bin.size(), "roundtrip.pcd");
  } catch (const offroad::ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    OFFROAD_FUZZ_CHECK(false, "binary round trip rejected");
  }
  OFFROAD_FUZZ_CHECK(b.cloud.size() == n && b.stats.records == n && b.stats.zero_points_dropped == 0,
                     "binary round trip changed the point count");
  OFFROAD_FUZZ_CHECK(b.stats.non_finite_points == r.stats.non_finite_points, "binary round trip: non-finite count");
  for (std::size_t i = 0; i < 4 * n; ++i) {
    const bool ok = i % 4 == 3 ? offroad_fuzz::same_value(b.cloud.data()[i], p[i])
                               : offroad_fuzz::same_bits(b.cloud.data()[i], p[i]);
    OFFROAD_FUZZ_CHECK(ok, "binary round trip changed a value");
  }

  check_compressed_round_trip(r, counts);

  // Ascii round trip: %.9g gives every float back exactly (and inf / nan as words).
  std::string ascii = "FIELDS x y z intensity\nSIZE 4 4 4 4\nTYPE F F F F\n" + counts + "DATA ascii\n";
  char buffer[160];
  for (std::size_t i = 0; i < n; ++i) {
    const float* q = p + 4 * i;
    std::snprintf(buffer, sizeof buffer, "%.9g %.9g %.9g %.9g\r\n", static_cast<double>(q[0]),
                  static_cast<double>(q[1]), static_cast<double>(q[2]), static_cast<double>(q[3]));
    ascii += buffer;
  }
  offroad::PointCloudRead a;
  try {
    a = offroad::parse_pcd(ascii.data(), ascii.size(), "roundtrip.pcd");
  } catch (const offroad::ParseError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    OFFROAD_FUZZ_CHECK(false, "ascii round trip rejected");
  }
  OFFROAD_FUZZ_CHECK(a.cloud.size() == n && a.stats.records == n, "ascii round trip changed the point count");
  for (std::size_t i = 0; i < 4 * n; ++i) {
    OFFROAD_FUZZ_CHECK(offroad_fuzz::same_value(a.cloud.data()[i], p[i]), "ascii round trip changed a value");
  }
  return 0;
}
