# app: the vio-firmware executable (command line, board configuration, signals, statistics, wiring).
add_library(vio_firmware_app STATIC cli_options.cpp run_stats.cpp board_config.cpp signal_events.cpp
  replay_calibration.cpp)
add_library(vio::firmware_app ALIAS vio_firmware_app)
target_include_directories(vio_firmware_app PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vio_firmware_app PUBLIC vio::firmware_pipeline vio::firmware_publisher vio::firmware_config
  vio::firmware_health)
vio_target_defaults(vio_firmware_app)

add_executable(vio-firmware main.cpp)
target_link_libraries(vio-firmware PRIVATE vio::firmware_app vio::firmware_estimator vio::firmware_publisher
  vio::firmware_config vio::firmware_health vio::drivers_replay)
vio_target_defaults(vio-firmware)
