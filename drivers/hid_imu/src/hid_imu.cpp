#include "vio/drivers/hid_imu/hid_imu.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <stdexcept>
#include <utility>

namespace vio::drivers {
namespace {

// Input reports are 22 bytes; a longer buffer keeps longer (newer-version) reports whole.
constexpr std::size_t kReadBuffer = 64;

int ms_ceil(std::int64_t ns) noexcept {
  if (ns <= 0) {
    return 0;
  }
  const std::int64_t ms = (ns + 999'999) / 1'000'000;
  return ms > INT_MAX ? INT_MAX : static_cast<int>(ms);
}

}  // namespace

HidImu::HidImu(HidImuConfig config, std::unique_ptr<HidTransport> transport)
    : config_(std::move(config)),
      spec_(parse_hid_device_spec(config_.device)),
      transport_(transport ? std::move(transport) : std::make_unique<HidapiTransport>()),
      stream_(config_.stream) {
  if (config_.reopen_backoff_min_ns <= 0 || config_.reopen_backoff_max_ns < config_.reopen_backoff_min_ns) {
    throw std::invalid_argument("HidImu '" + config_.device +
                                "': needs reopen_backoff_min_ns > 0 and reopen_backoff_max_ns >= it");
  }
  if (config_.scales && (config_.scales->gyro_scale_nrad_s == 0 || config_.scales->accel_scale_nm_s2 == 0)) {
    throw std::invalid_argument("HidImu '" + config_.device + "': configured scales must be > 0");
  }
  backoff_ns_ = config_.reopen_backoff_min_ns;
}

HidImu::~HidImu() { transport_->close(); }

hal::IoStatus HidImu::open_device() {
  if (!transport_->open(spec_, last_error_)) {
    return hal::IoStatus::no_device;
  }
  if (config_.scales) {
    device_ = *config_.scales;
  } else {
    std::array<std::uint8_t, kReadBuffer> buf{};
    buf[0] = kHidImuConfigReportId;
    const int n = transport_->get_feature(buf);
    HidImuDeviceConfig dc;
    const HidImuDecode d = n < 0 ? HidImuDecode::too_short
                                 : decode_hid_imu_config(std::span(buf.data(), static_cast<std::size_t>(n)), dc);
    if (d != HidImuDecode::ok) {
      last_error_ = "HID IMU " + to_string(spec_) + ": feature report 0x02 (scales) " +
                    (n < 0 ? std::string("not answered") : "invalid: " + std::string(to_string(d))) +
                    " (set HidImuConfig::scales for boards without it)";
      transport_->close();
      return hal::IoStatus::bad_data;
    }
    device_ = dc;
  }
  stream_.set_device_config(device_);
  stream_.restart();
  last_error_.clear();
  connected_ = true;
  return hal::IoStatus::ok;
}

hal::IoStatus HidImu::start() {
  if (started_.load(std::memory_order_acquire)) {
    return hal::IoStatus::ok;
  }
  const hal::IoStatus s = open_device();
  if (s == hal::IoStatus::ok) {
    backoff_ns_ = config_.reopen_backoff_min_ns;
    started_.store(true, std::memory_order_release);
  }
  return s;
}

void HidImu::stop() {
  started_.store(false, std::memory_order_release);
  transport_->close();
  connected_ = false;
}

void HidImu::mark_disconnected(std::int64_t now_ns) noexcept {
  transport_->close();
  connected_ = false;
  disconnects_.fetch_add(1, std::memory_order_relaxed);
  backoff_ns_ = config_.reopen_backoff_min_ns;
  next_probe_ns_ = now_ns + backoff_ns_;
}

hal::IoStatus HidImu::read(std::span<hal::ImuSample> out, std::size_t& n_out, std::int64_t timeout_ns) {
  n_out = 0;
  if (!started_.load(std::memory_order_acquire)) {
    return hal::IoStatus::not_started;
  }
  if (out.empty()) {
    return hal::IoStatus::bad_data;
  }
  const std::int64_t deadline = transport_->now_ns() + std::max<std::int64_t>(timeout_ns, 0);
  std::array<std::uint8_t, kReadBuffer> buf{};
  std::size_t pushed = 0;     // samples in out, the last (pushed - segment) not yet stamped
  std::size_t segment = 0;    // first unstamped sample
  // Stamps the pending segment; returns true when there is something to hand over.
  auto finish = [&]() noexcept {
    const std::uint64_t rejected_before = stream_.stats().rejected;
    const std::size_t kept = stream_.stamp(out.subspan(segment, pushed - segment));
    rejected_.fetch_add(stream_.stats().rejected - rejected_before, std::memory_order_relaxed);
    samples_.fetch_add(kept, std::memory_order_relaxed);
    pushed = segment + kept;
    segment = pushed;
    n_out = pushed;
    return n_out > 0;
  };
  for (;;) {
    std::int64_t now = transport_->now_ns();
    if (!connected_) {
      if (now >= next_probe_ns_) {
        if (open_device() == hal::IoStatus::ok) {
          reopens_.fetch_add(1, std::memory_order_relaxed);
          backoff_ns_ = config_.reopen_backoff_min_ns;
          continue;
        }
        reopen_failures_.fetch_add(1, std::memory_order_relaxed);
        now = transport_->now_ns();
        backoff_ns_ = std::min(2 * backoff_ns_, config_.reopen_backoff_max_ns);
        next_probe_ns_ = now + backoff_ns_;
      }
      if (now >= deadline) {
        return hal::IoStatus::no_device;
      }
      transport_->sleep_until_ns(std::min(next_probe_ns_, deadline));
      continue;
    }
    // The first report may be waited for; the rest are only what is queued already.
    const int wait_ms = pushed == 0 ? ms_ceil(deadline - now) : 0;
    const int n = transport_->read(buf, wait_ms);
    const std::int64_t rx_ns = transport_->now_ns();
    if (n < 0) {
      read_errors_.fetch_add(1, std::memory_order_relaxed);
      mark_disconnected(rx_ns);
      // Hand over what came before; the next read reports the loss.
      return finish() ? hal::IoStatus::ok : hal::IoStatus::no_device;
    }
    if (n == 0) {
      if (finish()) {
        return hal::IoStatus::ok;
      }
      if (rx_ns >= deadline) {
        return hal::IoStatus::timeout;
      }
      continue;
    }
    const std::span<const std::uint8_t> report(buf.data(), static_cast<std::size_t>(n));
    if (pushed > segment && stream_.starts_new_baseline(report, rx_ns)) {
      (void)finish();  // stamp with the old baseline before the model restarts
    }
    const std::uint64_t dropped_before = stream_.stats().dropped;
    const std::uint64_t rejected_before = stream_.stats().rejected;
    const hal::IoStatus s = stream_.push(report, rx_ns, out[pushed]);
    dropped_.fetch_add(stream_.stats().dropped - dropped_before, std::memory_order_relaxed);
    rejected_.fetch_add(stream_.stats().rejected - rejected_before, std::memory_order_relaxed);
    if (s == hal::IoStatus::ok && ++pushed == out.size() && finish() && n_out == out.size()) {
      return hal::IoStatus::ok;  // full (else stamps were rejected: room for more)
    }
  }
}

hal::ImuStats HidImu::stats() const {
  hal::ImuStats s;
  s.samples = samples_.load(std::memory_order_relaxed);
  s.dropped = dropped_.load(std::memory_order_relaxed);
  s.read_errors = read_errors_.load(std::memory_order_relaxed);
  s.rejected = rejected_.load(std::memory_order_relaxed);
  return s;
}

HidImuStats HidImu::detailed_stats() const {
  HidImuStats s;
  s.hal = stats();
  s.stream = stream_.stats();
  s.disconnects = disconnects_.load(std::memory_order_relaxed);
  s.reopens = reopens_.load(std::memory_order_relaxed);
  s.reopen_failures = reopen_failures_.load(std::memory_order_relaxed);
  s.drift_ppm = stream_.clock().drift_ppm();
  return s;
}

}  // namespace vio::drivers
