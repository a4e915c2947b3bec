#include "vio/firmware/inertial_only_estimator.hpp"

#include <Eigen/Geometry>

namespace vio::firmware {

InertialOnlyEstimator::InertialOnlyEstimator(const core::ImuNoise& noise, rt::LatestValue<StateSnapshot>& out,
                                             const core::StaticInitializerConfig& config)
    : initializer_(config, noise), out_(out) {}

StateSnapshot make_snapshot(const core::NavState& state, const core::ImuBias& bias, const core::Matrix15d& covariance,
                            EstimatorStatus status) {
  StateSnapshot s;
  s.t_ns = state.t_ns;
  const Eigen::Quaterniond q(state.R_w_i);
  s.q_w_i = {q.x(), q.y(), q.z(), q.w()};
  for (int k = 0; k < 3; ++k) {
    s.p_w_m[static_cast<std::size_t>(k)] = state.p_w[k];
    s.v_w_mps[static_cast<std::size_t>(k)] = state.v_w[k];
    s.gyro_bias_rps[static_cast<std::size_t>(k)] = bias.gyro_rps[k];
    s.accel_bias_mps2[static_cast<std::size_t>(k)] = bias.accel_mps2[k];
  }
  for (int r = 0; r < 15; ++r) {
    for (int c = 0; c < 15; ++c) s.covariance[static_cast<std::size_t>(r * 15 + c)] = covariance(r, c);
  }
  s.status = status;
  return s;
}

void InertialOnlyEstimator::on_imu(const hal::ImuSample& sample) noexcept {
  if (initializer_.initialized()) return;
  core::ImuMeasurement m;
  m.t_ns = sample.t_ns;
  m.gyro_rps = Eigen::Vector3d(sample.gyro_rps[0], sample.gyro_rps[1], sample.gyro_rps[2]);
  m.accel_mps2 = Eigen::Vector3d(sample.accel_mps2[0], sample.accel_mps2[1], sample.accel_mps2[2]);
  if (initializer_.add(m) == core::StaticInitStatus::kInitialized) {
    const core::StaticInitialization& r = initializer_.result();
    out_.publish(make_snapshot(r.state, r.bias, r.covariance, EstimatorStatus::inertial_only));
    init_time_ns_.store(r.time_to_initialize_ns, std::memory_order_relaxed);
  }
}

void InertialOnlyEstimator::on_frame(const hal::Frame& /*frame*/) noexcept {
  frames_.fetch_add(1, std::memory_order_relaxed);
}

double InertialOnlyEstimator::init_time_s() const noexcept {
  const std::int64_t t = init_time_ns_.load(std::memory_order_relaxed);
  return t < 0 ? -1.0 : static_cast<double>(t) * 1e-9;
}

}  // namespace vio::firmware
