// HidImuStream: reports -> samples. Scaling, axes, counter and device-time wrap-around, gaps,
// duplicates, device restarts.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>

#include "vio/drivers/hid_imu/hid_imu_stream.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t ms = 1'000'000;

HidImuDeviceConfig scales() {
  HidImuDeviceConfig c;
  c.odr_hz = 200;
  c.gyro_scale_nrad_s = 1064225;  // +-2000 dps / 16 bit
  c.accel_scale_nm_s2 = 4788403;  // +-16 g / 16 bit
  return c;
}

HidImuRawSample raw(std::uint16_t counter, std::uint32_t t_us) {
  HidImuRawSample r;
  r.counter = counter;
  r.device_time_us = t_us;
  r.gyro = {1000, -2000, 3000};
  r.accel = {0, 0, 2048};
  r.temperature_centi_c = 2550;
  return r;
}

// Pushes and stamps one report (a batch of one).
hal::IoStatus push(HidImuStream& s, const HidImuRawSample& r, std::int64_t host_ns, hal::ImuSample& out) {
  const auto b = encode_hid_imu_sample(r);
  const hal::IoStatus st = s.push(b, host_ns, out);
  if (st == hal::IoStatus::ok && s.stamp(std::span(&out, 1)) != 1) return hal::IoStatus::bad_data;
  return st;
}

TEST(HidImuStream, ScalesRotatesAndStamps) {
  HidImuStreamConfig c;
  c.R_i_s = {0, 1, 0, -1, 0, 0, 0, 0, 1};  // x_i = y_s, y_i = -x_s: board rotated 90 deg about z
  c.fixed_latency_ns = 1 * ms;
  HidImuStream s(c);
  hal::ImuSample out;
  EXPECT_EQ(push(s, raw(0, 0), 0, out), hal::IoStatus::not_started) << "no scales yet";
  s.set_device_config(scales());
  ASSERT_EQ(push(s, raw(7, 1'000'000), 50 * ms, out), hal::IoStatus::ok);
  EXPECT_EQ(out.seq, 0U);
  EXPECT_EQ(out.t_ns, 49 * ms) << "receive time minus the fixed latency for the first sample";
  EXPECT_NEAR(out.gyro_rps[0], -2000 * 1.064225e-3, 1e-12);
  EXPECT_NEAR(out.gyro_rps[1], -1000 * 1.064225e-3, 1e-12);
  EXPECT_NEAR(out.gyro_rps[2], 3000 * 1.064225e-3, 1e-12);
  EXPECT_NEAR(out.accel_mps2[2], 2048 * 4.788403e-3, 1e-9);
  EXPECT_NEAR(out.accel_mps2[2], 9.80665, 1e-3) << "2048 LSB = 1 g at +-16 g";
  EXPECT_FLOAT_EQ(out.temperature_c, 25.5F);
  // 5 ms later on the device clock, received 0.3 ms later than the first relative to it: the
  // stamp follows the device clock, not the receive time.
  ASSERT_EQ(push(s, raw(8, 1'005'000), 55 * ms + 300'000, out), hal::IoStatus::ok);
  EXPECT_EQ(out.seq, 1U);
  EXPECT_EQ(out.t_ns, 54 * ms);
}

TEST(HidImuStream, CounterGapsAreDroppedAndWrapsAreNot) {
  HidImuStream s({});
  s.set_device_config(scales());
  hal::ImuSample out;
  std::uint32_t t = 0xFFFF'F000U;  // device time wraps after two samples
  std::uint16_t c = 65534;
  std::int64_t host = 1000 * ms;
  std::uint64_t last_seq = 0;
  std::int64_t last_t = 0;
  for (int k = 0; k < 6; ++k) {
    const std::uint16_t step = k == 3 ? 4 : 1;  // three samples lost before the fourth
    c = static_cast<std::uint16_t>(c + (k == 0 ? 0 : step));
    t += k == 0 ? 0U : 5000U * step;
    host += k == 0 ? 0 : 5 * ms * step;
    ASSERT_EQ(push(s, raw(c, t), host, out), hal::IoStatus::ok) << k;
    if (k > 0) {
      EXPECT_EQ(out.seq - last_seq, step) << k;
      EXPECT_EQ(out.t_ns - last_t, 5 * ms * step) << "device time unwrapped across 2^32 us, " << k;
    }
    last_seq = out.seq;
    last_t = out.t_ns;
  }
  EXPECT_EQ(s.stats().dropped, 3U);
  EXPECT_EQ(s.stats().samples, 6U);
  EXPECT_EQ(s.stats().device_restarts, 0U);
}

TEST(HidImuStream, DuplicatesAndForeignReportsAreRejected) {
  HidImuStream s({});
  s.set_device_config(scales());
  hal::ImuSample out;
  ASSERT_EQ(push(s, raw(1, 100), 10 * ms, out), hal::IoStatus::ok);
  EXPECT_EQ(push(s, raw(1, 100), 11 * ms, out), hal::IoStatus::bad_data);
  const auto cfg = encode_hid_imu_config(scales());
  EXPECT_EQ(s.push(cfg, 12 * ms, out), hal::IoStatus::timeout) << "another report id is ignored";
  const std::uint8_t shortr[3] = {0x01, 0x02, 0x00};
  EXPECT_EQ(s.push(shortr, 12 * ms, out), hal::IoStatus::bad_data);
  EXPECT_EQ(s.stats().rejected, 2U);
  EXPECT_EQ(s.stats().other_reports, 1U);
  EXPECT_EQ(s.stats().samples, 1U);
}

TEST(HidImuStream, DeviceRebootStartsANewBaseline) {
  HidImuStream s({});
  s.set_device_config(scales());
  hal::ImuSample out;
  std::int64_t host = 2000 * ms;
  for (std::uint16_t k = 0; k < 10; ++k) {
    ASSERT_EQ(push(s, raw(static_cast<std::uint16_t>(500 + k), 9'000'000U + 5000U * k), host, out), hal::IoStatus::ok);
    host += 5 * ms;
  }
  const std::int64_t before = out.t_ns;
  const std::uint64_t seq_before = out.seq;
  // The board rebooted: counter and clock start again from 0.
  host += 100 * ms;
  ASSERT_EQ(push(s, raw(0, 0), host, out), hal::IoStatus::ok);
  EXPECT_EQ(s.stats().device_restarts, 1U);
  EXPECT_EQ(s.stats().dropped, 0U) << "no invented gap across a restart";
  EXPECT_EQ(out.seq, seq_before + 1);
  EXPECT_GT(out.t_ns, before);
  EXPECT_EQ(out.t_ns, host);
}

TEST(HidImuStream, ABacklogIsStampedByTheDeviceClock) {
  // Five reports read at once (a stalled reader), the model still warming up: stamped one by one
  // they would all get the same receive time; stamped as a batch they keep the device spacing.
  HidImuStream s({});
  s.set_device_config(scales());
  std::array<hal::ImuSample, 5> batch{};
  for (std::uint16_t k = 0; k < 5; ++k) {
    const auto b = encode_hid_imu_sample(raw(k, 5000U * k));
    ASSERT_FALSE(s.starts_new_baseline(b, 100 * ms));
    ASSERT_EQ(s.push(b, 100 * ms, batch[k]), hal::IoStatus::ok);
  }
  ASSERT_EQ(s.stamp(batch), 5U);
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(batch[k].t_ns, 80 * ms + 5 * ms * static_cast<std::int64_t>(k));
  EXPECT_EQ(s.stats().samples, 5U);
  // A report from a rebooted device would start a new baseline: the caller stamps first.
  EXPECT_TRUE(s.starts_new_baseline(encode_hid_imu_sample(raw(0, 0)), 101 * ms));
  EXPECT_FALSE(s.starts_new_baseline(encode_hid_imu_sample(raw(5, 25000)), 101 * ms));
  // A stamp that does not increase is rejected and the batch compacted.
  std::array<hal::ImuSample, 2> two{};
  ASSERT_EQ(s.push(encode_hid_imu_sample(raw(5, 25000)), 101 * ms, two[0]), hal::IoStatus::ok);
  ASSERT_EQ(s.push(encode_hid_imu_sample(raw(6, 30000)), 101 * ms, two[1]), hal::IoStatus::ok);
  two[0].t_ns = 0;  // pretend the first maps before the last stamp
  ASSERT_EQ(s.stamp(two), 1U);
  EXPECT_EQ(two[0].seq, 6U);
  EXPECT_EQ(s.stats().rejected, 1U);
}

TEST(HidImuStream, NoTemperatureIsNaNAndClippingIsCounted) {
  HidImuStream s({});
  s.set_device_config(scales());
  hal::ImuSample out;
  HidImuRawSample r = raw(3, 50);
  r.temperature_centi_c = kHidImuNoTemperature;
  r.flags = kHidImuFlagClipped;
  ASSERT_EQ(push(s, r, 5 * ms, out), hal::IoStatus::ok);
  EXPECT_TRUE(std::isnan(out.temperature_c));
  EXPECT_EQ(s.stats().clipped, 1U);
}

TEST(HidImuStream, RefusesAReflectionOrAnUnnormalisedMatrix) {
  HidImuStreamConfig c;
  c.R_i_s = {1, 0, 0, 0, 1, 0, 0, 0, -1};
  EXPECT_THROW(HidImuStream{c}, std::invalid_argument);
  c.R_i_s = {2, 0, 0, 0, 1, 0, 0, 0, 1};
  EXPECT_THROW(HidImuStream{c}, std::invalid_argument);
  c = {};
  c.fixed_latency_ns = -1;
  EXPECT_THROW(HidImuStream{c}, std::invalid_argument);
}

}  // namespace
}  // namespace vio::drivers
