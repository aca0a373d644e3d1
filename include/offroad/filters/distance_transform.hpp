#pragma once
/// \file
/// Euclidean distance transforms of a binary source mask, distances between cell centres in cells:
///  - TruncatedDistanceTransform: exact up to a radius R, branch-free and vectorizable, cost
///    independent of how many source cells there are; what inflation needs;
///  - EuclideanDistanceTransform: the full, unbounded transform of Felzenszwalb & Huttenlocher
///    (2012), for when a whole distance field is wanted.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include "offroad/core/assert.hpp"
#include "offroad/core/error.hpp"
#include "offroad/core/grid_geometry.hpp"
#include "offroad/filters/cell_rect.hpp"

namespace offroad {

/// Source mask of the distance transforms: element (iy, ix), nonzero = source cell.
using SourceMask = GridArray<std::uint8_t>;

/// Squared Euclidean distance to the nearest source cell, exact up to a radius.
///
/// Two separable passes. The column pass gives, per cell, the distance to the nearest source in
/// its own column clamped to R + 1 (two running sweeps, one byte per cell, 16 cells per SSE2
/// instruction). The row pass takes the minimum over |k| <= R of k^2 + g(ix + k)^2, which is the
/// exact squared distance whenever it is < (R + 1)^2: a nearest source closer than R + 1 is less
/// than R + 1 cells away along both axes, so both passes see it. Every operation is a min, add or
/// compare over whole rows, so the time depends only on the grid size and R, never on the number
/// or layout of the sources.
class TruncatedDistanceTransform {
 public:
  /// Largest supported radius: 2 (R + 1)^2 must fit the 16-bit row pass.
  static constexpr int kMaxRadiusCells = 126;

  /// Sized for width x height masks, exact up to `radius_cells` (in [1, kMaxRadiusCells]).
  TruncatedDistanceTransform(int width, int height, int radius_cells)
      : width_(width), height_(height), radius_(radius_cells) {
    require(width > 0 && height > 0, "width/height", "must be > 0");
    require(radius_cells >= 1 && radius_cells <= kMaxRadiusCells, "radius_cells", "must be in [1, 126]");
    const auto w = static_cast<std::size_t>(width);
    const auto r = static_cast<std::size_t>(radius_cells);
    column_.assign(w * static_cast<std::size_t>(height), 0);
    const auto far = static_cast<std::uint8_t>(radius_cells + 1);
    row8_.assign(w + 2 * r, far);
    const auto far2 = static_cast<std::int16_t>((radius_cells + 1) * (radius_cells + 1));
    row16_.assign(w + 2 * r, far2);
    chord_.assign(r + 1, 0);
  }

  int width() const { return width_; }
  int height() const { return height_; }
  int radius_cells() const { return radius_; }
  /// The value squared_distance() gives to cells with no source closer than R + 1: (R + 1)^2.
  std::int16_t far_value() const { return static_cast<std::int16_t>((radius_ + 1) * (radius_ + 1)); }

  /// out(iy, ix) = min(d^2, (R + 1)^2), d the distance in cells from the cell to the nearest source
  /// (exact integer). `out` is resized when its size differs (the only allocation).
  void squared_distance(const SourceMask& sources, GridArray<std::int16_t>& out) {
    squared_distance(sources, out, CellRect::all(width_, height_));
  }

  /// The same inside `region` (clipped to the grid), with no source outside it; nothing outside
  /// `region` is read or written.
  void squared_distance(const SourceMask& sources, GridArray<std::int16_t>& out, const CellRect& region) {
    check(sources);
    if (out.rows() != height_ || out.cols() != width_) out.resize(height_, width_);
    const CellRect rg = region.clipped(width_, height_);
    if (rg.empty()) return;
    column_pass(sources, rg);
    const std::ptrdiff_t w = width_;
    const std::ptrdiff_t rw = rg.width();
    const int r = radius_;
    std::int16_t* p = row16_.data() + r;
    for (int k = 0; k < r; ++k) p[rw + k] = far_value();  // right padding (the width varies)
    for (int iy = rg.y0; iy < rg.y1; ++iy) {
      const std::uint8_t* g = column_.data() + iy * w + rg.x0;
      for (std::ptrdiff_t ix = 0; ix < rw; ++ix) p[ix] = static_cast<std::int16_t>(g[ix] * g[ix]);
      std::int16_t* o = out.data() + iy * w + rg.x0;
      // The k = 0 term is at most (R + 1)^2, so the result never exceeds it: no final clamp.
      for (std::ptrdiff_t ix = 0; ix < rw; ++ix) o[ix] = p[ix];
      for (int k = 1; k <= r; ++k) {
        const auto kk = static_cast<std::int16_t>(k * k);
        const std::int16_t* a = p - k;
        const std::int16_t* b = p + k;
        for (std::ptrdiff_t ix = 0; ix < rw; ++ix) {
          o[ix] = std::min(o[ix], static_cast<std::int16_t>(std::min(a[ix], b[ix]) + kk));
        }
      }
    }
  }

  /// out(iy, ix) = 1 when a source lies within `radius_cells` of the cell (d^2 <= radius^2, with a
  /// 1e-9 relative tolerance so that 3.0 m / 0.2 m counts as 15 cells), else 0: the source mask
  /// dilated by a disk. radius in [0, R]. Returns the number of cells set. Cheaper than
  /// squared_distance(): the row pass compares bytes against the disk's chord half-heights.
  long within(const SourceMask& sources, double radius_cells, SourceMask& out) {
    return within(sources, radius_cells, out, CellRect::all(width_, height_));
  }

  /// The same inside `region` (clipped to the grid), with no source outside it; nothing outside
  /// `region` is read or written.
  long within(const SourceMask& sources, double radius_cells, SourceMask& out, const CellRect& region) {
    check(sources);
    OFFROAD_ASSERT(radius_cells >= 0.0 && radius_cells <= static_cast<double>(radius_) + 1e-9,
                   "radius beyond the transform's exact range");
    if (out.rows() != height_ || out.cols() != width_) out.resize(height_, width_);
    const CellRect rg = region.clipped(width_, height_);
    if (rg.empty()) return 0;
    column_pass(sources, rg);
    const double r2 = radius_cells * radius_cells * (1.0 + 1e-9);
    const int kmax = std::min(radius_, static_cast<int>(std::floor(std::sqrt(r2))));
    for (int k = 0; k <= kmax; ++k) {
      // Largest vertical offset whose cell still lies in the disk at horizontal offset k.
      chord_[static_cast<std::size_t>(k)] =
          static_cast<std::uint8_t>(std::min(radius_, static_cast<int>(std::floor(std::sqrt(r2 - k * k)))));
    }
    const std::ptrdiff_t w = width_;
    const std::ptrdiff_t rw = rg.width();
    const int r = radius_;
    std::uint8_t* p = row8_.data() + r;
    for (int k = 0; k < r; ++k) p[rw + k] = static_cast<std::uint8_t>(radius_ + 1);  // right padding
    long count = 0;
    for (int iy = rg.y0; iy < rg.y1; ++iy) {
      const std::uint8_t* g = column_.data() + iy * w + rg.x0;
      for (std::ptrdiff_t ix = 0; ix < rw; ++ix) p[ix] = g[ix];
      std::uint8_t* o = out.data() + iy * w + rg.x0;
      {
        const std::uint8_t h0 = chord_[0];
        for (std::ptrdiff_t ix = 0; ix < rw; ++ix) o[ix] = static_cast<std::uint8_t>(p[ix] <= h0);
      }
      for (int k = 1; k <= kmax; ++k) {
        const std::uint8_t hk = chord_[static_cast<std::size_t>(k)];
        const std::uint8_t* a = p - k;
        const std::uint8_t* b = p + k;
        for (std::ptrdiff_t ix = 0; ix < rw; ++ix) {
          o[ix] = static_cast<std::uint8_t>(o[ix] | static_cast<std::uint8_t>(std::min(a[ix], b[ix]) <= hk));
        }
      }
      unsigned row_count = 0;
      for (std::ptrdiff_t ix = 0; ix < rw; ++ix) row_count += o[ix];
      count += static_cast<long>(row_count);
    }
    return count;
  }

 private:
  void check(const SourceMask& sources) const {
    OFFROAD_ASSERT(sources.rows() == height_ && sources.cols() == width_, "source mask size mismatch");
    static_cast<void>(sources);
  }

  // column_(iy, ix) = min(distance to the nearest source in column ix, R + 1), inside rg.
  void column_pass(const SourceMask& sources, const CellRect& rg) {
    const std::ptrdiff_t w = width_;
    const std::ptrdiff_t x0 = rg.x0;
    const std::ptrdiff_t x1 = rg.x1;
    const auto far = static_cast<std::uint8_t>(radius_ + 1);
    {
      const std::uint8_t* s = sources.data() + rg.y0 * w;
      std::uint8_t* g = column_.data() + rg.y0 * w;
      for (std::ptrdiff_t ix = x0; ix < x1; ++ix) {
        const auto keep = static_cast<std::uint8_t>(0u - static_cast<unsigned>(s[ix] == 0));
        g[ix] = static_cast<std::uint8_t>(far & keep);
      }
    }
    for (int iy = rg.y0 + 1; iy < rg.y1; ++iy) {
      const std::uint8_t* s = sources.data() + iy * w;
      const std::uint8_t* prev = column_.data() + (iy - 1) * w;
      std::uint8_t* g = column_.data() + iy * w;
      for (std::ptrdiff_t ix = x0; ix < x1; ++ix) {
        const auto keep = static_cast<std::uint8_t>(0u - static_cast<unsigned>(s[ix] == 0));
        const auto next = std::min(static_cast<std::uint8_t>(prev[ix] + 1), far);
        g[ix] = static_cast<std::uint8_t>(next & keep);
      }
    }
    for (int iy = rg.y1 - 2; iy >= rg.y0; --iy) {
      const std::uint8_t* next_row = column_.data() + (iy + 1) * w;
      std::uint8_t* g = column_.data() + iy * w;
      for (std::ptrdiff_t ix = x0; ix < x1; ++ix) {
        g[ix] = std::min(g[ix], static_cast<std::uint8_t>(next_row[ix] + 1));
      }
    }
  }

  int width_;
  int height_;
  int radius_;
  std::vector<std::uint8_t> column_;
  std::vector<std::uint8_t> row8_;   // one row of column distances, padded by R far cells each side
  std::vector<std::int16_t> row16_;  // the same, squared
  std::vector<std::uint8_t> chord_;  // disk half-heights per horizontal offset, for within()
};

/// The full squared Euclidean distance transform (Felzenszwalb & Huttenlocher, "Distance Transforms
/// of Sampled Functions", 2012): for each cell the exact squared distance in cells^2 to the nearest
/// source, +inf when the mask has no source at all. Two passes of the 1D lower envelope of
/// parabolas, linear in the number of cells; branchy (the envelope's pops), so slower than the
/// truncated transform when only a neighbourhood matters.
class EuclideanDistanceTransform {
 public:
  EuclideanDistanceTransform(int width, int height) : width_(width), height_(height) {
    require(width > 0 && height > 0, "width/height", "must be > 0");
    const auto n = static_cast<std::size_t>(std::max(width, height));
    f_.assign(n, 0.0f);
    d_.assign(n, 0.0f);
    v_.assign(n, 0);
    z_.assign(n + 1, 0.0);
    columns_.assign(static_cast<std::size_t>(width) * static_cast<std::size_t>(height), 0.0f);
  }

  int width() const { return width_; }
  int height() const { return height_; }

  /// out(iy, ix) = squared distance in cells^2 to the nearest source (exact integer values);
  /// +inf everywhere when there is no source. `out` is resized when its size differs.
  void squared_distance(const SourceMask& sources, GridArray<float>& out) {
    OFFROAD_ASSERT(sources.rows() == height_ && sources.cols() == width_, "source mask size mismatch");
    if (out.rows() != height_ || out.cols() != width_) out.resize(height_, width_);
    const float inf = std::numeric_limits<float>::infinity();
    const std::ptrdiff_t w = width_;
    // Columns first: columns_ holds the transposed result (column ix contiguous).
    for (int ix = 0; ix < width_; ++ix) {
      for (int iy = 0; iy < height_; ++iy) f_[static_cast<std::size_t>(iy)] = sources(iy, ix) != 0 ? 0.0f : inf;
      transform_1d(height_);
      float* col = columns_.data() + static_cast<std::ptrdiff_t>(ix) * height_;
      for (int iy = 0; iy < height_; ++iy) col[iy] = d_[static_cast<std::size_t>(iy)];
    }
    for (int iy = 0; iy < height_; ++iy) {
      for (int ix = 0; ix < width_; ++ix) {
        f_[static_cast<std::size_t>(ix)] =
            columns_[static_cast<std::size_t>(ix) * static_cast<std::size_t>(height_) + static_cast<std::size_t>(iy)];
      }
      transform_1d(width_);
      float* o = out.data() + iy * w;
      for (int ix = 0; ix < width_; ++ix) o[ix] = d_[static_cast<std::size_t>(ix)];
    }
  }

 private:
  // d_[q] = min_p (f_[p] + (q - p)^2) over the n samples; samples with f = inf never enter the
  // envelope (their intersections would be inf - inf), and an all-inf line stays inf.
  void transform_1d(int n) {
    int k = -1;
    for (int q = 0; q < n; ++q) {
      const float fq = f_[static_cast<std::size_t>(q)];
      if (!(fq < std::numeric_limits<float>::infinity())) continue;
      const double qd = static_cast<double>(q);
      double s = -std::numeric_limits<double>::infinity();
      while (k >= 0) {
        const int p = v_[static_cast<std::size_t>(k)];
        const double pd = static_cast<double>(p);
        s = ((static_cast<double>(fq) + qd * qd) - (static_cast<double>(f_[static_cast<std::size_t>(p)]) + pd * pd)) /
            (2.0 * (qd - pd));
        if (s > z_[static_cast<std::size_t>(k)]) break;
        --k;
      }
      ++k;
      v_[static_cast<std::size_t>(k)] = q;
      z_[static_cast<std::size_t>(k)] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
      z_[static_cast<std::size_t>(k) + 1] = std::numeric_limits<double>::infinity();
    }
    if (k < 0) {
      std::fill(d_.begin(), d_.begin() + n, std::numeric_limits<float>::infinity());
      return;
    }
    int j = 0;
    for (int q = 0; q < n; ++q) {
      const double qd = static_cast<double>(q);
      while (z_[static_cast<std::size_t>(j) + 1] < qd) ++j;
      const int p = v_[static_cast<std::size_t>(j)];
      const float dq = static_cast<float>(q - p);
      d_[static_cast<std::size_t>(q)] = dq * dq + f_[static_cast<std::size_t>(p)];
    }
  }

  int width_;
  int height_;
  std::vector<float> f_;   // one line of input
  std::vector<float> d_;   // one line of output
  std::vector<int> v_;     // envelope parabola positions
  std::vector<double> z_;  // envelope boundaries
  std::vector<float> columns_;
};

}  // namespace offroad
