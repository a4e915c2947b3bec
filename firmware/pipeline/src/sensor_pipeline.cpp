#include "vio/firmware/sensor_pipeline.hpp"

#include <algorithm>
#include <array>
#include <span>
#include <utility>

#include "vio/rt/clock.hpp"
#include "vio/rt/spsc_ring.hpp"

namespace vio::firmware {
namespace {

// Ring sizes: the IMU ring holds 20 s at 200 Hz so a slow estimator start never drops samples; the
// frame ring is bounded by the driver's buffer pool anyway (a held frame is a held buffer).
constexpr std::size_t kImuRingSize = 4096;
constexpr std::size_t kFrameRingSize = 32;
constexpr std::int64_t kReadTimeoutNs = 20 * rt::kNsPerMs;
constexpr std::int64_t kFullRingBackoffNs = 50 * rt::kNsPerUs;
constexpr std::int64_t kIdleBackoffNs = 200 * rt::kNsPerUs;
// Lossless mode (a replay at maximum speed) has no latency to keep, only throughput: the publisher's
// wait for the estimator polls every 1 ms. At 50 us it cost the publisher 0.4 s of CPU per 20 s of
// data (tools/latency-bench.sh), taken from the front end on a 2-core machine; the publish ring
// holds 20 s, so a 1 ms period never holds the IMU reader back.
constexpr std::int64_t kLosslessPublisherWaitNs = 1 * rt::kNsPerMs;
constexpr std::int64_t kBarrierPollNs = 100 * rt::kNsPerUs;
// A driver error (the driver counts it and recovers): do not spin on it.
constexpr std::int64_t kDriverErrorBackoffNs = 1 * rt::kNsPerMs;

struct QueuedFrame {
  hal::Frame frame;
  std::int64_t acquired_mono_ns = 0;
};

struct QueuedImu {
  hal::ImuSample sample;
  std::int64_t read_mono_ns = 0;
};

// A frame stage's result on its way to the estimator.
struct QueuedResult {
  std::int64_t t_ns = 0;             // the frame's time stamp
  std::uint32_t slot = 0;            // the stage's result slot
  std::int64_t stage_wall_ns = 0;    // time the stage spent on it
  std::int64_t stage_cpu_ns = 0;
};
// Holds every slot there can be, so handing a result on never waits.
constexpr std::size_t kResultRingSize = 2 * FrameStage::kMaxSlots;

}  // namespace

struct SensorPipeline::Rings {
  rt::SpscRing<hal::ImuSample, kImuRingSize> imu;
  rt::SpscRing<QueuedFrame, kFrameRingSize> frames;
  rt::SpscRing<QueuedImu, kImuRingSize> publish;
  // Only with a frame stage: its own copy of the IMU, its results, and the slots given back.
  rt::SpscRing<hal::ImuSample, kImuRingSize> stage_imu;
  rt::SpscRing<QueuedResult, kResultRingSize> results;
  rt::SpscRing<std::uint32_t, kResultRingSize> free_slots;
};

SensorPipeline::SensorPipeline(hal::Imu& imu, hal::Camera& camera, SampleSink& sink, SensorPipelineConfig config,
                               ImuObserver* publisher)
    : imu_(imu),
      camera_(camera),
      sink_(sink),
      publisher_(publisher),
      config_(std::move(config)),
      rings_(std::make_unique<Rings>()) {}

SensorPipeline::~SensorPipeline() { stop(); }

std::string SensorPipeline::start() {
  if (!threads_.empty()) return "pipeline already started";
  // Threads first, drivers second: a thread's start-up (creation, stack pre-fault, locking its
  // memory) takes milliseconds, and samples that fall due meanwhile would open every run with a
  // latency spike. The threads wait at a barrier until the drivers run.
  FrameStage* const stage = config_.frame_stage;
  if (stage != nullptr) {
    const std::size_t slots = stage->slot_count();
    if (slots == 0 || slots > FrameStage::kMaxSlots) {
      return "frame stage has " + std::to_string(slots) + " result slots, expected 1.." +
             std::to_string(FrameStage::kMaxSlots);
    }
    // Before the threads exist: their start happens after these pushes.
    for (std::uint32_t k = 0; k < slots; ++k) rings_->free_slots.try_push(k);
  } else {
    frontend_done_.store(true, std::memory_order_release);
  }
  const std::size_t n_threads = (publisher_ != nullptr ? 4 : 3) + (stage != nullptr ? 1 : 0);
  threads_.reserve(n_threads);
  threads_.emplace_back(config_.estimator_thread, [this](rt::StopToken t) { estimator_main(t); });
  if (stage != nullptr) {
    threads_.emplace_back(config_.frontend_thread, [this](rt::StopToken t) { frontend_main(t); });
  }
  if (publisher_ != nullptr) {
    threads_.emplace_back(config_.publisher_thread, [this](rt::StopToken t) { publisher_main(t); });
  } else {
    publisher_done_.store(true, std::memory_order_release);
  }
  threads_.emplace_back(config_.imu_thread, [this](rt::StopToken t) { imu_main(t); });
  threads_.emplace_back(config_.camera_thread, [this](rt::StopToken t) { camera_main(t); });
  while (threads_ready_.load(std::memory_order_acquire) < n_threads) rt::sleep_for_ns(kBarrierPollNs);

  std::string error;
  if (const hal::IoStatus st = imu_.start(); st != hal::IoStatus::ok) {
    error = std::string("IMU did not start: ") + hal::to_string(st);
  } else if (const hal::IoStatus sc = camera_.start(); sc != hal::IoStatus::ok) {
    imu_.stop();
    error = std::string("camera did not start: ") + hal::to_string(sc);
  }
  if (!error.empty()) {
    for (auto& t : threads_) t.request_stop();
    go_.store(true, std::memory_order_release);
    for (auto& t : threads_) t.join();
    threads_.clear();
    return error;
  }
  drivers_started_ = true;
  go_.store(true, std::memory_order_release);
  return {};
}

// Each thread: announce readiness, then wait for the drivers (or a stop) before its loop.
bool SensorPipeline::wait_for_go(rt::StopToken stop) noexcept {
  threads_ready_.fetch_add(1, std::memory_order_acq_rel);
  while (!go_.load(std::memory_order_acquire)) rt::sleep_for_ns(kBarrierPollNs);
  return !stop.stop_requested();
}

// Lock-free: an increment and, when the publisher sleeps in wait(), one futex wake (libstdc++ skips
// the system call when nobody waits).
void SensorPipeline::wake_publisher() noexcept {
  publish_seq_.fetch_add(1, std::memory_order_release);
  publish_seq_.notify_one();
}

void SensorPipeline::stop() {
  for (auto& t : threads_) t.request_stop();
  wake_publisher();  // a publisher waiting for a sample sees the stop
  for (auto& t : threads_) {
    if (t.joinable()) t.join();
  }
  if (drivers_started_) {
    camera_.stop();
    imu_.stop();
    drivers_started_ = false;
  }
  // Frames still queued were never handed on: give their buffers back.
  QueuedFrame q;
  while (rings_->frames.try_pop(q)) camera_.release(q.frame.buffer_index);
}

namespace {
struct SteadyStateScope {
  explicit SteadyStateScope(void (*hook)(bool)) : hook_(hook) {
    if (hook_ != nullptr) hook_(true);
  }
  ~SteadyStateScope() {
    if (hook_ != nullptr) hook_(false);
  }
  SteadyStateScope(const SteadyStateScope&) = delete;
  SteadyStateScope& operator=(const SteadyStateScope&) = delete;
  void (*hook_)(bool);
};
}  // namespace

// Pushes v; a full ring makes a lossless pipeline wait and a live one drop (counted).
template <class Ring, class T>
void SensorPipeline::push_or_count(Ring& ring, const T& v, std::atomic<std::uint64_t>& dropped, rt::StopToken stop) {
  while (!ring.try_push(v)) {
    if (!config_.lossless || stop.stop_requested()) {
      dropped.fetch_add(1, std::memory_order_relaxed);
      return;
    }
    rt::sleep_for_ns(kFullRingBackoffNs);
  }
}

void SensorPipeline::publisher_main(rt::StopToken stop) {
  if (!wait_for_go(stop)) return;
  const SteadyStateScope steady(config_.steady_state_hook);
  while (!stop.stop_requested()) {
    loops_[3].fetch_add(1, std::memory_order_relaxed);
    const bool imu_done = imu_done_.load(std::memory_order_acquire);
    // Read before looking at the ring: a push after this read changes it, so the wait below cannot
    // miss a sample.
    const std::uint32_t seen = publish_seq_.load(std::memory_order_acquire);
    QueuedImu* q = rings_->publish.front();
    if (q == nullptr) {
      if (imu_done) break;
      // Woken by the IMU thread's push (or the end, or stop()). Polling every 50 us instead cost this
      // SCHED_FIFO thread a quarter of a core at 1x (14-16 s CPU per 60 s replay, tools/latency-bench.sh),
      // taken from everything below it; the wake-up itself is a futex, no lock.
      publish_seq_.wait(seen, std::memory_order_acquire);
      continue;
    }
    // A replay at maximum speed has no clock to keep the publisher behind the estimator, and an
    // unthrottled publisher runs seconds of sensor time ahead of it, pairing samples with states
    // (and statuses) from long before them. Lossless mode therefore waits until the estimator has
    // taken a later sample (so every frame up to this one is in), as on the board where the only
    // lag is the estimator's processing time.
    if (config_.lossless && estimator_imu_t_ns_.load(std::memory_order_acquire) <= q->sample.t_ns &&
        !estimator_drained_.load(std::memory_order_acquire)) {
      rt::sleep_for_ns(kLosslessPublisherWaitNs);
      continue;
    }
    publisher_->on_imu(q->sample, q->read_mono_ns);
    imu_published_.fetch_add(1, std::memory_order_relaxed);
    rings_->publish.pop();
  }
  publisher_done_.store(true, std::memory_order_release);
  exited_[3].store(true, std::memory_order_release);
  cpu_ns_[3].store(rt::thread_cpu_time_ns(), std::memory_order_relaxed);
}

void SensorPipeline::imu_main(rt::StopToken stop) {
  if (!wait_for_go(stop)) return;
  std::array<hal::ImuSample, 64> batch{};
  const SteadyStateScope steady(config_.steady_state_hook);
  while (!stop.stop_requested()) {
    loops_[1].fetch_add(1, std::memory_order_relaxed);
    std::size_t n = 0;
    const hal::IoStatus s = imu_.read(std::span<hal::ImuSample>(batch), n, kReadTimeoutNs);
    if (s == hal::IoStatus::end_of_stream) break;
    if (s != hal::IoStatus::ok) {
      if (s != hal::IoStatus::timeout) rt::sleep_for_ns(kDriverErrorBackoffNs);
      // The publisher's loop keeps turning while the IMU is silent (at the read timeout's pace), so
      // the health check sees it alive and judges the IMU by its own thread.
      wake_publisher();
      continue;  // an error the driver counts and recovers from
    }
    const std::int64_t read_mono_ns = rt::monotonic_now_ns();
    imu_in_.fetch_add(n, std::memory_order_relaxed);
    for (std::size_t k = 0; k < n; ++k) {
      if (config_.tap != nullptr) config_.tap->on_imu_read(batch[k]);
      // The publisher first: it is the latency-critical consumer.
      if (publisher_ != nullptr) {
        push_or_count(rings_->publish, QueuedImu{batch[k], read_mono_ns}, imu_publish_dropped_, stop);
        wake_publisher();
      }
      push_or_count(rings_->imu, batch[k], imu_ring_dropped_, stop);
      if (config_.frame_stage != nullptr) push_or_count(rings_->stage_imu, batch[k], imu_ring_dropped_, stop);
    }
  }
  imu_done_.store(true, std::memory_order_release);
  wake_publisher();
  exited_[1].store(true, std::memory_order_release);
  cpu_ns_[1].store(rt::thread_cpu_time_ns(), std::memory_order_relaxed);
}

void SensorPipeline::camera_main(rt::StopToken stop) {
  if (!wait_for_go(stop)) return;
  const SteadyStateScope steady(config_.steady_state_hook);
  while (!stop.stop_requested()) {
    loops_[2].fetch_add(1, std::memory_order_relaxed);
    QueuedFrame q;
    const hal::IoStatus s = camera_.acquire(q.frame, kReadTimeoutNs);
    if (s == hal::IoStatus::end_of_stream) break;
    if (s != hal::IoStatus::ok) {
      if (s != hal::IoStatus::timeout) rt::sleep_for_ns(kDriverErrorBackoffNs);
      continue;
    }
    q.acquired_mono_ns = rt::monotonic_now_ns();
    frames_in_.fetch_add(1, std::memory_order_relaxed);
    if (config_.tap != nullptr) config_.tap->on_frame_acquired(q.frame);
    while (!rings_->frames.try_push(q)) {
      if (!config_.lossless || stop.stop_requested()) {
        camera_.release(q.frame.buffer_index);
        frames_ring_dropped_.fetch_add(1, std::memory_order_relaxed);
        break;
      }
      rt::sleep_for_ns(kFullRingBackoffNs);
    }
  }
  camera_done_.store(true, std::memory_order_release);
  exited_[2].store(true, std::memory_order_release);
  cpu_ns_[2].store(rt::thread_cpu_time_ns(), std::memory_order_relaxed);
}

// The front end's thread: the same merge as the estimator's (a frame once the IMU covers it), with
// the stage in place of the sink; the frame waits while every result slot is still at the estimator.
void SensorPipeline::frontend_main(rt::StopToken stop) {
  FrameStage& stage = *config_.frame_stage;
  std::int64_t last_imu_t_ns = INT64_MIN;
  std::int64_t last_frame_t_ns = INT64_MIN;
  if (!wait_for_go(stop)) {
    frontend_done_.store(true, std::memory_order_release);
    return;
  }
  const SteadyStateScope steady(config_.steady_state_hook);
  while (!stop.stop_requested()) {
    loops_[4].fetch_add(1, std::memory_order_relaxed);
    bool progressed = false;
    const bool imu_done = imu_done_.load(std::memory_order_acquire);
    const bool camera_done = camera_done_.load(std::memory_order_acquire);
    QueuedFrame* qf = rings_->frames.front();
    const std::int64_t frame_t_ns = qf != nullptr ? qf->frame.info.t_ns : INT64_MAX;
    // The estimator holds its IMU at this frame too, until the result for it comes (as it would
    // with the frame itself): a sink must not run ahead of frames still being processed.
    stage_front_t_ns_.store(frame_t_ns, std::memory_order_release);
    while (hal::ImuSample* s = rings_->stage_imu.front()) {
      if (last_imu_t_ns >= frame_t_ns) break;
      if (s->t_ns > last_imu_t_ns) {  // the estimator counts the out-of-order ones
        last_imu_t_ns = s->t_ns;
        stage.on_imu(*s);
      }
      rings_->stage_imu.pop();
      progressed = true;
    }
    const std::uint32_t* slot = rings_->free_slots.front();
    if (qf != nullptr && slot != nullptr && (last_imu_t_ns >= frame_t_ns || imu_done)) {
      const std::int64_t t0 = rt::monotonic_now_ns();
      frame_handoff_ns_.record(t0 - qf->acquired_mono_ns);
      if (frame_t_ns <= last_frame_t_ns) {
        out_of_order_.fetch_add(1, std::memory_order_relaxed);
      } else {
        last_frame_t_ns = frame_t_ns;
        const std::int64_t cpu0_ns = rt::thread_cpu_time_ns();
        stage.process(qf->frame, *slot);
        const std::int64_t wall_ns = rt::monotonic_now_ns() - t0;
        frame_stage_ns_.record(wall_ns);
        rings_->results.try_push(QueuedResult{frame_t_ns, *slot, wall_ns, rt::thread_cpu_time_ns() - cpu0_ns});
        rings_->free_slots.pop();
      }
      camera_.release(qf->frame.buffer_index);
      rings_->frames.pop();
      progressed = true;
    }
    if (!progressed) {
      if (imu_done && camera_done && rings_->frames.empty() && rings_->stage_imu.empty()) break;
      rt::sleep_for_ns(kIdleBackoffNs);
    }
  }
  frontend_done_.store(true, std::memory_order_release);
  exited_[4].store(true, std::memory_order_release);
  cpu_ns_[4].store(rt::thread_cpu_time_ns(), std::memory_order_relaxed);
}

// Merges the two rings. IMU samples go on as soon as they arrive (never held back for a frame
// still in flight: the camera's latency is larger than the IMU's), except that once the IMU has
// covered the frame at the front, later samples wait for it; a frame goes on once a sample at or
// after its time was handed on (or the IMU ended), so the sink always has the IMU up to a frame.
void SensorPipeline::estimator_main(rt::StopToken stop) {
  std::int64_t last_imu_t_ns = INT64_MIN;
  std::int64_t last_frame_t_ns = INT64_MIN;
  const bool staged = config_.frame_stage != nullptr;
  if (!wait_for_go(stop)) return;
  const SteadyStateScope steady(config_.steady_state_hook);
  while (!stop.stop_requested()) {
    loops_[0].fetch_add(1, std::memory_order_relaxed);
    bool progressed = false;
    // Read the done flags before looking at the rings: a reader sets its flag after its last push.
    const bool imu_done = imu_done_.load(std::memory_order_acquire);
    // Frames come from the camera ring, or as results from the front-end thread.
    const bool camera_done =
        camera_done_.load(std::memory_order_acquire) && frontend_done_.load(std::memory_order_acquire);
    QueuedFrame* qf = staged ? nullptr : rings_->frames.front();
    QueuedResult* qr = staged ? rings_->results.front() : nullptr;
    const std::int64_t frame_t_ns = qf != nullptr ? qf->frame.info.t_ns : qr != nullptr ? qr->t_ns : INT64_MAX;
    const std::int64_t hold_t_ns =
        staged ? std::min(frame_t_ns, stage_front_t_ns_.load(std::memory_order_acquire)) : frame_t_ns;
    // IMU samples go first until one at or after the front frame's time has been handed on.
    while (hal::ImuSample* s = rings_->imu.front()) {
      if (last_imu_t_ns >= hold_t_ns) break;
      if (s->t_ns <= last_imu_t_ns) {
        out_of_order_.fetch_add(1, std::memory_order_relaxed);
      } else {
        last_imu_t_ns = s->t_ns;
        sink_.on_imu(*s);
        imu_processed_.fetch_add(1, std::memory_order_relaxed);
        estimator_imu_t_ns_.store(last_imu_t_ns, std::memory_order_release);
      }
      rings_->imu.pop();
      progressed = true;
    }
    if (qr != nullptr && (last_imu_t_ns >= frame_t_ns || imu_done)) {
      // The front-end thread already refused frames out of order; its results are in time order.
      const std::int64_t t0 = rt::monotonic_now_ns();
      const std::int64_t cpu0_ns = rt::thread_cpu_time_ns();
      sink_.on_frame_result(qr->t_ns, qr->slot);
      frame_processing_ns_.record(qr->stage_wall_ns + rt::monotonic_now_ns() - t0);
      frame_cpu_ns_.record(qr->stage_cpu_ns + rt::thread_cpu_time_ns() - cpu0_ns);
      frames_processed_.fetch_add(1, std::memory_order_relaxed);
      rings_->free_slots.try_push(qr->slot);  // never full: it holds every slot there is
      rings_->results.pop();
      progressed = true;
    }
    if (qf != nullptr && (last_imu_t_ns >= frame_t_ns || imu_done)) {
      const std::int64_t t0 = rt::monotonic_now_ns();
      frame_handoff_ns_.record(t0 - qf->acquired_mono_ns);
      if (frame_t_ns <= last_frame_t_ns) {
        out_of_order_.fetch_add(1, std::memory_order_relaxed);
      } else {
        last_frame_t_ns = frame_t_ns;
        const std::int64_t cpu0_ns = rt::thread_cpu_time_ns();
        sink_.on_frame(qf->frame);
        frame_processing_ns_.record(rt::monotonic_now_ns() - t0);
        frame_cpu_ns_.record(rt::thread_cpu_time_ns() - cpu0_ns);
        frames_processed_.fetch_add(1, std::memory_order_relaxed);
      }
      camera_.release(qf->frame.buffer_index);
      rings_->frames.pop();
      progressed = true;
    }
    if (!progressed) {
      // Staged, the camera ring is the front end's (it is empty once that thread is done).
      const bool drained = imu_done && camera_done && rings_->imu.empty() &&
                           (staged ? rings_->results.empty() : rings_->frames.empty());
      if (drained) estimator_drained_.store(true, std::memory_order_release);
      if (drained && publisher_done_.load(std::memory_order_acquire)) {
        finished_.store(true, std::memory_order_release);
        break;
      }
      rt::sleep_for_ns(kIdleBackoffNs);
    }
  }
  exited_[0].store(true, std::memory_order_release);
  cpu_ns_[0].store(rt::thread_cpu_time_ns(), std::memory_order_relaxed);
}

SensorPipelineStats SensorPipeline::stats() const {
  SensorPipelineStats s;
  const hal::ImuStats imu = imu_.stats();
  const hal::CameraStats cam = camera_.stats();
  s.imu_in = imu_in_.load(std::memory_order_relaxed);
  s.imu_dropped = imu.dropped + imu_ring_dropped_.load(std::memory_order_relaxed);
  s.frames_in = frames_in_.load(std::memory_order_relaxed);
  s.frames_dropped = cam.dropped + frames_ring_dropped_.load(std::memory_order_relaxed);
  s.frames_processed = frames_processed_.load(std::memory_order_relaxed);
  s.imu_processed = imu_processed_.load(std::memory_order_relaxed);
  s.out_of_order = out_of_order_.load(std::memory_order_relaxed);
  s.imu_published = imu_published_.load(std::memory_order_relaxed);
  s.imu_publish_dropped = imu_publish_dropped_.load(std::memory_order_relaxed);
  s.imu_dropped += s.imu_publish_dropped;
  for (std::size_t k = 0; k < kThreadKinds; ++k) {
    if (!thread_runs(k)) continue;
    s.thread_cpu.push_back(
        {thread_name(k), static_cast<double>(cpu_ns_[k].load(std::memory_order_relaxed)) * 1e-9});
  }
  for (const auto& t : threads_) s.thread_reports.push_back(t.report().to_string());
  return s;
}

std::vector<ThreadProgress> SensorPipeline::progress() const {
  std::vector<ThreadProgress> out;
  if (threads_.empty()) return out;
  for (std::size_t k = 0; k < kThreadKinds; ++k) {
    if (!thread_runs(k)) continue;
    out.push_back({thread_name(k), loops_[k].load(std::memory_order_relaxed), exited_[k].load(std::memory_order_acquire)});
  }
  return out;
}

bool SensorPipeline::thread_runs(std::size_t kind) const noexcept {
  if (kind == 3) return publisher_ != nullptr;
  if (kind == 4) return config_.frame_stage != nullptr;
  return true;
}

const std::string& SensorPipeline::thread_name(std::size_t kind) const noexcept {
  const rt::RtThreadConfig* configs[kThreadKinds] = {&config_.estimator_thread, &config_.imu_thread,
                                                     &config_.camera_thread, &config_.publisher_thread,
                                                     &config_.frontend_thread};
  return configs[kind]->name;
}

}  // namespace vio::firmware
