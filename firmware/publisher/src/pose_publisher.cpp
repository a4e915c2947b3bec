#include "vio/firmware/pose_publisher.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <span>

#include "vio/rt/clock.hpp"
#include "vio/rt/spsc_ring.hpp"

namespace vio::firmware {
namespace {

// Recent IMU samples, to re-propagate from a new estimator state that is older than the newest
// sample (the estimator runs behind the IMU by its processing time): 1024 samples = 5 s at 200 Hz.
constexpr std::size_t kHistory = 1024;
// Poses waiting for the trajectory writer: 80 s at 200 Hz, far more than the writer's period.
constexpr std::size_t kPoseRing = 16384;
// wait_for_bus: a log bus drains its ring to a file; up to 1 s (10000 x 100 us) covers a slow disk
// flush and a writer thread kept off the CPU on a loaded machine (10 ms did not, under load).
constexpr std::int64_t kBusRetryNs = 100 * rt::kNsPerUs;
constexpr int kMaxBusRetries = 10000;

core::ImuMeasurement to_measurement(const hal::ImuSample& s) {
  core::ImuMeasurement m;
  m.t_ns = s.t_ns;
  m.gyro_rps = Eigen::Vector3d(s.gyro_rps[0], s.gyro_rps[1], s.gyro_rps[2]);
  m.accel_mps2 = Eigen::Vector3d(s.accel_mps2[0], s.accel_mps2[1], s.accel_mps2[2]);
  return m;
}

VioStatus to_can_status(EstimatorStatus s) { return static_cast<VioStatus>(static_cast<std::uint8_t>(s)); }

}  // namespace

struct PosePublisher::Buffers {
  std::array<core::ImuMeasurement, kHistory> history{};
  std::size_t history_count = 0;  // samples stored so far (saturates at kHistory)
  std::size_t history_next = 0;   // slot of the next sample
  rt::SpscRing<PublishedPose, kPoseRing> poses;
  std::array<hal::CanFrame, PoseCanEncoder::max_frames_per_epoch> frames{};
};

PosePublisher::PosePublisher(rt::LatestValue<StateSnapshot>& state, const core::ImuNoise& noise, hal::CanBus* bus,
                             const PoseCanConfig& can_config, bool wait_for_bus, const core::ImuRange& imu_range)
    : state_(state),
      bus_(bus),
      wait_for_bus_(wait_for_bus),
      encoder_(can_config),
      propagator_(noise),
      imu_range_(imu_range),
      buffers_(std::make_unique<Buffers>()) {}

PosePublisher::~PosePublisher() = default;

// Restarts the propagation from a new estimator state, re-feeding the remembered samples from the
// last one at or before the state's time (the propagator interpolates the measurement there).
void PosePublisher::take_over(const StateSnapshot& s) noexcept {
  core::NavState nav;
  nav.t_ns = s.t_ns;
  nav.R_w_i = Eigen::Quaterniond(s.q_w_i[3], s.q_w_i[0], s.q_w_i[1], s.q_w_i[2]).normalized().toRotationMatrix();
  nav.p_w = Eigen::Vector3d(s.p_w_m[0], s.p_w_m[1], s.p_w_m[2]);
  nav.v_w = Eigen::Vector3d(s.v_w_mps[0], s.v_w_mps[1], s.v_w_mps[2]);
  core::ImuBias bias;
  bias.gyro_rps = Eigen::Vector3d(s.gyro_bias_rps[0], s.gyro_bias_rps[1], s.gyro_bias_rps[2]);
  bias.accel_mps2 = Eigen::Vector3d(s.accel_bias_mps2[0], s.accel_bias_mps2[1], s.accel_bias_mps2[2]);
  core::Matrix15d cov;
  for (int r = 0; r < 15; ++r) {
    for (int c = 0; c < 15; ++c) cov(r, c) = s.covariance[static_cast<std::size_t>(r * 15 + c)];
  }
  if (have_state_ && s.reset_counter != reset_counter_) resets_.fetch_add(1, std::memory_order_relaxed);
  propagator_.reset(nav, bias, cov);
  status_ = s.status;
  reset_counter_ = s.reset_counter;
  tracked_features_ = s.tracked_features;
  inliers_ = s.inliers;
  have_state_ = true;

  auto& b = *buffers_;
  const std::size_t n = b.history_count;
  std::size_t first = 0;  // index (0 = oldest) of the last remembered sample at or before s.t_ns
  for (std::size_t k = 0; k < n; ++k) {
    if (b.history[(b.history_next + kHistory - n + k) % kHistory].t_ns <= s.t_ns) first = k;
  }
  for (std::size_t k = first; k < n; ++k) propagator_.add(b.history[(b.history_next + kHistory - n + k) % kHistory]);
}

void PosePublisher::on_imu(const hal::ImuSample& sample, std::int64_t read_mono_ns) noexcept {
  const core::ImuMeasurement m = to_measurement(sample);
  StateSnapshot snapshot;
  std::uint64_t version = 0;
  // Never propagate from a state ahead of the sample's own time (the estimator dead-reckons at IMU
  // times and, in a lossless replay, may run ahead): the pose would jump forward by the lead. Such a
  // state waits in pending_ until the samples reach it; a newer one stays unread meanwhile, so the
  // states are taken in order. The status is the newest known at once: it is what the estimator
  // knows now (vision gone, say), whatever the time of its state, once there is a pose to qualify.
  if (state_.try_read(snapshot, version) && version != state_version_ && version != 0) {
    if (have_state_) status_ = snapshot.status;  // (before the first state: initialising, no pose)
    if (snapshot.t_ns <= sample.t_ns) {
      state_version_ = version;
      have_pending_ = false;
      take_over(snapshot);
    } else if (!have_pending_) {
      state_version_ = version;
      pending_ = snapshot;
      have_pending_ = true;
    }
  }
  if (have_pending_ && pending_.t_ns <= sample.t_ns) {
    take_over(pending_);
    have_pending_ = false;
  }
  auto& b = *buffers_;
  const bool saturated = imu_range_.saturated(m);
  if (!saturated) {
    b.history[b.history_next] = m;
    b.history_next = (b.history_next + 1) % kHistory;
    if (b.history_count < kHistory) ++b.history_count;
  }
  // A clipped sample is no measurement: never claim vision-backed tracking over it.
  const EstimatorStatus status = saturated && status_ == EstimatorStatus::tracking ? EstimatorStatus::inertial_only : status_;

  CanPose pose;
  pose.t_ns = sample.t_ns;
  pose.status = to_can_status(status);
  pose.reset_counter = reset_counter_;
  pose.tracked_features = tracked_features_;  // of the estimator's newest frame
  pose.inliers = inliers_;
  if (have_state_) {
    if (!saturated) propagator_.add(m);
    const core::NavState& x = propagator_.state();
    const Eigen::Quaterniond q(x.R_w_i);
    pose.p_w_i = {x.p_w.x(), x.p_w.y(), x.p_w.z()};
    pose.q_w_i = {q.x(), q.y(), q.z(), q.w()};
    pose.v_w_mps = {x.v_w.x(), x.v_w.y(), x.v_w.z()};
    const Eigen::Vector3d omega = m.gyro_rps - propagator_.bias().gyro_rps;
    pose.omega_i_rps = {omega.x(), omega.y(), omega.z()};
    const core::Matrix15d& P = propagator_.covariance();
    std::array<double, 9> p3{};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) p3[static_cast<std::size_t>(r * 3 + c)] = P(6 + r, 6 + c);  // [dphi dv dp ...]
    }
    pose.position_sigma_m = largest_sigma_3x3(p3);
    // The attitude error dphi is in the body frame (R <- R Exp(dphi)); yaw and roll/pitch are about
    // world axes, so rotate its covariance: Cov_w = R Cov_phi R^T.
    const Eigen::Matrix3d cov_att_w = x.R_w_i * P.topLeftCorner<3, 3>() * x.R_w_i.transpose();
    pose.yaw_sigma_rad = std::sqrt(std::max(0.0, cov_att_w(2, 2)));
    pose.roll_pitch_sigma_rad = std::sqrt(std::max(0.0, std::max(cov_att_w(0, 0), cov_att_w(1, 1))));
    pose.imu_only = status != EstimatorStatus::tracking;
  } else {
    constexpr double nan = std::numeric_limits<double>::quiet_NaN();
    pose.p_w_i = {nan, nan, nan};
    pose.q_w_i = {nan, nan, nan, nan};
    pose.v_w_mps = {nan, nan, nan};
    pose.omega_i_rps = {nan, nan, nan};
  }

  const std::size_t n = encoder_.encode(pose, std::span<hal::CanFrame, PoseCanEncoder::max_frames_per_epoch>(b.frames));
  if (bus_ != nullptr) {
    for (std::size_t k = 0; k < n; ++k) {
      hal::IoStatus st = bus_->send(b.frames[k]);
      for (int retry = 0; wait_for_bus_ && st == hal::IoStatus::would_block && retry < kMaxBusRetries; ++retry) {
        rt::sleep_for_ns(kBusRetryNs);
        st = bus_->send(b.frames[k]);
      }
      if (st == hal::IoStatus::ok) {
        can_out_.fetch_add(1, std::memory_order_relaxed);
      } else {
        can_failed_.fetch_add(1, std::memory_order_relaxed);
      }
    }
  }
  imu_to_can_ns_.record(rt::monotonic_now_ns() - read_mono_ns);
  epochs_.fetch_add(1, std::memory_order_relaxed);
  by_status_[static_cast<std::size_t>(status)].fetch_add(1, std::memory_order_relaxed);
  if (have_state_) {
    poses_.fetch_add(1, std::memory_order_relaxed);
    if (!b.poses.try_push(PublishedPose{pose.t_ns, pose.p_w_i, pose.q_w_i, status})) {
      not_queued_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

bool PosePublisher::pop_pose(PublishedPose& out) noexcept { return buffers_->poses.try_pop(out); }

PosePublisherStats PosePublisher::stats() const noexcept {
  PosePublisherStats s;
  s.epochs = epochs_.load(std::memory_order_relaxed);
  s.poses = poses_.load(std::memory_order_relaxed);
  s.can_frames_out = can_out_.load(std::memory_order_relaxed);
  s.can_frames_failed = can_failed_.load(std::memory_order_relaxed);
  s.poses_not_queued = not_queued_.load(std::memory_order_relaxed);
  s.state_resets = resets_.load(std::memory_order_relaxed);
  for (std::size_t k = 0; k < 4; ++k) s.epochs_by_status[k] = by_status_[k].load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::firmware
