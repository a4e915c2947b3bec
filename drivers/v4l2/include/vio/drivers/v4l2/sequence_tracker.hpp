#pragma once
// SequenceTracker: dropped-frame counting from v4l2_buffer::sequence. The driver numbers every
// frame it captures (V4L2 spec: "set by the driver, counting the frames (not fields!) in
// sequence"); a frame captured while no buffer was queued is lost but still numbered, so a gap
// of k between consecutive dequeued buffers means k - 1 frames dropped. The 32-bit counter wraps
// (after 4.5 years at 30 fps, but some drivers start it high): differences are taken mod 2^32.
// The result is extended to a 64-bit frame counter that stays increasing across stream restarts
// (the kernel restarts at 0 on STREAMON; restart() continues the 64-bit count past the last frame).
#include <cstdint>

namespace vio::drivers {

class SequenceTracker {
 public:
  // Frames dropped before this one (0 for the first frame after construction or restart(), which
  // has no predecessor to compare with). seq64() is this frame's 64-bit number afterwards.
  std::uint32_t next(std::uint32_t device_sequence) noexcept;
  // A new stream (STREAMON after a reopen or restart): its first frame gets seq64() + 1 of the last
  // frame, whatever its device sequence.
  void restart() noexcept { has_last_ = false; }
  [[nodiscard]] std::uint64_t seq64() const noexcept { return seq64_; }
  [[nodiscard]] bool any() const noexcept { return any_; }

 private:
  std::uint32_t last_ = 0;
  std::uint64_t seq64_ = 0;
  bool has_last_ = false;  // a frame of the current stream was seen
  bool any_ = false;       // a frame at all was seen
};

}  // namespace vio::drivers
