#pragma once
/// \file
/// `OFFROAD_ASSERT(condition, message)`: precondition checks for programming errors.
///
/// Compiled out when NDEBUG is defined (unless OFFROAD_ENABLE_ASSERTS is defined). A user may
/// define OFFROAD_ASSERT before including any offroad header to route failures elsewhere (their
/// own logger, an exception in tests).

#include <cstdio>
#include <cstdlib>

namespace offroad::detail {
[[noreturn]] inline void assert_failed(const char* expression, const char* message, const char* file, int line) {
  std::fprintf(stderr, "offroad: assertion '%s' failed at %s:%d: %s\n", expression, file, line, message);
  std::abort();
}
}  // namespace offroad::detail

#ifndef OFFROAD_ASSERT
#if defined(NDEBUG) && !defined(OFFROAD_ENABLE_ASSERTS)
#define OFFROAD_ASSERT(condition, message) ((void)0)
#else
#define OFFROAD_ASSERT(condition, message) \
  ((condition) ? (void)0 : ::offroad::detail::assert_failed(#condition, message, __FILE__, __LINE__))
#endif
#endif
