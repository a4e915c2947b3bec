#include "vio/core/estimator/wheel_speed_factor.hpp"

#include <cmath>

#include "vio/core/estimator/non_holonomic_factor.hpp"

namespace vio::core {

const char* wheel_speed_config_error(const WheelSpeedConfig& c, const NonHolonomicConfig& geometry) {
  if (!c.enabled) return "";
  if (!(c.sigma_mps > 0.0) || !std::isfinite(c.sigma_mps)) return "sigma_mps must be finite and > 0";
  if (!(c.max_gap_s > 0.0) || !std::isfinite(c.max_gap_s)) return "max_gap_s must be finite and > 0";
  // A wheel calibration, not a sign convention: a speed measured backwards is a wiring fault.
  if (!(c.scale > 0.0) || !std::isfinite(c.scale)) return "scale must be finite and > 0";
  // The axle geometry comes from the non-holonomic configuration, validated there only when that
  // factor is enabled.
  if (!geometry.forward_i.allFinite() || std::abs(geometry.forward_i.norm() - 1.0) > 1e-3) {
    return "non_holonomic.forward_i (the wheel speed's direction) must be a finite unit vector";
  }
  if (!geometry.p_i_v_m.allFinite()) return "non_holonomic.p_i_v_m (the axle's lever arm) must be finite";
  return "";
}

double linearize_wheel_speed_factor(const WheelSpeedConfig& c, const NonHolonomicConfig& geometry, const WindowState& x,
                                    const Eigen::Vector3d& gyro_rps, double speed_mps, WheelSpeedLinearization& out,
                                    bool want_jacobians) {
  AxleVelocity v;
  axle_velocity(geometry, x, gyro_rps, v, want_jacobians);
  const double inv_sigma = 1.0 / c.sigma_mps;
  out.residual = (geometry.forward_i.dot(v.v_i) - c.scale * speed_mps) * inv_sigma;
  if (want_jacobians) {
    const Eigen::RowVector3d f = geometry.forward_i.transpose() * inv_sigma;
    out.d_state.setZero();
    out.d_state.segment<3>(kRot) = f * v.d_rot;
    out.d_state.segment<3>(kVel) = f * v.d_vel;
    out.d_state.segment<3>(kBg) = f * v.d_bg;
  }
  return out.residual * out.residual;
}

}  // namespace vio::core
