#pragma once
// FakeClock: manual time for deterministic host tests. Sleeping does not block: it moves time
// forward to the wake-up instant, as if the sleep took exactly that long. So a driver fake that
// "waits" for data scripted at a later t_ns, or for its timeout, finishes at once and leaves the
// clock where a real clock would be after the wait.

#include <atomic>
#include <cstdint>

#include "vio/hal/clock.hpp"

namespace vio::drivers {

// Thread-safe: any thread may read, sleep, advance or set.
class FakeClock final : public hal::Clock {
 public:
  explicit FakeClock(std::int64_t t0_ns = 0) noexcept : t_ns_(t0_ns) {}

  [[nodiscard]] std::int64_t now_ns() const override;
  // Moves time forward to t_ns if it is later than now; never backwards.
  void sleep_until_ns(std::int64_t t_ns) override;

  // Moves time forward by dt_ns; throws std::invalid_argument for dt_ns < 0.
  void advance_ns(std::int64_t dt_ns);
  // Sets time to t_ns, also backwards (to test code that must survive a misbehaving clock).
  void set_ns(std::int64_t t_ns) noexcept;

  // How many times sleep_until_ns() was called (tests that check a loop really waited).
  [[nodiscard]] std::uint64_t sleep_calls() const noexcept;

 private:
  std::atomic<std::int64_t> t_ns_;
  std::atomic<std::uint64_t> sleep_calls_{0};
};

}  // namespace vio::drivers
