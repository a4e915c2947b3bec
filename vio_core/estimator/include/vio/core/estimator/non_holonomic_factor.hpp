#pragma once
// The non-holonomic constraint of a wheeled robot as a soft factor on one window state: the
// velocity of the point that cannot slide sideways or leave the floor (the middle of a
// differential drive's axle, a car's rear axle) has no lateral and no vertical component in the
// vehicle frame (Dissanayake et al., "The aiding of a low-cost strapdown inertial measurement unit
// using vehicle model constraints for land vehicle applications", IEEE T-RA 2001; the same two
// pseudo-measurements as OpenVINS's and VINS-on-wheels' planar-motion priors, Wu et al., ICRA 2017).
// With the point at p_i_v (body frame) and the body rate w = gyro - bg:
//   v_p = R_w_i^T v_w + w x p_i_v                      (point velocity in the body frame)
//   r   = [left^T v_p; up^T v_p] / sigma               (left = up x forward, axes in the body frame)
// Jacobians on the window-state tangent (window_state.hpp): d v_p / d dphi = [R^T v]x (right
// perturbation), d v_p / d dv = R^T, d v_p / d dbg = [p_i_v]x (w x p = -p x w, w = g - bg).
#include <Eigen/Core>

#include "vio/core/estimator/non_holonomic_config.hpp"
#include "vio/core/estimator/window_state.hpp"

namespace vio::core {

// The velocity of the point at c.p_i_v_m in the body frame, v_p above, and its Jacobian blocks on the
// window-state tangent (the only non-zero ones): the lever-arm kinematics this factor and the
// wheel-speed factor (wheel_speed_factor.hpp) share.
struct AxleVelocity {
  Eigen::Vector3d v_i = Eigen::Vector3d::Zero();
  Eigen::Matrix3d d_rot = Eigen::Matrix3d::Zero();  // d v_p / d dphi
  Eigen::Matrix3d d_vel = Eigen::Matrix3d::Zero();  // d v_p / d dv
  Eigen::Matrix3d d_bg = Eigen::Matrix3d::Zero();   // d v_p / d dbg
};
void axle_velocity(const NonHolonomicConfig& c, const WindowState& x, const Eigen::Vector3d& gyro_rps, AxleVelocity& out,
                   bool want_jacobians = true);

struct NonHolonomicLinearization {
  Eigen::Vector2d residual = Eigen::Vector2d::Zero();  // whitened
  Eigen::Matrix<double, 2, kStateDim> d_state = Eigen::Matrix<double, 2, kStateDim>::Zero();
};

// gyro_rps: the raw gyro sample at the state's time. Returns |r|^2 (whitened).
double linearize_non_holonomic_factor(const NonHolonomicConfig& c, const WindowState& x, const Eigen::Vector3d& gyro_rps,
                                      NonHolonomicLinearization& out, bool want_jacobians = true);

}  // namespace vio::core
