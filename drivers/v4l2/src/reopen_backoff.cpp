#include "vio/drivers/v4l2/reopen_backoff.hpp"

#include <algorithm>

namespace vio::drivers {

ReopenBackoff::ReopenBackoff(std::int64_t min_ns, std::int64_t max_ns, std::uint32_t max_attempts) noexcept
    : min_ns_(std::max<std::int64_t>(min_ns, 0)),
      max_ns_(std::max(max_ns, min_ns_)),
      max_attempts_(max_attempts),
      wait_ns_(min_ns_) {}

void ReopenBackoff::lost(std::int64_t now_ns) noexcept {
  wait_ns_ = min_ns_;
  failures_ = 0;
  next_ns_ = now_ns + wait_ns_;
}

void ReopenBackoff::failed(std::int64_t now_ns) noexcept {
  ++failures_;
  wait_ns_ = wait_ns_ > max_ns_ / 2 ? max_ns_ : std::max<std::int64_t>(2 * wait_ns_, 1);
  next_ns_ = now_ns + wait_ns_;
}

void ReopenBackoff::reset() noexcept {
  wait_ns_ = min_ns_;
  failures_ = 0;
  next_ns_ = 0;
}

}  // namespace vio::drivers
