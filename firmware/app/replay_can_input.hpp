#pragma once
// ReplayCanInput: the frames of a `vio-firmware --can-in` log (candump -l, time stamps on the
// dataset's clock in seconds: EuRoC stamps in ns / 1e9) as the receive side of a hal::CanBus,
// delivered when the replay's sensor time reaches them, on the replay's ReplayClock:
//   paced (--speed 1|N): receive() waits until the clock's dataset time reaches the frame's stamp;
//   max speed: receive() hands a frame out once the IMU reader has handed out every sample up to its
//     stamp (ReplayClock::imu_complete_ns() >= t), and the IMU may not go past the stamp until the
//     receiver comes back for the next frame, i.e. has dispatched this one. For that the input takes
//     one of the clock's reader slots (register_camera(), a reader that holds the IMU back) and
//     publishes t - max_imu_lead_ns there, so the IMU's limit (slot + lead) is the frame's stamp.
//     The publisher applies a command at the first epoch after its stamp (PosePublisher), so with
//     the frame in its queue before any later sample exists, the result is the same every run.
// The frame's t_ns is its stamp. send() refuses (no_device): the input is receive-only; the pose
// goes out through --can-log. After the last frame receive() times out, and the slot no longer holds
// the IMU.
//
// receive() allocates nothing (the frames are read at start-up).
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "vio/drivers/replay/replay_clock.hpp"
#include "vio/hal/can_bus.hpp"

namespace vio::firmware {

class ReplayCanInput final : public hal::CanBus {
 public:
  // frames in non-decreasing t_ns. clock must outlive this object; construct before the IMU starts.
  ReplayCanInput(std::vector<hal::CanFrame> frames, drivers::ReplayClock& clock);
  ~ReplayCanInput() override;
  ReplayCanInput(const ReplayCanInput&) = delete;
  ReplayCanInput& operator=(const ReplayCanInput&) = delete;

  [[nodiscard]] hal::IoStatus send(const hal::CanFrame& f) override;
  [[nodiscard]] hal::IoStatus receive(hal::CanFrame& out, std::int64_t timeout_ns) override;
  [[nodiscard]] hal::CanErrorState error_state() const override { return hal::CanErrorState::active; }
  [[nodiscard]] hal::CanStats stats() const override;

  // Stops holding the IMU back (the receiver has stopped, or the replay ends).
  void release() noexcept;
  std::size_t size() const noexcept { return frames_.size(); }

 private:
  void publish_hold() noexcept;

  std::vector<hal::CanFrame> frames_;
  drivers::ReplayClock& clock_;
  bool max_speed_;
  std::size_t slot_ = 0;
  bool has_slot_ = false;
  std::size_t next_ = 0;         // receiving thread only
  bool delivered_ = false;       // frames_[next_] was handed out; released at the next receive()
  std::atomic<bool> released_{false};
  std::atomic<std::uint64_t> rx_{0};
};

}  // namespace vio::firmware
