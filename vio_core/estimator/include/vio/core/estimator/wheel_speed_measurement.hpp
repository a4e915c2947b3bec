#pragma once
// One wheel-odometry speed as the estimator consumes it (the firmware converts the CAN frame
// VIO_WheelSpeed into this): the vehicle's forward speed at its axle point, stamped on the IMU clock
// (CLOCK_MONOTONIC, like ImuMeasurement), in m/s, positive forward.
#include <cstdint>

namespace vio::core {

struct WheelSpeedMeasurement {
  int64_t t_ns = 0;
  double speed_mps = 0.0;
};

}  // namespace vio::core
