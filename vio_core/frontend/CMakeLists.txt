# vio_core_frontend: the visual front end (illumination normalisation, grid Shi-Tomasi detection,
# gyro-aided pyramidal KLT, 2-point RANSAC, stereo matching) producing TrackedFrame for the smoother.
# Eigen, OpenCV and the camera/IMU math only; no Linux headers.
add_library(vio_core_frontend
  src/feature_detector.cpp
  src/front_end.cpp
  src/illumination_normalizer.cpp
  src/klt_tracker.cpp
  src/pixel_prediction.cpp
  src/stereo_matcher.cpp
  src/two_point_ransac.cpp
  src/frozen_frame_detector.cpp)
add_library(vio::core_frontend ALIAS vio_core_frontend)
target_include_directories(vio_core_frontend PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_core_frontend
  PUBLIC vio::core_camera vio::core_imu Eigen3::Eigen VioOpenCV::core VioOpenCV::imgproc
  PRIVATE VioOpenCV::video VioOpenCV::features2d VioOpenCV::calib3d)
vio_target_defaults(vio_core_frontend)
