#include "vio/drivers/device_clock/device_clock_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace vio::drivers {

DeviceClockModel::DeviceClockModel(DeviceClockModelConfig config) : config_(config) {
  if (config_.window_ns <= 0 || config_.windows < 2 || config_.reset_below_ns <= 0 || config_.outlier_floor_ns < 0 ||
      !(config_.max_drift_ppm > 0.0 && config_.max_drift_ppm <= 1e5)) {
    throw std::invalid_argument(
        "DeviceClockModel: needs window_ns > 0, windows >= 2, reset_below_ns > 0, outlier_floor_ns >= 0 and "
        "max_drift_ppm in (0, 1e5]");
  }
  ring_.resize(config_.windows);
  hull_.resize(config_.windows);
}

void DeviceClockModel::reset() noexcept {
  ring_head_ = 0;
  ring_count_ = 0;
  have_offset_ = false;
  window_open_ = false;
  fitted_ = false;
  slope_ = 0.0;
}

std::int64_t DeviceClockModel::to_host_ns(std::int64_t device_ns) const noexcept {
  if (!fitted_) {
    return device_ns + running_min_y_ns_;
  }
  const double dy = slope_ * static_cast<double>(device_ns - ref_d_ns_);
  return device_ns + ref_y_ns_ + std::llround(dy);
}

bool DeviceClockModel::would_reset(std::int64_t device_ns, std::int64_t host_ns) const noexcept {
  // Latency is never negative and device time never runs backwards: otherwise the model no
  // longer holds. (Before the first fit the offset is only a running minimum: a lower y then is
  // just a less delayed report.)
  return (fitted_ && to_host_ns(device_ns) - host_ns > config_.reset_below_ns) ||
         (window_open_ && device_ns < window_start_ns_);
}

bool DeviceClockModel::observe(std::int64_t device_ns, std::int64_t host_ns) noexcept {
  ++stats_.observations;
  const std::int64_t y = host_ns - device_ns;
  bool jumped = false;
  if (would_reset(device_ns, host_ns)) {
    ++stats_.resets;
    reset();
    jumped = true;
  }
  if (!have_offset_) {
    have_offset_ = true;
    running_min_y_ns_ = y;
  } else if (!fitted_) {
    running_min_y_ns_ = std::min(running_min_y_ns_, y);
  }
  if (!window_open_) {
    window_open_ = true;
    window_start_ns_ = device_ns;
    window_min_ = {device_ns, y};
  } else {
    if (device_ns - window_start_ns_ >= config_.window_ns) {
      close_window();
      window_start_ns_ = device_ns;
      window_min_ = {device_ns, y};
    } else if (y < window_min_.y_ns) {
      window_min_ = {device_ns, y};
    }
  }
  return !jumped;
}

void DeviceClockModel::close_window() noexcept {
  ++stats_.windows_closed;
  ring_[(ring_head_ + ring_count_) % ring_.size()] = window_min_;
  if (ring_count_ < ring_.size()) {
    ++ring_count_;
  } else {
    ring_head_ = (ring_head_ + 1) % ring_.size();
  }
  if (ring_count_ >= 2) {
    fit();
  }
}

void DeviceClockModel::fit() noexcept {
  // Coordinates relative to the newest minimum, so the arithmetic stays exact enough in double.
  const Point ref = ring_[(ring_head_ + ring_count_ - 1) % ring_.size()];
  auto x_of = [&](std::size_t k) {
    return static_cast<double>(ring_[(ring_head_ + k) % ring_.size()].d_ns - ref.d_ns);
  };
  auto y_of = [&](std::size_t k) {
    return static_cast<double>(ring_[(ring_head_ + k) % ring_.size()].y_ns - ref.y_ns);
  };
  // Lower convex hull of the window minima (Andrew's monotone chain; device time increases).
  std::size_t h = 0;
  for (std::size_t k = 0; k < ring_count_; ++k) {
    while (h >= 2) {
      const std::size_t o = hull_[h - 2];
      const std::size_t a = hull_[h - 1];
      const double cross = (x_of(a) - x_of(o)) * (y_of(k) - y_of(o)) - (y_of(a) - y_of(o)) * (x_of(k) - x_of(o));
      if (cross > 0.0) {
        break;  // a turn to the left: a stays on the lower hull
      }
      --h;
    }
    hull_[h++] = k;
  }
  // Of the lines below every minimum, the one closest to them in sum (the linear programme of
  // Moon et al.) is the hull edge above the mean device time.
  double mean_x = 0.0;
  for (std::size_t k = 0; k < ring_count_; ++k) {
    mean_x += x_of(k);
  }
  mean_x /= static_cast<double>(ring_count_);
  std::size_t e = 0;
  while (e + 2 < h && x_of(hull_[e + 1]) < mean_x) {
    ++e;
  }
  const std::size_t i0 = hull_[e];
  const std::size_t i1 = hull_[e + 1];
  const double max_slope = config_.max_drift_ppm * 1e-6;
  const double b = std::clamp((y_of(i1) - y_of(i0)) / (x_of(i1) - x_of(i0)), -max_slope, max_slope);
  const double a = y_of(i0) - b * x_of(i0);  // value at the newest minimum's device time
  for (std::size_t k = 0; k < ring_count_; ++k) {
    if (y_of(k) - (a + b * x_of(k)) > static_cast<double>(config_.outlier_floor_ns)) {
      ++stats_.minima_discarded;
    }
  }
  ref_d_ns_ = ref.d_ns;
  ref_y_ns_ = ref.y_ns + std::llround(a);
  slope_ = b;
  fitted_ = true;
  ++stats_.fits;
}

}  // namespace vio::drivers
