#include "vio/drivers/fake_clock.hpp"

#include <stdexcept>
#include <string>

namespace vio::drivers {

std::int64_t FakeClock::now_ns() const { return t_ns_.load(std::memory_order_acquire); }

void FakeClock::sleep_until_ns(std::int64_t t_ns) {
  sleep_calls_.fetch_add(1U, std::memory_order_relaxed);
  std::int64_t cur = t_ns_.load(std::memory_order_acquire);
  while (cur < t_ns && !t_ns_.compare_exchange_weak(cur, t_ns, std::memory_order_acq_rel)) {
  }
}

void FakeClock::advance_ns(std::int64_t dt_ns) {
  if (dt_ns < 0) {
    throw std::invalid_argument("FakeClock::advance_ns: dt_ns must be >= 0, got " +
                                std::to_string(dt_ns));
  }
  t_ns_.fetch_add(dt_ns, std::memory_order_acq_rel);
}

void FakeClock::set_ns(std::int64_t t_ns) noexcept { t_ns_.store(t_ns, std::memory_order_release); }

std::uint64_t FakeClock::sleep_calls() const noexcept {
  return sleep_calls_.load(std::memory_order_relaxed);
}

}  // namespace vio::drivers
