# app: the vio-firmware executable (command line, board configuration, signals, statistics, wiring:
# the sensor sources live or replayed, and the --record recorder).
add_library(vio_firmware_app STATIC cli_options.cpp run_stats.cpp board_config.cpp signal_events.cpp
  replay_calibration.cpp)
target_sources(vio_firmware_app PRIVATE replay_sources.cpp replay_can_input.cpp live_sources.cpp sensor_recorder.cpp
  recording_layout.cpp process_memory_setup.cpp)
add_library(vio::firmware_app ALIAS vio_firmware_app)
target_include_directories(vio_firmware_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vio_firmware_app PUBLIC vio::firmware_pipeline vio::firmware_publisher vio::firmware_config
  vio::firmware_health vio::firmware_can vio::firmware_estimator)
target_link_libraries(vio_firmware_app PUBLIC vio::drivers_replay
  PRIVATE VioOpenCV::core vio::drivers_v4l2 vio::drivers_hid_imu vio::drivers_spi_imu vio::drivers_socketcan
    Threads::Threads)
vio_target_defaults(vio_firmware_app)

add_executable(vio-firmware main.cpp)
target_link_libraries(vio-firmware PRIVATE vio::firmware_app vio::firmware_estimator vio::firmware_publisher
  vio::firmware_config vio::firmware_health vio::firmware_can vio::drivers_replay)
vio_target_defaults(vio-firmware)
