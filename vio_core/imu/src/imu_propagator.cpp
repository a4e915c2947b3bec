#include "vio/core/imu/imu_propagator.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "midpoint_imu_step.hpp"
#include "vio/core/imu/so3.hpp"

namespace vio::core {
namespace {

double checked_square(double value, const char* field) {
  if (!(value >= 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("ImuNoise.") + field +
                                ": expected a finite value >= 0, got " + std::to_string(value));
  }
  return value * value;
}

}  // namespace

ImuPropagator::ImuPropagator(const ImuNoise& noise, const Eigen::Vector3d& g_w)
    : gyro_noise_var_(checked_square(noise.gyro_noise_density, "gyro_noise_density")),
      accel_noise_var_(checked_square(noise.accel_noise_density, "accel_noise_density")),
      gyro_walk_var_(checked_square(noise.gyro_random_walk, "gyro_random_walk")),
      accel_walk_var_(checked_square(noise.accel_random_walk, "accel_random_walk")),
      g_w_(g_w) {}

void ImuPropagator::reset(const NavState& state, const ImuBias& bias, const Matrix15d& covariance) {
  state_ = state;
  bias_ = bias;
  cov_ = covariance;
  t_reset_ns_ = state.t_ns;
  have_last_ = false;
}

ImuPropagationStatus ImuPropagator::add(const ImuMeasurement& m) {
  if (!m.gyro_rps.allFinite() || !m.accel_mps2.allFinite()) {
    return ImuPropagationStatus::kRejectedNonFinite;
  }
  if (have_last_ && m.t_ns <= last_.t_ns) {
    return ImuPropagationStatus::kRejectedTime;
  }
  const ImuMeasurement prev = have_last_ ? last_ : m;
  const bool had_prev = have_last_;
  last_ = m;
  have_last_ = true;
  if (m.t_ns <= state_.t_ns) {
    return ImuPropagationStatus::kStored;
  }
  // Measurement at the state time: interpolated if a sample precedes it, else held (see reset()).
  Eigen::Vector3d w_a = m.gyro_rps;
  Eigen::Vector3d a_a = m.accel_mps2;
  if (had_prev && prev.t_ns < state_.t_ns) {
    const double s = detail::interpolation_weight(prev.t_ns, m.t_ns, state_.t_ns);
    w_a = (1.0 - s) * prev.gyro_rps + s * m.gyro_rps;
    a_a = (1.0 - s) * prev.accel_mps2 + s * m.accel_mps2;
  } else if (had_prev) {
    w_a = prev.gyro_rps;
    a_a = prev.accel_mps2;
  }
  step(w_a - bias_.gyro_rps, m.gyro_rps - bias_.gyro_rps, a_a - bias_.accel_mps2,
       m.accel_mps2 - bias_.accel_mps2, static_cast<double>(m.t_ns - state_.t_ns) * 1e-9);
  state_.t_ns = m.t_ns;
  return ImuPropagationStatus::kPropagated;
}

void ImuPropagator::step(const Eigen::Vector3d& w_a, const Eigen::Vector3d& w_b,
                         const Eigen::Vector3d& a_a, const Eigen::Vector3d& a_b, double dt) {
  const detail::MidpointImuStep s = detail::midpoint_imu_step(state_.R_w_i, w_a, w_b, a_a, a_b, dt);
  const double half_dt2 = 0.5 * dt * dt;
  const Eigen::Vector3d a_w = s.a_mid + g_w_;

  using Matrix15x6d = Eigen::Matrix<double, 15, 6>;
  Matrix15d F = Matrix15d::Identity();
  F.block<3, 3>(kRot, kRot) = s.E_T;
  F.block<3, 3>(kVel, kRot) = s.da_dphi * dt;
  F.block<3, 3>(kPos, kRot) = s.da_dphi * half_dt2;
  F.block<3, 3>(kPos, kVel) = Eigen::Matrix3d::Identity() * dt;
  Matrix15x6d B = Matrix15x6d::Zero();  // white-noise input [n_g, n_a]
  B.block<3, 3>(kRot, 0) = s.Jr_dt;
  B.block<3, 3>(kVel, 0) = s.da_dng * dt;
  B.block<3, 3>(kPos, 0) = s.da_dng * half_dt2;
  B.block<3, 3>(kVel, 3) = s.R_avg * dt;
  B.block<3, 3>(kPos, 3) = s.R_avg * half_dt2;
  // The biases act like -n_g, -n_a.
  F.block<9, 6>(0, kBg) = -B.topRows<9>();

  Eigen::Matrix<double, 6, 1> q;
  q.head<3>().setConstant(gyro_noise_var_ / dt);
  q.tail<3>().setConstant(accel_noise_var_ / dt);
  cov_ = F * cov_ * F.transpose() + B * q.asDiagonal() * B.transpose();
  cov_.block<3, 3>(kBg, kBg).diagonal().array() += gyro_walk_var_ * dt;
  cov_.block<3, 3>(kBa, kBa).diagonal().array() += accel_walk_var_ * dt;
  cov_ = 0.5 * (cov_ + cov_.transpose()).eval();

  state_.p_w += state_.v_w * dt + a_w * half_dt2;
  state_.v_w += a_w * dt;
  // Re-projection keeps R on SO(3) over hours of dead reckoning (a few flops per sample).
  state_.R_w_i = so3_normalized(s.R_next);
}

}  // namespace vio::core
