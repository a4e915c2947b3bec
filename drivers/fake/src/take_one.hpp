#pragma once
// Pending-fault counters of the fakes: a test adds n, each faulty call consumes one.

#include <atomic>

namespace vio::drivers::detail {

// Consumes one unit of counter; false when none is pending.
template <typename T>
bool take_one(std::atomic<T>& counter) noexcept {
  T n = counter.load(std::memory_order_acquire);
  while (n > 0) {
    if (counter.compare_exchange_weak(n, static_cast<T>(n - 1U), std::memory_order_acq_rel)) {
      return true;
    }
  }
  return false;
}

}  // namespace vio::drivers::detail
