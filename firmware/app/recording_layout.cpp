#include "recording_layout.hpp"

#include <cstdio>
#include <string>

namespace vio::firmware {

drivers::EurocWriterLayout recording_layout(const FirmwareConfig& config, const ReplayCalibration& calibration) {
  drivers::EurocWriterLayout layout;
  const core::CameraCalibration& cam = calibration.cam0;
  drivers::EurocCameraYaml c;
  c.info.width_px = config.sensors.camera.width_px;
  c.info.height_px = config.sensors.camera.height_px;
  c.info.rate_hz = config.sensors.camera.rate_hz;
  const Eigen::Matrix4d T = cam.T_i_c.matrix();
  for (int r = 0; r < 4; ++r) {
    for (int k = 0; k < 4; ++k) c.T_B_S[static_cast<std::size_t>(r * 4 + k)] = T(r, k);
  }
  c.intrinsics = {cam.fx_px, cam.fy_px, cam.cx_px, cam.cy_px};
  switch (cam.model) {
    case core::CameraModelType::kPinhole: c.distortion_model = "none"; break;
    case core::CameraModelType::kPinholeRadtan: c.distortion_model = "radial-tangential"; break;
    case core::CameraModelType::kPinholeEquidistant: c.distortion_model = "equidistant"; break;
  }
  c.distortion_coefficients.assign(cam.distortion.begin(), cam.distortion.end());
  c.comment = "recorded by vio-firmware from " + config.sensors.camera.device + " (" +
              std::string(to_string(config.sensors.camera.driver)) + "); calibration " +
              (config.calibration.camchain_file.empty() ? std::string("inline") : config.calibration.camchain_file);
  if (cam.td_s != 0.0) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "; timeshift_cam_imu %.9g s NOT applied to the stamps", cam.td_s);
    c.comment += buf;
  }
  layout.cameras.push_back(c);

  drivers::EurocImuYaml& imu = layout.imu;
  imu.info.rate_hz = config.sensors.imu.rate_hz;
  imu.comment = "recorded by vio-firmware from " + config.sensors.imu.device + " (" +
                std::string(to_string(config.sensors.imu.driver)) + "), body frame";
  imu.gyroscope_noise_density = calibration.imu.gyro_noise_density;
  imu.gyroscope_random_walk = calibration.imu.gyro_random_walk;
  imu.accelerometer_noise_density = calibration.imu.accel_noise_density;
  imu.accelerometer_random_walk = calibration.imu.accel_random_walk;
  layout.groundtruth = false;
  return layout;
}

}  // namespace vio::firmware
