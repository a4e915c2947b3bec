#pragma once
// Camera interface: zero-copy capture into a fixed pool of buffers owned by the driver (V4L2 mmap
// style). Steady-state capture allocates nothing: the pool is allocated by start().

#include <cstddef>
#include <cstdint>

#include "vio/hal/status.hpp"

namespace vio::hal {

enum class PixelFormat : std::uint8_t {
  grey8,  // 8-bit luma, 1 byte per pixel
  y10,    // 10-bit luma in the low bits of a little-endian 16-bit word (V4L2 Y10)
  y16,    // 16-bit little-endian luma (V4L2 Y16)
  yuyv,   // 4:2:2 packed Y0 U Y1 V, 2 bytes per pixel
};

inline constexpr std::uint32_t bytes_per_pixel(PixelFormat f) noexcept {
  return f == PixelFormat::grey8 ? 1U : 2U;
}

struct FrameInfo {
  std::int64_t t_ns = 0;           // middle of the exposure, monotonic time base
  std::uint64_t seq = 0;           // frame counter of the device; a gap means dropped frames
  std::int32_t exposure_us = 0;    // exposure time actually used for this frame
  float gain = 1.0F;               // analogue gain used for this frame (1 = unity)
  std::uint32_t width = 0;         // pixels
  std::uint32_t height = 0;        // rows
  std::uint32_t stride_bytes = 0;  // bytes from one row to the next (>= width * bytes_per_pixel)
  PixelFormat format = PixelFormat::grey8;
  // A stereo pair delivered in one buffer, as stereo camera modules do over one V4L2 device
  // (side by side: view_offset_bytes = width * bytes per pixel; one above the other: stride * height).
  // views == 2: view 0 (cam0) starts at data, view 1 (cam1) at data + view_offset_bytes; each view
  // is width x height pixels with stride_bytes from row to row.
  std::uint8_t views = 1;
  std::uint32_t view_offset_bytes = 0;
};

// A view into one buffer of the camera's pool. data stays valid until release(buffer_index) or
// the camera's destruction, whichever comes first.
struct Frame {
  FrameInfo info;
  std::uint32_t buffer_index = 0;
  const std::uint8_t* data = nullptr;
  std::size_t size_bytes = 0;  // >= stride_bytes * height
};

struct CameraStats {
  std::uint64_t frames = 0;   // frames handed out by acquire()
  std::uint64_t dropped = 0;  // frames lost, from gaps in seq (e.g. no free buffer in time)
  std::uint64_t errors = 0;   // failed acquires, bad releases, bad frames
  std::uint64_t reopens = 0;  // times the driver reopened the device after a failure
};

// Threads: start()/stop()/controls from a control thread, never while acquire() runs; acquire()
// from one capture thread; release() from one thread, which may be another than the capture
// thread (the consumer that got the frame through a queue).
class Camera {
 public:
  virtual ~Camera() = default;

  // Opens the device, allocates the buffer pool and starts streaming.
  [[nodiscard]] virtual IoStatus start() = 0;
  // Stops streaming. Frames still held stay valid until released. Idempotent.
  virtual void stop() = 0;

  // Waits at most timeout_ns (0 = poll) for the next captured frame, oldest first. Returns ok
  // and fills out; timeout when none arrived; end_of_stream when a finite source is exhausted;
  // not_started; no_device/io_error on device failure. Allocates nothing.
  [[nodiscard]] virtual IoStatus acquire(Frame& out, std::int64_t timeout_ns) = 0;
  // Gives the buffer back to the driver for capture. A buffer index that is not currently held
  // is ignored and counted in stats().errors. Each acquired frame must be released exactly once,
  // promptly: while the consumer holds every buffer, new frames are dropped.
  virtual void release(std::uint32_t buffer_index) = 0;

  [[nodiscard]] virtual CameraStats stats() const = 0;

  // Optional controls; they apply to frames captured after the call. bad_data when the value is
  // outside the device's range, unsupported when the device has no such control.
  [[nodiscard]] virtual IoStatus set_exposure_us(std::int32_t /*exposure_us*/) {
    return IoStatus::unsupported;
  }
  [[nodiscard]] virtual IoStatus set_gain(float /*gain*/) { return IoStatus::unsupported; }
};

}  // namespace vio::hal
