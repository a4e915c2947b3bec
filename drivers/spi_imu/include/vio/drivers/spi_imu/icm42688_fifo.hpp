#pragma once
// The pure parts of reading the ICM-42688 FIFO: decoding one 16-byte packet (packet structure 3,
// DS-000347 section 6.1) and unwrapping its 16-bit microsecond time stamp. No I/O: host tests and
// the fuzzer (tests/drivers/fuzz/icm42688_fifo_fuzz.cpp) drive them directly.
#include <array>
#include <cstdint>
#include <span>

#include "vio/drivers/spi_imu/icm42688_registers.hpp"

namespace vio::drivers {

// One packet as the chip wrote it, sensor axes, raw counts.
struct Icm42688RawPacket {
  std::uint8_t header = 0;
  std::array<std::int16_t, 3> accel{};  // X, Y, Z
  std::array<std::int16_t, 3> gyro{};
  std::int8_t temperature = 0;          // T_degC = raw / 2.07 + 25
  std::uint16_t timestamp_us = 0;       // ODR time stamp, 1 us, wraps every 65.536 ms
};

enum class Icm42688Packet : std::uint8_t {
  ok,           // a complete packet 3 with valid accel and gyro values
  empty,        // header bit 7 (HEADER_MSG): the FIFO had no more data (reads as 0xFF)
  bad_header,   // not packet 3: accel or gyro missing, 20-bit packet, no ODR time stamp; a
                // misaligned read or a chip configured otherwise
  invalid_data, // packet 3, but a sensor value is -32768 (the chip's "invalid" marker, e.g.
                // while a sensor starts up); timestamp_us is valid
  truncated,    // fewer than 16 bytes
};

[[nodiscard]] constexpr const char* to_string(Icm42688Packet p) noexcept {
  switch (p) {
    case Icm42688Packet::ok: return "ok";
    case Icm42688Packet::empty: return "empty";
    case Icm42688Packet::bad_header: return "bad_header";
    case Icm42688Packet::invalid_data: return "invalid_data";
    case Icm42688Packet::truncated: return "truncated";
  }
  return "unknown";
}

// Decodes bytes[0..16) (big-endian sensor data: INTF_CONFIG0 SENSOR_DATA_ENDIAN=1). out is filled
// for ok and invalid_data, left with the header only otherwise.
[[nodiscard]] Icm42688Packet decode_icm42688_packet(std::span<const std::uint8_t> bytes,
                                                    Icm42688RawPacket& out) noexcept;
// The inverse, for tests, the fuzzer and the emulated chip of the host tests.
[[nodiscard]] std::array<std::uint8_t, icm42688::kPacket3Bytes> encode_icm42688_packet(
    const Icm42688RawPacket& p) noexcept;

// The unwrapped time (us) congruent to stamp_us modulo 2^16 that is nearest to hint_us and later
// than after_us. For consecutive packets hint_us = previous + ODR period; after a gap (a flushed
// FIFO) it is the device time predicted from the host clock, which resolves any number of wraps
// as long as the prediction is within +-32.768 ms.
[[nodiscard]] std::int64_t unwrap_icm42688_stamp(std::uint16_t stamp_us, std::int64_t hint_us,
                                                 std::int64_t after_us) noexcept;

}  // namespace vio::drivers
