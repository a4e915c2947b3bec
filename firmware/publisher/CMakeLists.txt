# publisher: IMU-rate propagation of the newest estimator state to the CAN pose and the trajectory.
add_library(vio_firmware_publisher src/pose_publisher.cpp)
add_library(vio::firmware_publisher ALIAS vio_firmware_publisher)
target_include_directories(vio_firmware_publisher PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_firmware_publisher PUBLIC vio::firmware_pipeline vio::firmware_can vio::core_imu)
vio_target_defaults(vio_firmware_publisher)
