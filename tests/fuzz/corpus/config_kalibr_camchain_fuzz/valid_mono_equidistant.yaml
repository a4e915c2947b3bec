# A monocular fisheye camera as kalibr_calibrate_imu_camera writes it (pinhole + equidistant), with
# matrices rounded to 8 decimals as in the Kalibr wiki examples and a non-zero camera-IMU time shift.
cam0:
  T_cam_imu:
  - [-0.00370954, -0.99981594, 0.01882378, 0.04520000]
  - [-0.00567935, -0.01880254, -0.99980709, -0.00710000]
  - [0.99997699, -0.00381573, -0.00560855, -0.01230000]
  - [0.00000000, 0.00000000, 0.00000000, 1.00000000]
  cam_overlaps: []
  camera_model: pinhole
  distortion_coeffs: [0.0034823894022493434, 0.0007150348452162257, -0.0020532361418706202, 0.00020293673591811182]
  distortion_model: equidistant
  intrinsics: [190.97847715128717, 190.9733070521226, 254.93170605935475, 256.8974428996504]
  resolution: [512, 512]
  rostopic: /cam0/image_raw
  timeshift_cam_imu: -0.0052637
