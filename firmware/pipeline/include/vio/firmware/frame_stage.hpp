#pragma once
// FrameStage: the per-frame work that can run ahead of the estimator on a thread of its own (the
// visual front end), so that the image processing of frame k+1 overlaps the estimator's update for
// frame k, and the camera's buffer goes back to the driver as soon as the image has been read.
//
//   [camera thread] --frames--> [front-end thread] FrameStage::process(frame, slot)
//   [imu thread]    --samples-> [front-end thread] FrameStage::on_imu (the gyro prior)
//                               --(t_ns, slot)--> [estimator thread] SampleSink::on_frame_result
//
// The stage owns slot_count() result slots: a slot is written on the front-end thread, read on the
// estimator thread, and given back by the pipeline after on_frame_result returns, so slots pass
// between the threads only through the pipeline's lock-free rings (never shared at the same time).
#include <cstddef>

#include "vio/hal/camera.hpp"
#include "vio/hal/imu.hpp"

namespace vio::firmware {

class FrameStage {
 public:
  virtual ~FrameStage() = default;
  // Result slots the stage holds; the pipeline uses at most kMaxSlots of them.
  static constexpr std::size_t kMaxSlots = 8;
  virtual std::size_t slot_count() const noexcept = 0;
  // Front-end thread: IMU samples in time order; every sample up to a frame's time comes before it
  // (unless the IMU ended).
  virtual void on_imu(const hal::ImuSample& sample) noexcept = 0;
  // Front-end thread: the frame's work into slot `slot`. The frame's buffer is released to the
  // driver after this returns. Must not block or allocate in steady state.
  virtual void process(const hal::Frame& frame, std::size_t slot) noexcept = 0;
};

}  // namespace vio::firmware
