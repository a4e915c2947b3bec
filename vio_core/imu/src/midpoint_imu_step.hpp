#pragma once
// One midpoint step of IMU kinematics shared by ImuPreintegrator and ImuPropagator (private header).
//
// Over a step [t_k, t_k+1] of length dt with bias-corrected endpoint measurements (w_a, a_a) at t_k and
// (w_b, a_b) at t_k+1 (VINS-Mono's midpoint integration, Qin et al. 2018, eq. 4-5 / its
// integration_base.h):
//   R_k+1 = R_k Exp(w_mid dt),                 w_mid = (w_a + w_b) / 2
//   a_mid = (R_k a_a + R_k+1 a_b) / 2          (specific force in the frame R maps into)
// Rotating each endpoint accel by its own rotation makes the velocity integral second-order; with
// Forster's Euler step (R_k for the whole step) the bias of the left Riemann sum is
// (R(t_j) - R(t_i)) a dt / 2, ~0.025 m/s after 1 rad of turn at 200 Hz, which is many sigma of the
// EuRoC accelerometer noise.
//
// Linearisation with the right perturbation R_k <- R_k Exp(dphi_k) and white noises n_g on w_mid,
// n_a on the mean accel (the Forster 2017 appendix A derivation applied to this step):
//   dphi_k+1 = E^T dphi_k + Jr(w_mid dt) dt n_g,                         E = Exp(w_mid dt)
//   d a_mid  = da_dphi dphi_k + da_dng n_g + R_avg n_a
//   da_dphi  = -1/2 R_k [a_a]x - 1/2 R_k+1 [a_b]x E^T
//   da_dng   = -1/2 R_k+1 [a_b]x Jr(w_mid dt) dt,   R_avg = (R_k + R_k+1) / 2
// The biases enter as -n_g and -n_a, so the same blocks give the bias Jacobians exactly.
#include <Eigen/Core>

#include "vio/core/imu/so3.hpp"

namespace vio::core::detail {

struct MidpointImuStep {
  Eigen::Matrix3d R_next;   // R_k+1
  Eigen::Vector3d a_mid;    // mean specific force in the frame of R
  Eigen::Matrix3d E_T;      // d dphi_k+1 / d dphi_k
  Eigen::Matrix3d Jr_dt;    // d dphi_k+1 / d n_g
  Eigen::Matrix3d da_dphi;  // d a_mid / d dphi_k
  Eigen::Matrix3d da_dng;   // d a_mid / d n_g
  Eigen::Matrix3d R_avg;    // d a_mid / d n_a
};

inline MidpointImuStep midpoint_imu_step(const Eigen::Matrix3d& R_k, const Eigen::Vector3d& w_a,
                                         const Eigen::Vector3d& w_b, const Eigen::Vector3d& a_a,
                                         const Eigen::Vector3d& a_b, double dt) {
  MidpointImuStep s;
  const Eigen::Vector3d theta = 0.5 * (w_a + w_b) * dt;
  const Eigen::Matrix3d E = so3_exp(theta);
  s.R_next = R_k * E;
  s.a_mid = 0.5 * (R_k * a_a + s.R_next * a_b);
  s.E_T = E.transpose();
  s.Jr_dt = so3_right_jacobian(theta) * dt;
  const Eigen::Matrix3d Rb_hat_ab = s.R_next * hat(a_b);
  s.da_dphi = -0.5 * (R_k * hat(a_a) + Rb_hat_ab * s.E_T);
  s.da_dng = -0.5 * Rb_hat_ab * s.Jr_dt;
  s.R_avg = 0.5 * (R_k + s.R_next);
  return s;
}

// Linear interpolation of a measurement between two samples at time t_ns (t0_ns <= t_ns <= t1_ns).
inline double interpolation_weight(int64_t t0_ns, int64_t t1_ns, int64_t t_ns) {
  return static_cast<double>(t_ns - t0_ns) / static_cast<double>(t1_ns - t0_ns);
}

}  // namespace vio::core::detail
