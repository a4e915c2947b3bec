%YAML:1.0
# Synthetic IMU in the EuRoC/ASL sensor.yaml format (not a real calibration).
sensor_type: imu
comment: synthetic test IMU
T_BS:
  cols: 4
  rows: 4
  data: [1.0, 0.0, 0.0, 0.0,
         0.0, 1.0, 0.0, 0.0,
         0.0, 0.0, 1.0, 0.0,
         0.0, 0.0, 0.0, 1.0]
rate_hz: 400
gyroscope_noise_density: 2.0e-04
gyroscope_random_walk: 2.0e-05
accelerometer_noise_density: 1.5e-3
accelerometer_random_walk: 2.5e-3
