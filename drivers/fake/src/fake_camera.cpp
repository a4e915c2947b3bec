#include "vio/drivers/fake_camera.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "scripted_wait.hpp"
#include "take_one.hpp"

namespace vio::drivers {
namespace {

constexpr std::int64_t never_released_t_ns = std::numeric_limits<std::int64_t>::min();

[[noreturn]] void bad_config(const std::string& what) {
  throw std::invalid_argument("FakeCameraConfig: " + what);
}

FakeCameraConfig validated(FakeCameraConfig c) {
  if (c.width == 0 || c.height == 0) {
    bad_config("width and height must be > 0, got " + std::to_string(c.width) + "x" +
               std::to_string(c.height));
  }
  if (c.stride_bytes != 0 && c.stride_bytes < c.width) {
    bad_config("stride_bytes must be 0 or >= width (" + std::to_string(c.width) + "), got " +
               std::to_string(c.stride_bytes));
  }
  if (c.buffer_count == 0) {
    bad_config("buffer_count must be > 0");
  }
  if (c.schedule_t_ns.empty() && c.period_ns <= 0) {
    bad_config("period_ns must be > 0 when schedule_t_ns is empty, got " +
               std::to_string(c.period_ns));
  }
  for (std::size_t k = 1; k < c.schedule_t_ns.size(); ++k) {
    if (c.schedule_t_ns[k] <= c.schedule_t_ns[k - 1]) {
      bad_config("schedule_t_ns must increase strictly; entry " + std::to_string(k) + " (" +
                 std::to_string(c.schedule_t_ns[k]) + ") <= entry " + std::to_string(k - 1) +
                 " (" + std::to_string(c.schedule_t_ns[k - 1]) + ")");
    }
  }
  if (c.latency_ns < 0) {
    bad_config("latency_ns must be >= 0, got " + std::to_string(c.latency_ns));
  }
  if (c.exposure_min_us <= 0 || c.exposure_min_us > c.exposure_max_us ||
      c.exposure_us < c.exposure_min_us || c.exposure_us > c.exposure_max_us) {
    bad_config("need 0 < exposure_min_us <= exposure_us <= exposure_max_us, got " +
               std::to_string(c.exposure_min_us) + " <= " + std::to_string(c.exposure_us) +
               " <= " + std::to_string(c.exposure_max_us));
  }
  if (!std::isfinite(c.gain_min) || !std::isfinite(c.gain_max) || !std::isfinite(c.gain) ||
      c.gain_min <= 0.0F || c.gain_min > c.gain_max || c.gain < c.gain_min || c.gain > c.gain_max) {
    bad_config("need finite 0 < gain_min <= gain <= gain_max, got " + std::to_string(c.gain_min) +
               " <= " + std::to_string(c.gain) + " <= " + std::to_string(c.gain_max));
  }
  if (c.stride_bytes == 0) {
    c.stride_bytes = c.width;
  }
  return c;
}

}  // namespace

FakeCamera::FakeCamera(hal::Clock& clock, FakeCameraConfig config)
    : clock_(clock),
      config_(validated(std::move(config))),
      stride_bytes_(config_.stride_bytes),
      pool_(config_.buffer_count,
            static_cast<std::size_t>(config_.stride_bytes) * config_.height),
      state_(config_.buffer_count),
      released_t_ns_(config_.buffer_count),
      info_(config_.buffer_count),
      free_local_(config_.buffer_count),
      ready_(config_.buffer_count),
      exposure_us_(config_.exposure_us),
      gain_(config_.gain) {
  for (std::uint32_t i = 0; i < config_.buffer_count; ++i) {
    state_[i].store(BufferState::free, std::memory_order_relaxed);
    released_t_ns_[i].store(never_released_t_ns, std::memory_order_relaxed);
  }
}

std::uint8_t FakeCamera::pattern_pixel(std::uint64_t seq, std::uint32_t x, std::uint32_t y,
                                       std::uint32_t width) noexcept {
  if (x >= width) {
    return 0;
  }
  if (y == 0 && x < 8) {
    return static_cast<std::uint8_t>((seq >> (8U * x)) & 0xFFU);
  }
  return static_cast<std::uint8_t>((x + y + seq) & 0xFFU);
}

std::optional<std::int64_t> FakeCamera::frame_t_ns(std::uint64_t k) const noexcept {
  if (!config_.schedule_t_ns.empty()) {
    if (k >= config_.schedule_t_ns.size()) {
      return std::nullopt;
    }
    return config_.schedule_t_ns[static_cast<std::size_t>(k)];
  }
  return config_.t0_ns + static_cast<std::int64_t>(k) * config_.period_ns;
}

void FakeCamera::fill(std::uint32_t buffer_index, std::uint64_t seq) noexcept {
  std::uint8_t* const base = pool_.buffer(buffer_index).data();
  for (std::uint32_t y = 0; y < config_.height; ++y) {
    std::uint8_t* const row = base + static_cast<std::size_t>(y) * stride_bytes_;
    const std::uint64_t row_base = y + seq;
    for (std::uint32_t x = 0; x < config_.width; ++x) {
      row[x] = static_cast<std::uint8_t>((row_base + x) & 0xFFU);
    }
    for (std::uint32_t x = config_.width; x < stride_bytes_; ++x) {
      row[x] = 0;
    }
  }
  for (std::uint32_t x = 0; x < 8 && x < config_.width; ++x) {
    base[x] = pattern_pixel(seq, x, 0, config_.width);
  }
}

void FakeCamera::capture_until(std::int64_t now_ns) noexcept {
  // Take back what the consumer released; the pool's release/acquire ordering makes the
  // released_t_ns_ stored before pool_.release() visible here.
  while (const auto index = pool_.try_acquire()) {
    free_local_[n_free_local_++] = *index;
  }
  for (;;) {
    const auto t_ns = frame_t_ns(next_k_);
    if (!t_ns) {
      return;
    }
    const std::int64_t available_t_ns = *t_ns + config_.latency_ns;
    if (available_t_ns > now_ns) {
      return;
    }
    // A buffer counts only if it was already free when the frame arrived.
    std::size_t pick = n_free_local_;
    for (std::size_t j = 0; j < n_free_local_; ++j) {
      if (released_t_ns_[free_local_[j]].load(std::memory_order_relaxed) <= available_t_ns) {
        pick = j;
        break;
      }
    }
    if (pick == n_free_local_) {
      dropped_.fetch_add(1U, std::memory_order_relaxed);
    } else {
      const std::uint32_t index = free_local_[pick];
      free_local_[pick] = free_local_[--n_free_local_];
      fill(index, next_k_);
      hal::FrameInfo& info = info_[index];
      info.t_ns = *t_ns;
      info.seq = next_k_;
      info.exposure_us = exposure_us_.load(std::memory_order_relaxed);
      info.gain = gain_.load(std::memory_order_relaxed);
      info.width = config_.width;
      info.height = config_.height;
      info.stride_bytes = stride_bytes_;
      info.format = hal::PixelFormat::grey8;
      state_[index].store(BufferState::ready, std::memory_order_relaxed);
      ready_[(ready_head_ + ready_count_) % ready_.size()] = index;
      ++ready_count_;
    }
    ++next_k_;
  }
}

hal::IoStatus FakeCamera::start() {
  if (started_.load(std::memory_order_acquire)) {
    return hal::IoStatus::ok;
  }
  const std::int64_t now = clock_.now_ns();
  for (auto t_ns = frame_t_ns(next_k_); t_ns && *t_ns + config_.latency_ns < now;
       t_ns = frame_t_ns(next_k_)) {
    ++next_k_;
  }
  started_.store(true, std::memory_order_release);
  return hal::IoStatus::ok;
}

void FakeCamera::stop() {
  if (!started_.exchange(false, std::memory_order_acq_rel)) {
    return;
  }
  const std::int64_t now = clock_.now_ns();
  while (ready_count_ > 0) {
    const std::uint32_t index = ready_[ready_head_];
    ready_head_ = (ready_head_ + 1U) % ready_.size();
    --ready_count_;
    state_[index].store(BufferState::free, std::memory_order_relaxed);
    released_t_ns_[index].store(now, std::memory_order_relaxed);
    free_local_[n_free_local_++] = index;
  }
}

hal::IoStatus FakeCamera::acquire(hal::Frame& out, std::int64_t timeout_ns) {
  if (!started_.load(std::memory_order_acquire)) {
    return hal::IoStatus::not_started;
  }
  if (!connected_.load(std::memory_order_acquire)) {
    errors_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::no_device;
  }
  if (detail::take_one(acquire_failures_pending_)) {
    errors_.fetch_add(1U, std::memory_order_relaxed);
    return hal::IoStatus::io_error;
  }
  return detail::wait_for_script(clock_, timeout_ns, [&](std::int64_t now) {
    capture_until(now);
    if (ready_count_ > 0) {
      const std::uint32_t index = ready_[ready_head_];
      ready_head_ = (ready_head_ + 1U) % ready_.size();
      --ready_count_;
      state_[index].store(BufferState::held, std::memory_order_release);
      const auto bytes = pool_.buffer(index);
      out.info = info_[index];
      out.buffer_index = index;
      out.data = bytes.data();
      out.size_bytes = bytes.size();
      frames_.fetch_add(1U, std::memory_order_relaxed);
      return detail::ScriptStep::done(hal::IoStatus::ok);
    }
    const auto t_ns = frame_t_ns(next_k_);
    if (!t_ns) {
      return detail::ScriptStep::done(hal::IoStatus::end_of_stream);
    }
    return detail::ScriptStep::wait_until(*t_ns + config_.latency_ns);  // when frame k reaches the host
  });
}

void FakeCamera::release(std::uint32_t buffer_index) {
  if (buffer_index >= config_.buffer_count) {
    errors_.fetch_add(1U, std::memory_order_relaxed);
    return;
  }
  BufferState expected = BufferState::held;
  if (!state_[buffer_index].compare_exchange_strong(expected, BufferState::free,
                                                    std::memory_order_acq_rel)) {
    errors_.fetch_add(1U, std::memory_order_relaxed);
    return;
  }
  released_t_ns_[buffer_index].store(clock_.now_ns(), std::memory_order_relaxed);
  pool_.release(buffer_index);
}

hal::CameraStats FakeCamera::stats() const {
  hal::CameraStats s;
  s.frames = frames_.load(std::memory_order_relaxed);
  s.dropped = dropped_.load(std::memory_order_relaxed);
  s.errors = errors_.load(std::memory_order_relaxed);
  s.reopens = reopens_.load(std::memory_order_relaxed);
  return s;
}

hal::IoStatus FakeCamera::set_exposure_us(std::int32_t exposure_us) {
  if (exposure_us < config_.exposure_min_us || exposure_us > config_.exposure_max_us) {
    return hal::IoStatus::bad_data;
  }
  exposure_us_.store(exposure_us, std::memory_order_relaxed);
  return hal::IoStatus::ok;
}

hal::IoStatus FakeCamera::set_gain(float gain) {
  if (!std::isfinite(gain) || gain < config_.gain_min || gain > config_.gain_max) {
    return hal::IoStatus::bad_data;
  }
  gain_.store(gain, std::memory_order_relaxed);
  return hal::IoStatus::ok;
}

void FakeCamera::fail_next_acquires(std::uint32_t n) noexcept {
  acquire_failures_pending_.fetch_add(n, std::memory_order_acq_rel);
}

void FakeCamera::set_connected(bool connected) noexcept {
  const bool was = connected_.exchange(connected, std::memory_order_acq_rel);
  if (!was && connected) {
    reopens_.fetch_add(1U, std::memory_order_relaxed);
  }
}

std::uint32_t FakeCamera::buffers_held() const noexcept {
  std::uint32_t n = 0;
  for (const auto& s : state_) {
    if (s.load(std::memory_order_relaxed) == BufferState::held) {
      ++n;
    }
  }
  return n;
}

}  // namespace vio::drivers
