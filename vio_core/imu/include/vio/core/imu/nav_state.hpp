#pragma once
// Navigation state of the IMU/body frame i in the world frame w (z up, gravity along -z), and the
// tangent-space conventions every IMU factor of the estimator shares.
//
// Perturbation (x [+] delta), 9-vector delta = [dphi, dv, dp] (indices kRot, kVel, kPos):
//   R_w_i <- R_w_i Exp(dphi)   (right, body-frame rotation error, as Forster et al. 2017 eq. 2)
//   v_w   <- v_w + dv          (world frame)
//   p_w   <- p_w + dp          (world frame)
// Biases (15-state layouts) follow at kBg = 9, kBa = 12, both additive.
#include <cstdint>

#include <Eigen/Core>

namespace vio::core {

inline constexpr int kRot = 0;
inline constexpr int kVel = 3;
inline constexpr int kPos = 6;
inline constexpr int kBg = 9;
inline constexpr int kBa = 12;

// Standard gravity magnitude; |g| at the EuRoC site (Zurich) is 9.807, within the accelerometer
// bias budget. Configurable where it matters.
inline constexpr double kStandardGravityMps2 = 9.81;

inline Eigen::Vector3d standard_gravity_w() { return {0.0, 0.0, -kStandardGravityMps2}; }

struct NavState {
  int64_t t_ns = 0;
  Eigen::Matrix3d R_w_i = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_w = Eigen::Vector3d::Zero();  // position of i in w, m
  Eigen::Vector3d v_w = Eigen::Vector3d::Zero();  // velocity of i in w, m/s
};

using Vector9d = Eigen::Matrix<double, 9, 1>;
using Matrix9d = Eigen::Matrix<double, 9, 9>;
using Matrix96d = Eigen::Matrix<double, 9, 6>;
using Matrix15d = Eigen::Matrix<double, 15, 15>;

}  // namespace vio::core
