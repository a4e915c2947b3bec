# spi_imu: hal::Imu for SPI IMUs on spidev: the TDK InvenSense ICM-42688-P and the Analog Devices
# ADIS16448 (README.md).
# The pure stages (FIFO packet codec, time-stamp unwrap, register table, rest check) have no I/O,
# so host tests and the fuzzer drive them; the driver runs against a scripted chip behind the
# SpiDevice seam on the host (tests/drivers/spi_imu_*) and against an emulated chip behind a
# fake SPI controller in the qemu guest (tests/hil/spi_imu_hil_test.cpp).
# DeviceClockModel (device clock -> CLOCK_MONOTONIC) is drivers/device_clock, shared with hid_imu.
add_library(vio_drivers_spi_imu STATIC
  src/spi_device.cpp
  src/icm42688_fifo.cpp
  src/icm42688_config.cpp
  src/imu_rest_check.cpp
  src/icm42688.cpp
  src/adis16448_burst.cpp
  src/adis16448_config.cpp
  src/adis16448.cpp)
add_library(vio::drivers_spi_imu ALIAS vio_drivers_spi_imu)
target_include_directories(vio_drivers_spi_imu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_drivers_spi_imu PUBLIC vio::hal vio::rt vio::drivers_device_clock vio::drivers_gpiod)
vio_target_defaults(vio_drivers_spi_imu)
