#include "vio/drivers/replay/replay_camera.hpp"

#include <algorithm>
#include <exception>
#include <new>
#include <stdexcept>
#include <utility>

#include "vio/drivers/replay/euroc_format_error.hpp"
#include "vio/rt/clock.hpp"

namespace vio::drivers {

namespace {
// Poll period of the waits that have no deadline of their own (a buffer to free up, the loader to
// catch up, the IMU watermark). A frame period is 25-50 ms, so 100 us costs nothing in latency.
constexpr int64_t kPollNs = 100'000;
// acquire() in max mode: a wait for the loader or the IMU watermark. The consumer normally has frames
// queued (up to buffer_count), and when it has none a frame reaches it at most 0.5 ms late against
// 10+ ms of front-end work per 752x480 frame; 100 us cost the reader 0.22 s of CPU per 20 s of data
// at --speed max (tools/latency-bench.sh).
constexpr int64_t kMaxSpeedAcquirePollNs = 500'000;
}  // namespace

ReplayCamera::ReplayCamera(std::shared_ptr<const EurocDataset> dataset, ReplayClock& clock,
                           const ReplayCameraOptions& options)
    : dataset_(std::move(dataset)), clock_(clock), options_(options) {
  if (options_.camera >= dataset_->camera_count()) {
    throw std::invalid_argument("ReplayCamera: dataset '" + dataset_->mav0().string() + "' has no cam" +
                                std::to_string(options_.camera));
  }
  if (options_.buffer_count < 2 || options_.buffer_count > ReplayCameraOptions::kMaxBuffers) {
    throw std::invalid_argument("ReplayCamera: buffer_count must be in 2.." +
                                std::to_string(ReplayCameraOptions::kMaxBuffers) + ", got " +
                                std::to_string(options_.buffer_count));
  }
  if (cam().frames().size() >= UINT32_MAX) throw std::invalid_argument("ReplayCamera: too many frames");
  if (options_.stereo) {
    if (options_.camera != 0 || dataset_->camera_count() < 2) {
      throw std::invalid_argument("ReplayCamera: stereo needs cam0 and cam1; dataset '" + dataset_->mav0().string() +
                                  "' has " + std::to_string(dataset_->camera_count()) + " camera(s)");
    }
    const EurocCamera& c1 = dataset_->camera(1);
    if (c1.info().width_px != cam().info().width_px || c1.info().height_px != cam().info().height_px) {
      throw std::invalid_argument("ReplayCamera: stereo needs cam0 and cam1 of one size");
    }
    // Both lists are in time order: pair equal stamps in one pass.
    const auto& f0 = cam().frames();
    const auto& f1 = c1.frames();
    pair_.assign(f0.size(), kNoPair);
    std::size_t j = 0;
    for (std::size_t k = 0; k < f0.size(); ++k) {
      while (j < f1.size() && f1[j].t_ns < f0[k].t_ns) ++j;
      if (j < f1.size() && f1[j].t_ns == f0[k].t_ns) pair_[k] = static_cast<std::uint32_t>(j);
    }
  }
  const auto& frames = cam().frames();
  slot_ = clock_.register_camera(frames.empty() ? ReplayClock::kInfinity : frames.front().t_ns);
}

ReplayCamera::~ReplayCamera() {
  stop();
  if (ready_) drain_ready();
}

void ReplayCamera::set_error(const std::string& message) {
  const std::lock_guard<std::mutex> lock(error_mutex_);
  last_error_ = message;
}

std::string ReplayCamera::last_error() const {
  const std::lock_guard<std::mutex> lock(error_mutex_);
  return last_error_;
}

// Control thread, loader stopped: frames decoded but not handed out go back, and the loader will
// decode them again from the earliest one.
void ReplayCamera::drain_ready() {
  bool first = true;
  while (Ready* r = ready_->front()) {
    if (first) load_next_ = r->frame;
    first = false;
    (void)pool_->release(r->buffer);
    ready_->pop();
  }
}

hal::IoStatus ReplayCamera::start() {
  if (running_.load(std::memory_order_acquire)) return hal::IoStatus::ok;
  if (!pool_) {
    const EurocCameraInfo& info = cam().info();
    const std::size_t bytes = static_cast<std::size_t>(info.width_px) * static_cast<std::size_t>(info.height_px) *
                              (options_.stereo ? 2U : 1U);
    try {
      pool_ = std::make_unique<rt::BufferPool>(options_.buffer_count, bytes);
      ready_ = std::make_unique<rt::SpscRing<Ready, kRingSize>>();
      held_ = std::make_unique<std::atomic<bool>[]>(options_.buffer_count);
    } catch (const std::exception& e) {
      set_error(std::string("ReplayCamera: cannot allocate the buffer pool: ") + e.what());
      pool_.reset();
      ready_.reset();
      return hal::IoStatus::io_error;
    }
    for (std::uint32_t i = 0; i < options_.buffer_count; ++i) held_[i].store(false, std::memory_order_relaxed);
  }
  drain_ready();
  clock_.anchor(replay_start_ns(*dataset_));
  // Restate which frame comes next (stop() had released the IMU from waiting for this camera).
  const auto& frames = cam().frames();
  clock_.publish_camera_next(slot_, load_next_ < frames.size() ? frames[load_next_].t_ns : ReplayClock::kInfinity);
  stop_loader_.store(false, std::memory_order_release);
  loader_done_.store(false, std::memory_order_release);
  try {
    loader_ = std::thread([this] { loader_main(); });
  } catch (const std::exception& e) {
    set_error(std::string("ReplayCamera: cannot start the loader thread: ") + e.what());
    return hal::IoStatus::io_error;
  }
  running_.store(true, std::memory_order_release);
  return hal::IoStatus::ok;
}

void ReplayCamera::stop() {
  running_.store(false, std::memory_order_release);
  stop_loader_.store(true, std::memory_order_release);
  if (loader_.joinable()) loader_.join();
  clock_.publish_camera_next(slot_, ReplayClock::kInfinity);  // stop constraining the IMU
}

void ReplayCamera::loader_main() {
  const auto& frames = cam().frames();
  const bool max_speed = clock_.max_speed();
  while (load_next_ < frames.size() && !stop_loader_.load(std::memory_order_acquire)) {
    const std::size_t k = load_next_;
    const int64_t due_mono = max_speed ? 0 : clock_.monotonic_due_ns(frames[k].t_ns);
    std::optional<std::uint32_t> buffer = pool_->try_acquire();
    bool dropped = false;
    while (!buffer) {
      if (stop_loader_.load(std::memory_order_acquire)) break;
      if (!max_speed && rt::monotonic_now_ns() >= due_mono) {
        dropped = true;  // frame k is due and there is nowhere to put it: a real camera loses it
        break;
      }
      (void)rt::sleep_for_ns(kPollNs);
      buffer = pool_->try_acquire();
    }
    if (dropped) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      ++load_next_;
      continue;
    }
    if (!buffer) break;  // stopping
    try {
      const std::span<std::uint8_t> dst = pool_->buffer(*buffer);
      if (options_.stereo) {
        if (pair_[k] == kNoPair) {
          throw EurocFormatError((cam().folder() / "data.csv").string() + ": frame " + std::to_string(frames[k].t_ns) +
                                 " has no cam1 image of the same stamp (stereo replay pairs by timestamp)");
        }
        const std::size_t half = dst.size() / 2;
        cam().load_image_into(k, dst.first(half));
        dataset_->camera(1).load_image_into(pair_[k], dst.subspan(half));
      } else {
        cam().load_image_into(k, dst);
      }
    } catch (const std::exception& e) {  // EurocFormatError, cv::Exception, bad_alloc
      (void)pool_->release(*buffer);
      errors_.fetch_add(1, std::memory_order_relaxed);
      set_error(e.what());
      ++load_next_;
      continue;
    }
    // Never full: every queued entry owns one of the buffer_count <= kRingSize buffers.
    (void)ready_->try_push(Ready{static_cast<std::uint32_t>(k), *buffer});
    ++load_next_;
  }
  if (load_next_ >= frames.size()) loader_done_.store(true, std::memory_order_release);
}

hal::IoStatus ReplayCamera::acquire(hal::Frame& out, int64_t timeout_ns) {
  if (!running_.load(std::memory_order_acquire)) return hal::IoStatus::not_started;
  const auto& frames = cam().frames();
  const EurocCameraInfo& info = cam().info();
  const int64_t deadline = rt::monotonic_now_ns() + std::max<int64_t>(timeout_ns, 0);
  for (;;) {
    const int64_t now = rt::monotonic_now_ns();
    int64_t wake = now + (clock_.max_speed() ? kMaxSpeedAcquirePollNs : kPollNs);
    if (const Ready* r = ready_->front()) {
      const int64_t t_ns = frames[r->frame].t_ns;
      bool due = false;
      if (clock_.max_speed()) {
        // Tell the IMU which frame we wait for (frames the loader skipped are not waited for).
        clock_.publish_camera_next(slot_, t_ns);
        due = clock_.imu_complete_ns() >= t_ns;
      } else {
        const int64_t due_mono = clock_.monotonic_due_ns(t_ns);
        due = now >= due_mono;
        wake = due_mono;
      }
      if (due) {
        const Ready ready = *r;
        ready_->pop();
        held_[ready.buffer].store(true, std::memory_order_release);
        const auto bytes = pool_->buffer(ready.buffer);
        out.info.t_ns = t_ns;
        out.info.seq = ready.frame;
        out.info.exposure_us = 0;  // EuRoC does not record exposure
        out.info.gain = 1.0F;
        out.info.width = static_cast<std::uint32_t>(info.width_px);
        out.info.height = static_cast<std::uint32_t>(info.height_px);
        out.info.stride_bytes = out.info.width;
        out.info.format = hal::PixelFormat::grey8;
        out.info.views = options_.stereo ? 2 : 1;
        out.info.view_offset_bytes = options_.stereo ? out.info.width * out.info.height : 0U;
        out.buffer_index = ready.buffer;
        out.data = bytes.data();
        out.size_bytes = bytes.size();
        frames_.fetch_add(1, std::memory_order_relaxed);
        clock_.note_delivered(t_ns);
        clock_.publish_camera_next(slot_, ready.frame + 1U < frames.size() ? frames[ready.frame + 1U].t_ns
                                                                          : ReplayClock::kInfinity);
        return hal::IoStatus::ok;
      }
    } else if (loader_done_.load(std::memory_order_acquire) && ready_->front() == nullptr) {
      clock_.publish_camera_next(slot_, ReplayClock::kInfinity);
      return hal::IoStatus::end_of_stream;
    }
    if (now >= deadline) return hal::IoStatus::timeout;
    (void)rt::sleep_until_ns(std::min(wake, deadline));
  }
}

void ReplayCamera::release(std::uint32_t buffer_index) {
  if (!held_ || buffer_index >= options_.buffer_count ||
      !held_[buffer_index].exchange(false, std::memory_order_acq_rel)) {
    errors_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  (void)pool_->release(buffer_index);
}

hal::CameraStats ReplayCamera::stats() const {
  hal::CameraStats s;
  s.frames = frames_.load(std::memory_order_relaxed);
  s.dropped = dropped_.load(std::memory_order_relaxed);
  s.errors = errors_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::drivers
