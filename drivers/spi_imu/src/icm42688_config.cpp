#include "vio/drivers/spi_imu/icm42688_config.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "vio/drivers/spi_imu/icm42688_registers.hpp"

namespace vio::drivers {

namespace ir = icm42688;

namespace {

constexpr double kStandardGravity = 9.80665;  // m/s^2 per g (the chip's "g": CGPM 1901)

std::optional<std::uint8_t> odr_code(std::uint32_t hz) {
  for (const auto& c : ir::kOdrCodes) {
    if (c.hz == hz) return c.code;
  }
  return std::nullopt;
}

template <std::size_t N>
std::optional<std::uint8_t> fs_code(const std::uint32_t (&table)[N], std::uint32_t v) {
  for (std::size_t n = 0; n < N; ++n) {
    if (table[n] == v) return static_cast<std::uint8_t>(n);
  }
  return std::nullopt;
}

template <typename T, std::size_t N>
std::string list(const T (&table)[N]) {
  std::string s;
  for (const auto& v : table) {
    if constexpr (std::is_same_v<T, ir::OdrCode>) {
      s += " " + std::to_string(v.hz);
    } else {
      s += " " + std::to_string(v);
    }
  }
  return s;
}

}  // namespace

void validate(const Icm42688Config& c) {
  auto bad = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("Icm42688Config." + field + ": " + what);
  };
  if (!odr_code(c.odr_hz)) bad("odr_hz", std::to_string(c.odr_hz) + " is not one of" + list(ir::kOdrCodes));
  if (!fs_code(ir::kGyroFsDps, c.gyro_fs_dps)) {
    bad("gyro_fs_dps", std::to_string(c.gyro_fs_dps) + " is not one of" + list(ir::kGyroFsDps));
  }
  if (!fs_code(ir::kAccelFsG, c.accel_fs_g)) {
    bad("accel_fs_g", std::to_string(c.accel_fs_g) + " is not one of" + list(ir::kAccelFsG));
  }
  const auto& R = c.R_i_s;
  double worst = 0.0;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) {
      double dot = 0.0;
      for (int j = 0; j < 3; ++j) dot += R[static_cast<std::size_t>(3 * r + j)] * R[static_cast<std::size_t>(3 * k + j)];
      worst = std::max(worst, std::abs(dot - (r == k ? 1.0 : 0.0)));
    }
  }
  const double det = R[0] * (R[4] * R[8] - R[5] * R[7]) - R[1] * (R[3] * R[8] - R[5] * R[6]) +
                     R[2] * (R[3] * R[7] - R[4] * R[6]);
  if (!(worst < 1e-6) || !(det > 0.0)) bad("R_i_s", "not a rotation (needs R R^T = I and det +1)");
  if (c.recheck_every_reads == 0) bad("recheck_every_reads", "must be >= 1");
  if (c.max_consecutive_errors == 0) bad("max_consecutive_errors", "must be >= 1");
  if (c.reinit_backoff_ns < 0) bad("reinit_backoff_ns", "must be >= 0");
  if (c.fixed_latency_ns < 0) bad("fixed_latency_ns", "must be >= 0");
  if (c.max_count_transfer_ns <= 0) bad("max_count_transfer_ns", "must be > 0");
  if (!(c.rest_accel_tol_mps2 > 0.0) || !(c.rest_gyro_max_rps > 0.0)) {
    bad("rest_accel_tol_mps2/rest_gyro_max_rps", "must be > 0");
  }
}

Icm42688RegisterTable icm42688_register_table(const Icm42688Config& c, bool data_ready) {
  validate(c);
  const auto gyro0 = static_cast<std::uint8_t>((*fs_code(ir::kGyroFsDps, c.gyro_fs_dps) << 5) | *odr_code(c.odr_hz));
  const auto accel0 = static_cast<std::uint8_t>((*fs_code(ir::kAccelFsG, c.accel_fs_g) << 5) | *odr_code(c.odr_hz));
  const std::uint8_t drdy = data_ready ? ir::INT_SOURCE0_UI_DRDY_INT1_EN : 0;
  return {{
      // Big-endian count and data (the defaults, made explicit); SPI only: I2C off (14.27).
      {0, ir::INTF_CONFIG0,
       ir::INTF_CONFIG0_FIFO_COUNT_ENDIAN_BIG | ir::INTF_CONFIG0_SENSOR_DATA_ENDIAN_BIG | ir::INTF_CONFIG0_UI_SIFS_DISABLE_I2C,
       0xC0, "INTF_CONFIG0"},  // bit 7 FIFO_HOLD_LAST_DATA_EN off, bit 6 FIFO_COUNT_REC off: count in bytes
      // Clock: PLL when available, RTC off (14.28).
      {0, ir::INTF_CONFIG1, ir::INTF_CONFIG1_CLKSEL_PLL, 0x06, "INTF_CONFIG1"},
      {0, ir::GYRO_CONFIG0, gyro0, static_cast<std::uint8_t>(~gyro0), "GYRO_CONFIG0"},
      {0, ir::ACCEL_CONFIG0, accel0, static_cast<std::uint8_t>(~accel0), "ACCEL_CONFIG0"},
      // Absolute ODR time stamps of 1 us in the packets (14.35).
      {0, ir::TMST_CONFIG, ir::TMST_CONFIG_TMST_EN, ir::TMST_CONFIG_DELTA_EN | ir::TMST_CONFIG_RES_16US, "TMST_CONFIG"},
      // Packet 3: accel, gyro, temperature; not 20-bit, not FSYNC time, no partial-read resume (14.39).
      {0, ir::FIFO_CONFIG1, ir::FIFO_CONFIG1_TEMP_EN | ir::FIFO_CONFIG1_GYRO_EN | ir::FIFO_CONFIG1_ACCEL_EN, 0x58,
       "FIFO_CONFIG1"},
      // Stop-on-full: a full FIFO keeps the oldest, contiguous samples; the loss is at its end (14.6).
      {0, ir::FIFO_CONFIG, ir::FIFO_CONFIG_MODE_STOP_ON_FULL, ir::FIFO_CONFIG_MODE_STREAM, "FIFO_CONFIG"},
      {0, ir::INT_CONFIG, ir::INT_CONFIG_INT1_PUSH_PULL | ir::INT_CONFIG_INT1_ACTIVE_HIGH, ir::INT_CONFIG_INT1_LATCHED,
       "INT_CONFIG"},
      // INT_ASYNC_RESET must be 0 for INT1 to work (14.43).
      {0, ir::INT_CONFIG1, 0, ir::INT_CONFIG1_ASYNC_RESET, "INT_CONFIG1"},
      {0, ir::INT_SOURCE0, drdy, static_cast<std::uint8_t>(~drdy), "INT_SOURCE0"},
      // Gyro and accel in low-noise mode, temperature on (14.29); last, after the rates are set.
      {0, ir::PWR_MGMT0, ir::PWR_MGMT0_GYRO_LN | ir::PWR_MGMT0_ACCEL_LN, 0x30, "PWR_MGMT0"},
  }};
}

std::string describe_mismatch(const Icm42688Register& r, std::uint8_t value) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s (bank %u, 0x%02X) reads 0x%02X, expected bits 0x%02X set and 0x%02X clear",
                r.name, static_cast<unsigned>(r.bank), static_cast<unsigned>(r.reg), static_cast<unsigned>(value),
                static_cast<unsigned>(r.set), static_cast<unsigned>(r.clear));
  return buf;
}

double icm42688_gyro_rps_per_lsb(std::uint32_t gyro_fs_dps) noexcept {
  return static_cast<double>(gyro_fs_dps) / 32768.0 * std::numbers::pi / 180.0;
}

double icm42688_accel_mps2_per_lsb(std::uint32_t accel_fs_g) noexcept {
  return static_cast<double>(accel_fs_g) / 32768.0 * kStandardGravity;
}

}  // namespace vio::drivers
