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
    c.cam0 = config.calibration.camchain->cameras.front().calibration;  // Kalibr: T_i_c = T_cam_imu^-1
  } else {
    // EuRoC gives both sensors relative to the body frame B: T_i_c = T_B_i^-1 T_B_c.
    EurocCamera cam = load_euroc_camera(mav0_dir / "cam0" / "sensor.yaml");
    const EurocImu imu = load_euroc_imu(mav0_dir / "imu0" / "sensor.yaml");
    c.cam0 = cam.calibration;
    c.cam0.T_i_c = imu.T_B_i.inverse() * cam.T_B_c;
  }
  return c;
}

}  // namespace vio::firmware
