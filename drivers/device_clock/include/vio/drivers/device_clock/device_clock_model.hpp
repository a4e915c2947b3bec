#pragma once
// DeviceClockModel: maps a device's own sample clock onto CLOCK_MONOTONIC with an affine model
// (offset + drift) fitted online from (device time, host receive time) pairs, for IMUs that
// stamp their samples but reach the host through a transport with variable latency (USB HID:
// the host polls the interrupt endpoint every 1 ms or 125 us, then a thread has to wake up).
//
// Every observation is host = device + offset + drift * device + latency, latency >= L0 > 0 and
// heavy-tailed. Averaging would bias the line by the mean latency and let congestion bend it, so
// the fit uses the lower envelope, as clock-skew estimators for one-way delay do (Moon, Skelly,
// Towsley, "Estimation and removal of clock skew from network delay measurements", INFOCOM 1999):
//   1. a min filter: the observation with the smallest y = host - device in each window of
//      window_ns device time (at 200 Hz and 0.5 s, the least delayed of 100 reports);
//   2. the lower envelope of the last `windows` window minima: of the lines lying below all of
//      them, the one with the least summed distance to them (Moon et al.'s linear programme),
//      which is the edge of their lower convex hull above their mean device time. Windows in
//      which every report was delayed (a busy bus, a stalled reader) lie above it and pull
//      nothing, unlike in a least-squares fit.
// The mapping therefore estimates host = device time + the minimum latency L0; what L0 is cannot
// be seen from the host, so the driver subtracts a configured constant (HidImuStreamConfig).
// Until two windows have closed there is no slope: the offset is the running minimum of y.
//
// An observation more than reset_below_ns *below* the line is impossible for a correct model
// (latency is never negative): the device clock jumped (reboot, re-sync); the model restarts from
// that observation and counts a reset. Drift beyond +-max_drift_ppm is clamped.
//
// Not thread-safe; observe() and to_host_ns() allocate nothing (the windows are preallocated).
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vio::drivers {

struct DeviceClockModelConfig {
  std::int64_t window_ns = 500'000'000;     // device time per min-filter window
  std::size_t windows = 32;                 // window minima in the fit (>= 2): 16 s by default
  std::int64_t reset_below_ns = 2'000'000;  // an observation this far below the line: clock jump
  std::int64_t outlier_floor_ns = 20'000;   // minima this far above the envelope count as delayed
  double max_drift_ppm = 1000.0;            // crystals: +-50 ppm; RC oscillators: ~1 %, use 2e4
};

struct DeviceClockModelStats {
  std::uint64_t observations = 0;
  std::uint64_t windows_closed = 0;
  std::uint64_t fits = 0;
  std::uint64_t resets = 0;            // clock jumps detected (not counting reset() calls)
  std::uint64_t minima_discarded = 0;  // per fit, window minima > outlier_floor_ns above the envelope
};

class DeviceClockModel {
 public:
  // Throws std::invalid_argument for window_ns <= 0, windows < 2, reset_below_ns <= 0,
  // outlier_floor_ns < 0 or max_drift_ppm outside (0, 1e5].
  explicit DeviceClockModel(DeviceClockModelConfig config = {});

  // Adds one pair: device_ns the device's sample time (unwrapped, in ns, increasing), host_ns the
  // host's receive time. Returns false when the pair revealed a clock jump (the model restarted).
  bool observe(std::int64_t device_ns, std::int64_t host_ns) noexcept;
  // True when observe(device_ns, host_ns) would restart the model (a clock jump).
  [[nodiscard]] bool would_reset(std::int64_t device_ns, std::int64_t host_ns) const noexcept;
  // Host time for a device time; valid() must be true.
  [[nodiscard]] std::int64_t to_host_ns(std::int64_t device_ns) const noexcept;
  [[nodiscard]] bool valid() const noexcept { return have_offset_; }
  // True once the line has a slope (two windows closed).
  [[nodiscard]] bool has_drift() const noexcept { return fitted_; }
  [[nodiscard]] double drift_ppm() const noexcept { return slope_ * 1e6; }
  [[nodiscard]] const DeviceClockModelStats& stats() const noexcept { return stats_; }
  // Forgets everything (a reopened device); counters are kept.
  void reset() noexcept;

 private:
  struct Point {
    std::int64_t d_ns = 0;
    std::int64_t y_ns = 0;  // host - device
  };
  void close_window() noexcept;
  void fit() noexcept;

  DeviceClockModelConfig config_;
  std::vector<Point> ring_;
  std::vector<std::size_t> hull_;  // lower-hull indices into the ring (fit scratch)
  std::size_t ring_head_ = 0, ring_count_ = 0;

  bool have_offset_ = false;
  bool window_open_ = false;
  std::int64_t window_start_ns_ = 0;
  Point window_min_{};
  std::int64_t running_min_y_ns_ = 0;

  bool fitted_ = false;
  std::int64_t ref_d_ns_ = 0;   // the line: y = ref_y_ns_ + slope_ * (d - ref_d_ns_)
  std::int64_t ref_y_ns_ = 0;
  double slope_ = 0.0;

  DeviceClockModelStats stats_;
};

}  // namespace vio::drivers
