#pragma once
// Configuration of the non-holonomic factor (non_holonomic_factor.hpp); Eigen only, so the firmware's
// configuration can hold it without the estimator's headers.
#include <Eigen/Core>

namespace vio::core {

struct NonHolonomicConfig {
  bool enabled = false;
  // The vehicle's forward and up directions in the body (IMU) frame, unit and orthogonal.
  Eigen::Vector3d forward_i = Eigen::Vector3d::UnitX();
  Eigen::Vector3d up_i = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d p_i_v_m = Eigen::Vector3d::Zero();  // the non-sliding point, from the IMU, body frame
  // How far the point's sideways and vertical speed may stray (wheel slip, suspension, a bumpy floor).
  double sigma_mps = 0.05;
};

// Empty when valid, else what is wrong (for the configuration's error message).
const char* non_holonomic_config_error(const NonHolonomicConfig& c);

}  // namespace vio::core
