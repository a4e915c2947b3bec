#pragma once
// The raw IMU samples of the last seconds, kept so that an interval can be preintegrated again: when
// the smoother drops a frame (two intervals merge into one) or the bias estimate has moved too far
// from an interval's linearisation point for the first-order correction (Forster eq. 44) to hold.
// A fixed-capacity ring in time order; the oldest samples are overwritten.
#include <cstddef>
#include <cstdint>

#include "vio/core/estimator/time_ordered_ring.hpp"
#include "vio/core/imu/imu_bias.hpp"
#include "vio/core/imu/imu_measurement.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"

namespace vio::core {

class ImuSampleBuffer {
 public:
  explicit ImuSampleBuffer(std::size_t capacity);

  // Samples must come in strictly increasing time; others are refused (false).
  bool push(const ImuMeasurement& m) { return ring_.push(m); }
  void clear() { ring_.clear(); }
  std::size_t size() const { return ring_.size(); }
  bool empty() const { return ring_.empty(); }
  const ImuMeasurement& oldest() const { return ring_.oldest(); }
  const ImuMeasurement& newest() const { return ring_.newest(); }

  // Preintegrates [t0_ns, t1_ns] about bias into out. False when the buffer does not cover the whole
  // interval (a sample at or before t0 and one at or after t1 are needed).
  bool preintegrate(int64_t t0_ns, int64_t t1_ns, const ImuBias& bias, ImuPreintegrator& out) const;

  // Calls f(sample) for every sample from the last one at or before t_ns (or the oldest, when all
  // are later) to the newest, in time order.
  template <class F>
  void visit_from(int64_t t_ns, F&& f) const {
    std::size_t k = ring_.last_at_or_before(t_ns);
    if (k == ring_.size()) k = 0;
    for (; k < ring_.size(); ++k) f(ring_.at(k));
  }

 private:
  TimeOrderedRing<ImuMeasurement> ring_;
};

}  // namespace vio::core
