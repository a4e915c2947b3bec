# health: what the non-real-time health thread tells systemd (Type=notify: READY, WATCHDOG pings
# gated on the pipeline threads' progress, STOPPING, STATUS), without libsystemd.
add_library(vio_firmware_health STATIC src/sd_notify.cpp src/systemd_watchdog.cpp)
add_library(vio::firmware_health ALIAS vio_firmware_health)
target_include_directories(vio_firmware_health PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_firmware_health PUBLIC vio::firmware_pipeline)
vio_target_defaults(vio_firmware_health)
