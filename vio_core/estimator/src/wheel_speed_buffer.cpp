#include "vio/core/estimator/wheel_speed_buffer.hpp"

#include <cmath>

namespace vio::core {

WheelSpeedBuffer::WheelSpeedBuffer(std::size_t capacity, int64_t max_gap_ns)
    : ring_(capacity == 0 ? 1 : capacity), max_gap_ns_(max_gap_ns) {}

bool WheelSpeedBuffer::push(const WheelSpeedMeasurement& m) {
  if (!std::isfinite(m.speed_mps)) return false;
  if (size_ > 0 && m.t_ns <= newest().t_ns) return false;
  if (size_ < ring_.size()) {
    ring_[(head_ + size_) % ring_.size()] = m;
    ++size_;
  } else {
    ring_[head_] = m;
    head_ = (head_ + 1) % ring_.size();
  }
  return true;
}

std::size_t WheelSpeedBuffer::last_at_or_before(int64_t t_ns) const {
  if (size_ == 0 || at(0).t_ns > t_ns) return size_;
  std::size_t lo = 0, hi = size_ - 1;  // invariant: at(lo).t <= t_ns
  while (lo < hi) {
    const std::size_t mid = lo + (hi - lo + 1) / 2;
    if (at(mid).t_ns <= t_ns) {
      lo = mid;
    } else {
      hi = mid - 1;
    }
  }
  return lo;
}

bool WheelSpeedBuffer::speed_at(int64_t t_ns, double& speed_mps) const {
  if (size_ == 0) return false;
  const int64_t max_hold_ns = max_gap_ns_ / 2;
  const std::size_t k = last_at_or_before(t_ns);
  if (k == size_) {  // before the oldest
    if (oldest().t_ns - t_ns > max_hold_ns) return false;
    speed_mps = oldest().speed_mps;
    return true;
  }
  const WheelSpeedMeasurement& a = at(k);
  if (a.t_ns == t_ns) {
    speed_mps = a.speed_mps;
    return true;
  }
  if (k + 1 == size_) {  // after the newest
    if (t_ns - a.t_ns > max_hold_ns) return false;
    speed_mps = a.speed_mps;
    return true;
  }
  const WheelSpeedMeasurement& b = at(k + 1);
  const int64_t gap_ns = b.t_ns - a.t_ns;
  if (gap_ns > max_gap_ns_) return false;
  const double u = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(gap_ns);
  speed_mps = a.speed_mps + u * (b.speed_mps - a.speed_mps);
  return true;
}

}  // namespace vio::core
