#pragma once
// ICM-42688-P configuration: what the board config asks for (rate, ranges, axis mapping), the
// register table it becomes, and the checks of a register file against that table. Pure: the
// driver (icm42688.hpp) writes and re-checks the table over SPI; host tests check it directly.
#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>

#include "vio/drivers/device_clock/device_clock_model.hpp"

namespace vio::drivers {

struct Icm42688Config {
  std::uint32_t odr_hz = 200;        // 25, 50, 100, 200, 500, 1000, 2000, 4000 or 8000 (gyro and accel)
  std::uint32_t gyro_fs_dps = 2000;  // 2000, 1000, 500, 250 or 125
  std::uint32_t accel_fs_g = 16;     // 16, 8, 4 or 2
  // R_i_s, row-major: body (IMU) frame i from the chip's axes s (its datasheet figure 14 "Orientation
  // of axes of sensitivity"); a rotation, usually a signed permutation from the board's mounting.
  std::array<double, 9> R_i_s{1, 0, 0, 0, 1, 0, 0, 0, 1};
  // Re-check of the configuration (as PX4's InvenSense drivers do): every recheck_every_reads
  // reads, the next register of the table is read back; a wrong one is rewritten and counted.
  std::uint32_t recheck_every_reads = 10;
  // After this many failed transfers in a row the chip is reset and configured again on the next
  // read, at most once per reinit_backoff_ns.
  std::uint32_t max_consecutive_errors = 3;
  std::int64_t reinit_backoff_ns = 50'000'000;
  // Subtracted from every t_ns: the least delay from the sample instant to the host stamp the
  // clock model cannot see (data-ready: interrupt latency, a few us; polling: about 0).
  std::int64_t fixed_latency_ns = 0;
  // Polling: a (newest packet, host time after FIFO_COUNT) pair is a clock observation only when
  // the FIFO_COUNT transfer took at most this long; a longer one means the thread was preempted
  // (or a VM's vCPU stalled) around it, and the pair's delay is unknown. (As NTP discards samples
  // with a long round trip.) A 3-byte transfer takes ~10 us at 10 MHz plus the syscall.
  std::int64_t max_count_transfer_ns = 1'000'000;
  // Device clock -> CLOCK_MONOTONIC. The chip's time stamps run on its internal oscillator
  // (or its PLL): up to ~1 % off, hence the wide drift limit.
  DeviceClockModelConfig clock{500'000'000, 32, 2'000'000, 20'000, 2e4};
  // Plausibility check at rest over the first rest_check_samples samples after start
  // (0: none): |mean accel| within rest_accel_tol_mps2 of g, |mean gyro| under rest_gyro_max_rps.
  std::uint32_t rest_check_samples = 200;
  double rest_accel_tol_mps2 = 1.5;
  double rest_gyro_max_rps = 0.1;
};

// Throws std::invalid_argument naming the field and the values accepted, e.g.
// "Icm42688Config.odr_hz: 300 is not one of 25 50 100 200 500 1000 2000 4000 8000".
void validate(const Icm42688Config& config);

// One line of the register table: after configuration, (value & set) == set and (value & clear)
// == 0 (PX4's register_config_t style: the bits not named keep their reset values).
struct Icm42688Register {
  std::uint8_t bank = 0;
  std::uint8_t reg = 0;
  std::uint8_t set = 0;
  std::uint8_t clear = 0;
  const char* name = "";
};

inline constexpr std::size_t kIcm42688RegisterCount = 11;
using Icm42688RegisterTable = std::array<Icm42688Register, kIcm42688RegisterCount>;

// The table for a validated config, in write order (power on last: PWR_MGMT0). data_ready: route
// the data-ready interrupt to INT1 (push-pull, active high, pulsed: one edge per sample).
[[nodiscard]] Icm42688RegisterTable icm42688_register_table(const Icm42688Config& config, bool data_ready);

// The value to write over `current` (read-modify-write).
[[nodiscard]] constexpr std::uint8_t apply(const Icm42688Register& r, std::uint8_t current) noexcept {
  return static_cast<std::uint8_t>((current | r.set) & static_cast<std::uint8_t>(~r.clear));
}
[[nodiscard]] constexpr bool matches(const Icm42688Register& r, std::uint8_t value) noexcept {
  return (value & r.set) == r.set && (value & r.clear) == 0;
}
// "PWR_MGMT0 (bank 0, 0x4E) reads 0x00, expected bits 0x0F set and 0x30 clear".
[[nodiscard]] std::string describe_mismatch(const Icm42688Register& r, std::uint8_t value);

// Scales of a validated config: rad/s and m/s^2 per count.
[[nodiscard]] double icm42688_gyro_rps_per_lsb(std::uint32_t gyro_fs_dps) noexcept;
[[nodiscard]] double icm42688_accel_mps2_per_lsb(std::uint32_t accel_fs_g) noexcept;

}  // namespace vio::drivers
