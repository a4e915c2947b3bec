#include "vio/core/estimator/imu_factor.hpp"

#include <algorithm>

#include <Eigen/Cholesky>

namespace vio::core {

double linearize_imu_factor(const ImuPreintegrator& preintegration, const ImuNoise& noise, const WindowState& x_i,
                            const WindowState& x_j, ImuFactorLinearization& out, bool want_jacobians) {
  ImuResidualJacobians J;
  out.residual.head<9>() = preintegration.residual(x_i.nav, x_j.nav, x_i.bias, want_jacobians ? &J : nullptr);
  out.residual.segment<3>(kBg) = x_j.bias.gyro_rps - x_i.bias.gyro_rps;
  out.residual.segment<3>(kBa) = x_j.bias.accel_mps2 - x_i.bias.accel_mps2;

  // Information: the 9x9 preintegration block by a Cholesky solve (it is well conditioned for any
  // interval of at least one sample), the random walk in closed form. A floor on dt keeps a
  // degenerate zero-length interval from producing infinite information.
  const double dt = std::max(preintegration.dt_s(), 1e-4);
  out.information.setZero();
  out.information.topLeftCorner<9, 9>() = preintegration.covariance().llt().solve(Matrix9d::Identity());
  const double info_bg = 1.0 / (noise.gyro_random_walk * noise.gyro_random_walk * dt);
  const double info_ba = 1.0 / (noise.accel_random_walk * noise.accel_random_walk * dt);
  for (int k = 0; k < 3; ++k) {
    out.information(kBg + k, kBg + k) = info_bg;
    out.information(kBa + k, kBa + k) = info_ba;
  }
  if (want_jacobians) {
    out.d_state_i.setZero();
    out.d_state_j.setZero();
    out.d_state_i.topLeftCorner<9, 9>() = J.d_state_i;
    out.d_state_i.block<9, 6>(0, kBg) = J.d_bias;
    out.d_state_j.topLeftCorner<9, 9>() = J.d_state_j;
    out.d_state_i.block<6, 6>(kBg, kBg) = -Eigen::Matrix<double, 6, 6>::Identity();
    out.d_state_j.block<6, 6>(kBg, kBg) = Eigen::Matrix<double, 6, 6>::Identity();
  }
  return out.residual.dot(out.information * out.residual);
}

}  // namespace vio::core
