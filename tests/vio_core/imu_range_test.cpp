#include "vio/core/imu/imu_range.hpp"

#include <gtest/gtest.h>

namespace vio::core {
namespace {

ImuMeasurement reading(double gyro_x_rps, double accel_z_mps2) {
  ImuMeasurement m;
  m.gyro_rps = Eigen::Vector3d(gyro_x_rps, 0.1, -0.1);
  m.accel_mps2 = Eigen::Vector3d(0.2, -0.3, accel_z_mps2);
  return m;
}

TEST(ImuRange, UnknownRangeNeverSaturates) {
  const ImuRange unknown;
  EXPECT_FALSE(unknown.saturated(reading(1e6, -1e6)));
}

TEST(ImuRange, AReadingAtTheRailOfEitherSensorOnAnyAxisIsSaturated) {
  const ImuRange r{34.9, 156.9};  // ICM-42688-P at +-2000 dps, +-16 g
  EXPECT_FALSE(r.saturated(reading(10.0, 9.81)));
  EXPECT_FALSE(r.saturated(reading(0.98 * 34.9, -0.98 * 156.9)));
  EXPECT_TRUE(r.saturated(reading(34.9, 9.81)));
  EXPECT_TRUE(r.saturated(reading(-34.9, 9.81)));
  EXPECT_TRUE(r.saturated(reading(1.0, -156.9)));
  ImuMeasurement y = reading(1.0, 9.81);
  y.gyro_rps.y() = 0.995 * 34.9;
  EXPECT_TRUE(r.saturated(y));
  // Only the gyro's range known: the accelerometer is not judged.
  EXPECT_FALSE((ImuRange{34.9, 0.0}).saturated(reading(1.0, 1e4)));
}

}  // namespace
}  // namespace vio::core
