%YAML:1.0
# Synthetic camera in the EuRoC/ASL sensor.yaml format (not a real calibration).
sensor_type: camera
comment: synthetic test camera

T_BS:
  cols: 4
  rows: 4
  data: [0.0, -1.0, 0.0, -0.02,
         1.0, 0.0, 0.0, -0.06,
         0.0, 0.0, 1.0, 0.01,
         0.0, 0.0, 0.0, 1.0]

rate_hz: 30
resolution: [640, 480]
camera_model: pinhole
intrinsics: [400.0, 401.0, 320.5, 239.5] #fu, fv, cu, cv
distortion_model: radial-tangential
distortion_coefficients: [-0.25, 0.06, 0.0002, -0.0001]
