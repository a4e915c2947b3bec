#pragma once
// StateSnapshot: what the estimator thread hands the publisher through rt::LatestValue (a seqlock,
// so the payload must be trivially copyable: plain arrays, no Eigen types).
#include <array>
#include <cstdint>

namespace vio::firmware {

enum class EstimatorStatus : std::uint8_t { initialising = 0, tracking = 1, inertial_only = 2, lost = 3 };

struct StateSnapshot {
  std::int64_t t_ns = 0;                            // time of the state (sensor time)
  std::array<double, 4> q_w_i{0.0, 0.0, 0.0, 1.0};  // x y z w, body to world
  std::array<double, 3> p_w_m{};
  std::array<double, 3> v_w_mps{};
  std::array<double, 3> gyro_bias_rps{};
  std::array<double, 3> accel_bias_mps2{};
  // Error-state covariance over [dphi dv dp dbg dba] (vio::core::NavState layout), row-major.
  std::array<double, 15 * 15> covariance{};
  EstimatorStatus status = EstimatorStatus::initialising;
  std::uint8_t reset_counter = 0;
  std::uint32_t tracked_features = 0;
  std::uint32_t inliers = 0;
};

}  // namespace vio::firmware
