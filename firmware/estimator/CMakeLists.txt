# estimator: the estimator stage of the pipeline (IMU-only start and dead reckoning; the visual-inertial smoother with its front end).
add_library(vio_firmware_estimator src/inertial_only_estimator.cpp src/visual_front_end_stage.cpp
  src/visual_inertial_estimator.cpp)
add_library(vio::firmware_estimator ALIAS vio_firmware_estimator)
target_include_directories(vio_firmware_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_firmware_estimator PUBLIC vio::firmware_pipeline vio::firmware_can vio::core_imu vio::core_estimator vio::core_frontend)
vio_target_defaults(vio_firmware_estimator)
