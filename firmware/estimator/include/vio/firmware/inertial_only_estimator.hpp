#pragma once
// InertialOnlyEstimator: the estimator stage until the visual-inertial smoother exists. It starts the
// state from the IMU alone (static initialisation: gravity direction and gyro bias while parked) and
// publishes it; from then on the publisher dead-reckons with every IMU sample and says so honestly
// (status inertial_only). Frames are counted, not used.
#include <atomic>
#include <cstdint>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/imu/static_initializer.hpp"
#include "vio/firmware/sample_sink.hpp"
#include "vio/firmware/state_snapshot.hpp"
#include "vio/rt/latest_value.hpp"

namespace vio::firmware {

class InertialOnlyEstimator final : public SampleSink {
 public:
  InertialOnlyEstimator(const core::ImuNoise& noise, rt::LatestValue<StateSnapshot>& out,
                        const core::StaticInitializerConfig& config = {});

  void on_imu(const hal::ImuSample& sample) noexcept override;
  void on_frame(const hal::Frame& frame) noexcept override;

  // A VIO_Command reset is refused (false: the ack says rejected): this stage has no window to drop
  // and no way to place a new start at the current pose, and re-running the static start would
  // move the frame to the origin.
  bool request_reset(std::int64_t /*after_t_ns*/ = 0) noexcept { return false; }

  // Any thread. Time from the first IMU sample to the initial state, or -1 while not initialised.
  double init_time_s() const noexcept;
  std::uint64_t frames_seen() const noexcept { return frames_.load(std::memory_order_relaxed); }

 private:
  core::StaticInitializer initializer_;
  rt::LatestValue<StateSnapshot>& out_;
  std::atomic<std::int64_t> init_time_ns_{-1};
  std::atomic<std::uint64_t> frames_{0};
};

// Converts an estimator state into the channel's plain form.
StateSnapshot make_snapshot(const core::NavState& state, const core::ImuBias& bias, const core::Matrix15d& covariance,
                            EstimatorStatus status);

}  // namespace vio::firmware
