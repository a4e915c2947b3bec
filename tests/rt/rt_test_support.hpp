#pragma once
// Helpers shared by the rt/ tests: sanitizer detection for scaling stress tests, a polite spin.
#include <chrono>
#include <cstdint>
#include <thread>

#include "vio/rt/cpu_relax.hpp"

namespace vio::rt::test {

#if defined(__SANITIZE_THREAD__)
inline constexpr bool kTsan = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
inline constexpr bool kTsan = true;
#else
inline constexpr bool kTsan = false;
#endif
#else
inline constexpr bool kTsan = false;
#endif

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kAsan = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kAsan = true;
#else
inline constexpr bool kAsan = false;
#endif
#else
inline constexpr bool kAsan = false;
#endif

// Stress sizes: >= 10^7 normally, 10^6 under TSan (which runs such loops 10-50x slower).
inline constexpr std::uint64_t kStressCount = kTsan ? 1'000'000 : 10'000'000;

// Spin-wait backoff: pause for a while, then yield, so that two spinning threads on an oversubscribed
// machine (ctest -j on 2 cores) still make progress.
class Backoff {
 public:
  void operator()() noexcept {
    if (++spins_ < 64) {
      cpu_relax();
    } else {
      spins_ = 0;
      std::this_thread::yield();
    }
  }
  void reset() noexcept { spins_ = 0; }

 private:
  unsigned spins_ = 0;
};

// Wall-clock stopwatch for reporting stress-test durations.
class Stopwatch {
 public:
  double elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// Keeps the compiler from proving a pointer unused (and eliding an allocation).
inline void escape(const void* p) { asm volatile("" : : "g"(p) : "memory"); }

}  // namespace vio::rt::test
