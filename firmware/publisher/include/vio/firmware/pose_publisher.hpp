#pragma once
// PosePublisher: runs on the publisher thread. With every IMU sample it propagates the newest
// estimator state (rt::LatestValue<StateSnapshot>) to that sample's time, turns it into the CAN pose
// epoch and sends it, and queues the pose for the trajectory writer. Before the estimator has a state
// it still sends an epoch every sample (status initialising, pose fields invalid), so a consumer
// always sees the firmware alive.
//
// Real-time: nothing allocates, locks or does I/O here; the poses reach the (non-RT) trajectory writer
// through an SPSC ring, and CAN goes through hal::CanBus::send, which never blocks.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/imu/imu_propagator.hpp"
#include "vio/core/imu/imu_range.hpp"
#include "vio/firmware/imu_observer.hpp"
#include "vio/firmware/pose_can_encoder.hpp"
#include "vio/firmware/state_snapshot.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/rt/latency_histogram.hpp"
#include "vio/rt/latest_value.hpp"

namespace vio::firmware {

// One published pose, as the trajectory writer needs it.
struct PublishedPose {
  std::int64_t t_ns = 0;
  std::array<double, 3> p_w_m{};
  std::array<double, 4> q_w_i{0.0, 0.0, 0.0, 1.0};  // x y z w
  EstimatorStatus status = EstimatorStatus::initialising;
};

struct PosePublisherStats {
  std::uint64_t epochs = 0;        // CAN epochs produced (one per IMU sample)
  std::uint64_t poses = 0;         // epochs that carried a valid pose (the estimator had a state)
  std::uint64_t can_frames_out = 0;
  std::uint64_t can_frames_failed = 0;
  std::uint64_t poses_not_queued = 0;  // the trajectory writer fell behind (full ring)
  std::uint64_t state_resets = 0;      // new estimator states taken over
  std::array<std::uint64_t, 4> epochs_by_status{};  // indexed by EstimatorStatus
};

class PosePublisher final : public ImuObserver {
 public:
  // bus may be null (no CAN output). wait_for_bus: retry a send the bus refuses with would_block
  // instead of counting it failed; only for a replay at maximum speed into a log, where nothing may
  // be lost and time does not matter (a live bus must never make the publisher wait).
  // imu_range: samples at full scale are not propagated (the pose holds, and a tracking status is
  // sent as inertial_only for that epoch); the estimator leaves them out the same way.
  PosePublisher(rt::LatestValue<StateSnapshot>& state, const core::ImuNoise& noise, hal::CanBus* bus,
                const PoseCanConfig& can_config, bool wait_for_bus = false, const core::ImuRange& imu_range = {});
  ~PosePublisher() override;
  PosePublisher(const PosePublisher&) = delete;
  PosePublisher& operator=(const PosePublisher&) = delete;

  void on_imu(const hal::ImuSample& sample, std::int64_t read_mono_ns) noexcept override;

  // Non-RT side (one thread): takes the queued poses, oldest first. Returns false when none is left.
  bool pop_pose(PublishedPose& out) noexcept;

  PosePublisherStats stats() const noexcept;
  // CLOCK_MONOTONIC from the IMU thread's read of a sample to the return of its last CAN send.
  const rt::LatencyHistogram& imu_to_can_ns() const noexcept { return imu_to_can_ns_; }

 private:
  struct Buffers;
  void take_over(const StateSnapshot& s) noexcept;

  rt::LatestValue<StateSnapshot>& state_;
  hal::CanBus* bus_;
  bool wait_for_bus_;
  PoseCanEncoder encoder_;
  core::ImuPropagator propagator_;
  core::ImuRange imu_range_;
  std::unique_ptr<Buffers> buffers_;
  std::uint64_t state_version_ = 0;
  bool have_state_ = false;
  // A state newer than the sample being published waits here until the samples reach its time
  // (the estimator dead-reckons at IMU times and, in a lossless replay, may run ahead).
  StateSnapshot pending_{};
  bool have_pending_ = false;
  EstimatorStatus status_ = EstimatorStatus::initialising;
  std::uint8_t reset_counter_ = 0;
  std::uint32_t tracked_features_ = 0;
  std::uint32_t inliers_ = 0;

  std::atomic<std::uint64_t> epochs_{0}, poses_{0}, can_out_{0}, can_failed_{0}, not_queued_{0}, resets_{0};
  std::array<std::atomic<std::uint64_t>, 4> by_status_{};
  rt::LatencyHistogram imu_to_can_ns_;
};

}  // namespace vio::firmware
