#pragma once
// The prior covariance of a window's first state when the estimator starts (or restarts) anywhere
// but from rest: position and yaw are the gauge (the output frame's origin and heading, kept
// continuous), so they are tight; tilt, velocity and the biases are as uncertain as the start knows
// them. Yaw is the body-frame rotation error along the world's vertical u_i = R_w_i^T e_z, so the
// tilt block is s_tilt^2 (I - u u^T) + s_yaw^2 u u^T.
#include <Eigen/Core>

#include "vio/core/estimator/window_state.hpp"

namespace vio::core {

struct StartSigmas {
  double tilt_rad = 0.05;
  double velocity_mps = 0.5;
  double gyro_bias_rps = 0.01;
  double accel_bias_mps2 = 0.2;
  double position_m = 1e-3;  // the gauge
  double yaw_rad = 1e-3;     // the gauge
};

Matrix15d start_covariance(const Eigen::Matrix3d& R_w_i, const StartSigmas& s);

}  // namespace vio::core
