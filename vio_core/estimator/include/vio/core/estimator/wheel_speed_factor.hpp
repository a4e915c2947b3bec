#pragma once
// The wheel speed as a soft factor on one window state: the forward component of the axle point's
// velocity (the point non_holonomic_factor.hpp constrains, at lever arm p_i_v from the IMU) equals the
// measured speed times the wheel calibration's scale (the wheel-odometry velocity measurement of
// VINS-on-wheels, Wu et al., "VINS on wheels", ICRA 2017, section IV, here the forward speed only and
// at the window's own state times):
//   r = (forward^T v_p - scale * speed) / sigma,   v_p = R_w_i^T v_w + (gyro - bg) x p_i_v
// Monocular VIO on a straight, steady drive sees no acceleration to fix its scale by; this is what
// fixes it. The Jacobian is forward^T d v_p / d x / sigma, d v_p / d x as in axle_velocity().
#include <Eigen/Core>

#include "vio/core/estimator/non_holonomic_config.hpp"
#include "vio/core/estimator/wheel_speed_config.hpp"
#include "vio/core/estimator/window_state.hpp"

namespace vio::core {

// Empty when valid, else what is wrong, naming the field (for the configuration's error message).
// geometry: SmootherConfig::non_holonomic, whose forward_i and p_i_v_m the factor uses.
const char* wheel_speed_config_error(const WheelSpeedConfig& c, const NonHolonomicConfig& geometry);

struct WheelSpeedLinearization {
  double residual = 0.0;  // whitened
  Eigen::Matrix<double, 1, kStateDim> d_state = Eigen::Matrix<double, 1, kStateDim>::Zero();
};

// gyro_rps: the raw gyro sample at the state's time; speed_mps: the measured (unscaled) wheel speed
// there. Returns r^2 (whitened).
double linearize_wheel_speed_factor(const WheelSpeedConfig& c, const NonHolonomicConfig& geometry, const WindowState& x,
                                    const Eigen::Vector3d& gyro_rps, double speed_mps, WheelSpeedLinearization& out,
                                    bool want_jacobians = true);

}  // namespace vio::core
