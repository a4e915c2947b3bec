#include "sensor_recorder.hpp"

#include <cstring>
#include <exception>
#include <stdexcept>

#include <opencv2/core/mat.hpp>

#include "vio/drivers/replay/euroc_rows.hpp"
#include "vio/rt/clock.hpp"

namespace vio::firmware {
namespace {
// The writer thread's idle wait: frames come every 25-50 ms, so a few ms costs nothing.
constexpr std::int64_t kWriterIdleNs = 2 * rt::kNsPerMs;
}  // namespace

SensorRecorder::SensorRecorder(const std::filesystem::path& dir, const drivers::EurocWriterLayout& layout,
                               const SensorRecorderConfig& config)
    : config_(config) {
  if (config.width == 0 || config.height == 0) throw std::invalid_argument("recorder: frame size must be positive");
  if (config.frame_slots == 0 || config.frame_slots > SensorRecorderConfig::kMaxFrameSlots) {
    throw std::invalid_argument("recorder: frame_slots must be 1.." + std::to_string(SensorRecorderConfig::kMaxFrameSlots));
  }
  if (config.format == hal::PixelFormat::yuyv) {
    throw std::invalid_argument("recorder: YUYV frames cannot be stored as EuRoC grey images (convert to grey8)");
  }
  row_bytes_ = static_cast<std::size_t>(config.width) * hal::bytes_per_pixel(config.format);
  slots_.reserve(config.frame_slots);
  for (std::size_t k = 0; k < config.frame_slots; ++k) {
    slots_.push_back(std::make_unique<std::uint8_t[]>(row_bytes_ * config.height));
    // Touch every page now: the camera thread's first copies must not fault pages in.
    std::memset(slots_.back().get(), 0, row_bytes_ * config.height);
    (void)free_.try_push(static_cast<std::uint32_t>(k));
  }
  writer_ = drivers::EurocWriter::create(dir, layout);
  thread_ = std::thread([this] { writer_main(); });
}

SensorRecorder::~SensorRecorder() { (void)finish(); }

void SensorRecorder::on_imu_read(const hal::ImuSample& sample) noexcept {
  if (!imu_.try_push(sample)) imu_lost_.fetch_add(1, std::memory_order_relaxed);
}

void SensorRecorder::on_frame_acquired(const hal::Frame& frame) noexcept {
  const hal::FrameInfo& info = frame.info;
  if (info.width != config_.width || info.height != config_.height || info.format != config_.format ||
      info.stride_bytes < row_bytes_ || frame.data == nullptr ||
      frame.size_bytes < static_cast<std::size_t>(info.stride_bytes) * (info.height - 1U) + row_bytes_) {
    frames_unrecordable_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::uint32_t* free_slot = free_.front();
  if (free_slot == nullptr) {
    frames_lost_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::uint32_t slot = *free_slot;
  free_.pop();
  std::uint8_t* dst = slots_[slot].get();
  for (std::uint32_t y = 0; y < info.height; ++y) {
    std::memcpy(dst + static_cast<std::size_t>(y) * row_bytes_, frame.data + static_cast<std::size_t>(y) * info.stride_bytes,
                row_bytes_);
  }
  // Never full: it holds at most frame_slots entries, and its capacity is kMaxFrameSlots.
  (void)frames_.try_push(QueuedFrame{slot, info.t_ns});
}

void SensorRecorder::note_error(const char* what) noexcept {
  write_errors_.fetch_add(1, std::memory_order_relaxed);
  if (first_error_.empty()) {
    try {
      first_error_ = what;
    } catch (...) {  // out of memory while reporting: the count still says it
    }
  }
}

bool SensorRecorder::drain_once() noexcept {
  bool progressed = false;
  // The IMU first, all of it: a row is a few dozen bytes.
  while (hal::ImuSample* s = imu_.front()) {
    if (s->t_ns <= last_imu_t_ns_) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
    } else {
      try {
        writer_->write_imu(drivers::EurocImuRow{s->t_ns, s->gyro_rps, s->accel_mps2});
        last_imu_t_ns_ = s->t_ns;
        imu_recorded_.fetch_add(1, std::memory_order_relaxed);
      } catch (const std::exception& e) {
        note_error(e.what());
      }
    }
    imu_.pop();
    progressed = true;
  }
  // Then one frame (PNG encoding takes milliseconds; the IMU is looked at again in between).
  if (QueuedFrame* f = frames_.front()) {
    if (f->t_ns <= last_frame_t_ns_) {
      rejected_.fetch_add(1, std::memory_order_relaxed);
    } else {
      try {
        const int type = config_.format == hal::PixelFormat::grey8 ? CV_8UC1 : CV_16UC1;
        const cv::Mat image(static_cast<int>(config_.height), static_cast<int>(config_.width), type,
                            slots_[f->slot].get(), row_bytes_);
        writer_->write_image(0, f->t_ns, image);
        last_frame_t_ns_ = f->t_ns;
        frames_recorded_.fetch_add(1, std::memory_order_relaxed);
      } catch (const std::exception& e) {
        note_error(e.what());
      }
    }
    (void)free_.try_push(f->slot);  // never full: at most frame_slots slots exist
    frames_.pop();
    progressed = true;
  }
  return progressed;
}

void SensorRecorder::writer_main() noexcept {
  for (;;) {
    if (drain_once()) continue;
    // Read stop_ before the last look at the rings: the producers are done once it is set.
    if (stop_.load(std::memory_order_acquire)) {
      while (drain_once()) {
      }
      break;
    }
    rt::sleep_for_ns(kWriterIdleNs);
  }
  try {
    writer_->sync();
  } catch (const std::exception& e) {
    note_error(e.what());
  }
}

SensorRecorderStats SensorRecorder::finish() {
  if (!finished_) {
    finished_ = true;
    stop_.store(true, std::memory_order_release);
    if (thread_.joinable()) thread_.join();
  }
  SensorRecorderStats s = stats();
  s.first_error = first_error_;
  return s;
}

SensorRecorderStats SensorRecorder::stats() const {
  SensorRecorderStats s;
  s.imu_recorded = imu_recorded_.load(std::memory_order_relaxed);
  s.imu_lost = imu_lost_.load(std::memory_order_relaxed);
  s.frames_recorded = frames_recorded_.load(std::memory_order_relaxed);
  s.frames_lost = frames_lost_.load(std::memory_order_relaxed);
  s.frames_unrecordable = frames_unrecordable_.load(std::memory_order_relaxed);
  s.rejected = rejected_.load(std::memory_order_relaxed);
  s.write_errors = write_errors_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::firmware
