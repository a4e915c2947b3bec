// The HID IMU report codec and its HID report descriptor: the descriptor must declare exactly the
// byte layout the decoder reads (a board built from it sends what the driver expects).
#include <gtest/gtest.h>

#include <cstdint>
#include <map>
#include <vector>

#include "vio/drivers/hid_imu/hid_imu_descriptor.hpp"
#include "vio/drivers/hid_imu/hid_imu_report.hpp"

namespace vio::drivers {
namespace {

TEST(HidImuReport, SampleRoundTripsLittleEndian) {
  HidImuRawSample s;
  s.counter = 0xBEEF;
  s.device_time_us = 0xFEDCBA98U;
  s.gyro = {-32768, 1, 32767};
  s.accel = {-2, 0, 2048};
  s.temperature_centi_c = -1234;
  s.flags = kHidImuFlagClipped;
  const auto b = encode_hid_imu_sample(s);
  EXPECT_EQ(b[0], 0x01);
  EXPECT_EQ(b[1], 0xEF);  // counter low byte first
  EXPECT_EQ(b[2], 0xBE);
  EXPECT_EQ(b[3], 0x98);
  EXPECT_EQ(b[6], 0xFE);
  EXPECT_EQ(b[7], 0x00);  // gyro x = -32768 = 0x8000
  EXPECT_EQ(b[8], 0x80);
  HidImuRawSample d;
  ASSERT_EQ(decode_hid_imu_sample(b, d), HidImuDecode::ok);
  EXPECT_EQ(d.counter, s.counter);
  EXPECT_EQ(d.device_time_us, s.device_time_us);
  EXPECT_EQ(d.gyro, s.gyro);
  EXPECT_EQ(d.accel, s.accel);
  EXPECT_EQ(d.temperature_centi_c, s.temperature_centi_c);
  EXPECT_EQ(d.flags, s.flags);
}

TEST(HidImuReport, SampleRejectsShortAndForeignReports) {
  const auto b = encode_hid_imu_sample({});
  HidImuRawSample d;
  EXPECT_EQ(decode_hid_imu_sample(std::span(b.data(), b.size() - 1), d), HidImuDecode::too_short);
  EXPECT_EQ(decode_hid_imu_sample({}, d), HidImuDecode::too_short);
  auto other = b;
  other[0] = 0x02;
  EXPECT_EQ(decode_hid_imu_sample(other, d), HidImuDecode::wrong_report_id);
  std::vector<std::uint8_t> longer(b.begin(), b.end());
  longer.push_back(0xAA);  // a later version's extra field
  EXPECT_EQ(decode_hid_imu_sample(longer, d), HidImuDecode::ok);
}

TEST(HidImuReport, ConfigRoundTripAndValidation) {
  HidImuDeviceConfig c;
  c.odr_hz = 1000;
  c.gyro_scale_nrad_s = 1064225;
  c.accel_scale_nm_s2 = 4788403;
  auto b = encode_hid_imu_config(c);
  HidImuDeviceConfig d;
  ASSERT_EQ(decode_hid_imu_config(b, d), HidImuDecode::ok);
  EXPECT_EQ(d.odr_hz, 1000);
  EXPECT_EQ(d.gyro_scale_nrad_s, 1064225U);
  EXPECT_EQ(d.accel_scale_nm_s2, 4788403U);
  auto bad = b;
  bad[1] = 2;
  EXPECT_EQ(decode_hid_imu_config(bad, d), HidImuDecode::bad_version);
  bad = b;
  bad[5] = bad[6] = bad[7] = bad[8] = 0;
  EXPECT_EQ(decode_hid_imu_config(bad, d), HidImuDecode::bad_value);
  EXPECT_EQ(d.gyro_scale_nrad_s, 1064225U) << "out untouched on failure";
  EXPECT_EQ(decode_hid_imu_config(std::span(b.data(), 12), d), HidImuDecode::too_short);
}

// A minimal HID 1.11 item walker: bits per (main item kind, report id), and the logical range in
// force for each main item.
struct Field {
  int main = 0;  // 0x81 input, 0xB1 feature
  int report_id = 0;
  int size = 0, count = 0;
  std::int64_t lmin = 0, lmax = 0;
};

std::vector<Field> walk(const std::uint8_t* d, std::size_t n) {
  std::vector<Field> out;
  int report_id = 0, size = 0, count = 0;
  std::int64_t lmin = 0, lmax = 0;
  std::size_t i = 0;
  while (i < n) {
    const std::uint8_t prefix = d[i];
    const std::size_t len = (prefix & 3U) == 3U ? 4U : (prefix & 3U);
    EXPECT_LE(i + 1 + len, n) << "item at " << i << " runs past the end";
    std::uint32_t u = 0;
    for (std::size_t k = 0; k < len; ++k) u |= static_cast<std::uint32_t>(d[i + 1 + k]) << (8U * k);
    std::int64_t sv = u;
    if (len == 1) sv = static_cast<std::int8_t>(u);
    if (len == 2) sv = static_cast<std::int16_t>(u);
    if (len == 4) sv = static_cast<std::int32_t>(u);
    switch (prefix & 0xFCU) {
      case 0x84: report_id = static_cast<int>(u); break;
      case 0x74: size = static_cast<int>(u); break;
      case 0x94: count = static_cast<int>(u); break;
      case 0x14: lmin = sv; break;
      case 0x24: lmax = sv; break;
      case 0x80: case 0xB0: out.push_back({prefix & 0xFC, report_id, size, count, lmin, lmax}); break;
      default: break;
    }
    i += 1 + len;
  }
  return out;
}

TEST(HidImuDescriptor, DeclaresTheDecodersLayout) {
  const auto fields = walk(kHidImuReportDescriptor.data(), kHidImuReportDescriptor.size());
  std::map<std::pair<int, int>, int> bits;
  for (const auto& f : fields) bits[{f.main, f.report_id}] += f.size * f.count;
  EXPECT_EQ(bits.size(), 2U) << "one input and one feature report";
  EXPECT_EQ((bits[{0x80, 1}]), 8 * static_cast<int>(kHidImuSampleReportSize - 1));
  EXPECT_EQ((bits[{0xB0, 2}]), 8 * static_cast<int>(kHidImuConfigReportSize - 1));
  // Field by field: counter u16, time 32 bit, 6 signed 16-bit axes, signed temperature, u8 flags.
  ASSERT_GE(fields.size(), 5U);
  EXPECT_EQ(fields[0].size, 16);
  EXPECT_EQ(fields[0].lmax, 65535);
  EXPECT_EQ(fields[1].size, 32);
  EXPECT_EQ(fields[2].size * fields[2].count, 96);
  EXPECT_EQ(fields[2].lmin, -32768);
  EXPECT_EQ(fields[2].lmax, 32767);
  EXPECT_EQ(fields[3].lmin, -32768) << "temperature is signed";
  EXPECT_EQ(fields[4].size, 8);
  EXPECT_EQ(fields[4].lmin, 0);
  EXPECT_EQ(kHidImuReportDescriptor.front(), 0x06);
  EXPECT_EQ(kHidImuReportDescriptor.back(), 0xC0) << "ends the collection";
}

}  // namespace
}  // namespace vio::drivers
