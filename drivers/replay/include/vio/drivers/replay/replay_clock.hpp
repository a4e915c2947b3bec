#pragma once
// ReplayClock: the time base shared by the ReplayImu and ReplayCamera(s) of one replay.
//
// Paced mode (speed > 0): dataset time t_ds is mapped to CLOCK_MONOTONIC as
//   mono(t_ds) = mono_anchor + (t_ds - ds_anchor) / speed,
// anchored when the first reader starts (ds_anchor = the dataset's first timestamp). speed 1 is
// real time, 10 is ten times faster. Each reader hands out a sample once mono(t_ds) has passed, so
// IMU and camera stay in step exactly as on the board.
//
// Max mode (speed = kMaxSpeed): nothing waits for the wall clock, so the readers could drift apart
// arbitrarily. A shared watermark keeps them consistent instead:
//   * the IMU publishes imu_complete_ns = (t of its next undelivered sample) - 1, i.e. every sample
//     with t <= imu_complete_ns has been handed out;
//   * a camera hands out frame k only when imu_complete_ns >= t_k (the IMU up to the frame is out);
//   * the IMU hands out a sample t only when t <= min over cameras of (t of the next frame it will
//     hand out) + max_imu_lead_ns.
// So a consumer never gets an image older than the newest IMU sample it has by more than
// max_imu_lead_ns, and never gets an image before the IMU leading up to it. A reader that is
// stopped or exhausted publishes +infinity and stops constraining the others.
//
// now_ns() is dataset time (the time base of every sample and frame of the replay): the mapped wall
// clock in paced mode; in max mode the newest timestamp handed out so far (the dataset's first
// timestamp once anchored, before anything was handed out).
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <limits>

#include "vio/hal/clock.hpp"

namespace vio::drivers {

struct ReplayClockOptions {
  double speed = 1.0;  // > 0: multiple of real time; kMaxSpeed: as fast as the consumer reads
  int64_t max_imu_lead_ns = 0;  // max mode: how far the IMU may run ahead of the next frame
  static constexpr double kMaxSpeed = 0.0;
};

class ReplayClock final : public hal::Clock {
 public:
  static constexpr int64_t kInfinity = std::numeric_limits<int64_t>::max();
  static constexpr std::size_t kMaxCameras = 4;

  // Throws std::invalid_argument for a negative or non-finite speed or a negative lead.
  explicit ReplayClock(const ReplayClockOptions& options = {});

  bool max_speed() const { return max_speed_; }
  double speed() const { return speed_; }
  int64_t max_imu_lead_ns() const { return max_imu_lead_ns_; }

  // hal::Clock, in dataset time.
  [[nodiscard]] int64_t now_ns() const override;
  // Paced: sleeps until dataset time t_ns is due. Max mode: returns at once.
  void sleep_until_ns(int64_t t_ns) override;

  // ---- used by the replay readers ---------------------------------------------------------------
  // Fixes the mapping on the first call (later calls keep it). Thread-safe.
  void anchor(int64_t ds_anchor_ns);
  bool anchored() const { return anchored_.load(std::memory_order_acquire); }
  // CLOCK_MONOTONIC instant at which dataset time t_ds is due (paced mode, after anchor()).
  int64_t monotonic_due_ns(int64_t t_ds_ns) const;

  // Watermark (max mode). The ReplayImu constructor publishes its first value; camera slots are
  // claimed by ReplayCamera constructors (at most kMaxCameras). Before that nothing waits.
  void publish_imu_complete(int64_t t_ns) { imu_complete_ns_.store(t_ns, std::memory_order_release); }
  int64_t imu_complete_ns() const { return imu_complete_ns_.load(std::memory_order_acquire); }
  // Returns the slot index; throws std::length_error when all slots are taken.
  std::size_t register_camera(int64_t first_frame_t_ns);
  void publish_camera_next(std::size_t slot, int64_t t_ns) { camera_next_ns_[slot].store(t_ns, std::memory_order_release); }
  // Largest IMU timestamp the IMU may hand out now: min over cameras of next frame + lead.
  int64_t imu_limit_ns() const;
  // The earliest frame a camera still has to hand out (kInfinity when none).
  int64_t camera_next_ns() const;

  // Every reader reports what it handed out; max-mode now_ns() is the newest of these.
  void note_delivered(int64_t t_ns);

 private:
  double speed_;
  bool max_speed_;
  int64_t max_imu_lead_ns_;
  std::atomic<bool> anchored_{false};
  std::atomic<bool> anchoring_{false};
  int64_t ds_anchor_ns_ = 0;    // written once before anchored_ is released
  int64_t mono_anchor_ns_ = 0;
  std::atomic<int64_t> imu_complete_ns_{kInfinity};
  std::array<std::atomic<int64_t>, kMaxCameras> camera_next_ns_{};
  std::atomic<std::size_t> cameras_{0};
  std::atomic<int64_t> newest_delivered_ns_{std::numeric_limits<int64_t>::min()};
};

// The first timestamp of a dataset over imu0 and every camera: the anchor of a replay.
class EurocDataset;
int64_t replay_start_ns(const EurocDataset& dataset);

}  // namespace vio::drivers
