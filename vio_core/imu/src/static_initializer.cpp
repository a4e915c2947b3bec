#include "vio/core/imu/static_initializer.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "vio/core/imu/so3.hpp"
#include "vio/core/imu/tilt.hpp"

namespace vio::core {
namespace {

void require_positive(double value, const char* field) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("StaticInitializerConfig.") + field +
                                ": expected a finite value > 0, got " + std::to_string(value));
  }
}

}  // namespace

StaticInitializer::StaticInitializer(const StaticInitializerConfig& config, const ImuNoise& noise)
    : config_(config), window_ns_(0) {
  require_positive(config.window_s, "window_s");
  require_positive(config.gyro_mean_norm_max_rps, "gyro_mean_norm_max_rps");
  require_positive(config.gyro_std_max_rps, "gyro_std_max_rps");
  require_positive(config.accel_norm_std_max_mps2, "accel_norm_std_max_mps2");
  require_positive(config.accel_norm_tolerance_mps2, "accel_norm_tolerance_mps2");
  require_positive(static_cast<double>(config.max_sample_gap_ns), "max_sample_gap_ns");
  require_positive(config.gravity_mps2, "gravity_mps2");
  require_positive(config.yaw_sigma_rad, "yaw_sigma_rad");
  require_positive(config.accel_bias_sigma_mps2, "accel_bias_sigma_mps2");
  require_positive(config.velocity_sigma_mps, "velocity_sigma_mps");
  require_positive(config.position_sigma_m, "position_sigma_m");
  if (!(noise.rate_hz > 0.0) || !std::isfinite(noise.rate_hz) || noise.rate_hz > 1e5) {
    throw std::invalid_argument("ImuNoise.rate_hz: expected a finite rate in (0, 1e5] Hz, got " +
                                std::to_string(noise.rate_hz));
  }
  if (config.window_s * noise.rate_hz > 1e6) {
    throw std::invalid_argument(
        "StaticInitializerConfig.window_s: window_s * rate_hz must be <= 1e6 samples");
  }
  window_ns_ = static_cast<int64_t>(std::llround(config.window_s * 1e9));
  // Room for the window at up to twice the nominal rate (clock jitter, bursts); beyond that the
  // oldest samples are dropped and the window never spans window_s.
  ring_.resize(static_cast<std::size_t>(std::ceil(2.0 * config.window_s * noise.rate_hz)) + 2U);
}

void StaticInitializer::reset() {
  head_ = 0;
  count_ = 0;
  have_first_ = false;
  initialized_ = false;
  result_ = StaticInitialization{};
  last_window_ = ImuWindowStats{};
}

StaticInitStatus StaticInitializer::add(const ImuMeasurement& m) {
  if (!m.gyro_rps.allFinite() || !m.accel_mps2.allFinite()) {
    return StaticInitStatus::kRejected;
  }
  if (count_ > 0 && m.t_ns <= at(count_ - 1).t_ns) {
    return StaticInitStatus::kRejected;
  }
  if (initialized_) {
    return StaticInitStatus::kInitialized;
  }
  if (!have_first_) {
    have_first_ = true;
    t_first_ns_ = m.t_ns;
  }
  if (count_ > 0 && m.t_ns - at(count_ - 1).t_ns > config_.max_sample_gap_ns) {
    count_ = 0;  // a dropout: stillness across it is unknown
    head_ = 0;
  }
  if (count_ == ring_.size()) {
    head_ = (head_ + 1) % ring_.size();
    --count_;
  }
  ring_[(head_ + count_) % ring_.size()] = m;
  ++count_;
  // Keep the shortest suffix that still spans window_s.
  while (count_ >= 2 && m.t_ns - at(1).t_ns >= window_ns_) {
    head_ = (head_ + 1) % ring_.size();
    --count_;
  }
  if (count_ < 2 || m.t_ns - at(0).t_ns < window_ns_) {
    return StaticInitStatus::kCollecting;
  }
  last_window_ = window_stats();
  if (!still(last_window_)) {
    return StaticInitStatus::kMoving;
  }
  initialize(last_window_);
  return StaticInitStatus::kInitialized;
}

ImuWindowStats StaticInitializer::window_stats() const {
  ImuWindowStats s;
  s.samples = count_;
  s.span_s = static_cast<double>(at(count_ - 1).t_ns - at(0).t_ns) * 1e-9;
  const double n = static_cast<double>(count_);
  for (std::size_t k = 0; k < count_; ++k) {
    s.gyro_mean_rps += at(k).gyro_rps;
    s.accel_mean_mps2 += at(k).accel_mps2;
    s.accel_norm_mean_mps2 += at(k).accel_mps2.norm();
  }
  s.gyro_mean_rps /= n;
  s.accel_mean_mps2 /= n;
  s.accel_norm_mean_mps2 /= n;
  double accel_norm_var = 0.0;
  for (std::size_t k = 0; k < count_; ++k) {
    const Eigen::Vector3d dw = at(k).gyro_rps - s.gyro_mean_rps;
    const Eigen::Vector3d da = at(k).accel_mps2 - s.accel_mean_mps2;
    s.gyro_cov += dw * dw.transpose();
    s.accel_cov += da * da.transpose();
    const double dn = at(k).accel_mps2.norm() - s.accel_norm_mean_mps2;
    accel_norm_var += dn * dn;
  }
  s.gyro_cov /= n;
  s.accel_cov /= n;
  s.gyro_std_rps = std::sqrt(s.gyro_cov.trace());
  s.accel_norm_std_mps2 = std::sqrt(accel_norm_var / n);
  return s;
}

bool StaticInitializer::still(const ImuWindowStats& s) const {
  return s.gyro_mean_rps.norm() <= config_.gyro_mean_norm_max_rps &&
         s.gyro_std_rps <= config_.gyro_std_max_rps &&
         s.accel_norm_std_mps2 <= config_.accel_norm_std_max_mps2 &&
         std::abs(s.accel_mean_mps2.norm() - config_.gravity_mps2) <= config_.accel_norm_tolerance_mps2;
}

void StaticInitializer::initialize(const ImuWindowStats& s) {
  StaticInitialization& r = result_;
  r.window = s;
  r.state.t_ns = at(count_ - 1).t_ns;
  r.state.R_w_i = rotation_from_up_direction(s.accel_mean_mps2);
  r.state.p_w.setZero();
  r.state.v_w.setZero();
  r.bias.gyro_rps = s.gyro_mean_rps;
  r.bias.accel_mps2.setZero();
  r.t_first_sample_ns = t_first_ns_;
  r.time_to_initialize_ns = r.state.t_ns - t_first_ns_;

  // Covariance. With R_true = R_est Exp(dphi), the rest condition g u = g u + g [u]x dphi + b_a + n
  // (n: error of the mean accel) gives dphi_perp = [u]x (b_a + n) / g; yaw (dphi along u) is free.
  const double g = config_.gravity_mps2;
  const double n = static_cast<double>(s.samples);
  const Eigen::Vector3d u = r.state.R_w_i.row(2).transpose();
  const Eigen::Matrix3d U = hat(u);
  const Eigen::Matrix3d cov_ba =
      Eigen::Matrix3d::Identity() * (config_.accel_bias_sigma_mps2 * config_.accel_bias_sigma_mps2);
  // Error of the window mean; samples are treated as independent (vibration is broadband).
  const Eigen::Matrix3d cov_accel_mean = s.accel_cov / n;
  Matrix15d& P = r.covariance;
  P.setZero();
  P.block<3, 3>(kRot, kRot) = U * (cov_ba + cov_accel_mean) * U.transpose() / (g * g) +
                              (config_.yaw_sigma_rad * config_.yaw_sigma_rad) * u * u.transpose();
  P.block<3, 3>(kRot, kBa) = U * cov_ba / g;
  P.block<3, 3>(kBa, kRot) = P.block<3, 3>(kRot, kBa).transpose();
  P.block<3, 3>(kBa, kBa) = cov_ba;
  P.block<3, 3>(kVel, kVel).diagonal().setConstant(config_.velocity_sigma_mps *
                                                   config_.velocity_sigma_mps);
  P.block<3, 3>(kPos, kPos).diagonal().setConstant(config_.position_sigma_m *
                                                   config_.position_sigma_m);
  P.block<3, 3>(kBg, kBg) = s.gyro_cov / n;
  initialized_ = true;
}

}  // namespace vio::core
