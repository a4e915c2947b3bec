# vio_core_camera: camera projection models (pinhole, radtan, equidistant) and the calibration types
# the estimator consumes. Eigen only; no Linux headers, no file parsing (that is firmware/config).
add_library(vio_core_camera
  src/camera_calibration.cpp
  src/camera_model.cpp
  src/equidistant_distortion.cpp
  src/radtan_distortion.cpp)
add_library(vio::core_camera ALIAS vio_core_camera)
target_include_directories(vio_core_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_core_camera PUBLIC Eigen3::Eigen)
vio_target_defaults(vio_core_camera)
