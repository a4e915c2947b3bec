#pragma once
// The few fields of an EuRoC/ASL `sensor.yaml` that replay needs: camera resolution and rate, IMU
// rate. Full calibration (intrinsics, T_BS, noise densities) is parsed by firmware/config, not here.
// EuRoC files start with OpenCV's `%YAML:1.0` directive; it is accepted. Errors name the file and
// the field and say what was expected.
#include <array>
#include <string>
#include <string_view>
#include <vector>

namespace vio::drivers {

struct EurocCameraInfo {
  int width_px = 0;
  int height_px = 0;
  double rate_hz = 0.0;
};

struct EurocImuInfo {
  double rate_hz = 0.0;
};

// `file_name` is used in messages only. Throws EurocFormatError.
EurocCameraInfo parse_euroc_camera_yaml(std::string_view text, std::string_view file_name);
EurocImuInfo parse_euroc_imu_yaml(std::string_view text, std::string_view file_name);

// What EurocWriter puts into a camera's sensor.yaml. Calibration fields are written so that other
// tools (firmware/config, Kimera, OpenVINS) can read the recording; replay itself reads only
// resolution and rate_hz back.
struct EurocCameraYaml {
  EurocCameraInfo info;
  std::string comment = "recorded by vio-firmware";
  std::array<double, 16> T_B_S{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};  // row-major 4x4, body <- sensor
  std::string camera_model = "pinhole";
  std::array<double, 4> intrinsics{};  // fu, fv, cu, cv [px]
  std::string distortion_model = "radial-tangential";
  std::vector<double> distortion_coefficients{0.0, 0.0, 0.0, 0.0};
};

struct EurocImuYaml {
  EurocImuInfo info;
  std::string comment = "recorded by vio-firmware";
  std::array<double, 16> T_B_S{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  double gyroscope_noise_density = 0.0;      // rad / s / sqrt(Hz)
  double gyroscope_random_walk = 0.0;        // rad / s^2 / sqrt(Hz)
  double accelerometer_noise_density = 0.0;  // m / s^2 / sqrt(Hz)
  double accelerometer_random_walk = 0.0;    // m / s^3 / sqrt(Hz)
};

std::string format_euroc_camera_yaml(const EurocCameraYaml& yaml);
std::string format_euroc_imu_yaml(const EurocImuYaml& yaml);
std::string format_euroc_groundtruth_yaml();

}  // namespace vio::drivers
