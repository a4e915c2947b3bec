#pragma once
// Deadline arithmetic shared by the fakes' timed waits.

#include <cstdint>
#include <limits>

namespace vio::drivers::detail {

// now + timeout, with a negative timeout treated as 0 (poll) and no signed overflow.
inline constexpr std::int64_t deadline_ns(std::int64_t now_ns, std::int64_t timeout_ns) noexcept {
  if (timeout_ns <= 0) {
    return now_ns;
  }
  if (now_ns > std::numeric_limits<std::int64_t>::max() - timeout_ns) {
    return std::numeric_limits<std::int64_t>::max();
  }
  return now_ns + timeout_ns;
}

}  // namespace vio::drivers::detail
