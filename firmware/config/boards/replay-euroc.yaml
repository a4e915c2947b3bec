# vio-firmware configuration for hardware-in-loop replay of a EuRoC/ASL dataset:
#   vio-firmware --config replay-euroc.yaml --replay DATASET --speed 1 --can-log can.log
# The replay drivers feed the recorded data through the same threads; without a calibration here
# the dataset's sensor.yaml files are used. The IMU noise below is the EuRoC ADIS16448's (the values
# of mav0/imu0/sensor.yaml), inline to show the form; a Kalibr file path works as well.

sensors:
  camera:
    driver: replay
    width: 752
    height: 480
    rate_hz: 20
  imu:
    driver: replay
    rate_hz: 200                 # the dataset's rate: CAN rates are divisors of it

calibration:
  # camchain: camchain-imucam.yaml   # omitted: cam0/cam1 sensor.yaml of the dataset
  imu:
    accelerometer_noise_density: 2.0e-3   # m/s^2/sqrt(Hz)
    accelerometer_random_walk: 3.0e-3     # m/s^3/sqrt(Hz)
    gyroscope_noise_density: 1.6968e-4    # rad/s/sqrt(Hz)
    gyroscope_random_walk: 1.9393e-5      # rad/s^2/sqrt(Hz)
    update_rate: 200.0                    # Hz

threads:
  # No pinning on a development machine; the priorities apply at --speed 1 or N (never at max).
  imu:       {priority: 80}
  publisher: {priority: 78}
  camera:    {priority: 70}
  estimator: {priority: 60}

can:
  interface: vcan0               # the interface name written into the --can-log lines
  pose_rate_hz: 200
  twist_rate_hz: 50
