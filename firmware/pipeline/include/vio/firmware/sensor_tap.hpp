#pragma once
// SensorTap: an optional observer of the raw sensor streams, called by the SensorPipeline's reader
// threads right after the driver delivered, before the hand-off rings (so it sees every sample and
// frame the drivers produced, also those a full ring then drops). The recorder of `vio-firmware
// --record` (firmware/app/sensor_recorder.hpp) is one: it copies into preallocated storage and
// leaves the file I/O to a thread of its own.
#include "vio/hal/camera.hpp"
#include "vio/hal/imu.hpp"

namespace vio::firmware {

class SensorTap {
 public:
  virtual ~SensorTap() = default;
  // On the IMU thread, in driver order. Must not block, allocate, lock or do I/O.
  virtual void on_imu_read(const hal::ImuSample& sample) noexcept = 0;
  // On the camera thread, in driver order. frame.data is valid only during the call (the buffer
  // goes on to the estimator and back to the driver): copy what is kept. Same rules as on_imu_read.
  virtual void on_frame_acquired(const hal::Frame& frame) noexcept = 0;
};

}  // namespace vio::firmware
