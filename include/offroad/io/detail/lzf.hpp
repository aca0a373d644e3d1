#pragma once
/// \file
/// A bounds-checked LZF decompressor (the format of Marc Lehmann's liblzf, which PCL uses for
/// `DATA binary_compressed`), written from the format's description. It writes into a buffer the
/// caller owns and allocates nothing.
///
/// The stream is a sequence of instructions, each starting with a control byte c:
/// - c < 32: a literal run; the next c + 1 bytes (1..32) are copied to the output.
/// - c >= 32: a back reference. len = c >> 5 (1..7); when len is 7 the next byte is added to it.
///   The next byte b gives the distance d = ((c & 31) << 8 | b) + 1 (1..8192); len + 2 bytes
///   (3..264) are copied from d bytes before the end of the output, one at a time, so a copy may
///   overlap what it writes (d = 1 repeats the last byte).

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace offroad::detail {

/// Why lzf_decompress() stopped.
enum class LzfStatus : std::uint8_t {
  kOk,                    ///< the whole input decoded to exactly the whole output buffer
  kTruncatedInput,        ///< an instruction needs more bytes than the input has
  kOutputOverrun,         ///< an instruction would write past the end of the output buffer
  kReferenceBeforeStart,  ///< a back reference points before the first output byte
  kShortOutput,           ///< the input ended before the output buffer was full
};

/// The outcome, with the position of the instruction that failed (or of the end of the input).
struct LzfResult {
  LzfStatus status = LzfStatus::kOk;
  std::size_t in_pos = 0;   ///< input offset of the failing instruction's control byte
  std::size_t out_pos = 0;  ///< output bytes written before it
};

/// One line describing a status, for error messages.
inline const char* lzf_status_text(LzfStatus status) {
  switch (status) {
    case LzfStatus::kOk:
      return "ok";
    case LzfStatus::kTruncatedInput:
      return "the compressed data ends inside an instruction";
    case LzfStatus::kOutputOverrun:
      return "an instruction writes past the declared uncompressed size";
    case LzfStatus::kReferenceBeforeStart:
      return "a back reference points before the start of the output";
    default:
      return "the compressed data ends before the declared uncompressed size is reached";
  }
}

/// Copies `length` bytes in blocks of `kBlock` from `distance` >= kBlock bytes back: each block
/// reads only bytes written before it. Blocks may run past `length` (bytes the next instructions
/// rewrite) while they stay inside `out_size`; an exact copy ends the job.
template <std::size_t kBlock>
void lzf_copy_blocks(unsigned char* out, std::size_t out_size, std::size_t op, std::size_t distance,
                     std::size_t length) {
  unsigned char* dst = out + op;
  const unsigned char* src = dst - distance;
  std::size_t k = 0;
  for (; k < length && out_size - op - k >= kBlock; k += kBlock) std::memcpy(dst + k, src + k, kBlock);
  for (; k < length; ++k) dst[k] = src[k];
}

/// Copies `length` bytes from `distance` bytes back into out[op, op + length) (in bounds: checked
/// by the caller). Byte by byte below a distance of 8, because then a byte copied may be the
/// source of one in the same block.
inline void lzf_copy_back(unsigned char* out, std::size_t out_size, std::size_t op, std::size_t distance,
                          std::size_t length) {
  if (distance >= 16) return lzf_copy_blocks<16>(out, out_size, op, distance, length);
  if (distance >= 8) return lzf_copy_blocks<8>(out, out_size, op, distance, length);
  unsigned char* dst = out + op;
  const unsigned char* src = dst - distance;
  for (std::size_t k = 0; k < length; ++k) dst[k] = src[k];
}

/// Decodes `in[0, in_size)` into `out[0, out_size)`. Succeeds only when the input decodes to
/// exactly `out_size` bytes; never reads or writes outside the two buffers, whatever the input.
inline LzfResult lzf_decompress(const unsigned char* in, std::size_t in_size, unsigned char* out,
                                std::size_t out_size) noexcept {
  std::size_t ip = 0, op = 0;
  while (ip < in_size) {
    const std::size_t at = ip;
    const unsigned ctrl = in[ip++];
    if (ctrl < 32) {
      const std::size_t run = ctrl + 1u;
      if (run > in_size - ip) return {LzfStatus::kTruncatedInput, at, op};
      if (run > out_size - op) return {LzfStatus::kOutputOverrun, at, op};
      // A fixed 32-byte copy (two vector moves) when both buffers have the room, else the exact one;
      // bytes past the run are rewritten by the next instructions or lie beyond what is checked.
      if (in_size - ip >= 32 && out_size - op >= 32) {
        std::memcpy(out + op, in + ip, 32);
      } else {
        std::memcpy(out + op, in + ip, run);
      }
      ip += run;
      op += run;
      continue;
    }
    std::size_t length = ctrl >> 5;
    if (length == 7) {
      if (ip == in_size) return {LzfStatus::kTruncatedInput, at, op};
      length += in[ip++];
    }
    if (ip == in_size) return {LzfStatus::kTruncatedInput, at, op};
    const std::size_t distance = (std::size_t{ctrl & 31u} << 8 | in[ip++]) + 1;
    length += 2;
    if (distance > op) return {LzfStatus::kReferenceBeforeStart, at, op};
    if (length > out_size - op) return {LzfStatus::kOutputOverrun, at, op};
    lzf_copy_back(out, out_size, op, distance, length);
    op += length;
  }
  if (op != out_size) return {LzfStatus::kShortOutput, ip, op};
  return {LzfStatus::kOk, ip, op};
}

/// An upper bound of the output `in_size` bytes of LZF can decode to: no instruction yields more
/// than 88 bytes per byte it takes (a 3-byte back reference yields 264). Lets a reader refuse a
/// declared size no input could produce before it allocates for it. `in_size` < 2^48.
inline std::size_t lzf_max_output(std::size_t in_size) { return in_size * 88; }

}  // namespace offroad::detail
