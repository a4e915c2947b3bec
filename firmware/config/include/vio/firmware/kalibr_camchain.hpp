#pragma once
// Reader for Kalibr's camchain-imucam.yaml (kalibr_calibrate_imu_camera output; format documented in
// the Kalibr wiki "YAML formats"). Supported: camera_model pinhole with distortion_model radtan,
// equidistant or none. Per camera: intrinsics [fu fv pu pv], distortion_coeffs, resolution [w h],
// T_cam_imu (required; maps IMU points into the camera, so T_i_c = T_cam_imu^-1), timeshift_cam_imu
// (optional, default 0; t_imu = t_cam + shift), rostopic (optional), T_cn_cnm1 (optional for cam1..,
// checked against the T_cam_imu chain to 1e-4 rad / 1e-4 m). Kalibr gives no frame rate: rate_hz = 0.
// Throws ConfigError on any problem.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/stereo_rig.hpp"

namespace vio::firmware {

struct KalibrCamera {
  core::CameraCalibration calibration;  // calibration.name = "cam0", "cam1", ...
  std::string rostopic;                 // empty when absent
};

struct KalibrCamchain {
  std::string source;                 // file name, for messages
  std::vector<KalibrCamera> cameras;  // cam0, cam1, ... in order, at least one

  // cam0 + cam1; throws ConfigError when the chain has fewer than two cameras.
  core::StereoRig stereo_rig() const;
};

// source_name is only used in error messages (normally the file path).
KalibrCamchain parse_kalibr_camchain(std::string_view yaml_text, const std::string& source_name);
KalibrCamchain load_kalibr_camchain(const std::filesystem::path& file);

}  // namespace vio::firmware
