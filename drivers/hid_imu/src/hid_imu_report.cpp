#include "vio/drivers/hid_imu/hid_imu_report.hpp"

namespace vio::drivers {
namespace {

std::uint16_t u16_at(std::span<const std::uint8_t> b, std::size_t o) noexcept {
  return static_cast<std::uint16_t>(b[o] | (b[o + 1] << 8U));
}
std::int16_t i16_at(std::span<const std::uint8_t> b, std::size_t o) noexcept {
  return static_cast<std::int16_t>(u16_at(b, o));
}
std::uint32_t u32_at(std::span<const std::uint8_t> b, std::size_t o) noexcept {
  return static_cast<std::uint32_t>(b[o]) | (static_cast<std::uint32_t>(b[o + 1]) << 8U) |
         (static_cast<std::uint32_t>(b[o + 2]) << 16U) | (static_cast<std::uint32_t>(b[o + 3]) << 24U);
}
void put16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v & 0xFFU);
  p[1] = static_cast<std::uint8_t>(v >> 8U);
}
void put32(std::uint8_t* p, std::uint32_t v) noexcept {
  for (unsigned k = 0; k < 4; ++k) {
    p[k] = static_cast<std::uint8_t>((v >> (8U * k)) & 0xFFU);
  }
}

}  // namespace

const char* to_string(HidImuDecode d) noexcept {
  switch (d) {
    case HidImuDecode::ok: return "ok";
    case HidImuDecode::too_short: return "report too short";
    case HidImuDecode::wrong_report_id: return "wrong report id";
    case HidImuDecode::bad_version: return "unsupported format version";
    case HidImuDecode::bad_value: return "zero rate or scale";
  }
  return "unknown";
}

HidImuDecode decode_hid_imu_sample(std::span<const std::uint8_t> b, HidImuRawSample& out) noexcept {
  if (b.size() < kHidImuSampleReportSize) {
    return b.empty() || b[0] == kHidImuSampleReportId ? HidImuDecode::too_short : HidImuDecode::wrong_report_id;
  }
  if (b[0] != kHidImuSampleReportId) {
    return HidImuDecode::wrong_report_id;
  }
  out.counter = u16_at(b, 1);
  out.device_time_us = u32_at(b, 3);
  for (std::size_t a = 0; a < 3; ++a) {
    out.gyro[a] = i16_at(b, 7 + 2 * a);
    out.accel[a] = i16_at(b, 13 + 2 * a);
  }
  out.temperature_centi_c = i16_at(b, 19);
  out.flags = b[21];
  return HidImuDecode::ok;
}

HidImuDecode decode_hid_imu_config(std::span<const std::uint8_t> b, HidImuDeviceConfig& out) noexcept {
  if (b.size() < kHidImuConfigReportSize) {
    return b.empty() || b[0] == kHidImuConfigReportId ? HidImuDecode::too_short : HidImuDecode::wrong_report_id;
  }
  if (b[0] != kHidImuConfigReportId) {
    return HidImuDecode::wrong_report_id;
  }
  if (b[1] != kHidImuFormatVersion) {
    return HidImuDecode::bad_version;
  }
  HidImuDeviceConfig c;
  c.version = b[1];
  c.odr_hz = u16_at(b, 3);
  c.gyro_scale_nrad_s = u32_at(b, 5);
  c.accel_scale_nm_s2 = u32_at(b, 9);
  if (c.odr_hz == 0 || c.gyro_scale_nrad_s == 0 || c.accel_scale_nm_s2 == 0) {
    return HidImuDecode::bad_value;
  }
  out = c;
  return HidImuDecode::ok;
}

std::array<std::uint8_t, kHidImuSampleReportSize> encode_hid_imu_sample(const HidImuRawSample& s) noexcept {
  std::array<std::uint8_t, kHidImuSampleReportSize> b{};
  b[0] = kHidImuSampleReportId;
  put16(&b[1], s.counter);
  put32(&b[3], s.device_time_us);
  for (std::size_t a = 0; a < 3; ++a) {
    put16(&b[7 + 2 * a], static_cast<std::uint16_t>(s.gyro[a]));
    put16(&b[13 + 2 * a], static_cast<std::uint16_t>(s.accel[a]));
  }
  put16(&b[19], static_cast<std::uint16_t>(s.temperature_centi_c));
  b[21] = s.flags;
  return b;
}

std::array<std::uint8_t, kHidImuConfigReportSize> encode_hid_imu_config(const HidImuDeviceConfig& c) noexcept {
  std::array<std::uint8_t, kHidImuConfigReportSize> b{};
  b[0] = kHidImuConfigReportId;
  b[1] = c.version;
  put16(&b[3], c.odr_hz);
  put32(&b[5], c.gyro_scale_nrad_s);
  put32(&b[9], c.accel_scale_nm_s2);
  return b;
}

}  // namespace vio::drivers
