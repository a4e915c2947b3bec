#pragma once
// The inertial factor between two consecutive window states i and j: the preintegrated residual of
// Forster et al. 2017 (eq. 45, ImuPreintegrator::residual) stacked with the bias random walk
//   r_b = [bg_j - bg_i, ba_j - ba_i],  Cov(r_b) = diag(sigma_bg^2, sigma_ba^2) * dt
// (Kalibr's random-walk densities; Forster eq. 48 and VINS-Mono eq. 16 treat the biases the same
// way). Whitened: the caller gets the information matrix, inverse of blockdiag(preintegration
// covariance, random-walk covariance).
#include <Eigen/Core>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/estimator/window_state.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"

namespace vio::core {

struct ImuFactorLinearization {
  Vector15d residual = Vector15d::Zero();
  Matrix15d d_state_i = Matrix15d::Zero();
  Matrix15d d_state_j = Matrix15d::Zero();
  Matrix15d information = Matrix15d::Zero();
};

// Fills the linearisation of the factor; returns the squared Mahalanobis norm r^T Omega r. jacobians
// may be skipped (cost only) with want_jacobians = false.
double linearize_imu_factor(const ImuPreintegrator& preintegration, const ImuNoise& noise, const WindowState& x_i,
                            const WindowState& x_j, ImuFactorLinearization& out, bool want_jacobians = true);

}  // namespace vio::core
