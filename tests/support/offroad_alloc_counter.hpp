#pragma once
// Counts heap allocations by replacing the global operator new / delete, so a test can prove that
// a hot path allocates nothing: read offroad::test::allocations() before and after.
//
// Include this header in exactly ONE translation unit of a test executable: it defines the
// replaceable functions, which then apply to the whole program.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace offroad::test {
/// A function-local static, so it is constructed before the first allocation that needs it.
inline std::atomic<long>& allocation_counter() {
  static std::atomic<long> counter{0};
  return counter;
}
/// Number of calls of operator new / new[] so far in this program.
inline long allocations() { return allocation_counter().load(std::memory_order_relaxed); }
}  // namespace offroad::test

// GCC 12 may inline these replacements into callers and then call the malloc / free pair
// "mismatched"; both sides of the pair are replaced here together.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif
void* operator new(std::size_t size) {
  offroad::test::allocation_counter().fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) {
  offroad::test::allocation_counter().fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic pop
#endif
