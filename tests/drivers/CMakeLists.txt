# Tests of drivers/.

# replay (EuRoC/ASL reader, writer, ReplayImu/ReplayCamera). Real data: ../shared/data beside the
# source root; tests skip when it is absent.
set(VIO_REPLAY_TEST_DEFS VIO_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")
vio_add_test(replay_euroc_csv_test LABELS unit SOURCES replay_euroc_csv_test.cpp LIBS vio::drivers_replay)
vio_add_test(replay_euroc_dataset_test LABELS unit SOURCES replay_euroc_dataset_test.cpp
  LIBS vio::drivers_replay VioOpenCV::imgcodecs)
target_compile_definitions(replay_euroc_dataset_test PRIVATE ${VIO_REPLAY_TEST_DEFS})
vio_add_test(replay_euroc_writer_test LABELS unit SOURCES replay_euroc_writer_test.cpp LIBS vio::drivers_replay)
target_compile_definitions(replay_euroc_writer_test PRIVATE ${VIO_REPLAY_TEST_DEFS})
vio_add_test(replay_driver_test LABELS unit SOURCES replay_driver_test.cpp
  LIBS vio::drivers_replay vio::rt_alloc_guard)
target_compile_definitions(replay_driver_test PRIVATE ${VIO_REPLAY_TEST_DEFS})

# fake (host-test twins of the hal/ interfaces).
vio_add_test(fake_clock_test LABELS unit SOURCES fake_clock_test.cpp LIBS vio::drivers_fake)
vio_add_test(fake_imu_test LABELS unit SOURCES fake_imu_test.cpp LIBS vio::drivers_fake)
vio_add_test(fake_camera_test LABELS unit SOURCES fake_camera_test.cpp LIBS vio::drivers_fake)
vio_add_test(fake_can_bus_test LABELS unit SOURCES fake_can_bus_test.cpp LIBS vio::drivers_fake)
vio_add_test(fake_gpio_test LABELS unit SOURCES fake_gpio_test.cpp LIBS vio::drivers_fake)
vio_add_test(fake_alloc_test LABELS unit SOURCES fake_alloc_test.cpp
  LIBS vio::drivers_fake vio::rt_alloc_guard)

# Fuzz targets of the replay parsers; seed corpora and saved findings in tests/fuzz/corpus/<name>/.
vio_add_fuzzer(replay_euroc_csv_fuzz
  SOURCES fuzz/replay_euroc_csv_fuzz.cpp
  LIBS vio::drivers_replay
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/replay_euroc_csv_fuzz)
vio_add_fuzzer(replay_sensor_yaml_fuzz
  SOURCES fuzz/replay_sensor_yaml_fuzz.cpp
  LIBS vio::drivers_replay yaml-cpp
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/replay_sensor_yaml_fuzz)

# socketcan (SocketCanBus on raw CAN sockets). Host tests need no CAN interface: the kernel is
# scripted through CanSocketOps; the tests against vcan in a qemu guest are in tests/hil/.
vio_add_test(socketcan_frame_test LABELS unit SOURCES socketcan_frame_test.cpp LIBS vio::drivers_socketcan)
vio_add_test(socketcan_bus_test LABELS unit SOURCES socketcan_bus_test.cpp LIBS vio::drivers_socketcan)
vio_add_test(socketcan_alloc_test LABELS unit SOURCES socketcan_alloc_test.cpp
  LIBS vio::drivers_socketcan vio::rt_alloc_guard)

# v4l2 (V4l2Camera on V4L2 capture devices). Host tests need no video device: the pure rules are
# tested directly and the device is scripted through V4l2DeviceOps (v4l2_fake_device.hpp); the
# tests against the vivid driver in a qemu guest are in tests/hil/.
vio_add_test(v4l2_format_test LABELS unit SOURCES v4l2_format_test.cpp LIBS vio::drivers_v4l2)
vio_add_test(v4l2_timing_test LABELS unit SOURCES v4l2_timing_test.cpp LIBS vio::drivers_v4l2)
vio_add_test(v4l2_conversion_test LABELS unit SOURCES v4l2_conversion_test.cpp LIBS vio::drivers_v4l2)
vio_add_test(v4l2_camera_test LABELS unit SOURCES v4l2_camera_test.cpp LIBS vio::drivers_v4l2)
vio_add_test(v4l2_alloc_test LABELS unit SOURCES v4l2_alloc_test.cpp
  LIBS vio::drivers_v4l2 vio::rt_alloc_guard)

# gpiod (GpiodEdges/GpiodOutput, libgpiod 1.6). The host has no GPIO chip: configuration errors
# only here; edges, outputs and libgpiod-tool interop against gpio-sim in tests/hil/.
vio_add_test(gpiod_config_test LABELS unit SOURCES gpiod_config_test.cpp LIBS vio::drivers_gpiod)

# hid_imu (HidImu over hidapi; report codec, DeviceClockModel, HidImuStream). The device is scripted
# through HidTransport; the tests against a virtual device on /dev/uhid are in tests/hil/.
vio_add_test(hid_imu_report_test LABELS unit SOURCES hid_imu_report_test.cpp LIBS vio::drivers_hid_imu)
vio_add_test(device_clock_model_test LABELS unit SOURCES device_clock_model_test.cpp LIBS vio::drivers_device_clock)
vio_add_test(hid_imu_stream_test LABELS unit SOURCES hid_imu_stream_test.cpp LIBS vio::drivers_hid_imu)
vio_add_test(hid_imu_test LABELS unit SOURCES hid_imu_test.cpp LIBS vio::drivers_hid_imu vio::rt_alloc_guard)
vio_add_fuzzer(hid_imu_report_fuzz
  SOURCES fuzz/hid_imu_report_fuzz.cpp
  LIBS vio::drivers_hid_imu
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/hid_imu_report_fuzz)

# spi_imu (Icm42688 on spidev; FIFO codec, register table, rest check). The chip is scripted behind
# SpiDevice (spi_imu_fake_chip.hpp); the tests against an emulated chip behind a fake SPI
# controller in a qemu guest are in tests/hil/.
vio_add_test(icm42688_fifo_test LABELS unit SOURCES icm42688_fifo_test.cpp LIBS vio::drivers_spi_imu)
vio_add_test(icm42688_config_test LABELS unit SOURCES icm42688_config_test.cpp LIBS vio::drivers_spi_imu)
vio_add_test(icm42688_test LABELS unit SOURCES icm42688_test.cpp
  LIBS vio::drivers_spi_imu vio::drivers_fake vio::rt_alloc_guard)
vio_add_fuzzer(icm42688_fifo_fuzz
  SOURCES fuzz/icm42688_fifo_fuzz.cpp
  LIBS vio::drivers_spi_imu vio::drivers_fake
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/icm42688_fifo_fuzz)
# ADIS16448 (burst codec, register table; the driver against adis16448_fake_chip.hpp).
vio_add_test(adis16448_burst_test LABELS unit SOURCES adis16448_burst_test.cpp LIBS vio::drivers_spi_imu)
vio_add_test(adis16448_test LABELS unit SOURCES adis16448_test.cpp
  LIBS vio::drivers_spi_imu vio::drivers_fake vio::rt_alloc_guard)
vio_add_fuzzer(adis16448_burst_fuzz
  SOURCES fuzz/adis16448_burst_fuzz.cpp
  LIBS vio::drivers_spi_imu vio::drivers_fake
  CORPUS ${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/adis16448_burst_fuzz)
