# estimator: the estimator stage of the pipeline (today: IMU-only start, until the smoother lands).
add_library(vio_firmware_estimator src/inertial_only_estimator.cpp)
add_library(vio::firmware_estimator ALIAS vio_firmware_estimator)
target_include_directories(vio_firmware_estimator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_firmware_estimator PUBLIC vio::firmware_pipeline vio::core_imu)
vio_target_defaults(vio_firmware_estimator)
