#pragma once
// SampleSink: what the estimator thread of the SensorPipeline feeds, in time order. The estimator
// (vio_core) will implement it; until then CountingSink stands in and only measures the hand-off.
#include "vio/hal/camera.hpp"
#include "vio/hal/imu.hpp"

namespace vio::firmware {

class SampleSink {
 public:
  virtual ~SampleSink() = default;
  // Called on the estimator thread, IMU samples in time order, frames in time order, each frame after an IMU sample at or after its time (unless the IMU ended). Must not block or
  // allocate in steady state; the frame's buffer is released by the pipeline after on_frame returns.
  virtual void on_imu(const hal::ImuSample& sample) noexcept = 0;
  virtual void on_frame(const hal::Frame& frame) noexcept = 0;
};

}  // namespace vio::firmware
