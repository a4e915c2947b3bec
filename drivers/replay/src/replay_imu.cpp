#include "vio/drivers/replay/replay_imu.hpp"

#include <algorithm>
#include <limits>
#include <utility>

#include "vio/rt/clock.hpp"

namespace vio::drivers {

namespace {
// Max-mode poll period while waiting for the cameras. The wait ends when a camera hands out a frame,
// which moves the limit by a frame period (50 ms at 20 Hz) while the IMU already leads the next frame
// by max_imu_lead_ns (100 ms in vio-firmware), so nothing downstream waits on this period. 50 us cost
// the IMU reader 0.33 s of CPU per 20 s of data at --speed max (tools/latency-bench.sh).
constexpr int64_t kPollNs = 500'000;
// Max mode: how long the camera's next frame may stand still before the IMU breaks the wait (far
// longer than a consumer takes to release a frame, short against a replay).
constexpr int64_t kStallBreakNs = 50'000'000;
}  // namespace

ReplayImu::ReplayImu(std::shared_ptr<const EurocDataset> dataset, ReplayClock& clock)
    : dataset_(std::move(dataset)), clock_(clock) {
  publish_complete();
}

ReplayImu::~ReplayImu() { stop(); }

void ReplayImu::publish_complete() {
  const auto& rows = dataset_->imu();
  clock_.publish_imu_complete(next_ < rows.size() ? rows[next_].t_ns - 1 : ReplayClock::kInfinity);
}

void ReplayImu::count_skipped_rows() {
  // A skipped row placed before accepted row p is passed once rows 0..p have been handed out, or at
  // the end of the stream.
  const auto& skipped = dataset_->imu_csv_report().skipped_before_row;
  const std::size_t rows = dataset_->imu().size();
  std::size_t n = 0;
  while (skipped_next_ < skipped.size() && (skipped[skipped_next_] < next_ || next_ >= rows)) {
    ++skipped_next_;
    ++n;
  }
  if (n > 0) rejected_.fetch_add(n, std::memory_order_relaxed);
}

hal::IoStatus ReplayImu::start() {
  clock_.anchor(replay_start_ns(*dataset_));
  publish_complete();
  running_.store(true, std::memory_order_release);
  return hal::IoStatus::ok;
}

void ReplayImu::stop() {
  running_.store(false, std::memory_order_release);
  clock_.publish_imu_complete(ReplayClock::kInfinity);
}

hal::IoStatus ReplayImu::read(std::span<hal::ImuSample> out, std::size_t& n_out, int64_t timeout_ns) {
  n_out = 0;
  if (!running_.load(std::memory_order_acquire)) return hal::IoStatus::not_started;
  if (out.empty()) return hal::IoStatus::bad_data;
  const auto& rows = dataset_->imu();
  const int64_t deadline = rt::monotonic_now_ns() + std::max<int64_t>(timeout_ns, 0);
  for (;;) {
    if (next_ >= rows.size()) {
      count_skipped_rows();
      return hal::IoStatus::end_of_stream;
    }
    int64_t limit = clock_.max_speed() ? clock_.imu_limit_ns() : clock_.now_ns();
    // Max mode across a gap in the IMU longer than the lead: consumers release a frame only once
    // an IMU sample at or after it has come (SensorPipeline does), so frames inside the gap can hold
    // every camera buffer while the IMU waits for the camera: a deadlock. When the camera's next
    // frame has not moved for kStallBreakNs although the IMU is complete up to it, the first sample
    // after the gap goes out.
    if (clock_.max_speed() && rows[next_].t_ns > limit) {
      const int64_t cam_next = clock_.camera_next_ns();
      const int64_t now = rt::monotonic_now_ns();
      if (cam_next != stalled_camera_next_ns_) {
        stalled_camera_next_ns_ = cam_next;
        stalled_since_ns_ = now;
      } else if ((next_ == 0 || rows[next_ - 1].t_ns < cam_next) && now - stalled_since_ns_ >= kStallBreakNs) {
        limit = rows[next_].t_ns;
      }
    }
    std::size_t n = 0;
    while (n < out.size() && next_ + n < rows.size() && rows[next_ + n].t_ns <= limit) {
      const EurocImuRow& r = rows[next_ + n];
      hal::ImuSample& s = out[n];
      s.t_ns = r.t_ns;
      s.seq = next_ + n;
      s.gyro_rps = r.gyro_rps;
      s.accel_mps2 = r.accel_mps2;
      s.temperature_c = std::numeric_limits<float>::quiet_NaN();  // EuRoC records no temperature
      ++n;
    }
    if (n > 0) {
      next_ += n;
      n_out = n;
      count_skipped_rows();
      samples_.fetch_add(n, std::memory_order_relaxed);
      clock_.note_delivered(out[n - 1].t_ns);
      publish_complete();
      return hal::IoStatus::ok;
    }
    const int64_t now = rt::monotonic_now_ns();
    if (now >= deadline) return hal::IoStatus::timeout;
    const int64_t wake = clock_.max_speed() ? now + kPollNs : clock_.monotonic_due_ns(rows[next_].t_ns);
    (void)rt::sleep_until_ns(std::min(wake, deadline));
  }
}

hal::ImuStats ReplayImu::stats() const {
  hal::ImuStats s;
  s.samples = samples_.load(std::memory_order_relaxed);
  s.rejected = rejected_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::drivers
