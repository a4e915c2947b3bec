# device_clock: DeviceClockModel, the device-clock -> CLOCK_MONOTONIC mapping (offset + drift from
# the lower envelope of receive delays) shared by the IMU drivers that read device timestamps
# (hid_imu, spi_imu). Pure computation: no I/O, no Linux headers.
add_library(vio_drivers_device_clock STATIC src/device_clock_model.cpp)
add_library(vio::drivers_device_clock ALIAS vio_drivers_device_clock)
target_include_directories(vio_drivers_device_clock PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
vio_target_defaults(vio_drivers_device_clock)
