# Hardware-in-loop tests: real kernel drivers (vcan first) in a qemu guest booting Debian's own
# kernel (run-guest.sh; docs/hil.md). Label `hil` only: `ctest -L hil`. They skip (exit 77) where
# qemu, the kernel image or busybox is missing.

# Runs inside the guest, not on the host: a plain executable, not a vio_add_test().
add_executable(socketcan_hil_test socketcan_hil_test.cpp)
vio_target_defaults(socketcan_hil_test)
target_link_libraries(socketcan_hil_test PRIVATE
  vio::drivers_socketcan vio::firmware_can vio::rt_alloc_guard GTest::gtest GTest::gtest_main)

set(VIO_HIL_TIMEOUT_S 600 CACHE STRING "Whole qemu guest run of one HIL test, boot included")
add_test(NAME hil.socketcan
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run-guest.sh
    --work ${CMAKE_CURRENT_BINARY_DIR}/socketcan-guest
    --timeout ${VIO_HIL_TIMEOUT_S}
    socketcan=$<TARGET_FILE:socketcan_hil_test>)
set_tests_properties(hil.socketcan PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 660 RUN_SERIAL TRUE)

# GPIO: GpiodEdges/GpiodOutput against gpio-sim, which Debian's kernel lacks: build-gpio-sim.sh
# builds gpio-sim.ko from linux-source-6.1 against linux-headers (cached in the build tree; exit
# 77, skipped, when either is missing), then the guest insmods it and runs the test with the
# libgpiod 1.6 tools beside it.
add_executable(gpiod_hil_test gpiod_hil_test.cpp)
vio_target_defaults(gpiod_hil_test)
target_link_libraries(gpiod_hil_test PRIVATE vio::drivers_gpiod GTest::gtest GTest::gtest_main)
add_test(NAME hil.gpiod
  COMMAND bash -c "bash \"$0\"/build-gpio-sim.sh \"$1\" && exec bash \"$0\"/run-guest.sh --work \"$2\" --timeout \"$3\" --module configfs --ko \"$1\"/gpio-sim.ko --tool gpioinfo --tool gpioget --tool gpioset --tool gpiomon gpiod=\"$4\""
    ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/gpio-sim ${CMAKE_CURRENT_BINARY_DIR}/gpiod-guest
    ${VIO_HIL_TIMEOUT_S} $<TARGET_FILE:gpiod_hil_test>)
set_tests_properties(hil.gpiod PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 720 RUN_SERIAL TRUE)

# USB HID IMU: HidImu through hidapi/hidraw against a virtual IMU the test creates on /dev/uhid.
add_executable(hid_imu_hil_test hid_imu_hil_test.cpp)
vio_target_defaults(hid_imu_hil_test)
target_link_libraries(hid_imu_hil_test PRIVATE
  vio::drivers_hid_imu vio::rt_alloc_guard GTest::gtest GTest::gtest_main Threads::Threads)
add_test(NAME hil.hid_imu
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run-guest.sh
    --work ${CMAKE_CURRENT_BINARY_DIR}/hid-imu-guest
    --timeout ${VIO_HIL_TIMEOUT_S}
    --module uhid --module hid-generic
    hid_imu=$<TARGET_FILE:hid_imu_hil_test>)
set_tests_properties(hil.hid_imu PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 660 RUN_SERIAL TRUE)

# V4L2: V4l2Camera against vivid (capture node /dev/video0, output node /dev/video1 for injecting
# frames through its output->capture loopback), with v4l2-ctl in the guest for interop.
add_executable(v4l2_hil_test v4l2_hil_test.cpp)
vio_target_defaults(v4l2_hil_test)
target_link_libraries(v4l2_hil_test PRIVATE vio::drivers_v4l2 vio::rt_alloc_guard GTest::gtest GTest::gtest_main)
add_test(NAME hil.v4l2
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run-guest.sh
    --work ${CMAKE_CURRENT_BINARY_DIR}/v4l2-guest
    --timeout ${VIO_HIL_TIMEOUT_S}
    --module "vivid node_types=0x101 n_devs=1"
    --tool v4l2-ctl
    v4l2=$<TARGET_FILE:v4l2_hil_test>)
set_tests_properties(hil.v4l2 PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 660 RUN_SERIAL TRUE)

# SPI IMU: Icm42688 over the kernel's spidev against the project's emulated ICM-42688-P
# (kmod/spi-icm42688-sim.c, a virtual SPI controller; Debian's kernel has none), built out of tree
# by build-spi-icm42688-sim.sh against linux-headers (cached in the build tree; exit 77, skipped,
# when the headers are missing), insmodded in the guest with --ko. Poll mode, and data ready on the
# chip's INT1, a line of the module's GPIO chip "icm42688-sim" raised by its sample timer.
add_executable(spi_imu_hil_test spi_imu_hil_test.cpp)
vio_target_defaults(spi_imu_hil_test)
target_link_libraries(spi_imu_hil_test PRIVATE vio::drivers_spi_imu vio::rt_alloc_guard GTest::gtest GTest::gtest_main)
add_test(NAME hil.spi_imu
  COMMAND bash -c "bash \"$0\"/build-spi-icm42688-sim.sh \"$1\" && exec bash \"$0\"/run-guest.sh --work \"$2\" --timeout \"$3\" --ko \"$1\"/spi-icm42688-sim.ko spi_imu=\"$4\""
    ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/spi-icm42688-sim ${CMAKE_CURRENT_BINARY_DIR}/spi-imu-guest
    ${VIO_HIL_TIMEOUT_S} $<TARGET_FILE:spi_imu_hil_test>)
set_tests_properties(hil.spi_imu PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 720 RUN_SERIAL TRUE)

# ADIS16448: Adis16448 over spidev against the project's emulated ADIS16448
# (kmod/spi-adis16448-sim.c: a virtual SPI controller, and the chip's DIO1/DIO2 as a GPIO chip whose
# interrupt the chip's sample timer raises), built by build-spi-adis16448-sim.sh like the ICM one.
# Data ready on DIO1 through the real gpiolib character device (GpiodEdges), and a polling case.
add_executable(adis16448_hil_test adis16448_hil_test.cpp)
vio_target_defaults(adis16448_hil_test)
target_link_libraries(adis16448_hil_test PRIVATE vio::drivers_spi_imu vio::rt_alloc_guard GTest::gtest GTest::gtest_main)
add_test(NAME hil.adis16448
  COMMAND bash -c "bash \"$0\"/build-spi-adis16448-sim.sh \"$1\" && exec bash \"$0\"/run-guest.sh --work \"$2\" --timeout \"$3\" --ko \"$1\"/spi-adis16448-sim.ko adis16448=\"$4\""
    ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/spi-adis16448-sim ${CMAKE_CURRENT_BINARY_DIR}/adis16448-guest
    ${VIO_HIL_TIMEOUT_S} $<TARGET_FILE:adis16448_hil_test>)
set_tests_properties(hil.adis16448 PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 720 RUN_SERIAL TRUE)

# vio-firmware live on real kernel drivers only: vivid (camera), a virtual USB HID IMU on /dev/uhid
# (virtual_hid_imu.hpp, shared with hid_imu_hil_test), pose out on vcan0 seen by candump; then a
# --record run whose recording replays (firmware_live_hil_test.cpp). The firmware binary goes into
# the guest as a --tool (with its libraries).
add_executable(firmware_live_hil_test firmware_live_hil_test.cpp)
vio_target_defaults(firmware_live_hil_test)
target_link_libraries(firmware_live_hil_test PRIVATE
  vio::drivers_hid_imu vio::drivers_replay GTest::gtest GTest::gtest_main Threads::Threads)
target_include_directories(firmware_live_hil_test PRIVATE ${PROJECT_SOURCE_DIR}/firmware/can/include)  # vio_can.h: decode VIO_State from candump
add_dependencies(firmware_live_hil_test vio-firmware)
add_test(NAME hil.firmware_live
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run-guest.sh
    --work ${CMAKE_CURRENT_BINARY_DIR}/firmware-live-guest
    --timeout ${VIO_HIL_TIMEOUT_S}
    --module "vivid node_types=0x101 n_devs=1"
    --module uhid --module hid-generic
    --tool $<TARGET_FILE:vio-firmware>
    firmware_live=$<TARGET_FILE:firmware_live_hil_test>)
set_tests_properties(hil.firmware_live PROPERTIES
  LABELS hil SKIP_RETURN_CODE 77 TIMEOUT 660 RUN_SERIAL TRUE)
