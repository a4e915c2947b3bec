#include "vio/core/estimator/non_holonomic_factor.hpp"

#include <cmath>

#include <Eigen/Geometry>

#include "vio/core/imu/so3.hpp"

namespace vio::core {

const char* non_holonomic_config_error(const NonHolonomicConfig& c) {
  if (!c.enabled) return "";
  if (!(c.sigma_mps > 0.0)) return "sigma_mps must be > 0";
  if (!c.forward_i.allFinite() || !c.up_i.allFinite() || !c.p_i_v_m.allFinite()) return "axes and lever arm must be finite";
  if (std::abs(c.forward_i.norm() - 1.0) > 1e-3 || std::abs(c.up_i.norm() - 1.0) > 1e-3) {
    return "forward and up must be unit vectors";
  }
  if (std::abs(c.forward_i.dot(c.up_i)) > 1e-3) return "forward and up must be orthogonal";
  return "";
}

void axle_velocity(const NonHolonomicConfig& c, const WindowState& x, const Eigen::Vector3d& gyro_rps, AxleVelocity& out,
                   bool want_jacobians) {
  const Eigen::Vector3d v_i = x.nav.R_w_i.transpose() * x.nav.v_w;
  const Eigen::Vector3d w = gyro_rps - x.bias.gyro_rps;
  out.v_i = v_i + w.cross(c.p_i_v_m);
  if (want_jacobians) {
    out.d_rot = hat(v_i);
    out.d_vel = x.nav.R_w_i.transpose();
    out.d_bg = hat(c.p_i_v_m);
  }
}

double linearize_non_holonomic_factor(const NonHolonomicConfig& c, const WindowState& x, const Eigen::Vector3d& gyro_rps,
                                      NonHolonomicLinearization& out, bool want_jacobians) {
  const Eigen::Vector3d left = c.up_i.cross(c.forward_i);
  Eigen::Matrix<double, 2, 3> A;
  A.row(0) = left.transpose() / c.sigma_mps;
  A.row(1) = c.up_i.transpose() / c.sigma_mps;
  AxleVelocity v;
  axle_velocity(c, x, gyro_rps, v, want_jacobians);
  out.residual = A * v.v_i;
  if (want_jacobians) {
    out.d_state.setZero();
    out.d_state.block<2, 3>(0, kRot) = A * v.d_rot;
    out.d_state.block<2, 3>(0, kVel) = A * v.d_vel;
    out.d_state.block<2, 3>(0, kBg) = A * v.d_bg;
  }
  return out.residual.squaredNorm();
}

}  // namespace vio::core
