#pragma once
/// \file
/// `TripleBuffer<T>`: the lock-free "latest value" hand-over between one producer thread and one
/// consumer thread. Three slots allocated at construction: the producer fills `back()` and
/// publishes it, the consumer takes the newest published slot as `front()` and reads it for as
/// long as it likes. Neither side ever waits for the other, and neither ever sees a slot the other
/// is writing: a publish and a take are each one atomic exchange of a slot index.
///
/// ```
///   producer            shared             consumer
///   back()  ─publish─►  middle (+fresh)  ─acquire─►  front()
///     ▲  (exchange: back <-> middle)       (exchange: front <-> middle, only when fresh)
///     └── fills it with no lock held          reads it with no lock held ──┘
/// ```
/// A value published twice before the consumer takes one is overwritten (publish() says so): the
/// consumer always gets the newest, never a queue.

#include <array>
#include <atomic>
#include <cstdint>

namespace offroad {

template <typename T>
class TripleBuffer {
 public:
  /// Three slots made by `make()` (a callable returning T), e.g. values whose buffers are already
  /// reserved: a copy would not keep a std::vector's capacity, a returned value does.
  template <typename Make>
  explicit TripleBuffer(Make&& make) : slots_{make(), make(), make()} {}
  TripleBuffer(const TripleBuffer&) = delete;
  TripleBuffer& operator=(const TripleBuffer&) = delete;

  // ---- producer thread -----------------------------------------------------------------------
  /// The slot the producer owns: fill it, then publish().
  T& back() { return slots_[back_]; }
  /// Makes back() the newest value and hands the producer another slot (its content is stale: an
  /// older value). Returns true when the previously published value was never acquired (dropped).
  bool publish() {
    const std::uint8_t old = shared_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = static_cast<std::uint8_t>(old & kIndex);
    return (old & kFresh) != 0;
  }

  // ---- consumer thread -----------------------------------------------------------------------
  /// Takes the newest published value into front() when there is one; returns whether it did.
  bool acquire() {
    if ((shared_.load(std::memory_order_acquire) & kFresh) == 0) return false;
    // The producer may publish again between the load and the exchange: the exchange then takes
    // that newer value, which is still fresh.
    front_ = static_cast<std::uint8_t>(shared_.exchange(front_, std::memory_order_acq_rel) & kIndex);
    return true;
  }
  /// The value the consumer holds (stable until its next acquire()).
  const T& front() const { return slots_[front_]; }
  T& front() { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kFresh = 0x4;

  std::array<T, 3> slots_;
  std::uint8_t back_ = 0;                ///< producer's slot (only the producer touches it)
  std::atomic<std::uint8_t> shared_{1};  ///< middle slot index | kFresh when not yet acquired
  std::uint8_t front_ = 2;               ///< consumer's slot (only the consumer touches it)
};

}  // namespace offroad
