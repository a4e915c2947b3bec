# drivers: implementations of the hal/ interfaces, one folder per device family.
add_subdirectory(fake)
add_subdirectory(replay)
add_subdirectory(socketcan)
add_subdirectory(gpiod)
add_subdirectory(device_clock)
add_subdirectory(hid_imu)
add_subdirectory(v4l2)
add_subdirectory(spi_imu)

# vio::drivers: every driver family in one name (the fakes stay separate: tests only).
add_library(vio_drivers INTERFACE)
add_library(vio::drivers ALIAS vio_drivers)
target_link_libraries(vio_drivers INTERFACE vio::drivers_replay vio::drivers_socketcan)
target_link_libraries(vio_drivers INTERFACE vio::drivers_gpiod vio::drivers_hid_imu)
target_link_libraries(vio_drivers INTERFACE vio::drivers_v4l2)
target_link_libraries(vio_drivers INTERFACE vio::drivers_spi_imu)
