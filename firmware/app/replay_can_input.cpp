#include "replay_can_input.hpp"

#include <algorithm>
#include <utility>

#include "vio/rt/clock.hpp"

namespace vio::firmware {
namespace {
// Max speed: how often receive() looks at the IMU's watermark; finer once it is close to the frame
// (the IMU waits there for the receiver), coarse while it is far.
constexpr std::int64_t kPollFarNs = 1'000'000;
constexpr std::int64_t kPollNearNs = 50'000;
constexpr std::int64_t kNearNs = 50'000'000;  // dataset time
}  // namespace

ReplayCanInput::ReplayCanInput(std::vector<hal::CanFrame> frames, drivers::ReplayClock& clock)
    : frames_(std::move(frames)), clock_(clock), max_speed_(clock.max_speed()) {
  if (max_speed_ && !frames_.empty()) {
    slot_ = clock_.register_camera(frames_.front().t_ns - clock_.max_imu_lead_ns());
    has_slot_ = true;
  }
}

ReplayCanInput::~ReplayCanInput() { release(); }

void ReplayCanInput::release() noexcept {
  released_.store(true, std::memory_order_release);
  if (has_slot_) clock_.publish_camera_next(slot_, drivers::ReplayClock::kInfinity);
}

void ReplayCanInput::publish_hold() noexcept {
  if (!has_slot_ || released_.load(std::memory_order_acquire)) return;
  clock_.publish_camera_next(slot_, next_ < frames_.size() ? frames_[next_].t_ns - clock_.max_imu_lead_ns()
                                                           : drivers::ReplayClock::kInfinity);
}

hal::IoStatus ReplayCanInput::send(const hal::CanFrame& /*f*/) { return hal::IoStatus::no_device; }

hal::IoStatus ReplayCanInput::receive(hal::CanFrame& out, std::int64_t timeout_ns) {
  if (delivered_) {
    // The receiver is back: the previous frame is dispatched, the IMU may go past it.
    delivered_ = false;
    ++next_;
    publish_hold();
  }
  const std::int64_t deadline = rt::monotonic_now_ns() + std::max<std::int64_t>(timeout_ns, 0);
  for (;;) {
    const std::int64_t now = rt::monotonic_now_ns();
    if (next_ >= frames_.size()) {
      if (now < deadline) rt::sleep_for_ns(deadline - now);
      return hal::IoStatus::timeout;
    }
    const std::int64_t t = frames_[next_].t_ns;
    const bool due = max_speed_ ? clock_.imu_complete_ns() >= t : clock_.anchored() && clock_.now_ns() >= t;
    if (due) {
      out = frames_[next_];
      delivered_ = true;
      rx_.fetch_add(1, std::memory_order_relaxed);
      return hal::IoStatus::ok;
    }
    if (now >= deadline) return hal::IoStatus::timeout;
    std::int64_t wake = deadline;
    if (max_speed_) {
      const std::int64_t imu = clock_.imu_complete_ns();
      wake = std::min(wake, now + (t - imu <= kNearNs ? kPollNearNs : kPollFarNs));
    } else if (clock_.anchored()) {
      wake = std::min(wake, clock_.monotonic_due_ns(t));
    } else {
      wake = std::min(wake, now + kPollFarNs);
    }
    (void)rt::sleep_until_ns(wake);
  }
}

hal::CanStats ReplayCanInput::stats() const {
  hal::CanStats s;
  s.rx_frames = rx_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::firmware
