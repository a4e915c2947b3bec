#pragma once
// SensorSources: what feeds the pipeline of one vio-firmware run, built either from a dataset
// (replay_sources.hpp, --replay DIR) or from the board's drivers (live_sources.hpp, --config FILE),
// so main.cpp wires both the same way: sources -> estimator -> publisher -> pipeline -> health loop.
// Startup-time code: building the sources allocates and may throw; the drivers they own keep to the
// hal/ rules once started.
#include <memory>
#include <string>

#include "cli_options.hpp"
#include "replay_calibration.hpp"
#include "vio/firmware/firmware_config.hpp"
#include "vio/firmware/sensor_pipeline.hpp"
#include "vio/hal/camera.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/hal/imu.hpp"

namespace vio::firmware {

class SensorSources {
 public:
  virtual ~SensorSources() = default;
  virtual hal::Imu& imu() = 0;
  virtual hal::Camera& camera() = 0;
  // The pose output: a SocketCAN bus, a --can-log file, or null (no CAN).
  virtual hal::CanBus* can_bus() = 0;
  // Where received frames come from (the CAN receive thread's bus): the SocketCAN bus live (the same
  // object as can_bus(): send from the publisher, receive from the receiver), the --can-in log in a
  // replay, or null (nothing is received: --can-log live, a replay without --can-in, no CAN).
  virtual hal::CanBus* can_input() = 0;
  // The calibration the estimator runs with (and a recording's sensor.yaml is written from).
  virtual const ReplayCalibration& calibration() const = 0;
  // Sensor time advances with CLOCK_MONOTONIC (live, or a replay at 1x / Nx): SCHED_FIFO applies.
  virtual bool paced() const = 0;
  // Nothing may be lost (a replay at maximum speed): the readers wait for ring space, the publisher
  // for the CAN log.
  virtual bool lossless() const = 0;
  // One line for the log and systemd's STATUS=, e.g. "live: camera /dev/video0 (v4l2), ...".
  virtual std::string describe() const = 0;
  // After SensorPipeline::start() failed: the drivers' own reasons (naming the device), or "".
  virtual std::string start_failure_detail() const = 0;
  // Sensor time covered once `stats.imu_processed` samples went on, for the pose rate.
  virtual double data_span_s(const SensorPipelineStats& stats, double wall_s) const = 0;
  // At exit: the CAN output flushed (a --can-log file written). False when that failed.
  virtual bool flush_can() = 0;
  // At exit, for the summary: e.g. "can log: 123 frames -> f.log", or "".
  virtual std::string can_summary() const = 0;
};

// A built set of sources, or why not (exit_code and the message for stderr).
struct SourcesResult {
  std::unique_ptr<SensorSources> sources;
  int exit_code = 0;
  std::string error;
};

}  // namespace vio::firmware
