#pragma once
// The wheel speeds of the last seconds, so that each window state can be given the forward speed at
// its own time. A fixed-capacity ring in time order (allocated in the constructor, nothing after);
// the oldest measurements are overwritten.
//
// speed_at(t): with measurements a <= t <= b bracketing t (the last at or before, the first at or
// after), the linear interpolation between them, refused when b - a > max_gap (a hole in the feed:
// interpolating across it would invent a speed). A measurement exactly at t is used as it is. Beyond
// the oldest or the newest measurement the end value is held for at most max_gap / 2 and refused
// further out. Why a hold there: the newest frame is usually a few ms newer than the last wheel speed
// received (CAN latency), and the speed changes little over tens of ms; a linear extrapolation from
// the last two would double their noise. Why half the gap: within it the hold is never farther from a
// measurement than an interpolation across a permitted gap would be at its middle.
#include <cstddef>
#include <cstdint>

#include "vio/core/estimator/time_ordered_ring.hpp"
#include "vio/core/estimator/wheel_speed_measurement.hpp"

namespace vio::core {

class WheelSpeedBuffer {
 public:
  // capacity >= 1 measurements (0 is taken as 1); max_gap_ns > 0.
  WheelSpeedBuffer(std::size_t capacity, int64_t max_gap_ns);

  // Measurements must come in strictly increasing time with a finite speed; others are refused (false).
  bool push(const WheelSpeedMeasurement& m);
  void clear() { ring_.clear(); }
  std::size_t size() const { return ring_.size(); }
  std::size_t capacity() const { return ring_.capacity(); }
  bool empty() const { return ring_.empty(); }
  const WheelSpeedMeasurement& oldest() const { return ring_.oldest(); }
  const WheelSpeedMeasurement& newest() const { return ring_.newest(); }
  int64_t max_gap_ns() const { return max_gap_ns_; }

  // The speed at t_ns (see above); false, speed_mps untouched, when the buffer does not cover t_ns.
  bool speed_at(int64_t t_ns, double& speed_mps) const;

 private:
  TimeOrderedRing<WheelSpeedMeasurement> ring_;
  int64_t max_gap_ns_;
};

}  // namespace vio::core
