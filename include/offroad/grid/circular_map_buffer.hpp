#pragma once
/// \file
/// `CircularMapBuffer`: the ring of the last n scans (paper, "Map Storage" and "Map Processing")
/// and their fusion
///
///     H[x,y] = Σ h_i c_i f(i) / Σ c_i f(i),   f(i) = (n - i) / n,   i = 0 the newest scan,
///
/// for max height, min height and obstacle, at a cost that does not grow with n.
///
/// How: with j the absolute index of a scan and t that of the newest, f(i) ∝ w(j) = n - (t - j),
/// so Σ w(j) x_j = (n - t) A + B with A = Σ x_j and B = Σ j x_j over the window. A and B change
/// only in the cells a new scan observes (+) and the cells the scan leaving the window had
/// observed (-); the weighted value is formed when it is read. Counts and obstacle sums are exact
/// integers; height sums are doubles, reset exactly to 0 whenever a cell's count returns to 0, and
/// j is rebased every `rebase_interval_scans` so that B stays small (drift guard; the 10,000-scan
/// test compares against the naive O(n) fusion).
///
/// Design (instead of `CircularMapBuffer<Layers, n>`): n is a runtime parameter because it is a
/// tuning value read from configuration and, with the A/B sums, nothing in the hot path depends
/// on it, so a compile-time n would buy nothing. The ring holds each scan as the list of cells it
/// observed with their values (12-16 bytes per observed cell rather than 4 dense N² layers: 2 MB
/// instead of 42 MB at n = 10, 512²). A move of the ROI clears the leaving cells of the sums once
/// and stamps them with the sequence number of the last scan entered, so older ring entries for those cells are
/// recognised as cleared when they leave the window: the ROI clear applies to all n scans at a
/// cost independent of n.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <optional>
#include <vector>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/grid/grid_index.hpp"
#include "offroad/grid/scan_layers.hpp"
#include "offroad/grid/wrapping_grid_map.hpp"

namespace offroad {

/// Configuration of a CircularMapBuffer.
struct CircularMapBufferParams {
  /// Map size, resolution and ROI (must match the ScanLayers pushed into the buffer).
  WrappingGridParams grid{};
  /// n: the number of scans fused (the newest has weight n/n, the oldest 1/n); at most 1000.
  int scans = 10;
  /// Every this many scans the scan index origin is moved to the oldest scan (a pass over the
  /// map), keeping the B sums small.
  int rebase_interval_scans = 4096;

  void validate() const {
    grid.validate();
    require(scans >= 1 && scans <= 1000, "scans", "must be in [1, 1000]");
    require(rebase_interval_scans >= 1 && rebase_interval_scans <= 1000000, "rebase_interval_scans",
            "must be in [1, 1000000]");
  }
};

/// The fused, vehicle-centred layers (docs/conventions.md layout, element (iy, ix)).
struct FusedLayers {
  GridArray<float> max_height_m;  ///< NaN where no scan in the window observed the cell
  GridArray<float> min_height_m;  ///< NaN where unobserved
  /// Σ c_i f(i) / Σ f(i) over the scans held: 1 when every scan saw the cell, 0 when none did.
  GridArray<float> certainty;
  /// Weighted fraction of the observing scans that marked the cell an obstacle; 0 when unobserved.
  GridArray<float> obstacle;
  /// Placement: the buffer's ROI, i.e. GridGeometry::centred_on(vehicle x, y, ROI size, res).
  GridGeometry geometry{};
  /// Bookkeeping of CircularMapBuffer::fuse_centred: in row iy, only columns
  /// [written_begin[iy], written_end[iy]) may hold values other than the defaults, so the next
  /// fuse restores the defaults there and nowhere else (the observed disc is about a quarter of
  /// the ROI, so refilling every cell would dominate the fuse). Write into the layers yourself and
  /// call forget_written() before the next fuse.
  std::vector<int> written_begin;
  std::vector<int> written_end;
  /// The layers' contents are unknown to the next fuse: it rewrites every cell.
  void forget_written() {
    std::fill(written_begin.begin(), written_begin.end(), 0);
    std::fill(written_end.begin(), written_end.end(), static_cast<int>(max_height_m.cols()));
  }
};

/// The fused values of one cell.
struct FusedCell {
  float max_height_m;
  float min_height_m;
  float certainty;
  float obstacle;
};

/// What one push did.
struct PushStats {
  bool accepted = false;              ///< false: the scan's grid differs or it was not finalized
  std::size_t cells_added = 0;        ///< observed cells entered into the sums
  std::size_t cells_outside_roi = 0;  ///< observed cells outside the buffer's ROI (dropped)
  std::size_t cells_expired = 0;      ///< cells of the scan leaving the window removed from the sums
};

/// Ring of the last n scans with fusion independent of n (see the file comment).
class CircularMapBuffer {
 public:
  explicit CircularMapBuffer(const CircularMapBufferParams& params)
      : params_((params.validate(), params)),
        counts_(params.grid, std::uint16_t{0}),
        sums_(params.grid, CellSums{}),
        ring_(static_cast<std::size_t>(params.scans)) {
    require(static_cast<double>(params.scans) * (params.rebase_interval_scans + 2.0 * params.scans) < 2.0e9,
            "rebase_interval_scans", "scans * (rebase_interval_scans + 2 scans) must stay below 2e9");
    // Default-initialized (trivial records): the pages are committed only as scans fill them.
    for (Slot& slot : ring_) slot.records.reset(new Record[counts_.index().cell_count()]);
  }

  const CircularMapBufferParams& params() const { return params_; }
  const WrapIndex& index() const { return counts_.index(); }
  int capacity() const { return params_.scans; }
  /// Scans currently in the window (min(n, pushes since construction or clear())).
  int scans_held() const {
    return static_cast<int>(newest_ + 1 < params_.scans ? newest_ + 1 : static_cast<std::int64_t>(params_.scans));
  }
  /// Absolute index of the newest scan (-1 before the first push).
  std::int64_t newest_scan() const { return newest_; }
  const RoiWindow& roi() const { return counts_.roi(); }
  GridGeometry roi_geometry() const { return counts_.roi_geometry(); }

  /// Centres the ROI on the vehicle at world (x, y) and clears, in every scan of the ring, the
  /// cells that leave it. Returns the number of cells cleared, nullopt (nothing changed) when
  /// (x, y) is not finite or absurdly far.
  std::optional<std::size_t> move_roi_to(double x, double y) {
    if (!index().accepts(x) || !index().accepts(y)) return std::nullopt;
    const RoiWindow window = index().roi_centred_on(x, y, roi().size);
    counts_.move_roi_to_window(window, std::uint16_t{0});
    CellSums cleared{};
    cleared.stamp = entered_;
    return sums_.move_roi_to_window(window, cleared);
  }

  /// Forgets every scan.
  void clear() {
    counts_.clear();
    sums_.clear();
    for (Slot& slot : ring_) {
      slot.count = 0;
      slot.scan = -1;
      slot.entered = -1;
    }
    newest_ = -1;
    base_ = 0;
  }

  /// Adds a finalized scan as the newest and drops the oldest when n are held. Only the scan's
  /// observed cells inside this buffer's ROI are used. O(cells observed by the new and the
  /// dropped scan), no allocation.
  PushStats push(const ScanLayers& scan) { return enter(scan, /*replace=*/false); }

  /// Puts `scan` in the place of the newest scan, with the newest scan's age and weight (push()
  /// when the ring is empty): the scans before it keep their ages. For a vehicle that has barely
  /// moved since the newest scan: pushing would age the ring by a scan that adds almost nothing
  /// new, and at walking speed n scans cover less ground than the lidar's blind zone around the
  /// vehicle, so what it saw on the way in (the foot of a rock it now stands next to) would leave
  /// the window (TerrainMapperParams::min_push_distance_m). Same cost and guarantees as push().
  PushStats replace_newest(const ScanLayers& scan) { return enter(scan, /*replace=*/newest_ >= 0); }

  /// The fused value of global cell (gx, gy); nullopt outside the ROI. Unobserved cells give
  /// NaN heights and 0 certainty / obstacle.
  std::optional<FusedCell> fused_at(std::int64_t gx, std::int64_t gy) const {
    if (!roi().contains(gx, gy)) return std::nullopt;
    const auto i = static_cast<std::size_t>(index().storage_index(gx, gy));
    FusedCell out{};
    if (counts_.data()[i] == 0) {
      out = FusedCell{kNaN, kNaN, 0.0f, 0.0f};
    } else {
      fuse_cell(counts_.data()[i], sums_.data()[i], weights(), out.max_height_m, out.min_height_m, out.certainty,
                out.obstacle);
    }
    return out;
  }

  /// Fuses the window into vehicle-centred dense layers over the ROI (placement: roi_geometry()).
  /// One pass over the ROI in at most four contiguous blocks, writing straight into the centred
  /// arrays; runs of unobserved cells are detected 16 at a time from the 2-byte count layer, so the
  /// 64-byte sums are read only where there is data, and the defaults are stored only where the
  /// previous fuse into `out` wrote data (FusedLayers::written_begin / written_end). Allocates only
  /// when `out` changes size.
  void fuse_centred(FusedLayers& out) const {
    const RoiWindow& window = roi();
    const int size = window.size;
    out.geometry = roi_geometry();
    const auto rows = static_cast<std::size_t>(size);
    const bool reshaped = out.max_height_m.rows() != size || out.max_height_m.cols() != size ||
                          out.min_height_m.rows() != size || out.min_height_m.cols() != size ||
                          out.certainty.rows() != size || out.certainty.cols() != size || out.obstacle.rows() != size ||
                          out.obstacle.cols() != size || out.written_begin.size() != rows ||
                          out.written_end.size() != rows;
    if (reshaped) {
      out.max_height_m.resize(size, size);
      out.min_height_m.resize(size, size);
      out.certainty.resize(size, size);
      out.obstacle.resize(size, size);
      out.written_begin.assign(rows, 0);  // fresh memory: every cell needs its default
      out.written_end.assign(rows, size);
    }
    const Weights w = weights();
    const int n = index().size();
    const std::uint16_t* counts = counts_.data();
    const CellSums* sums = sums_.data();
    const StorageBlocks split = index().split(window);
    const StorageBlock* blocks = split.begin();
    // Blocks come in bands of equal offset_y (at most two side by side); a band is walked row by
    // row so that each output row's written range is read and replaced once.
    for (int i = 0; i < split.count;) {
      int j = i + 1;
      while (j < split.count && blocks[j].offset_y == blocks[i].offset_y) ++j;
      const StorageBlock& band = blocks[i];
      for (int r = 0; r < band.height; ++r) {
        const auto dy = static_cast<std::size_t>(band.offset_y + r);
        const std::ptrdiff_t row = static_cast<std::ptrdiff_t>(dy) * size;
        RowRange written{size, 0};
        const RowRange previous{out.written_begin[dy], out.written_end[dy]};
        for (int k = i; k < j; ++k) {
          const StorageBlock& b = blocks[k];
          const std::ptrdiff_t src = static_cast<std::ptrdiff_t>(b.storage_y + r) * n + b.storage_x;
          fuse_row(counts + src, sums + src, w, b.offset_x, b.width, previous, out.max_height_m.data() + row,
                   out.min_height_m.data() + row, out.certainty.data() + row, out.obstacle.data() + row, written);
        }
        out.written_begin[dy] = written.begin < written.end ? written.begin : 0;
        out.written_end[dy] = written.begin < written.end ? written.end : 0;
      }
      i = j;
    }
  }

 private:
  PushStats enter(const ScanLayers& scan, bool replace) {
    PushStats stats;
    const bool compatible = scan.size() == index().size() && scan.resolution_m() == index().resolution_m();
    OFFROAD_ASSERT(compatible, "the scan's grid must match the buffer's");
    OFFROAD_ASSERT(scan.finalized(), "finalize() the scan before pushing it");
    if (!compatible || !scan.finalized()) return stats;
    stats.accepted = true;

    // The slot written: the next one (its scan, the oldest of a full ring, leaves the window), or
    // the newest one (its scan leaves, the new one takes its index).
    const std::int64_t t = replace ? newest_ : newest_ + 1;
    if (!replace && t - base_ >= params_.rebase_interval_scans + params_.scans) rebase(t - params_.scans);
    Slot& slot = ring_[static_cast<std::size_t>(t % params_.scans)];
    if (slot.scan >= 0) stats.cells_expired = expire(slot);
    slot.scan = t;
    slot.entered = ++entered_;
    add(scan, slot, stats);
    newest_ = t;
    return stats;
  }

  static constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

  /// Sums of one cell (the count A of certainty lives in the separate 2-byte counts_ layer),
  /// and the stamp of the ROI clear. Index sums use scan indices relative to base_; integer sums
  /// are exact. One cache line per cell: a push or a fuse touches exactly one line of it (a
  /// 48-byte cell straddled two lines half of the time, and the stamp lived in another array).
  struct alignas(64) CellSums {
    double max_sum = 0;  // A, B for max height
    double max_index_sum = 0;
    double min_sum = 0;  // A, B for min height
    double min_index_sum = 0;
    std::int32_t index_sum = 0;           // B for certainty (certainty is 1 per observation)
    std::int32_t obstacles = 0;           // A for obstacle
    std::int32_t obstacle_index_sum = 0;  // B for obstacle
    std::int32_t unused = 0;
    std::int64_t stamp = -1;  // entered_ when the cell last left the ROI
  };
  /// The cells of a push are scattered over the map: prefetching a few records ahead overlaps
  /// their cache misses (measured: push is latency-bound without it).
  static constexpr std::size_t kPrefetchAhead = 32;

  static void prefetch_cell(std::int32_t cell, const std::uint16_t* counts, const CellSums* sums) {
#if defined(__GNUC__) || defined(__clang__)
    const auto i = static_cast<std::size_t>(cell);
    __builtin_prefetch(counts + i, 1);
    __builtin_prefetch(sums + i, 1);
#else
    (void)cell, (void)counts, (void)sums;
#endif
  }
  static void prefetch_read(const void* p) {
#if defined(__GNUC__) || defined(__clang__)
    __builtin_prefetch(p, 0);
#else
    (void)p;
#endif
  }
  struct Record {
    std::int32_t cell;
    float max_height_m;
    float min_height_m;
    std::int32_t obstacle;
  };
  struct Slot {
    std::unique_ptr<Record[]> records;  // N² slots; the first `count` hold the scan
    std::size_t count = 0;
    std::int64_t scan = -1;
    // Sequence number of the push or replacement that wrote the slot: a replacement reuses the
    // newest scan's index, so "cleared after this scan entered" cannot compare indices.
    std::int64_t entered = -1;
  };
  /// w(j) = w0 + (j - base_) for the scans of the window; total = Σ w over the scans held.
  struct Weights {
    std::int64_t w0 = 0;
    double w0d = 0;
    float inv_total = 0;
  };

  Weights weights() const {
    Weights w;
    w.w0 = params_.scans - (newest_ - base_);
    w.w0d = static_cast<double>(w.w0);
    const std::int64_t m = scans_held();
    const std::int64_t total = m * params_.scans - m * (m - 1) / 2;
    w.inv_total = total > 0 ? 1.0f / static_cast<float>(total) : 0.0f;
    return w;
  }

  /// Precondition: count > 0.
  static void fuse_cell(std::uint16_t count, const CellSums& s, const Weights& w, float& max_h, float& min_h,
                        float& certainty, float& obstacle) {
    const std::int64_t den = w.w0 * count + s.index_sum;
    const double inv = 1.0 / static_cast<double>(den);
    max_h = static_cast<float>((w.w0d * s.max_sum + s.max_index_sum) * inv);
    min_h = static_cast<float>((w.w0d * s.min_sum + s.min_index_sum) * inv);
    certainty = static_cast<float>(den) * w.inv_total;
    obstacle = static_cast<float>(static_cast<double>(w.w0 * s.obstacles + s.obstacle_index_sum) * inv);
  }

  /// Columns [begin, end) of one output row.
  struct RowRange {
    int begin;
    int end;
  };

  /// One row segment, output columns [x0, x0 + width): the defaults (NaN, NaN, 0, 0) are stored
  /// with plain vector fills where the previous fuse may have left data (`previous`), then only the
  /// observed cells are overwritten and `written` grows to cover them. The observed cells of each
  /// group of 16 come as a bit mask of the 2-byte counts, walked with count-trailing-zeros, so the
  /// per-cell "observed?" branch (unpredictable inside the scanned disc) is gone and the 64-byte
  /// sums are read only where there is data.
  static void fuse_row(const std::uint16_t* counts, const CellSums* sums, const Weights& w, int x0, int width,
                       const RowRange& previous, float* max_h, float* min_h, float* certainty, float* obstacle,
                       RowRange& written) {
    const int fill_begin = std::max(previous.begin, x0);
    const int fill_end = std::min(previous.end, x0 + width);
    if (fill_begin < fill_end) {
      const auto n = static_cast<std::size_t>(fill_end - fill_begin);
      std::fill_n(max_h + fill_begin, n, kNaN);
      std::fill_n(min_h + fill_begin, n, kNaN);
      std::fill_n(certainty + fill_begin, n, 0.0f);
      std::fill_n(obstacle + fill_begin, n, 0.0f);
    }
    max_h += x0, min_h += x0, certainty += x0, obstacle += x0;
    constexpr int kGroup = 16;
    for (int k = 0; k < width; k += kGroup) {
      const int end = k + kGroup <= width ? k + kGroup : width;
      std::uint32_t mask = 0;
      if (end - k == kGroup) {
        mask = observed_mask16(counts + k);
      } else {
        for (int q = k; q < end; ++q) mask |= static_cast<std::uint32_t>(counts[q] != 0) << (q - k);
      }
      if (mask == 0) continue;
      written.begin = std::min(written.begin, x0 + k + lowest_bit(mask));
      written.end = std::max(written.end, x0 + k + highest_bit(mask) + 1);
      while (mask != 0) {
        const int q = k + lowest_bit(mask);
        mask &= mask - 1;
        fuse_cell(counts[q], sums[q], w, max_h[q], min_h[q], certainty[q], obstacle[q]);
      }
    }
  }

  /// Bit q set when counts[q] != 0, q in [0, 16).
  static std::uint32_t observed_mask16(const std::uint16_t* counts) {
#if defined(__SSE2__)
    const __m128i zero = _mm_setzero_si128();
    const __m128i lo = _mm_cmpeq_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(counts)), zero);
    const __m128i hi = _mm_cmpeq_epi16(_mm_loadu_si128(reinterpret_cast<const __m128i*>(counts + 8)), zero);
    return ~static_cast<std::uint32_t>(_mm_movemask_epi8(_mm_packs_epi16(lo, hi))) & 0xffffu;
#else
    std::uint32_t mask = 0;
    for (int q = 0; q < 16; ++q) mask |= static_cast<std::uint32_t>(counts[q] != 0) << q;
    return mask;
#endif
  }

  /// Index of the lowest set bit (mask != 0).
  static int lowest_bit(std::uint32_t mask) {
#if defined(__GNUC__) || defined(__clang__)
    return __builtin_ctz(mask);
#else
    int b = 0;
    while ((mask & 1u) == 0) {
      mask >>= 1;
      ++b;
    }
    return b;
#endif
  }
  /// Index of the highest set bit (mask != 0).
  static int highest_bit(std::uint32_t mask) {
#if defined(__GNUC__) || defined(__clang__)
    return 31 - __builtin_clz(mask);
#else
    int b = 31;
    while ((mask & 0x80000000u) == 0) {
      mask <<= 1;
      --b;
    }
    return b;
#endif
  }

  /// Moves the scan index origin to `new_base`: B -= (new_base - base) A in every cell.
  void rebase(std::int64_t new_base) {
    const auto delta = static_cast<std::int32_t>(new_base - base_);
    const double delta_d = delta;
    const std::uint16_t* counts = counts_.data();
    CellSums* sums = sums_.data();
    const std::size_t cells = index().cell_count();
    for (std::size_t i = 0; i < cells; ++i) {
      if (counts[i] == 0) continue;
      sums[i].index_sum -= delta * counts[i];
      sums[i].obstacle_index_sum -= delta * sums[i].obstacles;
      sums[i].max_index_sum -= delta_d * sums[i].max_sum;
      sums[i].min_index_sum -= delta_d * sums[i].min_sum;
    }
    base_ = new_base;
  }

  CircularMapBufferParams params_;
  WrappingGridMap<std::uint16_t> counts_;  // A for certainty: observations of the cell in the window
  WrappingGridMap<CellSums> sums_;
  std::vector<Slot> ring_;
  std::int64_t newest_ = -1;
  std::int64_t base_ = 0;
  std::int64_t entered_ = -1;  // pushes and replacements since construction (never reset)

  /// Subtracts the slot's scan from the running sums of every cell it still contributes to (a cell
  /// cleared by an ROI move after the scan entered no longer holds it); returns the cells visited.
  std::size_t expire(const Slot& slot) {
    std::uint16_t* counts = counts_.data();
    CellSums* sums = sums_.data();
    const auto j = static_cast<std::int32_t>(slot.scan - base_);
    const double jd = j;
    const Record* records = slot.records.get();
    const std::size_t count = slot.count;
    std::size_t expired = 0;
    for (std::size_t k = 0; k < count; ++k) {
      const Record& r = records[k];
      if (k + kPrefetchAhead < count) prefetch_cell(records[k + kPrefetchAhead].cell, counts, sums);
      const auto i = static_cast<std::size_t>(r.cell);
      CellSums& c = sums[i];
      if (c.stamp >= slot.entered) continue;  // cleared by an ROI move after this scan entered
      if (--counts[i] == 0) {
        const std::int64_t stamp = c.stamp;
        c = CellSums{};  // exact zero: no drift survives an empty cell
        c.stamp = stamp;
      } else {
        c.index_sum -= j;
        c.obstacles -= r.obstacle;
        c.obstacle_index_sum -= r.obstacle * j;
        c.max_sum -= r.max_height_m;
        c.max_index_sum -= jd * r.max_height_m;
        c.min_sum -= r.min_height_m;
        c.min_index_sum -= jd * r.min_height_m;
      }
      ++expired;
    }
    return expired;
  }

  /// Adds the scan's observed cells inside the ROI to the running sums and records them in the
  /// slot, so that expire() can subtract exactly what was added.
  void add(const ScanLayers& scan, Slot& slot, PushStats& stats) {
    std::uint16_t* counts = counts_.data();
    CellSums* sums = sums_.data();
    const auto j = static_cast<std::int32_t>(slot.scan - base_);
    const double jd = j;
    const RoiWindow& window = roi();
    const bool same_roi = scan.roi() == window;
    const CellList observed = scan.observed_cells();
    Record* out = slot.records.get();
    std::size_t added = 0;
    for (std::size_t k = 0; k < observed.count; ++k) {
      const std::int32_t cell = observed.data[k];
      if (k + kPrefetchAhead < observed.count) {
        const std::int32_t ahead = observed.data[k + kPrefetchAhead];
        prefetch_cell(ahead, counts, sums);
        prefetch_read(&scan.at_storage(ahead));
      }
      if (!same_roi && !window.contains(scan.global_x_of(cell), scan.global_y_of(cell))) {
        ++stats.cells_outside_roi;
        continue;
      }
      const ScanCell& h = scan.at_storage(cell);
      const std::int32_t obstacle = h.obstacle > 0.0f ? 1 : 0;
      Record& r = out[added++];
      r.cell = cell;
      r.max_height_m = h.max_height_m;
      r.min_height_m = h.min_height_m;
      r.obstacle = obstacle;
      const auto i = static_cast<std::size_t>(cell);
      CellSums& c = sums[i];
      ++counts[i];
      c.index_sum += j;
      c.obstacles += obstacle;
      c.obstacle_index_sum += obstacle * j;
      c.max_sum += h.max_height_m;
      c.max_index_sum += jd * h.max_height_m;
      c.min_sum += h.min_height_m;
      c.min_index_sum += jd * h.min_height_m;
    }
    slot.count = added;
    stats.cells_added = added;
  }
};

}  // namespace offroad
