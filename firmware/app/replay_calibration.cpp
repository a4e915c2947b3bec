#include "replay_calibration.hpp"

#include "vio/firmware/euroc_sensor.hpp"

namespace vio::firmware {

ReplayCalibration resolve_replay_calibration(const FirmwareConfig& config, const std::filesystem::path& mav0_dir) {
  ReplayCalibration c;
  if (config.calibration.imu) {
    c.imu = config.calibration.imu->noise;
  } else {
    c.imu = load_euroc_imu(mav0_dir / "imu0" / "sensor.yaml").noise;
  }
  if (config.calibration.camchain && !config.calibration.camchain->cameras.empty()) {
    const auto& cams = config.calibration.camchain->cameras;  // Kalibr: T_i_c = T_cam_imu^-1
    c.cam0 = cams.front().calibration;
    if (cams.size() >= 2) c.cam1 = cams[1].calibration;
  } else {
    // EuRoC gives both sensors relative to the body frame B: T_i_c = T_B_i^-1 T_B_c.
    const EurocImu imu = load_euroc_imu(mav0_dir / "imu0" / "sensor.yaml");
    auto load = [&](const char* name) {
      EurocCamera cam = load_euroc_camera(mav0_dir / name / "sensor.yaml");
      cam.calibration.T_i_c = imu.T_B_i.inverse() * cam.T_B_c;
      return cam.calibration;
    };
    c.cam0 = load("cam0");
    if (std::filesystem::exists(mav0_dir / "cam1" / "sensor.yaml")) c.cam1 = load("cam1");
  }
  return c;
}

}  // namespace vio::firmware
