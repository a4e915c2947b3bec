#pragma once
// ADIS16448 configuration: what the board config asks for (rate, range, filter, CRC, axis
// mapping), the register table it becomes, and the checks of a register against that table.
// Pure: the driver (adis16448.hpp) writes and re-checks the table over SPI; host tests check it.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "vio/drivers/device_clock/device_clock_model.hpp"

namespace vio::drivers {

struct Adis16448Config {
  // SMPL_PRD D: samples at 819.2 / 2^D Hz on the internal clock (0: 819.2, 1: 409.6, 2: 204.8,
  // 3: 102.4 ... 6: 12.8). The data-ready pulse on DIO1 follows the decimated rate.
  std::uint32_t decimation_log2 = 2;
  std::uint32_t gyro_range_dps = 1000;  // 1000, 500 or 250 (SENS_AVG bits 10:8)
  // SENS_AVG B: a Bartlett window FIR of 2^B taps (0: off) before decimation, 0..6.
  std::uint32_t filter_log2 = 0;
  // CRC-16 at the end of each burst (MSC_CTRL bit 4): ADIS16448BMLZ. The older AMLZ has no such
  // bit (it reads back 0, so start() fails naming MSC_CTRL): set false for it, and frames are
  // then checked only for all-0/all-1 words and DIAG_STAT's SPI error flag.
  bool burst_crc = true;
  // R_i_s, row-major: body (IMU) frame i from the chip's axes s (the datasheet's "Inertial
  // sensor direction reference" figure); a rotation.
  std::array<double, 9> R_i_s{1, 0, 0, 0, 1, 0, 0, 0, 1};
  // The chip's internal self-test (MSC_CTRL bit 10, DIAG_STAT bits 15:10 and 5) at start();
  // a gyro or accel axis failing is fatal, the magnetometer and barometer are reported only.
  bool self_test = true;
  // Re-check of the configuration (as PX4 does): every recheck_every_reads reads, the next
  // register of the table is read back; a wrong one is rewritten and counted.
  std::uint32_t recheck_every_reads = 50;
  // After this many failed transfers in a row the chip is reset and configured again on the next
  // read, at most once per reinit_backoff_ns.
  std::uint32_t max_consecutive_errors = 3;
  std::int64_t reinit_backoff_ns = 200'000'000;
  // Subtracted from every t_ns: the delay from the sample instant to the data-ready edge's
  // kernel stamp that the clock model cannot see (DIO1 follows the update by a few us, then the
  // GPIO interrupt latency).
  std::int64_t fixed_latency_ns = 0;
  // Sample index -> CLOCK_MONOTONIC. The internal sample clock is an on-chip oscillator: its
  // rate error is not in the datasheet to better than a few %, hence the wide drift limit.
  DeviceClockModelConfig clock{500'000'000, 32, 2'000'000, 20'000, 3e4};
  // Plausibility check at rest over the first rest_check_samples samples (0: none).
  std::uint32_t rest_check_samples = 200;
  double rest_accel_tol_mps2 = 1.5;
  double rest_gyro_max_rps = 0.1;
};

// Throws std::invalid_argument naming the field and the values accepted, e.g.
// "Adis16448Config.gyro_range_dps: 2000 is not one of 1000 500 250".
void validate(const Adis16448Config& config);

// One 16-bit register of the table: after configuration (value & set) == set and
// (value & clear) == 0; bits named in neither keep their reset values.
struct Adis16448Register {
  std::uint8_t reg = 0;
  std::uint16_t set = 0;
  std::uint16_t clear = 0;
  const char* name = "";
};

inline constexpr std::size_t kAdis16448RegisterCount = 3;
using Adis16448RegisterTable = std::array<Adis16448Register, kAdis16448RegisterCount>;

// The table for a validated config in write order: SENS_AVG, SMPL_PRD, then MSC_CTRL (data
// ready on DIO1, active high, CRC).
[[nodiscard]] Adis16448RegisterTable adis16448_register_table(const Adis16448Config& config);

[[nodiscard]] constexpr std::uint16_t apply(const Adis16448Register& r, std::uint16_t current) noexcept {
  return static_cast<std::uint16_t>((current | r.set) & static_cast<std::uint16_t>(~r.clear));
}
[[nodiscard]] constexpr bool matches(const Adis16448Register& r, std::uint16_t value) noexcept {
  return (value & r.set) == r.set && (value & r.clear) == 0;
}
// "MSC_CTRL (0x34) reads 0x0006, expected bits 0x0016 set and 0x0C09 clear".
[[nodiscard]] std::string describe_mismatch(const Adis16448Register& r, std::uint16_t value);

// Scales of a validated config: rad/s and m/s^2 per count; the sample period in ns.
[[nodiscard]] double adis16448_gyro_rps_per_lsb(std::uint32_t gyro_range_dps) noexcept;
[[nodiscard]] double adis16448_accel_mps2_per_lsb() noexcept;
// Device time of sample k since the baseline: k * 2^D * 1e9 / 819.2 ns (exact in integers).
[[nodiscard]] std::int64_t adis16448_sample_time_ns(std::int64_t k, std::uint32_t decimation_log2) noexcept;

}  // namespace vio::drivers
