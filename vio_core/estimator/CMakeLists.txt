# vio_core_estimator: the fixed-lag visual-inertial smoother (window states, IMU factor,
# inverse-depth reprojection, marginalisation prior) over vio::core_imu and the front end's
# TrackedFrame. Eigen only; no OpenCV, no Linux headers.
add_library(vio_core_estimator
  src/window_state.cpp
  src/imu_factor.cpp
  src/non_holonomic_factor.cpp
  src/wheel_speed_factor.cpp
  src/wheel_speed_buffer.cpp
  src/inverse_depth_reprojection.cpp
  src/imu_sample_buffer.cpp
  src/marginalization_prior.cpp
  src/sliding_window_smoother.cpp
  src/rotation_aided_sfm.cpp
  src/visual_inertial_alignment.cpp
  src/visual_inertial_initializer.cpp
  src/start_covariance.cpp)
add_library(vio::core_estimator ALIAS vio_core_estimator)
target_include_directories(vio_core_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# TrackedFrame is a plain header of the front end (no OpenCV type in it); the include path is
# all that is needed, so the estimator does not link OpenCV.
target_include_directories(vio_core_estimator PUBLIC ${PROJECT_SOURCE_DIR}/vio_core/frontend/include)
target_link_libraries(vio_core_estimator PUBLIC Eigen3::Eigen vio::core_imu vio::core_camera)
vio_target_defaults(vio_core_estimator)
