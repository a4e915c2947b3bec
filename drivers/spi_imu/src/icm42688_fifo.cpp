#include "vio/drivers/spi_imu/icm42688_fifo.hpp"

namespace vio::drivers {

namespace ir = icm42688;

namespace {

std::int16_t be16(std::span<const std::uint8_t> b, std::size_t at) noexcept {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>((b[at] << 8) | b[at + 1]));
}

void put_be16(std::uint8_t* p, std::uint16_t v) noexcept {
  p[0] = static_cast<std::uint8_t>(v >> 8);
  p[1] = static_cast<std::uint8_t>(v & 0xFF);
}

}  // namespace

Icm42688Packet decode_icm42688_packet(std::span<const std::uint8_t> b, Icm42688RawPacket& out) noexcept {
  if (b.empty()) return Icm42688Packet::truncated;
  out.header = b[0];
  if ((b[0] & ir::FIFO_HEADER_MSG) != 0) return Icm42688Packet::empty;
  if (b.size() < ir::kPacket3Bytes) return Icm42688Packet::truncated;
  // Packet 3 (6.1): accel and gyro present, not the 20-bit format, ODR time stamp (bits 3:2 = 10).
  // The ODR-changed bits 1:0 may be set on the first packet after a configuration change.
  const std::uint8_t need = ir::FIFO_HEADER_ACCEL | ir::FIFO_HEADER_GYRO;
  if ((b[0] & need) != need || (b[0] & ir::FIFO_HEADER_20) != 0 ||
      (b[0] & ir::FIFO_HEADER_TMST_MASK) != ir::FIFO_HEADER_TMST_ODR) {
    return Icm42688Packet::bad_header;
  }
  bool valid = true;
  for (std::size_t a = 0; a < 3; ++a) {
    out.accel[a] = be16(b, 1 + 2 * a);
    out.gyro[a] = be16(b, 7 + 2 * a);
    valid = valid && out.accel[a] != ir::kInvalidSample && out.gyro[a] != ir::kInvalidSample;
  }
  out.temperature = static_cast<std::int8_t>(b[13]);
  out.timestamp_us = static_cast<std::uint16_t>((b[14] << 8) | b[15]);
  return valid ? Icm42688Packet::ok : Icm42688Packet::invalid_data;
}

std::array<std::uint8_t, ir::kPacket3Bytes> encode_icm42688_packet(const Icm42688RawPacket& p) noexcept {
  std::array<std::uint8_t, ir::kPacket3Bytes> b{};
  b[0] = p.header;
  for (std::size_t a = 0; a < 3; ++a) {
    put_be16(&b[1 + 2 * a], static_cast<std::uint16_t>(p.accel[a]));
    put_be16(&b[7 + 2 * a], static_cast<std::uint16_t>(p.gyro[a]));
  }
  b[13] = static_cast<std::uint8_t>(p.temperature);
  put_be16(&b[14], p.timestamp_us);
  return b;
}

std::int64_t unwrap_icm42688_stamp(std::uint16_t stamp_us, std::int64_t hint_us, std::int64_t after_us) noexcept {
  constexpr std::int64_t kWrap = 1 << 16;
  // Candidate in the wrap period of the hint, then the neighbour that is nearer.
  const std::int64_t base = hint_us - (((hint_us % kWrap) + kWrap) % kWrap);
  std::int64_t t = base + stamp_us;
  if (t - hint_us > kWrap / 2) t -= kWrap;
  if (hint_us - t > kWrap / 2) t += kWrap;
  if (t <= after_us) t += ((after_us - t) / kWrap + 1) * kWrap;  // time stamps only advance
  return t;
}

}  // namespace vio::drivers
