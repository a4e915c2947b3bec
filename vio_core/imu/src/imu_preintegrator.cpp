#include "vio/core/imu/imu_preintegrator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "midpoint_imu_step.hpp"
#include "vio/core/imu/so3.hpp"

namespace vio::core {
namespace {

bool finite(const ImuMeasurement& m) {
  return m.gyro_rps.allFinite() && m.accel_mps2.allFinite();
}

void require_noise(double value, const char* field) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("ImuNoise.") + field +
                                ": expected a finite value >= 0, got " + std::to_string(value));
  }
}

}  // namespace

ImuPreintegrator::ImuPreintegrator(const ImuNoise& noise, const Eigen::Vector3d& g_w)
    : gyro_noise_var_(noise.gyro_noise_density * noise.gyro_noise_density),
      accel_noise_var_(noise.accel_noise_density * noise.accel_noise_density),
      g_w_(g_w) {
  require_noise(noise.gyro_noise_density, "gyro_noise_density");
  require_noise(noise.accel_noise_density, "accel_noise_density");
  if (!g_w.allFinite()) {
    throw std::invalid_argument("ImuPreintegrator: g_w must be finite");
  }
}

void ImuPreintegrator::clear_deltas() {
  dR_.setIdentity();
  dv_.setZero();
  dp_.setZero();
  cov_.setZero();
  J_bias_.setZero();
  steps_ = 0;
  longest_gap_ns_ = 0;
}

bool ImuPreintegrator::reset(int64_t t_start_ns, int64_t t_end_ns, const ImuBias& bias_lin) {
  clear_deltas();
  t_start_ns_ = t_start_ns;
  t_end_ns_ = t_end_ns;
  t_covered_ns_ = t_start_ns;
  bias_lin_ = bias_lin;
  valid_ = t_end_ns > t_start_ns && bias_lin.gyro_rps.allFinite() && bias_lin.accel_mps2.allFinite();
  started_ = false;
  complete_ = false;
  // Replay the remembered samples (oldest first) so a continuous stream carries over, but only from
  // one at or before t_start; otherwise forget them, so the caller may go back in time and feed the
  // samples of an earlier interval.
  const int n = history_;
  const ImuMeasurement older = before_last_;
  const ImuMeasurement newer = last_;
  history_ = 0;
  if (n >= 1 && newer.t_ns <= t_start_ns) {
    add(newer);
  } else if (n == 2 && older.t_ns <= t_start_ns) {
    add(older);
    add(newer);
  }
  return valid_;
}

ImuFeedStatus ImuPreintegrator::add(const ImuMeasurement& m) {
  if (!finite(m)) {
    return ImuFeedStatus::kRejectedNonFinite;
  }
  if (history_ > 0 && m.t_ns <= last_.t_ns) {
    return ImuFeedStatus::kRejectedTime;
  }
  const bool have_prev = history_ > 0;
  const ImuMeasurement prev = last_;
  before_last_ = last_;
  last_ = m;
  history_ = std::min(history_ + 1, 2);

  if (!valid_) {
    return ImuFeedStatus::kStartNotCovered;
  }
  if (complete_) {
    return ImuFeedStatus::kAfterEnd;
  }
  if (m.t_ns <= t_start_ns_) {
    started_ = true;
    return ImuFeedStatus::kBeforeStart;
  }
  if (!started_) {
    return ImuFeedStatus::kStartNotCovered;
  }
  if (have_prev) {
    integrate_segment(prev, m);
  }
  if (m.t_ns >= t_end_ns_) {
    complete_ = true;
    return ImuFeedStatus::kCompleted;
  }
  return ImuFeedStatus::kIntegrated;
}

void ImuPreintegrator::integrate_segment(const ImuMeasurement& m0, const ImuMeasurement& m1) {
  const int64_t ta = std::max(m0.t_ns, t_start_ns_);
  const int64_t tb = std::min(m1.t_ns, t_end_ns_);
  if (tb <= ta) {
    return;
  }
  longest_gap_ns_ = std::max(longest_gap_ns_, m1.t_ns - m0.t_ns);
  const double sa = detail::interpolation_weight(m0.t_ns, m1.t_ns, ta);
  const double sb = detail::interpolation_weight(m0.t_ns, m1.t_ns, tb);
  const Eigen::Vector3d w_a = (1.0 - sa) * m0.gyro_rps + sa * m1.gyro_rps - bias_lin_.gyro_rps;
  const Eigen::Vector3d w_b = (1.0 - sb) * m0.gyro_rps + sb * m1.gyro_rps - bias_lin_.gyro_rps;
  const Eigen::Vector3d a_a = (1.0 - sa) * m0.accel_mps2 + sa * m1.accel_mps2 - bias_lin_.accel_mps2;
  const Eigen::Vector3d a_b = (1.0 - sb) * m0.accel_mps2 + sb * m1.accel_mps2 - bias_lin_.accel_mps2;
  step(w_a, w_b, a_a, a_b, static_cast<double>(tb - ta) * 1e-9);
  t_covered_ns_ = tb;
}

void ImuPreintegrator::step(const Eigen::Vector3d& w_a, const Eigen::Vector3d& w_b,
                            const Eigen::Vector3d& a_a, const Eigen::Vector3d& a_b, double dt) {
  const detail::MidpointImuStep s = detail::midpoint_imu_step(dR_, w_a, w_b, a_a, a_b, dt);
  const double half_dt2 = 0.5 * dt * dt;

  // Error-state transition A (9x9) and noise input B (9x6, columns [n_g, n_a]).
  Matrix9d A = Matrix9d::Identity();
  A.block<3, 3>(kRot, kRot) = s.E_T;
  A.block<3, 3>(kVel, kRot) = s.da_dphi * dt;
  A.block<3, 3>(kPos, kRot) = s.da_dphi * half_dt2;
  A.block<3, 3>(kPos, kVel) = Eigen::Matrix3d::Identity() * dt;
  Matrix96d B = Matrix96d::Zero();
  B.block<3, 3>(kRot, 0) = s.Jr_dt;
  B.block<3, 3>(kVel, 0) = s.da_dng * dt;
  B.block<3, 3>(kPos, 0) = s.da_dng * half_dt2;
  B.block<3, 3>(kVel, 3) = s.R_avg * dt;
  B.block<3, 3>(kPos, 3) = s.R_avg * half_dt2;

  // Discrete noise of the mean rate / mean specific force over the step: sigma^2 / dt (eq. 29).
  Eigen::Matrix<double, 6, 1> q;
  q.head<3>().setConstant(gyro_noise_var_ / dt);
  q.tail<3>().setConstant(accel_noise_var_ / dt);
  cov_ = A * cov_ * A.transpose() + B * q.asDiagonal() * B.transpose();
  cov_ = 0.5 * (cov_ + cov_.transpose()).eval();
  // Biases enter as -n_g, -n_a.
  J_bias_ = A * J_bias_ - B;

  dp_ += dv_ * dt + s.a_mid * half_dt2;
  dv_ += s.a_mid * dt;
  dR_ = s.R_next;
  ++steps_;
}

Eigen::Matrix3d ImuPreintegrator::delta_R(const ImuBias& bias) const {
  return dR_ * so3_exp(dR_dbg() * (bias.gyro_rps - bias_lin_.gyro_rps));
}

Eigen::Vector3d ImuPreintegrator::delta_v(const ImuBias& bias) const {
  return dv_ + dv_dbg() * (bias.gyro_rps - bias_lin_.gyro_rps) +
         dv_dba() * (bias.accel_mps2 - bias_lin_.accel_mps2);
}

Eigen::Vector3d ImuPreintegrator::delta_p(const ImuBias& bias) const {
  return dp_ + dp_dbg() * (bias.gyro_rps - bias_lin_.gyro_rps) +
         dp_dba() * (bias.accel_mps2 - bias_lin_.accel_mps2);
}

NavState ImuPreintegrator::predict(const NavState& state_i, const ImuBias& bias) const {
  const double dt = dt_s();
  NavState x;
  x.t_ns = state_i.t_ns + (t_covered_ns_ - t_start_ns_);
  x.R_w_i = so3_normalized(state_i.R_w_i * delta_R(bias));
  x.v_w = state_i.v_w + g_w_ * dt + state_i.R_w_i * delta_v(bias);
  x.p_w = state_i.p_w + state_i.v_w * dt + 0.5 * g_w_ * dt * dt + state_i.R_w_i * delta_p(bias);
  return x;
}

Vector9d ImuPreintegrator::residual(const NavState& state_i, const NavState& state_j,
                                    const ImuBias& bias, ImuResidualJacobians* jacobians) const {
  const double dt = dt_s();
  const Eigen::Vector3d dbg = bias.gyro_rps - bias_lin_.gyro_rps;
  const Eigen::Matrix3d dR_c = delta_R(bias);
  const Eigen::Matrix3d Ri_T = state_i.R_w_i.transpose();
  const Eigen::Matrix3d E = dR_c.transpose() * Ri_T * state_j.R_w_i;
  const Eigen::Vector3d dv_world = state_j.v_w - state_i.v_w - g_w_ * dt;
  const Eigen::Vector3d dp_world =
      state_j.p_w - state_i.p_w - state_i.v_w * dt - 0.5 * g_w_ * dt * dt;

  Vector9d r;
  r.segment<3>(kRot) = so3_log(E);
  r.segment<3>(kVel) = Ri_T * dv_world - delta_v(bias);
  r.segment<3>(kPos) = Ri_T * dp_world - delta_p(bias);

  if (jacobians != nullptr) {
    ImuResidualJacobians& J = *jacobians;
    J.d_state_i.setZero();
    J.d_state_j.setZero();
    J.d_bias.setZero();
    const Eigen::Matrix3d Jr_inv = so3_right_jacobian_inverse(r.segment<3>(kRot));
    // r_R: R_i <- R_i Exp(d) gives E <- E Exp(-E^T dR_c^T d) = E Exp(-R_j^T R_i d).
    J.d_state_i.block<3, 3>(kRot, kRot) = -Jr_inv * state_j.R_w_i.transpose() * state_i.R_w_i;
    J.d_state_j.block<3, 3>(kRot, kRot) = Jr_inv;
    // dR(b + d) = dR(b) Exp(Jr(J dbg) J d)  (eq. 7), which enters E transposed.
    J.d_bias.block<3, 3>(kRot, 0) =
        -Jr_inv * E.transpose() * so3_right_jacobian(dR_dbg() * dbg) * dR_dbg();
    // R_i^T y under R_i <- R_i Exp(d): Exp(-d) R_i^T y ~= R_i^T y + [R_i^T y]x d.
    J.d_state_i.block<3, 3>(kVel, kRot) = hat(Ri_T * dv_world);
    J.d_state_i.block<3, 3>(kVel, kVel) = -Ri_T;
    J.d_state_j.block<3, 3>(kVel, kVel) = Ri_T;
    J.d_bias.block<3, 3>(kVel, 0) = -dv_dbg();
    J.d_bias.block<3, 3>(kVel, 3) = -dv_dba();
    J.d_state_i.block<3, 3>(kPos, kRot) = hat(Ri_T * dp_world);
    J.d_state_i.block<3, 3>(kPos, kVel) = -Ri_T * dt;
    J.d_state_i.block<3, 3>(kPos, kPos) = -Ri_T;
    J.d_state_j.block<3, 3>(kPos, kPos) = Ri_T;
    J.d_bias.block<3, 3>(kPos, 0) = -dp_dbg();
    J.d_bias.block<3, 3>(kPos, 3) = -dp_dba();
  }
  return r;
}

}  // namespace vio::core
