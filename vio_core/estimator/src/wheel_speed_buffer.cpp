#include "vio/core/estimator/wheel_speed_buffer.hpp"

#include <cmath>

namespace vio::core {

WheelSpeedBuffer::WheelSpeedBuffer(std::size_t capacity, int64_t max_gap_ns) : ring_(capacity), max_gap_ns_(max_gap_ns) {}

bool WheelSpeedBuffer::push(const WheelSpeedMeasurement& m) { return std::isfinite(m.speed_mps) && ring_.push(m); }

bool WheelSpeedBuffer::speed_at(int64_t t_ns, double& speed_mps) const {
  if (ring_.empty()) return false;
  const int64_t max_hold_ns = max_gap_ns_ / 2;
  const std::size_t k = ring_.last_at_or_before(t_ns);
  if (k == ring_.size()) {  // before the oldest
    if (oldest().t_ns - t_ns > max_hold_ns) return false;
    speed_mps = oldest().speed_mps;
    return true;
  }
  const WheelSpeedMeasurement& a = ring_.at(k);
  if (a.t_ns == t_ns) {
    speed_mps = a.speed_mps;
    return true;
  }
  if (k + 1 == ring_.size()) {  // after the newest
    if (t_ns - a.t_ns > max_hold_ns) return false;
    speed_mps = a.speed_mps;
    return true;
  }
  const WheelSpeedMeasurement& b = ring_.at(k + 1);
  const int64_t gap_ns = b.t_ns - a.t_ns;
  if (gap_ns > max_gap_ns_) return false;
  const double u = static_cast<double>(t_ns - a.t_ns) / static_cast<double>(gap_ns);
  speed_mps = a.speed_mps + u * (b.speed_mps - a.speed_mps);
  return true;
}

}  // namespace vio::core
