// WheelSpeedBuffer: interpolation between the bracketing measurements, holes in the feed, the hold
// beyond either end (at most half the maximum gap), out-of-order and non-finite input, capacity wrap.
#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "vio/core/estimator/wheel_speed_buffer.hpp"

namespace vio::core {
namespace {

constexpr int64_t kMs = 1'000'000;

TEST(WheelSpeedBuffer, InterpolatesBetweenTheBracketingMeasurements) {
  WheelSpeedBuffer b(16, 100 * kMs);
  double v = -7.0;
  EXPECT_FALSE(b.speed_at(0, v)) << "empty";
  EXPECT_EQ(v, -7.0) << "untouched on failure";
  ASSERT_TRUE(b.push({1000 * kMs, 1.0}));
  ASSERT_TRUE(b.push({1020 * kMs, 2.0}));
  ASSERT_TRUE(b.push({1040 * kMs, 1.5}));
  ASSERT_TRUE(b.speed_at(1005 * kMs, v));
  EXPECT_DOUBLE_EQ(v, 1.25);
  ASSERT_TRUE(b.speed_at(1030 * kMs, v));
  EXPECT_DOUBLE_EQ(v, 1.75);
  ASSERT_TRUE(b.speed_at(1020 * kMs, v));
  EXPECT_DOUBLE_EQ(v, 2.0) << "exactly at a measurement";
  ASSERT_TRUE(b.speed_at(1040 * kMs, v));
  EXPECT_DOUBLE_EQ(v, 1.5) << "exactly at the newest";
}

TEST(WheelSpeedBuffer, HoldsTheEndValuesForHalfTheMaximumGapOnly) {
  WheelSpeedBuffer b(16, 100 * kMs);
  ASSERT_TRUE(b.push({1000 * kMs, 1.0}));
  ASSERT_TRUE(b.push({1020 * kMs, 2.0}));
  double v = 0.0;
  ASSERT_TRUE(b.speed_at(1070 * kMs, v)) << "50 ms after the newest = max_gap / 2";
  EXPECT_DOUBLE_EQ(v, 2.0) << "held, not extrapolated (that would be 4.5)";
  EXPECT_FALSE(b.speed_at(1071 * kMs, v));
  ASSERT_TRUE(b.speed_at(950 * kMs, v)) << "50 ms before the oldest";
  EXPECT_DOUBLE_EQ(v, 1.0);
  EXPECT_FALSE(b.speed_at(949 * kMs, v));
  // A single measurement covers +-max_gap/2 around it.
  WheelSpeedBuffer one(4, 100 * kMs);
  ASSERT_TRUE(one.push({500 * kMs, 0.3}));
  ASSERT_TRUE(one.speed_at(530 * kMs, v));
  EXPECT_DOUBLE_EQ(v, 0.3);
  EXPECT_FALSE(one.speed_at(551 * kMs, v));
}

TEST(WheelSpeedBuffer, DoesNotInterpolateAcrossAHoleInTheFeed) {
  WheelSpeedBuffer b(16, 100 * kMs);
  ASSERT_TRUE(b.push({1000 * kMs, 1.0}));
  ASSERT_TRUE(b.push({1100 * kMs, 2.0}));  // exactly max_gap: still interpolated
  ASSERT_TRUE(b.push({1250 * kMs, 3.0}));  // 150 ms: a hole
  ASSERT_TRUE(b.push({1260 * kMs, 3.0}));
  double v = 0.0;
  ASSERT_TRUE(b.speed_at(1050 * kMs, v));
  EXPECT_DOUBLE_EQ(v, 1.5);
  EXPECT_FALSE(b.speed_at(1101 * kMs, v)) << "right after the last measurement before the hole";
  EXPECT_FALSE(b.speed_at(1175 * kMs, v));
  EXPECT_FALSE(b.speed_at(1249 * kMs, v));
  ASSERT_TRUE(b.speed_at(1250 * kMs, v)) << "at the measurement that ends the hole";
  EXPECT_DOUBLE_EQ(v, 3.0);
  ASSERT_TRUE(b.speed_at(1100 * kMs, v));
  EXPECT_DOUBLE_EQ(v, 2.0);
}

TEST(WheelSpeedBuffer, RefusesOutOfOrderAndNonFiniteMeasurements) {
  WheelSpeedBuffer b(16, 100 * kMs);
  ASSERT_TRUE(b.push({1000 * kMs, 1.0}));
  EXPECT_FALSE(b.push({1000 * kMs, 1.1})) << "same time";
  EXPECT_FALSE(b.push({990 * kMs, 1.1})) << "older";
  EXPECT_FALSE(b.push({1010 * kMs, std::numeric_limits<double>::quiet_NaN()}));
  EXPECT_FALSE(b.push({1010 * kMs, std::numeric_limits<double>::infinity()}));
  EXPECT_EQ(b.size(), 1U);
  EXPECT_TRUE(b.push({1010 * kMs, -0.5})) << "reversing is a speed like any other";
  EXPECT_EQ(b.size(), 2U);
  b.clear();
  EXPECT_TRUE(b.empty());
  EXPECT_TRUE(b.push({10 * kMs, 1.0})) << "a cleared buffer takes a restarted feed";
}

TEST(WheelSpeedBuffer, OverwritesTheOldestWhenFull) {
  WheelSpeedBuffer b(5, 100 * kMs);
  EXPECT_EQ(b.capacity(), 5U);
  for (int k = 0; k < 12; ++k) ASSERT_TRUE(b.push({1000 * kMs + 20 * kMs * k, static_cast<double>(k)}));
  EXPECT_EQ(b.size(), 5U);
  EXPECT_EQ(b.oldest().t_ns, 1000 * kMs + 20 * kMs * 7);
  EXPECT_EQ(b.newest().t_ns, 1000 * kMs + 20 * kMs * 11);
  double v = 0.0;
  // Interpolation across the ring's wrap point (each k at 1000 + 20 k ms has speed k).
  for (int k = 7; k < 11; ++k) {
    ASSERT_TRUE(b.speed_at(1000 * kMs + 20 * kMs * k + 5 * kMs, v)) << k;
    EXPECT_NEAR(v, k + 0.25, 1e-12) << k;
  }
  // Measurement 3 is gone: 1060 ms lies 80 ms before the oldest (1140), beyond the 50 ms hold.
  EXPECT_FALSE(b.speed_at(1060 * kMs, v));
  ASSERT_TRUE(b.speed_at(1100 * kMs, v)) << "40 ms before the oldest: held";
  EXPECT_DOUBLE_EQ(v, 7.0);
  EXPECT_FALSE(WheelSpeedBuffer(0, 100 * kMs).capacity() == 0) << "capacity 0 is taken as 1";
}

}  // namespace
}  // namespace vio::core
