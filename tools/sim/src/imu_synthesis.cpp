#include "vio/tools/sim/imu_synthesis.hpp"

#include <cmath>
#include <stdexcept>

namespace vio::tools {

ImuReading ideal_imu_reading(const BodyState& state) {
  ImuReading r;
  r.t_ns = state.t_ns;
  r.gyro_rps = state.omega_i_rps;
  const Eigen::Vector3d g_w(0.0, 0.0, -kGravityMps2);
  r.accel_mps2 = state.q_w_i.conjugate() * (state.a_w_mps2 - g_w);
  return r;
}

ImuNoiseGenerator::ImuNoiseGenerator(const core::ImuNoise& noise, uint64_t seed, const Eigen::Vector3d& gyro_bias0_rps,
                                     const Eigen::Vector3d& accel_bias0_mps2)
    : rng_(seed), bg_(gyro_bias0_rps), ba_(accel_bias0_mps2) {
  if (!(noise.rate_hz > 0.0)) throw std::invalid_argument("IMU noise: rate_hz must be positive");
  if (noise.gyro_noise_density < 0.0 || noise.accel_noise_density < 0.0 || noise.gyro_random_walk < 0.0 ||
      noise.accel_random_walk < 0.0) {
    throw std::invalid_argument("IMU noise: densities and random walks must be >= 0");
  }
  const double dt = 1.0 / noise.rate_hz;
  gyro_white_ = noise.gyro_noise_density / std::sqrt(dt);
  accel_white_ = noise.accel_noise_density / std::sqrt(dt);
  gyro_step_ = noise.gyro_random_walk * std::sqrt(dt);
  accel_step_ = noise.accel_random_walk * std::sqrt(dt);
}

ImuReading ImuNoiseGenerator::corrupt(const ImuReading& ideal) {
  ImuReading r = ideal;
  // Draw order is fixed (gyro white, accel white, gyro walk, accel walk) so datasets are reproducible.
  r.gyro_rps += bg_ + gyro_white_ * gaussian3();
  r.accel_mps2 += ba_ + accel_white_ * gaussian3();
  bg_ += gyro_step_ * gaussian3();
  ba_ += accel_step_ * gaussian3();
  return r;
}

}  // namespace vio::tools
