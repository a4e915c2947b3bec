#pragma once
// The sensor.yaml files of a `vio-firmware --record` dataset, from the calibration the live run
// uses, so that `vio-firmware --replay DIR` (without --config) finds the same calibration in it:
// cam0 with T_BS = T_i_c (the body frame B is the IMU frame i, as in EuRoC), intrinsics and
// distortion; imu0 with T_BS = identity and the noise densities; rates from sensors.*.rate_hz.
//
// Timestamps are recorded as the drivers gave them. EuRoC's sensor.yaml has no camera-IMU time
// offset, so a calibration with timeshift_cam_imu != 0 is written into cam0's comment only: replay
// such a recording with the board's --config to apply it.
#include "replay_calibration.hpp"
#include "vio/drivers/replay/euroc_writer.hpp"
#include "vio/firmware/firmware_config.hpp"

namespace vio::firmware {

drivers::EurocWriterLayout recording_layout(const FirmwareConfig& config, const ReplayCalibration& calibration);

}  // namespace vio::firmware
