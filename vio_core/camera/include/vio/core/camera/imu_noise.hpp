#pragma once
// Continuous-time IMU noise model (white noise + bias random walk), the parameters Kalibr's imu.yaml
// and EuRoC's imu0/sensor.yaml give. Discrete sigmas follow from them with the sample period dt:
// sigma_w = density / sqrt(dt), sigma_b = random_walk * sqrt(dt) (Kalibr wiki, "IMU Noise Model").
namespace vio::core {

struct ImuNoise {
  double gyro_noise_density = 0.0;   // rad / s / sqrt(Hz)
  double gyro_random_walk = 0.0;     // rad / s^2 / sqrt(Hz)
  double accel_noise_density = 0.0;  // m / s^2 / sqrt(Hz)
  double accel_random_walk = 0.0;    // m / s^3 / sqrt(Hz)
  double rate_hz = 0.0;
};

}  // namespace vio::core
