#pragma once
// Initialisation of the IMU state from a stretch of stillness (a parked vehicle before take-off).
//
// Detection: over a sliding window of the latest `window_s` of samples (no gap > max_sample_gap_ns),
// the body is declared still when
//   * |mean gyro| <= gyro_mean_norm_max_rps  (a still gyro reads its bias; MEMS biases stay below
//     ~0.15 rad/s, EuRoC's ADIS16448 reads 0.08 rad/s),
//   * RMS of |w_k - mean w| <= gyro_std_max_rps,
//   * std of |a_k| <= accel_norm_std_max_mps2  (idling propellers shake a parked MAV: EuRoC V1_01
//     shows 0.15 - 0.3 m/s^2 before take-off, ~0.03 with the motors off),
//   * | |mean a| - g | <= accel_norm_tolerance_mps2.
// Estimate, from the window means (vibration is zero-mean):
//   * roll / pitch from the mean specific force, which at rest is R_w_i^T (-g_w) + b_a;
//   * yaw = 0 by convention (unobservable from gravity);
//   * b_g = mean gyro (true rate ~0; Earth rate, 7.3e-5 rad/s, is below the gyro noise);
//   * b_a = 0: at rest a horizontal accel bias is indistinguishable from a tilt error
//     (g [u]x dphi = -b_a_perp, u = body up direction) and the bias along u from a gravity-magnitude
//     error, so b_a only becomes observable once the body rotates; its prior sigma is kept in the
//     covariance, correlated with the tilt by exactly that relation;
//   * p_w = 0 (origin of w, a gauge choice), v_w = 0.
// Covariance over [dphi, dv, dp, dbg, dba] (nav_state.hpp layout).
//
// Storage for the window is allocated once in the constructor; add() allocates nothing.
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/imu/imu_bias.hpp"
#include "vio/core/imu/imu_measurement.hpp"
#include "vio/core/imu/nav_state.hpp"

namespace vio::core {

struct StaticInitializerConfig {
  double window_s = 1.0;                    // minimum duration of stillness
  double gyro_mean_norm_max_rps = 0.15;
  double gyro_std_max_rps = 0.1;
  double accel_norm_std_max_mps2 = 0.3;
  double accel_norm_tolerance_mps2 = 0.5;
  int64_t max_sample_gap_ns = 50'000'000;   // a longer gap restarts the window
  double gravity_mps2 = kStandardGravityMps2;
  // Priors of the output covariance (1 sigma).
  double yaw_sigma_rad = 3.14159;           // yaw unknown
  double accel_bias_sigma_mps2 = 0.1;       // unobservable at rest (see above)
  double velocity_sigma_mps = 0.02;         // "still" up to vibration
  double position_sigma_m = 1e-3;           // gauge: origin defined here
};

struct ImuWindowStats {
  std::size_t samples = 0;
  double span_s = 0.0;
  Eigen::Vector3d gyro_mean_rps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_mean_mps2 = Eigen::Vector3d::Zero();
  double gyro_std_rps = 0.0;         // RMS of |w_k - mean w|
  double accel_norm_mean_mps2 = 0.0;
  double accel_norm_std_mps2 = 0.0;
  Eigen::Matrix3d gyro_cov = Eigen::Matrix3d::Zero();   // sample covariance of w_k
  Eigen::Matrix3d accel_cov = Eigen::Matrix3d::Zero();  // sample covariance of a_k
};

struct StaticInitialization {
  NavState state;                   // at the newest sample of the still window
  ImuBias bias;
  Matrix15d covariance = Matrix15d::Zero();
  int64_t t_first_sample_ns = 0;    // first sample fed since construction / reset()
  int64_t time_to_initialize_ns = 0;  // state.t_ns - t_first_sample_ns
  ImuWindowStats window;
};

enum class StaticInitStatus {
  kCollecting,   // window shorter than window_s
  kMoving,       // window full but not still
  kInitialized,  // result() is valid (also returned for every sample after success)
  kRejected,     // non-finite sample or time not increasing; ignored
};

class StaticInitializer {
 public:
  // Throws std::invalid_argument naming the field if config or noise.rate_hz is invalid.
  StaticInitializer(const StaticInitializerConfig& config, const ImuNoise& noise);

  StaticInitStatus add(const ImuMeasurement& m);
  void reset();

  bool initialized() const { return initialized_; }
  const StaticInitialization& result() const { return result_; }
  // Statistics of the last full window evaluated (diagnostics, tuning).
  const ImuWindowStats& last_window() const { return last_window_; }
  const StaticInitializerConfig& config() const { return config_; }

 private:
  const ImuMeasurement& at(std::size_t i) const { return ring_[(head_ + i) % ring_.size()]; }
  ImuWindowStats window_stats() const;
  bool still(const ImuWindowStats& s) const;
  void initialize(const ImuWindowStats& s);

  StaticInitializerConfig config_;
  int64_t window_ns_;
  std::vector<ImuMeasurement> ring_;
  std::size_t head_ = 0;   // oldest
  std::size_t count_ = 0;
  bool have_first_ = false;
  int64_t t_first_ns_ = 0;
  bool initialized_ = false;
  StaticInitialization result_;
  ImuWindowStats last_window_;
};

}  // namespace vio::core
