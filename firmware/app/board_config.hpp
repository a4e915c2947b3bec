#pragma once
// The board configuration (vio/firmware/firmware_config.hpp) turned into the settings of the parts
// vio-firmware wires together: pipeline threads, CAN pose rates, the health thread's placement.
#include <cstddef>
#include <string>

#include "vio/firmware/can_inbound_receiver.hpp"
#include "vio/firmware/firmware_config.hpp"
#include "vio/firmware/pose_can_encoder.hpp"
#include "vio/firmware/sensor_pipeline.hpp"

namespace vio::firmware {

// Thread CPUs and SCHED_FIFO priorities from threads.*, and the threads' stack sizes. fifo = false leaves every thread
// SCHED_OTHER (a replay at maximum speed never idles, and FIFO threads would starve the machine);
// the CPUs still apply.
SensorPipelineConfig pipeline_config(const FirmwareConfig& config, bool fifo);

// can.* -> the encoder's dividers: one pose epoch per IMU sample (sensors.imu.rate_hz), the pose
// group every imu/pose_rate epochs, Velocity/AngularRate every imu/twist_rate, VIO_PoseFD with the
// pose group when can.fd.
PoseCanConfig pose_can_config(const FirmwareConfig& config);

// can.* -> the CAN receive thread (vio-can-rx): base id, can.commands, can.wheel_speed; placed as
// threads.can_rx says; fifo = false leaves it SCHED_OTHER like the others.
InboundCanReceiverConfig inbound_can_config(const FirmwareConfig& config, bool fifo);

// Pins / prioritises the calling thread (the health thread) as threads.health says. Returns an
// empty string, or what was refused (the thread then runs on as it was).
std::string place_current_thread(const ThreadPlacement& placement);

}  // namespace vio::firmware
