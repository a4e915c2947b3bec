#pragma once
// IMU-rate dead reckoning of the latest estimator state: the pose that keeps coming between estimator
// updates and while vision drops out. Strapdown kinematics with the midpoint step of
// src/midpoint_imu_step.hpp in the world frame
//   R <- R Exp(w_mid dt),  v <- v + (a_mid + g) dt,  p <- p + v dt + 1/2 (a_mid + g) dt^2
// and an error-state covariance over [dphi, dv, dp, dbg, dba] (layout and perturbations of
// nav_state.hpp), grown per step by P <- F P F^T + G Q G^T with the white noises sigma^2 / dt and the
// bias random walks sigma_w^2 dt (Kalibr noise model; Sola, "Quaternion kinematics for the
// error-state Kalman filter", 2017, sec. 5.4, with our midpoint transition). Biases stay constant.
//
// Real-time: fixed-size state; reset() and add() never allocate, lock or block.
#include <cstdint>

#include <Eigen/Core>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/imu/imu_bias.hpp"
#include "vio/core/imu/imu_measurement.hpp"
#include "vio/core/imu/nav_state.hpp"

namespace vio::core {

enum class ImuPropagationStatus {
  kStored,             // sample at or before the state time: remembered for interpolation only
  kPropagated,         // state advanced to this sample's time
  kRejectedTime,       // not strictly after the previous sample; ignored
  kRejectedNonFinite,  // NaN / inf in the sample; ignored
};

class ImuPropagator {
 public:
  explicit ImuPropagator(const ImuNoise& noise, const Eigen::Vector3d& g_w = standard_gravity_w());

  // Restarts from an estimate (state.t_ns is its time). Samples the caller feeds next should begin
  // with the one at or before state.t_ns: the measurement at state.t_ns is then interpolated. If the
  // first sample is already later, it is held constant back to state.t_ns (zero-order hold).
  void reset(const NavState& state, const ImuBias& bias, const Matrix15d& covariance);

  ImuPropagationStatus add(const ImuMeasurement& m);

  const NavState& state() const { return state_; }
  const ImuBias& bias() const { return bias_; }
  const Matrix15d& covariance() const { return cov_; }
  int64_t t_ns() const { return state_.t_ns; }
  // Time since the last reset(), i.e. how long the pose has been dead-reckoned.
  int64_t propagated_ns() const { return state_.t_ns - t_reset_ns_; }

 private:
  void step(const Eigen::Vector3d& w_a, const Eigen::Vector3d& w_b, const Eigen::Vector3d& a_a,
            const Eigen::Vector3d& a_b, double dt);

  double gyro_noise_var_;
  double accel_noise_var_;
  double gyro_walk_var_;
  double accel_walk_var_;
  Eigen::Vector3d g_w_;

  NavState state_;
  ImuBias bias_;
  Matrix15d cov_ = Matrix15d::Zero();
  int64_t t_reset_ns_ = 0;
  ImuMeasurement last_;
  bool have_last_ = false;
};

}  // namespace vio::core
