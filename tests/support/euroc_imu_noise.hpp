// The IMU noise most tests use: EuRoC's ADIS16448 (mav0/imu0/sensor.yaml of every EuRoC sequence,
// euroc_micro_v101 included), at its 200 Hz.
#pragma once

#include "vio/core/camera/imu_noise.hpp"

namespace vio::test {

inline core::ImuNoise euroc_imu_noise() {
  core::ImuNoise n;
  n.gyro_noise_density = 1.6968e-04;  // rad/s/sqrt(Hz)
  n.gyro_random_walk = 1.9393e-05;    // rad/s^2/sqrt(Hz)
  n.accel_noise_density = 2.0e-3;     // m/s^2/sqrt(Hz)
  n.accel_random_walk = 3.0e-3;       // m/s^3/sqrt(Hz)
  n.rate_hz = 200.0;
  return n;
}

}  // namespace vio::test
