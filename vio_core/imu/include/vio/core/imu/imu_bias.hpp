#pragma once
// Additive IMU biases: measured = true + bias + noise (Forster et al. 2017, eqs. 27-28).
#include <Eigen/Core>

namespace vio::core {

struct ImuBias {
  Eigen::Vector3d gyro_rps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
};

}  // namespace vio::core
