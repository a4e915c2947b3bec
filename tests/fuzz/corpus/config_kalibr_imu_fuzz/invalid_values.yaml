imu0:
  accelerometer_noise_density: -1
  accelerometer_random_walk: 1e-3
  gyroscope_noise_density: .inf
  gyroscope_random_walk: x
  update_rate: 0
