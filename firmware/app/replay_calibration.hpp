#pragma once
// The calibration a replay runs with: the board configuration's (Kalibr camchain / imu.yaml, inline
// or by path) where it gives one, otherwise the dataset's own mav0/{cam0,imu0}/sensor.yaml, as
// EuRoC recordings carry them. Throws std::exception (ConfigError, EurocFormatError, ...) naming
// the file when neither source can be read. cam1 is filled when the source has a second camera.
#include <filesystem>
#include <optional>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/firmware/firmware_config.hpp"

namespace vio::firmware {

struct ReplayCalibration {
  core::ImuNoise imu;
  core::CameraCalibration cam0;  // T_i_c relative to the IMU
  std::optional<core::CameraCalibration> cam1;  // stereo: the camchain's cam1 or the dataset's
};

ReplayCalibration resolve_replay_calibration(const FirmwareConfig& config, const std::filesystem::path& mav0_dir);

}  // namespace vio::firmware
