#pragma once
// SampleSink: what the estimator thread of the SensorPipeline feeds, in time order (the
// estimators of firmware/estimator implement it; tests use counting sinks).
#include <cstddef>
#include <cstdint>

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
  // With a FrameStage on its own thread (SensorPipelineConfig::frame_stage) frames reach the sink as
  // that stage's results instead of on_frame: slot `slot` of the stage, made from the frame stamped
  // t_ns, in time order and after the IMU covering t_ns, like frames. The slot is the sink's to read
  // until this returns.
  virtual void on_frame_result(std::int64_t t_ns, std::size_t slot) noexcept {
    (void)t_ns;
    (void)slot;
  }
};

}  // namespace vio::firmware
