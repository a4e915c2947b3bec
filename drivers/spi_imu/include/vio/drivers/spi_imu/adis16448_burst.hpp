#pragma once
// The pure part of reading an ADIS16448: decoding one burst frame (datasheet "Burst Mode Data
// Collection": after the 0x3E00 command word, DIAG_STAT, XGYRO..ZGYRO, XACCL..ZACCL,
// XMAGN..ZMAGN, BARO_OUT, TEMP_OUT and, when MSC_CTRL bit 4 is set (ADIS16448BMLZ), a CRC-16)
// with its checks. No I/O: host tests and the fuzzer (tests/drivers/fuzz/adis16448_burst_fuzz.cpp)
// drive it directly.
#include <array>
#include <cstdint>
#include <span>

#include "vio/drivers/spi_imu/adis16448_registers.hpp"

namespace vio::drivers {

// One burst as the chip sent it: sensor axes, raw counts.
struct Adis16448RawFrame {
  std::uint16_t diag_stat = 0;
  std::array<std::int16_t, 3> gyro{};   // X, Y, Z
  std::array<std::int16_t, 3> accel{};
  std::array<std::int16_t, 3> mag{};
  std::uint16_t baro = 0;
  std::uint16_t temp = 0;               // 12-bit twos complement in bits 11:0
  std::uint16_t crc = 0;                // as received (0 without CRC)
};

enum class Adis16448Frame : std::uint8_t {
  ok,
  all_zeros,   // every word 0x0000: nothing drives DOUT (MISO stuck low, chip unpowered)
  all_ones,    // every word 0xFFFF: DOUT floating high or the chip in reset / not started
  bad_crc,     // the CRC-16 does not match: a torn read (straddling an update) or bus noise
  spi_error,   // without a CRC, DIAG_STAT bit 3 (SPI communication failure): the framing is suspect
  truncated,   // fewer bytes than the frame needs
};

[[nodiscard]] constexpr const char* to_string(Adis16448Frame f) noexcept {
  switch (f) {
    case Adis16448Frame::ok: return "ok";
    case Adis16448Frame::all_zeros: return "all_zeros";
    case Adis16448Frame::all_ones: return "all_ones";
    case Adis16448Frame::bad_crc: return "bad_crc";
    case Adis16448Frame::spi_error: return "spi_error";
    case Adis16448Frame::truncated: return "truncated";
  }
  return "unknown";
}

// Bytes of a burst transfer including the command word: 26 without the CRC, 28 with.
[[nodiscard]] constexpr std::size_t adis16448_burst_bytes(bool crc) noexcept {
  return 2 * (1 + (crc ? adis16448::kBurstWordsCrc : adis16448::kBurstWords));
}

// The burst CRC: CRC-16-CCITT as the datasheet's burst CRC section describes it (initial 0xFFFF,
// polynomial 0x1021 applied LSB-first, i.e. a right-shifting register), over XGYRO_OUT..TEMP_OUT
// (not DIAG_STAT), each word low byte first; the result complemented and its bytes swapped.
[[nodiscard]] std::uint16_t adis16448_burst_crc(std::span<const std::uint16_t, 11> words) noexcept;

// Decodes rx[0 .. adis16448_burst_bytes(crc)) (big-endian words; rx[0..2) is the command frame's
// answer, ignored). out is filled for every kind but truncated.
[[nodiscard]] Adis16448Frame decode_adis16448_burst(std::span<const std::uint8_t> rx, bool crc,
                                                     Adis16448RawFrame& out) noexcept;
// The inverse, for tests, the fuzzer and the emulated chips: writes adis16448_burst_bytes(crc)
// bytes into out (command-frame answer 0x0000), computing the CRC when crc is set.
void encode_adis16448_burst(const Adis16448RawFrame& f, bool crc, std::span<std::uint8_t> out) noexcept;

// TEMP_OUT to degC (12-bit twos complement, 0.07386 degC per LSB, 0 = 31 degC).
[[nodiscard]] double adis16448_temperature_c(std::uint16_t temp_out) noexcept;

}  // namespace vio::drivers
