# hid_imu: hal::Imu for USB HID IMU boards in the vio HID IMU format (README.md), over hidapi's
# hidraw backend (Debian 12: libhidapi-dev 0.13). The pure stages (report codec, HidImuStream; the
# clock model is drivers/device_clock) carry no I/O so host tests and the fuzzer drive them; the tests against a virtual
# device on /dev/uhid run in the qemu guest (tests/hil/hid_imu_hil_test.cpp).
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIO_HIDAPI_HIDRAW REQUIRED IMPORTED_TARGET hidapi-hidraw>=0.10)
add_library(vio_drivers_hid_imu STATIC
  src/hid_imu_report.cpp
  src/hid_imu_stream.cpp
  src/hid_transport.cpp
  src/hid_imu.cpp)
add_library(vio::drivers_hid_imu ALIAS vio_drivers_hid_imu)
target_include_directories(vio_drivers_hid_imu PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(vio_drivers_hid_imu PUBLIC vio::hal vio::rt vio::drivers_device_clock PRIVATE PkgConfig::VIO_HIDAPI_HIDRAW)
vio_target_defaults(vio_drivers_hid_imu)
