#pragma once
// Reader for the EuRoC / ASL dataset format's per-sensor sensor.yaml (mav0/cam0/sensor.yaml,
// mav0/imu0/sensor.yaml; Burri et al., IJRR 2016). T_BS {rows: 4, cols: 4, data: [16, row-major]} maps
// sensor points into the body frame B. A camera file alone gives T_B_c; load_euroc_rig() composes
// T_i_c = T_B_i^-1 T_B_c with the IMU's own T_BS (identity in EuRoC, where B is the IMU frame).
// Accepted distortion_model names: radial-tangential (EuRoC), radtan, equidistant, none.
// Throws ConfigError on any problem.
#include <filesystem>
#include <string>
#include <string_view>

#include <Eigen/Geometry>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/camera/stereo_rig.hpp"

namespace vio::firmware {

struct EurocCamera {
  // T_i_c holds T_B_c (exact when the IMU is the body frame); td_s = 0 (EuRoC stamps are aligned).
  core::CameraCalibration calibration;
  Eigen::Isometry3d T_B_c = Eigen::Isometry3d::Identity();
};

struct EurocImu {
  core::ImuNoise noise;
  Eigen::Isometry3d T_B_i = Eigen::Isometry3d::Identity();
};

struct EurocRig {
  core::StereoRig stereo;  // T_i_c of both cameras relative to the IMU
  core::ImuNoise imu;
};

// camera_name becomes calibration.name (e.g. "cam0").
EurocCamera parse_euroc_camera(std::string_view yaml_text, const std::string& source_name,
                               const std::string& camera_name = "cam");
EurocImu parse_euroc_imu(std::string_view yaml_text, const std::string& source_name);

// Files: <dir>/sensor.yaml; name from the folder.
EurocCamera load_euroc_camera(const std::filesystem::path& sensor_yaml);
EurocImu load_euroc_imu(const std::filesystem::path& sensor_yaml);
// mav0_dir/{cam0,cam1,imu0}/sensor.yaml.
EurocRig load_euroc_rig(const std::filesystem::path& mav0_dir);

}  // namespace vio::firmware
