#pragma once
// ImuObserver: the publisher's feed. The IMU thread fans every sample out to the estimator ring and,
// through a ring of its own, to the publisher thread, which calls on_imu() in time order.
#include <cstdint>

#include "vio/hal/imu.hpp"

namespace vio::firmware {

class ImuObserver {
 public:
  virtual ~ImuObserver() = default;
  // read_mono_ns: CLOCK_MONOTONIC when the IMU thread got the sample from the driver (the start of
  // the IMU-to-CAN latency). Must not block, allocate or do I/O.
  virtual void on_imu(const hal::ImuSample& sample, std::int64_t read_mono_ns) noexcept = 0;
};

}  // namespace vio::firmware
