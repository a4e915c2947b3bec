#pragma once
// Time source behind every driver and scheduler, so host tests can run on manual time
// (drivers/fake FakeClock) and the target on CLOCK_MONOTONIC.

#include <cstdint>

namespace vio::hal {

// All times are int64_t nanoseconds on one monotonic time base (CLOCK_MONOTONIC on the target).
// now_ns() may be called from any thread. sleep_until_ns() returns at once for a time in the past.
class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual std::int64_t now_ns() const = 0;
  virtual void sleep_until_ns(std::int64_t t_ns) = 0;
};

}  // namespace vio::hal
