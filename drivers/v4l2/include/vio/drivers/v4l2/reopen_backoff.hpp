#pragma once
// ReopenBackoff: when to try reopening a lost device. The first attempt comes min_ns after the
// loss, each failure doubles the wait up to max_ns (bounded, so a camera replugged after a minute
// comes back within max_ns), and after max_attempts failures in a row (0 = no limit) it gives up
// until reset(). Plain state, no clock of its own: the caller passes monotonic times.
#include <cstdint>

namespace vio::drivers {

class ReopenBackoff {
 public:
  ReopenBackoff(std::int64_t min_ns, std::int64_t max_ns, std::uint32_t max_attempts) noexcept;

  // The device was lost at now_ns: first attempt at now_ns + min_ns.
  void lost(std::int64_t now_ns) noexcept;
  // An attempt at now_ns failed: the next one after twice the previous wait (at most max_ns).
  void failed(std::int64_t now_ns) noexcept;
  // Reopened: back to the initial state.
  void reset() noexcept;

  [[nodiscard]] bool due(std::int64_t now_ns) const noexcept { return !exhausted() && now_ns >= next_ns_; }
  [[nodiscard]] bool exhausted() const noexcept { return max_attempts_ != 0 && failures_ >= max_attempts_; }
  [[nodiscard]] std::int64_t next_attempt_ns() const noexcept { return next_ns_; }
  [[nodiscard]] std::int64_t current_wait_ns() const noexcept { return wait_ns_; }
  [[nodiscard]] std::uint32_t failures() const noexcept { return failures_; }

 private:
  std::int64_t min_ns_;
  std::int64_t max_ns_;
  std::uint32_t max_attempts_;
  std::int64_t wait_ns_;
  std::int64_t next_ns_ = 0;
  std::uint32_t failures_ = 0;
};

}  // namespace vio::drivers
