#pragma once
// The vio HID IMU report format, version 1 (README.md in this folder is the specification a
// board implements; hid_imu_descriptor.hpp is its HID report descriptor). Little-endian.
//
// Input report 0x01, one IMU sample, 22 bytes with the report id:
//   off  size  field
//    0   u8    report id = 0x01
//    1   u16   sample counter, +1 per sample taken (wraps at 65536); a gap = samples lost
//    3   u32   device time of the sample, microseconds of a free-running counter (wraps at 2^32)
//    7   i16x3 gyro x y z, raw LSB (sensor frame), rad/s = raw * gyro_scale_nrad_s / 1e9
//   13   i16x3 accel x y z, raw LSB (sensor frame), m/s^2 = raw * accel_scale_nm_s2 / 1e9
//   19   i16   die temperature, 0.01 degC per LSB; -32768 = no sensor
//   21   u8    flags: bit0 an axis clipped at full scale; other bits reserved (sent as 0)
// Feature report 0x02, the scales (GET_REPORT feature, read once at open), 13 bytes:
//    0   u8    report id = 0x02
//    1   u8    format version = 1
//    2   u8    reserved, 0
//    3   u16   nominal output data rate, Hz (> 0)
//    5   u32   gyro scale, nanoradian/s per LSB (> 0; e.g. +-2000 dps on 16 bit: 1064225)
//    9   u32   accel scale, nanometre/s^2 per LSB (> 0; e.g. +-16 g on 16 bit: 4788403)
// Longer reports are accepted and the extra bytes ignored, so a later version can append fields.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

namespace vio::drivers {

inline constexpr std::uint8_t kHidImuSampleReportId = 0x01;
inline constexpr std::size_t kHidImuSampleReportSize = 22;
inline constexpr std::uint8_t kHidImuConfigReportId = 0x02;
inline constexpr std::size_t kHidImuConfigReportSize = 13;
inline constexpr std::uint8_t kHidImuFormatVersion = 1;
inline constexpr std::int16_t kHidImuNoTemperature = -32768;
inline constexpr std::uint8_t kHidImuFlagClipped = 0x01;

// One sample report as sent, before scaling.
struct HidImuRawSample {
  std::uint16_t counter = 0;
  std::uint32_t device_time_us = 0;
  std::array<std::int16_t, 3> gyro{};
  std::array<std::int16_t, 3> accel{};
  std::int16_t temperature_centi_c = kHidImuNoTemperature;
  std::uint8_t flags = 0;
};

// The feature report: what the raw numbers mean.
struct HidImuDeviceConfig {
  std::uint8_t version = kHidImuFormatVersion;
  std::uint16_t odr_hz = 0;
  std::uint32_t gyro_scale_nrad_s = 0;   // per LSB
  std::uint32_t accel_scale_nm_s2 = 0;   // per LSB
};

enum class HidImuDecode : std::uint8_t {
  ok,
  too_short,        // fewer bytes than the report's size
  wrong_report_id,  // the first byte is another report
  bad_version,      // feature report: format version not 1
  bad_value,        // feature report: rate or a scale of 0
};
const char* to_string(HidImuDecode d) noexcept;

// Pure decoding, no allocation, any bytes accepted (fuzzed: tests/drivers/fuzz).
HidImuDecode decode_hid_imu_sample(std::span<const std::uint8_t> report, HidImuRawSample& out) noexcept;
HidImuDecode decode_hid_imu_config(std::span<const std::uint8_t> report, HidImuDeviceConfig& out) noexcept;

// Encoding, as a board (or the uhid test device) sends them.
std::array<std::uint8_t, kHidImuSampleReportSize> encode_hid_imu_sample(const HidImuRawSample& s) noexcept;
std::array<std::uint8_t, kHidImuConfigReportSize> encode_hid_imu_config(const HidImuDeviceConfig& c) noexcept;

}  // namespace vio::drivers
