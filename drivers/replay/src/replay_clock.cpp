#include "vio/drivers/replay/replay_clock.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "vio/drivers/replay/euroc_dataset.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {

ReplayClock::ReplayClock(const ReplayClockOptions& options)
    : speed_(options.speed),
      max_speed_(options.speed == ReplayClockOptions::kMaxSpeed),
      max_imu_lead_ns_(options.max_imu_lead_ns) {
  if (!std::isfinite(options.speed) || options.speed < 0.0) {
    throw std::invalid_argument("ReplayClock: speed must be > 0 (x real time) or kMaxSpeed (0), got " +
                                std::to_string(options.speed));
  }
  if (options.max_imu_lead_ns < 0) {
    throw std::invalid_argument("ReplayClock: max_imu_lead_ns must be >= 0, got " +
                                std::to_string(options.max_imu_lead_ns));
  }
  for (auto& c : camera_next_ns_) c.store(kInfinity, std::memory_order_relaxed);
}

void ReplayClock::anchor(int64_t ds_anchor_ns) {
  if (anchored_.load(std::memory_order_acquire)) return;
  bool expected = false;
  if (anchoring_.compare_exchange_strong(expected, true, std::memory_order_acq_rel)) {
    ds_anchor_ns_ = ds_anchor_ns;
    mono_anchor_ns_ = rt::monotonic_now_ns();
    anchored_.store(true, std::memory_order_release);
    note_delivered(ds_anchor_ns);  // max-mode now_ns() starts at the dataset's start
    return;
  }
  // Another reader is anchoring right now (start() path only, never real-time): wait for it.
  while (!anchored_.load(std::memory_order_acquire)) rt::sleep_for_ns(10'000);
}

int64_t ReplayClock::monotonic_due_ns(int64_t t_ds_ns) const {
  const double offset_ns = static_cast<double>(t_ds_ns - ds_anchor_ns_) / speed_;
  return mono_anchor_ns_ + static_cast<int64_t>(offset_ns);
}

int64_t ReplayClock::now_ns() const {
  if (max_speed_ || !anchored()) return newest_delivered_ns_.load(std::memory_order_acquire);
  const double elapsed_ns = static_cast<double>(rt::monotonic_now_ns() - mono_anchor_ns_) * speed_;
  return ds_anchor_ns_ + static_cast<int64_t>(elapsed_ns);
}

void ReplayClock::sleep_until_ns(int64_t t_ns) {
  if (max_speed_ || !anchored()) return;
  (void)rt::sleep_until_ns(monotonic_due_ns(t_ns));
}

std::size_t ReplayClock::register_camera(int64_t first_frame_t_ns) {
  const std::size_t slot = cameras_.fetch_add(1, std::memory_order_acq_rel);
  if (slot >= kMaxCameras) {
    cameras_.fetch_sub(1, std::memory_order_acq_rel);
    throw std::length_error("ReplayClock: more than " + std::to_string(kMaxCameras) + " cameras");
  }
  camera_next_ns_[slot].store(first_frame_t_ns, std::memory_order_release);
  return slot;
}

int64_t ReplayClock::camera_next_ns() const {
  int64_t next = kInfinity;
  for (const auto& c : camera_next_ns_) next = std::min(next, c.load(std::memory_order_acquire));
  return next;
}

int64_t ReplayClock::imu_limit_ns() const {
  const int64_t next = camera_next_ns();
  return next > kInfinity - max_imu_lead_ns_ ? kInfinity : next + max_imu_lead_ns_;
}

void ReplayClock::note_delivered(int64_t t_ns) {
  int64_t cur = newest_delivered_ns_.load(std::memory_order_relaxed);
  while (cur < t_ns && !newest_delivered_ns_.compare_exchange_weak(cur, t_ns, std::memory_order_acq_rel)) {
  }
}

int64_t replay_start_ns(const EurocDataset& dataset) {
  int64_t t = ReplayClock::kInfinity;
  if (!dataset.imu().empty()) t = dataset.imu().front().t_ns;
  for (std::size_t c = 0; c < dataset.camera_count(); ++c) {
    const auto& frames = dataset.camera(c).frames();
    if (!frames.empty()) t = std::min(t, frames.front().t_ns);
  }
  return t == ReplayClock::kInfinity ? 0 : t;
}

}  // namespace vio::drivers
