#include "vio/drivers/spi_imu/adis16448_config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "vio/drivers/spi_imu/adis16448_registers.hpp"

namespace vio::drivers {

namespace ar = adis16448;

namespace {

constexpr double kStandardGravity = 9.80665;  // m/s^2 per g
constexpr std::uint32_t kMaxDecimationLog2 = 6;
constexpr std::uint32_t kMaxFilterLog2 = 6;

// SENS_AVG bits 10:8 per range ("SENS_AVG bit descriptions").
std::uint16_t range_code(std::uint32_t dps) noexcept {
  switch (dps) {
    case 1000: return 0x4;
    case 500: return 0x2;
    case 250: return 0x1;
    default: return 0;
  }
}

}  // namespace

void validate(const Adis16448Config& c) {
  auto bad = [](const std::string& field, const std::string& what) {
    throw std::invalid_argument("Adis16448Config." + field + ": " + what);
  };
  if (c.decimation_log2 > kMaxDecimationLog2) {
    bad("decimation_log2", std::to_string(c.decimation_log2) + " is not in 0..6 (819.2 / 2^D Hz)");
  }
  if (range_code(c.gyro_range_dps) == 0) {
    bad("gyro_range_dps", std::to_string(c.gyro_range_dps) + " is not one of 1000 500 250");
  }
  if (c.filter_log2 > kMaxFilterLog2) bad("filter_log2", std::to_string(c.filter_log2) + " is not in 0..6");
  const auto& R = c.R_i_s;
  double worst = 0.0;
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t k = 0; k < 3; ++k) {
      double dot = 0.0;
      for (std::size_t j = 0; j < 3; ++j) dot += R[3 * r + j] * R[3 * k + j];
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
  if (!(c.rest_accel_tol_mps2 > 0.0) || !(c.rest_gyro_max_rps > 0.0)) {
    bad("rest_accel_tol_mps2/rest_gyro_max_rps", "must be > 0");
  }
}

Adis16448RegisterTable adis16448_register_table(const Adis16448Config& c) {
  validate(c);
  const auto sens = static_cast<std::uint16_t>((static_cast<std::uint32_t>(range_code(c.gyro_range_dps)) << ar::SENS_AVG_RANGE_SHIFT) | c.filter_log2);
  const auto smpl = static_cast<std::uint16_t>((c.decimation_log2 << ar::SMPL_PRD_D_SHIFT) | ar::SMPL_PRD_INTERNAL_CLOCK);
  const std::uint16_t crc = c.burst_crc ? ar::MSC_CTRL_BURST_CRC : 0;
  const auto msc_set = static_cast<std::uint16_t>(ar::MSC_CTRL_DR_ENABLE | ar::MSC_CTRL_DR_ACTIVE_HIGH | crc);
  // Clear: DIO1 (not DIO2), no self-test or memory test left running, no CRC when not asked.
  const auto msc_clear = static_cast<std::uint16_t>(ar::MSC_CTRL_DR_DIO2 | ar::MSC_CTRL_SELF_TEST | ar::MSC_CTRL_MEMORY_TEST |
                                                    (c.burst_crc ? 0 : ar::MSC_CTRL_BURST_CRC));
  return {{
      {ar::SENS_AVG, sens, static_cast<std::uint16_t>((ar::SENS_AVG_RANGE_MASK | ar::SENS_AVG_FILTER_MASK) & ~sens),
       "SENS_AVG"},
      {ar::SMPL_PRD, smpl, static_cast<std::uint16_t>((ar::SMPL_PRD_D_MASK | ar::SMPL_PRD_INTERNAL_CLOCK) & ~smpl),
       "SMPL_PRD"},
      {ar::MSC_CTRL, msc_set, msc_clear, "MSC_CTRL"},
  }};
}

std::string describe_mismatch(const Adis16448Register& r, std::uint16_t value) {
  char buf[128];
  std::snprintf(buf, sizeof buf, "%s (0x%02X) reads 0x%04X, expected bits 0x%04X set and 0x%04X clear", r.name,
                static_cast<unsigned>(r.reg), static_cast<unsigned>(value), static_cast<unsigned>(r.set),
                static_cast<unsigned>(r.clear));
  return buf;
}

double adis16448_gyro_rps_per_lsb(std::uint32_t gyro_range_dps) noexcept {
  // 0.04 deg/s per LSB at +-1000, scaling with the range.
  return ar::kGyroDpsPerLsb1000 * static_cast<double>(gyro_range_dps) / 1000.0 * std::numbers::pi / 180.0;
}

double adis16448_accel_mps2_per_lsb() noexcept { return ar::kAccelMgPerLsb * 1e-3 * kStandardGravity; }

std::int64_t adis16448_sample_time_ns(std::int64_t k, std::uint32_t decimation_log2) noexcept {
  // Split so that k * 2^D * 78125000 cannot overflow for any k of a run (2^63 ns is 292 years).
  const std::int64_t q = k << decimation_log2;
  return (q / ar::kPeriodDen) * ar::kPeriodNumNs + (q % ar::kPeriodDen) * ar::kPeriodNumNs / ar::kPeriodDen;
}

}  // namespace vio::drivers
