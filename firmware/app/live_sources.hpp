#pragma once
// The sources of a live run (--config FILE without --replay): the drivers the configuration names,
//   sensors.camera.driver  v4l2 -> drivers/v4l2 V4l2Camera (frames converted to grey8)
//   sensors.imu.driver     hid  -> drivers/hid_imu HidImu (axis_map -> R_i_s)
//                          icm42688 -> drivers/spi_imu Icm42688 (FIFO, data-ready edges if wired)
//                          adis16448 -> drivers/spi_imu Adis16448 (burst reads, data-ready edges)
//   can.enabled            SocketCanBus on can.interface (classic, or FD with can.fd), or the
//                          --can-log file instead of the bus
// with the calibration of the configuration (required live: exit 6 without it). The drivers are
// constructed here and started by SensorPipeline::start(); start_failure_detail() then has their
// own error, naming the device.
#include "sensor_sources.hpp"

namespace vio::firmware {

// Exit codes: kExitUsage for a replay driver without --replay, kExitConfig for a driver
// configuration the driver refuses or a missing calibration, kExitDriver for a driver not in this
// build or a CAN interface that cannot be opened, kExitInput for a --can-log that cannot be created.
SourcesResult make_live_sources(const FirmwareConfig& config, const CliOptions& options);

}  // namespace vio::firmware
