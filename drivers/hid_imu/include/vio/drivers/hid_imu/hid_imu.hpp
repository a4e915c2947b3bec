#pragma once
// HidImu: hal::Imu for small USB IMU boards speaking the vio HID IMU format (README.md in this
// folder, hid_imu_report.hpp), read through hidapi's hidraw backend.
//
// start() opens the device (by hidraw path or VID:PID[:serial]) and reads the scales from the
// feature report (or takes them from the configuration for boards without it). read() returns the
// samples the kernel has queued (hidraw keeps the last 64 reports per reader and drops newer ones
// when full: seen as counter gaps), each stamped by HidImuStream through the device clock model.
//
// Hot-plug: a failed read (the device was unplugged: hidraw reports POLLHUP/ENODEV) closes the
// device and returns no_device; later read()s try to reopen it every back-off period (doubling
// from reopen_backoff_min_ns to reopen_backoff_max_ns), waiting out their timeout in between, and
// once it is back the stream restarts (new clock model; seq continues). Reopening allocates
// (hidapi), so an unplugged device costs allocations on the reading thread; the steady state
// allocates nothing.
//
// Threads: start()/stop() from a control thread while no read() runs; read() from one thread;
// stats() from any.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "vio/drivers/hid_imu/hid_imu_report.hpp"
#include "vio/drivers/hid_imu/hid_imu_stream.hpp"
#include "vio/drivers/hid_imu/hid_transport.hpp"
#include "vio/hal/imu.hpp"

namespace vio::drivers {

struct HidImuConfig {
  std::string device;                           // "/dev/hidraw0" or "VVVV:PPPP[:SERIAL]"
  HidImuStreamConfig stream;                    // axes, fixed latency, clock model
  std::optional<HidImuDeviceConfig> scales;     // set: used instead of the feature report
  std::int64_t reopen_backoff_min_ns = 50'000'000;
  std::int64_t reopen_backoff_max_ns = 1'000'000'000;
};

struct HidImuStats {
  hal::ImuStats hal;                  // samples, dropped (counter gaps), read_errors, rejected
  HidImuStreamStats stream;           // the stream's own counters (restarts, clock jumps, ...)
  std::uint64_t disconnects = 0;      // reads that found the device gone
  std::uint64_t reopens = 0;          // successful reopens after a disconnect
  std::uint64_t reopen_failures = 0;  // attempts that found it still absent
  double drift_ppm = 0.0;             // device clock vs CLOCK_MONOTONIC, once estimated
};

class HidImu final : public hal::Imu {
 public:
  // Throws std::invalid_argument for a bad device text, stream configuration or back-off.
  explicit HidImu(HidImuConfig config, std::unique_ptr<HidTransport> transport = nullptr);
  ~HidImu() override;
  HidImu(const HidImu&) = delete;
  HidImu& operator=(const HidImu&) = delete;

  // ok; no_device when absent (last_error() says why); bad_data when the feature report is
  // missing or invalid and no scales are configured.
  [[nodiscard]] hal::IoStatus start() override;
  void stop() override;
  [[nodiscard]] hal::IoStatus read(std::span<hal::ImuSample> out, std::size_t& n_out,
                                   std::int64_t timeout_ns) override;
  [[nodiscard]] hal::ImuStats stats() const override;
  // Snapshot, same threads as read() (the stream counters are the reader's).
  [[nodiscard]] HidImuStats detailed_stats() const;
  // Why the last start() or reopen failed; control thread, after start() or while read() is idle.
  [[nodiscard]] const std::string& last_error() const noexcept { return last_error_; }
  [[nodiscard]] const HidImuDeviceConfig& device_config() const noexcept { return device_; }

 private:
  using Counter = std::atomic<std::uint64_t>;
  // Opens and reads the scales; sets last_error_ on failure.
  hal::IoStatus open_device();
  void mark_disconnected(std::int64_t now_ns) noexcept;

  HidImuConfig config_;
  HidDeviceSpec spec_;
  std::unique_ptr<HidTransport> transport_;
  HidImuStream stream_;
  HidImuDeviceConfig device_{};
  std::string last_error_;

  std::atomic<bool> started_{false};
  bool connected_ = false;
  std::int64_t next_probe_ns_ = 0;
  std::int64_t backoff_ns_ = 0;

  Counter samples_{0}, dropped_{0}, read_errors_{0}, rejected_{0}, disconnects_{0}, reopens_{0},
      reopen_failures_{0};
};

}  // namespace vio::drivers
