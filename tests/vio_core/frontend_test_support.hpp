#pragma once
// Shared helpers of the front-end tests and benchmark: the EuRoC V1_01 excerpt in ../shared/data
// (VIO_SHARED_DATA_DIR), its calibration (the EuRoC VI-sensor's, as vio-sim carries it) and the gyro
// rotation between two frames.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <vector>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include "vio/core/camera/stereo_rig.hpp"
#include "vio/core/imu/so3.hpp"
#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/tools/sim/simulation_config.hpp"

namespace vio::core::test {

inline std::filesystem::path euroc_micro_dir() {
  return std::filesystem::path(VIO_SHARED_DATA_DIR) / "euroc_micro_v101";
}

inline std::optional<drivers::EurocDataset> open_euroc_micro() {
  const std::filesystem::path dir = euroc_micro_dir();
  if (!std::filesystem::exists(dir / "mav0" / "cam0" / "data.csv")) return std::nullopt;
  return drivers::EurocDataset::open(dir);
}

// EuRoC V1_01 uses the VI-sensor calibration of every EuRoC sequence (cam0/cam1 sensor.yaml).
inline StereoRig euroc_rig() { return StereoRig{tools::euroc_cam0_calibration(), tools::euroc_cam1_calibration()}; }

// R_c_now_c_prev from the gyro rows in [t_prev, t_now): R_i_prev_i_now = prod Exp(w dt) (rectangle
// rule on the sample grid, first-order), then conjugated into the camera with T_i_c.
inline Eigen::Matrix3d gyro_rotation_c_now_c_prev(const std::vector<drivers::EurocImuRow>& imu, int64_t t_prev_ns,
                                                  int64_t t_now_ns, const Eigen::Matrix3d& R_i_c) {
  Eigen::Matrix3d R_prev_now = Eigen::Matrix3d::Identity();
  for (std::size_t k = 0; k + 1 < imu.size(); ++k) {
    const int64_t a = std::max(imu[k].t_ns, t_prev_ns);
    const int64_t b = std::min(imu[k + 1].t_ns, t_now_ns);
    if (b <= a) continue;
    const Eigen::Vector3d w(imu[k].gyro_rps[0], imu[k].gyro_rps[1], imu[k].gyro_rps[2]);
    R_prev_now = R_prev_now * so3_exp(w * (static_cast<double>(b - a) * 1e-9));
  }
  return R_i_c.transpose() * R_prev_now.transpose() * R_i_c;
}

}  // namespace vio::core::test
