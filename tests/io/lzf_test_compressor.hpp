#pragma once
// An LZF compressor for the tests and benchmarks of the PCD reader, written from the format
// (see include/offroad/io/detail/lzf.hpp for the instruction set) and sharing no code with the
// reader's decompressor: a greedy matcher over hash chains of 3-byte prefixes, or literals only.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace offroad::test {

/// How the test compressor encodes.
enum class LzfMode : std::uint8_t {
  kGreedy,       ///< the longest match found within the chain depth, else a literal byte
  kLiteralOnly,  ///< runs of 32 literals (and a shorter last run): no back reference at all
};

/// What the compressor emitted, so tests can show which instructions a stream exercises.
struct LzfCompressStats {
  std::size_t literal_runs = 0;
  std::size_t short_references = 0;    // 3..8 bytes: length in the control byte
  std::size_t long_references = 0;     // 9..264 bytes: an extra length byte
  std::size_t overlapping_copies = 0;  // distance < length: the copy reads what it writes
  std::size_t longest_reference = 0;
  std::size_t farthest_distance = 0;
};

/// Greedy hash-chain LZF encoder of `input`; `chain_depth` candidates are tried per position.
class LzfTestCompressor {
 public:
  static constexpr std::size_t kMaxDistance = 8192;  // 13 bits + 1
  static constexpr std::size_t kMaxLength = 264;     // (7 + 255) + 2
  static constexpr std::size_t kMaxLiteral = 32;

  explicit LzfTestCompressor(LzfMode mode, int chain_depth = 24) : mode_(mode), chain_depth_(chain_depth) {}

  std::string compress(const unsigned char* input, std::size_t size) {
    out_.clear();
    stats_ = {};
    literal_start_ = 0;
    if (mode_ == LzfMode::kLiteralOnly) {
      flush_literals(input, size);
      return out_;
    }
    std::vector<std::int64_t> head(kHashSize, -1), previous(size, -1);
    std::size_t i = 0;
    while (i < size) {
      std::size_t best_length = 0, best_distance = 0;
      if (i + 3 <= size) find_match(input, size, i, head, previous, best_length, best_distance);
      if (best_length < 3) {
        insert(input, size, i, head, previous);
        ++i;
        continue;
      }
      flush_literals(input, i);
      emit_reference(best_length, best_distance);
      for (std::size_t k = 0; k < best_length; ++k) insert(input, size, i + k, head, previous);
      i += best_length;
      literal_start_ = i;
    }
    flush_literals(input, size);
    return out_;
  }
  std::string compress(const std::string& input) {
    return compress(reinterpret_cast<const unsigned char*>(input.data()), input.size());
  }
  const LzfCompressStats& stats() const { return stats_; }

 private:
  static constexpr std::size_t kHashSize = std::size_t{1} << 16;

  static std::size_t hash3(const unsigned char* p) {
    const std::uint32_t v = std::uint32_t{p[0]} << 16 | std::uint32_t{p[1]} << 8 | p[2];
    return (v * 2654435761u) >> 16 & (kHashSize - 1);
  }
  void insert(const unsigned char* in, std::size_t size, std::size_t i, std::vector<std::int64_t>& head,
              std::vector<std::int64_t>& previous) const {
    if (i + 3 > size) return;
    const std::size_t h = hash3(in + i);
    previous[i] = head[h];
    head[h] = static_cast<std::int64_t>(i);
  }
  void find_match(const unsigned char* in, std::size_t size, std::size_t i, const std::vector<std::int64_t>& head,
                  const std::vector<std::int64_t>& previous, std::size_t& best_length,
                  std::size_t& best_distance) const {
    const std::size_t limit = std::min(kMaxLength, size - i);
    std::int64_t candidate = head[hash3(in + i)];
    for (int depth = 0; candidate >= 0 && depth < chain_depth_; ++depth) {
      const auto c = static_cast<std::size_t>(candidate);
      const std::size_t distance = i - c;
      if (distance > kMaxDistance) break;  // chains run backwards: every later one is farther
      std::size_t length = 0;
      while (length < limit && in[c + length] == in[i + length]) ++length;  // may run past i: overlap
      if (length > best_length) {
        best_length = length;
        best_distance = distance;
      }
      candidate = previous[c];
    }
  }
  void flush_literals(const unsigned char* in, std::size_t end) {
    while (literal_start_ < end) {
      const std::size_t run = std::min(kMaxLiteral, end - literal_start_);
      out_ += static_cast<char>(run - 1);
      out_.append(reinterpret_cast<const char*>(in + literal_start_), run);
      literal_start_ += run;
      ++stats_.literal_runs;
    }
  }
  void emit_reference(std::size_t length, std::size_t distance) {
    const std::size_t code = length - 2;  // 1..262
    const std::size_t d = distance - 1;   // 0..8191
    if (code < 7) {
      out_ += static_cast<char>(code << 5 | d >> 8);
      ++stats_.short_references;
    } else {
      out_ += static_cast<char>(7 << 5 | d >> 8);
      out_ += static_cast<char>(code - 7);
      ++stats_.long_references;
    }
    out_ += static_cast<char>(d & 0xff);
    stats_.overlapping_copies += distance < length ? 1 : 0;
    stats_.longest_reference = std::max(stats_.longest_reference, length);
    stats_.farthest_distance = std::max(stats_.farthest_distance, distance);
  }

  LzfMode mode_;
  int chain_depth_;
  std::string out_;
  LzfCompressStats stats_;
  std::size_t literal_start_ = 0;
};

/// `aos`: `points` records of the fields `field_bytes` (SIZE x COUNT each) one after another.
/// Returns the fields one after another (structure of arrays), leaving out those with
/// `keep[f]` false, as PCL's binary_compressed data holds them.
inline std::string pcd_records_to_fields(const std::string& aos, std::size_t points,
                                         const std::vector<std::size_t>& field_bytes, const std::vector<bool>& keep) {
  std::size_t step = 0;
  for (const std::size_t b : field_bytes) step += b;
  std::string soa;
  std::size_t offset = 0;
  for (std::size_t f = 0; f < field_bytes.size(); ++f) {
    if (keep[f]) {
      for (std::size_t k = 0; k < points; ++k) soa.append(aos, k * step + offset, field_bytes[f]);
    }
    offset += field_bytes[f];
  }
  return soa;
}

/// The 8-byte size header and the compressed bytes, as they follow `DATA binary_compressed`.
inline std::string pcd_compressed_block(const std::string& compressed, std::size_t uncompressed_size) {
  std::string out;
  for (const std::size_t v : {compressed.size(), uncompressed_size}) {
    for (int k = 0; k < 4; ++k) out += static_cast<char>((v >> (8 * k)) & 0xffu);
  }
  return out + compressed;
}

}  // namespace offroad::test
