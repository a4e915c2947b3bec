#pragma once
// PosePublisher: runs on the publisher thread. With every IMU sample it propagates the newest
// estimator state (rt::LatestValue<StateSnapshot>) to that sample's time, turns it into the CAN pose
// epoch and sends it, and queues the pose for the trajectory writer. Before the estimator has a state
// it still sends an epoch every sample (status initialising, pose fields invalid), so a consumer
// always sees the firmware alive.
//
// Commands (connect_commands): the VIO_Command frames the CAN receive thread queued are handled here,
// between epochs, and answered with a VIO_CommandAck sent just before the frames of the epoch they
// take effect in (this thread is the only one sending on the bus). A command takes effect at the
// first epoch whose IMU sample is later than the command's reception time (deterministic in a replay);
// see firmware/can/README.md "Commands".
//   set origin: from that epoch on every published pose (CAN and trajectory) is expressed in a world
//     frame whose origin is the current position and whose x axis is the current heading (the
//     vehicle's forward axis on the ground, see connect_commands; yaw only;
//     gravity stays along -z): p' = Rz(-yaw0) (p - p0), q' = Rz(-yaw0) q, v' = Rz(-yaw0) v; a later
//     set origin composes. Rejected while there is no valid pose (no state yet, initialising, lost).
//   reset: forwarded to the estimator (ResetRequestTarget); accepted when it takes the request.
// The published ResetCounter is the estimator's reset count plus the origin changes (mod 256): a
// change means the world frame moved (vio.dbc).
//
// Real-time: nothing allocates, locks or does I/O here; the poses reach the (non-RT) trajectory writer
// through an SPSC ring, and CAN goes through hal::CanBus::send, which never blocks.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/imu/imu_propagator.hpp"
#include "vio/core/imu/imu_range.hpp"
#include "vio/firmware/can_command_queue.hpp"
#include "vio/firmware/imu_observer.hpp"
#include "vio/firmware/pose_can_encoder.hpp"
#include "vio/firmware/state_snapshot.hpp"
#include "vio/hal/can_bus.hpp"
#include "vio/rt/latency_histogram.hpp"
#include "vio/rt/latest_value.hpp"
#include "vio_can.h"

namespace vio::firmware {

// One published pose, as the trajectory writer needs it.
struct PublishedPose {
  std::int64_t t_ns = 0;
  std::array<double, 3> p_w_m{};
  std::array<double, 4> q_w_i{0.0, 0.0, 0.0, 1.0};  // x y z w
  EstimatorStatus status = EstimatorStatus::initialising;
  std::uint8_t reset_counter = 0;  // as published in VIO_State (estimator resets + origin changes)
};

// Where a VIO_Command reset goes (the estimator; main.cpp adapts it). Called on the publisher thread
// with the command's reception time: must not block. True when the request was taken (ack
// accepted), false when refused (rejected).
class ResetRequestTarget {
 public:
  virtual ~ResetRequestTarget() = default;
  virtual bool request_reset(std::int64_t received_t_ns) noexcept = 0;
};

struct PosePublisherStats {
  std::uint64_t epochs = 0;        // CAN epochs produced (one per IMU sample)
  std::uint64_t poses = 0;         // epochs that carried a valid pose (the estimator had a state)
  std::uint64_t can_frames_out = 0;
  std::uint64_t can_frames_failed = 0;
  std::uint64_t poses_not_queued = 0;  // the trajectory writer fell behind (full ring)
  std::uint64_t state_resets = 0;      // new estimator states taken over
  std::array<std::uint64_t, 4> epochs_by_status{};  // indexed by EstimatorStatus
  // VIO_Command results (each answered with one VIO_CommandAck) and the acks themselves (not counted
  // in can_frames_out / can_frames_failed, which are the pose frames).
  std::uint64_t commands_accepted = 0;
  std::uint64_t commands_rejected = 0;
  std::uint64_t commands_unknown = 0;
  std::uint64_t commands_malformed = 0;
  std::uint64_t acks_sent = 0;
  std::uint64_t acks_failed = 0;     // refused by the bus, or no bus
  std::uint64_t origin_changes = 0;  // accepted set-origin commands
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

  // Before the pipeline starts: take VIO_Command frames from `commands` (the CAN receive thread is
  // its producer), resets going to `reset` (null: rejected). A command waits for the first epoch
  // sampled after its reception time, but at most max_hold_ns ahead of the epoch (a reception stamp
  // not on the IMU's clock); a lossless replay, whose publisher may lag the input by seconds, gives
  // INT64_MAX to stay deterministic.
  // forward_i: the vehicle's forward axis in the body frame, whose direction on the ground is the
  // heading a set origin zeroes (estimator.smoother.non_holonomic.forward_axis; unit).
  void connect_commands(CanCommandQueue& commands, ResetRequestTarget* reset,
                        std::int64_t max_hold_ns = 1'000'000'000,
                        const Eigen::Vector3d& forward_i = Eigen::Vector3d::UnitX()) noexcept;

  void on_imu(const hal::ImuSample& sample, std::int64_t read_mono_ns) noexcept override;

  // Non-RT side (one thread): takes the queued poses, oldest first. Returns false when none is left.
  bool pop_pose(PublishedPose& out) noexcept;

  PosePublisherStats stats() const noexcept;
  // CLOCK_MONOTONIC from the IMU thread's read of a sample to the return of its last CAN send.
  const rt::LatencyHistogram& imu_to_can_ns() const noexcept { return imu_to_can_ns_; }

 private:
  struct Buffers;
  void take_over(const StateSnapshot& s) noexcept;
  void handle_commands(std::int64_t t_ns) noexcept;
  vio_can_command_result execute(const CanCommand& c) noexcept;
  bool send_frame(const hal::CanFrame& f) noexcept;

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
  std::uint32_t base_id_ = 0x300;
  // Commands.
  CanCommandQueue* commands_ = nullptr;
  ResetRequestTarget* reset_target_ = nullptr;
  std::int64_t max_hold_ns_ = 1'000'000'000;
  Eigen::Vector3d forward_i_ = Eigen::Vector3d::UnitX();
  // The published world frame w' relative to the estimator's w: p_w' = R_wp_w (p_w - p0_w).
  Eigen::Matrix3d R_wp_w_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p0_w_ = Eigen::Vector3d::Zero();
  std::uint8_t origin_changes_ = 0;

  std::atomic<std::uint64_t> epochs_{0}, poses_{0}, can_out_{0}, can_failed_{0}, not_queued_{0}, resets_{0};
  std::array<std::atomic<std::uint64_t>, 4> by_status_{};
  std::atomic<std::uint64_t> cmd_accepted_{0}, cmd_rejected_{0}, cmd_unknown_{0}, cmd_malformed_{0}, acks_sent_{0},
      acks_failed_{0}, origins_{0};
  rt::LatencyHistogram imu_to_can_ns_;
};

}  // namespace vio::firmware
