#pragma once
// FakeCamera: a hal::Camera for host tests that behaves like a V4L2 mmap capture queue. Frames
// arrive on a scripted schedule; each arriving frame is captured into a free pool buffer, or
// dropped when the consumer holds (or has not yet acquired) every buffer at that instant, as the
// kernel drops frames when no buffer is queued. acquire() hands out captured frames oldest first.
//
// Frame k has seq k, mid-exposure time t_ns = schedule[k] (or t0_ns + k * period_ns), and
// becomes available at t_ns + latency_ns. Its grey8 pixels follow pattern_pixel(seq, x, y).

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "vio/hal/camera.hpp"
#include "vio/hal/clock.hpp"
#include "vio/rt/buffer_pool.hpp"

namespace vio::drivers {

struct FakeCameraConfig {
  std::uint32_t width = 64;
  std::uint32_t height = 48;
  std::uint32_t stride_bytes = 0;  // 0: width (no row padding); otherwise >= width
  std::uint32_t buffer_count = 4;
  std::int64_t t0_ns = 0;
  std::int64_t period_ns = 50'000'000;  // 20 Hz
  std::vector<std::int64_t> schedule_t_ns;  // non-empty: the frames' t_ns (strictly increasing);
                                            // the stream ends after the last one
  std::int64_t latency_ns = 0;  // mid-exposure to "frame available" (half exposure + readout)
  std::int32_t exposure_us = 5'000;
  std::int32_t exposure_min_us = 10;
  std::int32_t exposure_max_us = 40'000;
  float gain = 1.0F;
  float gain_min = 1.0F;
  float gain_max = 16.0F;
};

// Threads: start()/stop()/set_* from a control thread, never during acquire(); acquire() from
// one capture thread; release() from one thread (may differ from the capture thread); fault
// injection and stats() from any thread.
class FakeCamera final : public hal::Camera {
 public:
  // Validates config and allocates the buffer pool. Throws std::invalid_argument naming the
  // offending field.
  FakeCamera(hal::Clock& clock, FakeCameraConfig config);

  // The byte at column x (0-based, x < stride) of row y of frame seq: the 8 bytes of seq,
  // little-endian, at the start of row 0 (a frame-counter stamp), then (x + y + seq) mod 256,
  // and 0 in row padding (x >= width).
  [[nodiscard]] static std::uint8_t pattern_pixel(std::uint64_t seq, std::uint32_t x,
                                                  std::uint32_t y, std::uint32_t width) noexcept;

  // Starts streaming. Frames that arrived while stopped are skipped (not captured, not counted
  // as dropped; their seq numbers are missing from the stream).
  [[nodiscard]] hal::IoStatus start() override;
  // Stops streaming; captured frames not yet acquired go back to the pool, held ones stay valid.
  void stop() override;
  [[nodiscard]] hal::IoStatus acquire(hal::Frame& out, std::int64_t timeout_ns) override;
  void release(std::uint32_t buffer_index) override;
  [[nodiscard]] hal::CameraStats stats() const override;
  [[nodiscard]] hal::IoStatus set_exposure_us(std::int32_t exposure_us) override;
  [[nodiscard]] hal::IoStatus set_gain(float gain) override;

  // Fault injection; applies from the next acquire().
  void fail_next_acquires(std::uint32_t n) noexcept;  // io_error, errors += n
  // Unplugged: acquire() returns no_device; reconnecting counts a reopen.
  void set_connected(bool connected) noexcept;

  // Buffers currently held by the consumer (acquired, not released).
  [[nodiscard]] std::uint32_t buffers_held() const noexcept;

 private:
  enum class BufferState : std::uint8_t { free, ready, held };

  [[nodiscard]] std::optional<std::int64_t> frame_t_ns(std::uint64_t k) const noexcept;
  // Captures or drops every frame available by now_ns.
  void capture_until(std::int64_t now_ns) noexcept;
  void fill(std::uint32_t buffer_index, std::uint64_t seq) noexcept;

  hal::Clock& clock_;
  FakeCameraConfig config_;
  std::uint32_t stride_bytes_ = 0;
  rt::BufferPool pool_;

  // Per buffer, written by release() (any one thread) and read by the capture thread.
  std::vector<std::atomic<BufferState>> state_;
  std::vector<std::atomic<std::int64_t>> released_t_ns_;
  std::vector<hal::FrameInfo> info_;  // info of the frame in each buffer

  // Capture-thread state: buffers taken from the pool and free since released_t_ns_, and
  // captured frames waiting for acquire() (a FIFO of buffer indices).
  std::vector<std::uint32_t> free_local_;
  std::size_t n_free_local_ = 0;
  std::vector<std::uint32_t> ready_;
  std::size_t ready_head_ = 0;
  std::size_t ready_count_ = 0;
  std::uint64_t next_k_ = 0;

  std::atomic<bool> started_{false};
  std::atomic<bool> connected_{true};
  std::atomic<std::uint32_t> acquire_failures_pending_{0};
  std::atomic<std::int32_t> exposure_us_;
  std::atomic<float> gain_;

  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> errors_{0};
  std::atomic<std::uint64_t> reopens_{0};
};

}  // namespace vio::drivers
