#pragma once
// Ideal and noisy IMU readings from the body motion.
//   gyro  = omega_i                         (body angular velocity)
//   accel = R_w_i^T (a_w - g_w),  g_w = (0, 0, -9.81) m/s^2   (specific force; at rest it reads +9.81
//                                                               along the body axis pointing up)
// Noise: the continuous-time model of Kalibr / EuRoC sensor.yaml ("IMU Noise Model", Kalibr wiki;
// IEEE Std 952-1997 Annex C), discretised at the sample period dt:
//   y_k = y_ideal + b_k + sigma_n / sqrt(dt) * n_k,     b_{k+1} = b_k + sigma_b sqrt(dt) * m_k
// with n_k, m_k ~ N(0, I). The Allan deviation of y is then sqrt(sigma_n^2 / tau + sigma_b^2 tau / 3).
#include <cstdint>

#include <Eigen/Core>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/tools/sim/gaussian_rng.hpp"
#include "vio/tools/sim/se3_spline.hpp"

namespace vio::tools {

inline constexpr double kGravityMps2 = 9.81;

struct ImuReading {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro_rps = Eigen::Vector3d::Zero();
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();
};

// Noise-free reading of the body state.
ImuReading ideal_imu_reading(const BodyState& state);

class ImuNoiseGenerator {
 public:
  // noise.rate_hz must be positive. Initial biases default to zero.
  ImuNoiseGenerator(const core::ImuNoise& noise, uint64_t seed,
                    const Eigen::Vector3d& gyro_bias0_rps = Eigen::Vector3d::Zero(),
                    const Eigen::Vector3d& accel_bias0_mps2 = Eigen::Vector3d::Zero());

  // Adds the current bias and white noise to `ideal`, then steps the biases. gyro_bias()/accel_bias()
  // read before the call are the biases contained in the returned reading (ground truth).
  ImuReading corrupt(const ImuReading& ideal);

  const Eigen::Vector3d& gyro_bias() const { return bg_; }
  const Eigen::Vector3d& accel_bias() const { return ba_; }

 private:
  Eigen::Vector3d gaussian3() { return {rng_.normal(), rng_.normal(), rng_.normal()}; }
  GaussianRng rng_;
  double gyro_white_, accel_white_, gyro_step_, accel_step_;
  Eigen::Vector3d bg_, ba_;
};

}  // namespace vio::tools
