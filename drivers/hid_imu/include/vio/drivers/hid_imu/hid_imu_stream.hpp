#pragma once
// HidImuStream: the pure part of the HID IMU driver. Turns raw input reports and their host
// receive times into hal::ImuSamples: decoding, the 16-bit counter unwrapped into seq with gaps
// counted as dropped, the 32-bit microsecond device time unwrapped and mapped onto CLOCK_MONOTONIC
// through DeviceClockModel, scaling by the device's feature report and rotation into the body
// frame. No I/O, so host tests and the fuzzer drive it directly. Allocates nothing after
// construction.
//
// Two steps, so a batch is stamped with what the whole batch taught the clock model: push() decodes
// one report, feeds its (device time, receive time) pair to the model and leaves the sample's
// unwrapped device time in t_ns; stamp() then maps a batch of pushed samples onto CLOCK_MONOTONIC.
// (Stamping each report on arrival would give a backlog read at once, e.g. after a stalled reader,
// the same receive time, so the same stamp, while the model is still warming up.) A batch must not
// span a new baseline: ask starts_new_baseline() before pushing and stamp() the batch first.
//
// Device restarts: a counter or device time that runs backwards means the board rebooted (or
// re-enumerated). The stream then starts a new baseline: the clock model restarts, seq continues
// at +1 (the number of samples lost across a restart is unknown, so no gap is shown; restarts
// are counted instead).
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "vio/drivers/device_clock/device_clock_model.hpp"
#include "vio/drivers/hid_imu/hid_imu_report.hpp"
#include "vio/hal/imu.hpp"
#include "vio/hal/status.hpp"

namespace vio::drivers {

struct HidImuStreamConfig {
  // R_i_s, row-major: body (IMU) frame i from the sensor's axes s; a rotation (orthonormal,
  // det +1), usually a signed permutation from the board's mounting.
  std::array<double, 9> R_i_s{1, 0, 0, 0, 1, 0, 0, 0, 1};
  // Subtracted from every t_ns: the least transport latency from the sample instant to the
  // host's receive stamp, which the clock model cannot observe (sampling to report queued, plus
  // at least one USB polling interval: ~1 ms at full speed with bInterval 1, 125 us high speed).
  std::int64_t fixed_latency_ns = 0;
  DeviceClockModelConfig clock;
};

struct HidImuStreamStats {
  std::uint64_t samples = 0;         // samples stamped
  std::uint64_t dropped = 0;         // counter gaps
  std::uint64_t rejected = 0;        // duplicates, malformed reports, stamps not increasing
  std::uint64_t other_reports = 0;   // reports with another id (ignored)
  std::uint64_t clipped = 0;         // samples flagged clipped by the device
  std::uint64_t device_restarts = 0; // counter or device time ran backwards
  std::uint64_t clock_jumps = 0;     // the clock model saw a device time jump
};

class HidImuStream {
 public:
  // Throws std::invalid_argument when R_i_s is not a rotation (|R R^T - I| > 1e-6, det < 0),
  // fixed_latency_ns < 0, or the clock configuration is bad.
  explicit HidImuStream(HidImuStreamConfig config);

  // The scales to apply (from the feature report, or a board's datasheet). Before this, push()
  // returns not_started.
  void set_device_config(const HidImuDeviceConfig& device) noexcept;
  // A new baseline (after reopening the device): counter, device time and clock model restart.
  void restart() noexcept;

  // One input report received at host_ns. ok: out holds a sample with t_ns = its device time
  // (ns, unwrapped) until stamp(). timeout: a report of another id, ignored. bad_data: malformed
  // or a duplicate (rejected). not_started: no device config yet.
  [[nodiscard]] hal::IoStatus push(std::span<const std::uint8_t> report, std::int64_t host_ns,
                                   hal::ImuSample& out) noexcept;
  // True when push(report, host_ns) would start a new baseline (device restart or clock jump).
  [[nodiscard]] bool starts_new_baseline(std::span<const std::uint8_t> report, std::int64_t host_ns) const noexcept;
  // Maps the t_ns of pushed samples (oldest first, all since the last baseline) from device time
  // to CLOCK_MONOTONIC, drops those whose stamp would not increase (rejected) by moving the rest
  // up, and returns how many remain.
  std::size_t stamp(std::span<hal::ImuSample> batch) noexcept;

  [[nodiscard]] const HidImuStreamStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const DeviceClockModel& clock() const noexcept { return clock_; }

 private:
  HidImuStreamConfig config_;
  DeviceClockModel clock_;
  bool have_device_ = false;
  double gyro_scale_ = 0.0;   // rad/s per LSB
  double accel_scale_ = 0.0;  // m/s^2 per LSB

  bool have_last_ = false;
  std::uint16_t last_counter_ = 0;
  std::uint32_t last_time_us_ = 0;
  std::int64_t device_us_ = 0;  // unwrapped device time of the last sample
  std::uint64_t seq_ = 0;
  bool have_seq_ = false;
  bool have_last_t_ = false;
  std::int64_t last_t_ns_ = 0;

  HidImuStreamStats stats_;
};

}  // namespace vio::drivers
