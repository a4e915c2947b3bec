#include "vio/drivers/spi_imu/adis16448_burst.hpp"

namespace vio::drivers {

namespace ar = adis16448;

namespace {

void crc_byte(std::uint16_t& crc, std::uint8_t byte) noexcept {
  for (int bit = 0; bit < 8; ++bit) {
    const bool feedback = ((crc ^ byte) & 1U) != 0;
    crc = static_cast<std::uint16_t>(crc >> 1);
    if (feedback) crc = static_cast<std::uint16_t>(crc ^ 0x1021U);
    byte = static_cast<std::uint8_t>(byte >> 1);
  }
}

std::uint16_t word_at(std::span<const std::uint8_t> rx, std::size_t k) noexcept {
  return static_cast<std::uint16_t>((rx[2 * k] << 8) | rx[2 * k + 1]);
}

}  // namespace

std::uint16_t adis16448_burst_crc(std::span<const std::uint16_t, 11> words) noexcept {
  std::uint16_t crc = 0xFFFF;
  for (const std::uint16_t w : words) {
    crc_byte(crc, static_cast<std::uint8_t>(w & 0xFF));
    crc_byte(crc, static_cast<std::uint8_t>(w >> 8));
  }
  crc = static_cast<std::uint16_t>(~crc);
  return static_cast<std::uint16_t>((crc << 8) | (crc >> 8));
}

Adis16448Frame decode_adis16448_burst(std::span<const std::uint8_t> rx, bool crc, Adis16448RawFrame& out) noexcept {
  out = {};
  const std::size_t n_words = crc ? ar::kBurstWordsCrc : ar::kBurstWords;
  if (rx.size() < adis16448_burst_bytes(crc)) return Adis16448Frame::truncated;
  std::array<std::uint16_t, ar::kBurstWordsCrc> w{};
  bool zeros = true, ones = true;
  for (std::size_t k = 0; k < n_words; ++k) {
    w[k] = word_at(rx, k + 1);
    zeros = zeros && w[k] == 0x0000;
    ones = ones && w[k] == 0xFFFF;
  }
  out.diag_stat = w[0];
  for (std::size_t a = 0; a < 3; ++a) {
    out.gyro[a] = static_cast<std::int16_t>(w[1 + a]);
    out.accel[a] = static_cast<std::int16_t>(w[4 + a]);
    out.mag[a] = static_cast<std::int16_t>(w[7 + a]);
  }
  out.baro = w[10];
  out.temp = w[11];
  out.crc = crc ? w[12] : 0;
  if (zeros) return Adis16448Frame::all_zeros;
  if (ones) return Adis16448Frame::all_ones;
  if (crc) {
    if (adis16448_burst_crc(std::span<const std::uint16_t, 11>(w.data() + 1, 11)) != out.crc) {
      return Adis16448Frame::bad_crc;
    }
  } else if ((out.diag_stat & ar::DIAG_SPI_FAIL) != 0) {
    return Adis16448Frame::spi_error;
  }
  return Adis16448Frame::ok;
}

void encode_adis16448_burst(const Adis16448RawFrame& f, bool crc, std::span<std::uint8_t> out) noexcept {
  if (out.size() < adis16448_burst_bytes(crc)) return;
  std::array<std::uint16_t, ar::kBurstWordsCrc> w{};
  w[0] = f.diag_stat;
  for (std::size_t a = 0; a < 3; ++a) {
    w[1 + a] = static_cast<std::uint16_t>(f.gyro[a]);
    w[4 + a] = static_cast<std::uint16_t>(f.accel[a]);
    w[7 + a] = static_cast<std::uint16_t>(f.mag[a]);
  }
  w[10] = f.baro;
  w[11] = f.temp;
  w[12] = adis16448_burst_crc(std::span<const std::uint16_t, 11>(w.data() + 1, 11));
  out[0] = 0;
  out[1] = 0;
  const std::size_t n_words = crc ? ar::kBurstWordsCrc : ar::kBurstWords;
  for (std::size_t k = 0; k < n_words; ++k) {
    out[2 * (k + 1)] = static_cast<std::uint8_t>(w[k] >> 8);
    out[2 * (k + 1) + 1] = static_cast<std::uint8_t>(w[k] & 0xFF);
  }
}

double adis16448_temperature_c(std::uint16_t temp_out) noexcept {
  // Sign-extend bits 11:0.
  const int raw = (temp_out & 0x800) != 0 ? static_cast<int>(temp_out & 0xFFF) - 0x1000 : static_cast<int>(temp_out & 0xFFF);
  return static_cast<double>(raw) * ar::kTempDegCPerLsb + ar::kTempOffsetDegC;
}

}  // namespace vio::drivers
