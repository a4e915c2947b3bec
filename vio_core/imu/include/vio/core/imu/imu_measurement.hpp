#pragma once
// One IMU sample as the estimator consumes it (firmware converts vio::hal::ImuSample into this; the
// core never sees hal). Frame i = IMU/body; SI units; t_ns on CLOCK_MONOTONIC.
#include <cstdint>

#include <Eigen/Core>

namespace vio::core {

struct ImuMeasurement {
  int64_t t_ns = 0;
  Eigen::Vector3d gyro_rps = Eigen::Vector3d::Zero();    // angular rate of i w.r.t. inertial space, in i
  Eigen::Vector3d accel_mps2 = Eigen::Vector3d::Zero();  // specific force a - g in i (+9.81 along the
                                                         // body axis pointing up when at rest)
};

}  // namespace vio::core
