#pragma once
// The measuring range (full scale) of an IMU and the test for a saturated sample. A MEMS IMU reports
// a rate or specific force beyond its full scale as the full-scale value itself (ICM-42688-P
// datasheet 3.1/3.2: +-2000 dps, +-16 g at FS_SEL 0; ADIS16448 table 1: +-1000 dps, +-18 g), so a
// component at the range's edge says "at least this much": the sample is not a measurement, and
// integrating it would put an unbounded error into the state.
#include <cmath>

#include "vio/core/imu/imu_measurement.hpp"

namespace vio::core {

struct ImuRange {
  double gyro_rps = 0.0;    // full scale per axis; 0 = unknown (never saturated)
  double accel_mps2 = 0.0;  // full scale per axis; 0 = unknown

  // A reading within this fraction of full scale counts as clipped: the last LSBs below the rail
  // are quantisation and the sensor's own scale error (ICM-42688-P: +-0.5 % sensitivity tolerance).
  static constexpr double kSaturationFraction = 0.99;

  bool saturated(const ImuMeasurement& m) const {
    for (int k = 0; k < 3; ++k) {
      if (gyro_rps > 0.0 && std::abs(m.gyro_rps[k]) >= kSaturationFraction * gyro_rps) return true;
      if (accel_mps2 > 0.0 && std::abs(m.accel_mps2[k]) >= kSaturationFraction * accel_mps2) return true;
    }
    return false;
  }
};

}  // namespace vio::core
