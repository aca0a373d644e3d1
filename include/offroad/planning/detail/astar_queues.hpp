#pragma once
/// \file
/// AStarGrid's three open lists (not API). Each is a min-queue of (float key, cell) entries with
/// clear(), push(f, cell, g) and pop(); AStarGrid picks one per search and runs its search loop as
/// a template on it. `kKeepsG` says whether the queue holds each open cell's g in its entry and
/// supports decrease-key (then the search keeps no g array and asks remove_if_improved()), or
/// may hold stale duplicates that the search skips on pop (then g lives in the search's array).
///
/// Every queue breaks ties between equal keys towards the newest entry (the deepest cell), and
/// every queue is monotone: a key pushed below the last popped one is raised to it. A* with a
/// consistent heuristic pops f in nondecreasing order, so the clamp only absorbs float rounding.

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <vector>

#include "offroad/core/assert.hpp"

namespace offroad::detail {

/// Bits of a float f >= 0: they order like unsigned integers, so the queues compare them as such.
inline std::uint32_t astar_key_of(float f) {
  std::uint32_t key;
  std::memcpy(&key, &f, sizeof key);
  return key;
}

struct AStarQueueEntry {
  std::uint32_t key;  ///< bits of the float f = g + h
  std::uint32_t node;
};

/// Radix heap (Ahuja, Mehlhorn, Orlin, Tarjan 1990) over the key bits, for uniform-cost grids.
/// A push is an append to bucket bit_width(key ^ last popped key); a pop takes from bucket 0 (keys
/// equal to the last popped) or refills it by redistributing the first non-empty bucket. Appends
/// and sequential scans replace the dependent, mispredicted loads of a binary heap's sift-down.
/// Bucket 0 is LIFO: among equal f the newest (deepest) cell goes first.
class AStarRadixQueue {
 public:
  static constexpr bool kKeepsG = false;

  /// Buckets are vectors that keep their capacity across searches: they grow only while a search
  /// needs more room than every earlier one.
  void reserve() {
    for (std::vector<AStarQueueEntry>& bucket : buckets_) bucket.reserve(1024);
  }
  void clear() {
    for (std::vector<AStarQueueEntry>& bucket : buckets_) bucket.clear();
    nonempty_buckets_ = 0;
    last_key_ = 0;
  }
  void push(double f, std::uint32_t node, double /*g*/) { push_key(astar_key_of(static_cast<float>(f)), node); }
  /// False when the queue is empty.
  bool pop(AStarQueueEntry& out) {
    if (buckets_[0].empty()) {
      const std::uint64_t rest = nonempty_buckets_ & ~std::uint64_t{1};
      if (rest == 0) return false;
      redistribute(static_cast<std::uint32_t>(__builtin_ctzll(rest)));
    }
    out = buckets_[0].back();
    buckets_[0].pop_back();
    if (buckets_[0].empty()) nonempty_buckets_ &= ~std::uint64_t{1};
    return true;
  }

 private:
  static constexpr std::uint32_t kBuckets = 33;

  std::uint32_t bucket_of(std::uint32_t key) const {
    return key == last_key_ ? 0u : 32u - static_cast<std::uint32_t>(__builtin_clz(key ^ last_key_));
  }
  void push_key(std::uint32_t key, std::uint32_t node) {
    if (key < last_key_) key = last_key_;
    const std::uint32_t b = bucket_of(key);
    buckets_[b].push_back(AStarQueueEntry{key, node});
    nonempty_buckets_ |= std::uint64_t{1} << b;
  }
  /// Makes bucket i's smallest key the last popped one and moves bucket i's entries to the
  /// buckets they fall in relative to it (at least that one lands in bucket 0).
  void redistribute(std::uint32_t i) {
    std::vector<AStarQueueEntry>& bucket = buckets_[i];
    std::uint32_t smallest = bucket[0].key;
    for (const AStarQueueEntry& e : bucket) smallest = std::min(smallest, e.key);
    last_key_ = smallest;
    for (const AStarQueueEntry& e : bucket) {
      const std::uint32_t b = bucket_of(e.key);
      buckets_[b].push_back(e);
      nonempty_buckets_ |= std::uint64_t{1} << b;
    }
    bucket.clear();
    nonempty_buckets_ &= ~(std::uint64_t{1} << i);
  }

  std::vector<AStarQueueEntry> buckets_[kBuckets];
  /// Bit b set while buckets_[b] is not empty.
  std::uint64_t nonempty_buckets_ = 0;
  std::uint32_t last_key_ = 0;
};

/// Binary min-heap over the keys, the fallback for graded maps the bucket queue cannot cover. An
/// entry whose key is at most the one being expanded cannot be beaten, so it skips the heap onto a
/// LIFO stack (newest goes first). A pop moves the hole to the bottom along the smaller children
/// (one comparison per level; a sentinel written after the last element removes the bounds
/// branch), then sifts the last entry up.
class AStarBinaryQueue {
 public:
  static constexpr bool kKeepsG = false;

  /// Room for `capacity` entries in the heap and as many on the stack: they never grow. new[] of a
  /// trivial type leaves the pages untouched until used.
  void reserve(std::size_t capacity) {
    heap_.reset(new AStarQueueEntry[capacity]);
    stack_.reset(new AStarQueueEntry[capacity]);
  }
  void clear() {
    heap_size_ = 0;
    stack_size_ = 0;
    current_key_ = 0;
  }
  void push(double f, std::uint32_t node, double /*g*/) { push_key(astar_key_of(static_cast<float>(f)), node); }
  /// False when the queue is empty.
  bool pop(AStarQueueEntry& out) {
    if (stack_size_ > 0) {
      out = stack_[--stack_size_];
      return true;
    }
    if (heap_size_ == 0) return false;
    AStarQueueEntry* heap = heap_.get();
    out = heap[0];
    current_key_ = out.key;
    const std::size_t size = --heap_size_;
    const AStarQueueEntry last = heap[size];
    heap[size] = AStarQueueEntry{std::numeric_limits<std::uint32_t>::max(), 0u};
    std::size_t hole = 0;
    for (;;) {
      std::size_t child = 2 * hole + 1;
      if (child >= size) break;
      child += static_cast<std::size_t>(heap[child + 1].key < heap[child].key);
      heap[hole] = heap[child];
      hole = child;
    }
    sift_up(hole, last);
    return true;
  }

 private:
  void push_key(std::uint32_t key, std::uint32_t node) {
    if (key <= current_key_) {
      stack_[stack_size_++] = AStarQueueEntry{key, node};
      return;
    }
    sift_up(heap_size_++, AStarQueueEntry{key, node});
  }
  void sift_up(std::size_t hole, const AStarQueueEntry& entry) {
    AStarQueueEntry* heap = heap_.get();
    while (hole > 0) {
      const std::size_t parent = (hole - 1) >> 1;
      if (!(entry.key < heap[parent].key)) break;
      heap[hole] = heap[parent];
      hole = parent;
    }
    heap[hole] = entry;
  }

  std::unique_ptr<AStarQueueEntry[]> heap_;
  std::unique_ptr<AStarQueueEntry[]> stack_;
  std::size_t heap_size_ = 0;
  std::size_t stack_size_ = 0;
  /// Key of the entry being expanded (the last one popped from the heap).
  std::uint32_t current_key_ = 0;
};

/// Bucket queue for graded maps: a ring of kRing buckets of equal width over f. With a consistent
/// heuristic and symmetric edge costs every open key lies within twice the largest edge cost of
/// the smallest one (f(v) <= f(u) + 2 c(u, v) for a successor v of the expanded u), and
/// set_key_spread() sizes the buckets so that this spread covers at most half the ring: keys never
/// wrap onto the current bucket. A bucket is a doubly linked list (newest first) in a pool with a
/// free list; an occupancy bitmap skips empty buckets; a pop takes the smallest key of the current
/// bucket, the newest among equal keys. Each open cell knows its entry, so a cell whose g improves
/// unlinks the old one (decrease-key): the queue never holds stale duplicates.
class AStarBucketQueue {
 public:
  static constexpr bool kKeepsG = true;
  static constexpr std::uint32_t kRing = 1u << 16;

  /// Room for `cells` open cells: a cell has at most one entry and freed slots are reused.
  void reserve(std::size_t cells) {
    pool_.reset(new Link[cells]);
    slot_of_cell_.reset(new std::uint32_t[cells]);
    ring_.reset(new std::uint32_t[kRing]);
  }
  /// `spread` bounds the distance of every open f from the smallest one (see the class comment).
  void set_key_spread(double spread) { inv_bucket_width_ = static_cast<double>(kRing / 2) / spread; }
  void clear() {
    // The ring needs no clearing: a bucket's head is read only while its occupancy bit is set.
    std::fill(occupied_, occupied_ + kRing / 64, std::uint64_t{0});
    free_head_ = kNil;
    pool_used_ = 0;
    open_size_ = 0;
    current_bucket_ = kNoBucket;  // set by the first push
  }
  void push(double f, std::uint32_t node, double g) {
    const std::uint32_t key = astar_key_of(static_cast<float>(f));
    std::uint64_t bucket = bucket_of(f);
    if (current_bucket_ == kNoBucket) {
      current_bucket_ = bucket;
    } else if (bucket < current_bucket_) {
      bucket = current_bucket_;
    }
    OFFROAD_ASSERT(bucket - current_bucket_ < kRing, "bucket queue key spread exceeded");
    const std::uint32_t slot = allocate_slot();
    const std::uint32_t r = static_cast<std::uint32_t>(bucket) & (kRing - 1);
    // The occupancy bit (an 8 kB bitmap, cache-resident) saves loading the ring (256 kB) on the
    // many pushes into an empty bucket; only the store remains.
    std::uint64_t& word = occupied_[r >> 6];
    const std::uint64_t bit = std::uint64_t{1} << (r & 63u);
    std::uint32_t head = kNil;
    if (word & bit) {
      head = ring_[r];
      pool_[head].prev = slot;
    }
    pool_[slot] = Link{key, node, head, kHead | r, g};
    ring_[r] = slot;
    word |= bit;
    slot_of_cell_[node] = slot;
    ++open_size_;
  }
  /// Decrease-key for open cell `node`: true (and its entry removed, for the push that follows)
  /// when g beats the g of its entry; false (and nothing changed) otherwise.
  bool remove_if_improved(std::uint32_t node, double g) {
    const std::uint32_t slot = slot_of_cell_[node];
    if (!(g < pool_[slot].g)) return false;
    unlink(slot);
    return true;
  }
  /// False when the queue is empty; else the entry and the g of its cell. Forced inline (the
  /// search loop is its one caller): GCC otherwise moves most of it out of line, a call per pop.
  [[gnu::always_inline]] bool pop(AStarQueueEntry& out, double& g) {
    if (open_size_ == 0) return false;
    const std::uint32_t r = advance_to_occupied();
    Link* const pool = pool_.get();
    std::uint32_t best = ring_[r];
    std::uint32_t best_key = pool[best].key;
    for (std::uint32_t i = pool[best].next; i != kNil; i = pool[i].next) {
      if (pool[i].key < best_key) {
        best_key = pool[i].key;
        best = i;
      }
    }
    out = AStarQueueEntry{best_key, pool[best].node};
    g = pool[best].g;
    unlink(best);
    return true;
  }

 private:
  struct Link {
    std::uint32_t key;
    std::uint32_t node;
    std::uint32_t next;
    /// Previous link, or kHead | ring index for the first link of a bucket.
    std::uint32_t prev;
    /// g of the cell: while a cell is open its g lives only here (its decrease-key test reads the
    /// entry it unlinks anyway); closed cells need no g (the path follows the search's tags, its
    /// cost is the last g).
    double g;
  };
  static constexpr std::uint32_t kHead = 1u << 31;
  static constexpr std::uint32_t kNil = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::uint64_t kNoBucket = std::numeric_limits<std::uint64_t>::max();

  /// Absolute bucket of f, from the double f before its rounding to the float key (the same
  /// order). f * inv_bucket_width_ stays far below 2^63 (AStarGrid uses this queue only for maps
  /// under 2^22 cells with bounded factors), so the one-instruction signed conversion is exact enough.
  std::uint64_t bucket_of(double f) const {
    return static_cast<std::uint64_t>(static_cast<std::int64_t>(f * inv_bucket_width_));
  }
  std::uint32_t allocate_slot() {
    if (free_head_ == kNil) return pool_used_++;
    const std::uint32_t slot = free_head_;
    free_head_ = pool_[slot].next;
    return slot;
  }
  /// Ring index of the first occupied bucket from the current one on (the queue is not empty),
  /// skipping empty buckets 64 at a time through the occupancy bitmap; it becomes the current one.
  std::uint32_t advance_to_occupied() {
    const std::uint32_t r = static_cast<std::uint32_t>(current_bucket_) & (kRing - 1);
    if (occupied_[r >> 6] >> (r & 63u) & 1u) return r;
    std::uint32_t w = r >> 6;
    std::uint64_t bits = occupied_[w] & (~std::uint64_t{0} << (r & 63u));
    while (bits == 0) {
      w = (w + 1) & (kRing / 64 - 1);
      bits = occupied_[w];
    }
    const std::uint32_t next = w * 64u + static_cast<std::uint32_t>(__builtin_ctzll(bits));
    current_bucket_ += (next - r) & (kRing - 1);
    return next;
  }
  void unlink(std::uint32_t slot) {
    Link* const pool = pool_.get();
    const Link l = pool[slot];
    if (l.prev & kHead) {
      const std::uint32_t r = l.prev & ~kHead;
      ring_[r] = l.next;
      if (l.next == kNil) occupied_[r >> 6] &= ~(std::uint64_t{1} << (r & 63u));
    } else {
      pool[l.prev].next = l.next;
    }
    if (l.next != kNil) pool[l.next].prev = l.prev;
    pool[slot].next = free_head_;
    free_head_ = slot;
    --open_size_;
  }

  double inv_bucket_width_ = 1.0;
  std::unique_ptr<Link[]> pool_;
  /// Pool slot of each open cell's entry (valid while the cell is open).
  std::unique_ptr<std::uint32_t[]> slot_of_cell_;
  /// Pool slot of each bucket's first link (valid while its occupancy bit is set).
  std::unique_ptr<std::uint32_t[]> ring_;
  std::uint64_t occupied_[kRing / 64] = {};
  std::uint32_t free_head_ = kNil;
  std::uint32_t pool_used_ = 0;
  std::size_t open_size_ = 0;
  /// Absolute bucket of the smallest open key (not reduced onto the ring).
  std::uint64_t current_bucket_ = kNoBucket;
};

}  // namespace offroad::detail
