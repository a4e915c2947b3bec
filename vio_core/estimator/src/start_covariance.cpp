#include "vio/core/estimator/start_covariance.hpp"

namespace vio::core {

Matrix15d start_covariance(const Eigen::Matrix3d& R_w_i, const StartSigmas& s) {
  Matrix15d P = Matrix15d::Zero();
  for (int k = 0; k < 3; ++k) {
    P(kRot + k, kRot + k) = s.tilt_rad * s.tilt_rad;
    P(kVel + k, kVel + k) = s.velocity_mps * s.velocity_mps;
    P(kPos + k, kPos + k) = s.position_m * s.position_m;
    P(kBg + k, kBg + k) = s.gyro_bias_rps * s.gyro_bias_rps;
    P(kBa + k, kBa + k) = s.accel_bias_mps2 * s.accel_bias_mps2;
  }
  const Eigen::Vector3d up_i = R_w_i.transpose() * Eigen::Vector3d::UnitZ();
  P.block<3, 3>(kRot, kRot) -= (s.tilt_rad * s.tilt_rad - s.yaw_rad * s.yaw_rad) * up_i * up_i.transpose();
  return P;
}

}  // namespace vio::core
