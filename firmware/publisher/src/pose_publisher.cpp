#include "vio/firmware/pose_publisher.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <span>

#include "vio/firmware/can_inbound.hpp"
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
      buffers_(std::make_unique<Buffers>()),
      base_id_(can_config.base_id) {}

void PosePublisher::connect_commands(CanCommandQueue& commands, ResetRequestTarget* reset, std::int64_t max_hold_ns,
                                     const Eigen::Vector3d& forward_i) noexcept {
  commands_ = &commands;
  forward_i_ = forward_i.normalized();
  reset_target_ = reset;
  max_hold_ns_ = max_hold_ns < 0 ? 0 : max_hold_ns;
}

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

  if (have_state_ && !saturated) propagator_.add(m);
  // Commands between epochs: their acks go out before this epoch's frames, and a set origin applies
  // to this epoch already (it is the first one sampled after the command).
  handle_commands(sample.t_ns);

  CanPose pose;
  pose.t_ns = sample.t_ns;
  pose.status = to_can_status(status);
  // The world frame moved with every estimator reset and every origin change (mod 256, as on CAN).
  pose.reset_counter = static_cast<std::uint8_t>(reset_counter_ + origin_changes_);
  pose.tracked_features = tracked_features_;  // of the estimator's newest frame
  pose.inliers = inliers_;
  if (have_state_) {
    const core::NavState& x = propagator_.state();
    // In the published world frame (identity until the first set origin).
    const Eigen::Matrix3d R_wp_i = R_wp_w_ * x.R_w_i;
    const Eigen::Vector3d p_wp = R_wp_w_ * (x.p_w - p0_w_);
    const Eigen::Vector3d v_wp = R_wp_w_ * x.v_w;
    const Eigen::Quaterniond q(R_wp_i);
    pose.p_w_i = {p_wp.x(), p_wp.y(), p_wp.z()};
    pose.q_w_i = {q.x(), q.y(), q.z(), q.w()};
    pose.v_w_mps = {v_wp.x(), v_wp.y(), v_wp.z()};
    const Eigen::Vector3d omega = m.gyro_rps - propagator_.bias().gyro_rps;
    pose.omega_i_rps = {omega.x(), omega.y(), omega.z()};
    const core::Matrix15d& P = propagator_.covariance();
    std::array<double, 9> p3{};
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) p3[static_cast<std::size_t>(r * 3 + c)] = P(6 + r, 6 + c);  // [dphi dv dp ...]
    }
    // (A rotation of the world frame, R P R^T, leaves the eigenvalues of the position covariance as
    // they are: the estimator's frame serves.)
    pose.position_sigma_m = largest_sigma_3x3(p3);
    // The attitude error dphi is in the body frame (R <- R Exp(dphi)); yaw and roll/pitch are about
    // world axes (the published ones), so rotate its covariance: Cov_w = R Cov_phi R^T.
    const Eigen::Matrix3d cov_att_w = R_wp_i * P.topLeftCorner<3, 3>() * R_wp_i.transpose();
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
      if (send_frame(b.frames[k])) {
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
    if (!b.poses.try_push(PublishedPose{pose.t_ns, pose.p_w_i, pose.q_w_i, status, pose.reset_counter})) {
      not_queued_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

bool PosePublisher::send_frame(const hal::CanFrame& f) noexcept {
  hal::IoStatus st = bus_->send(f);
  for (int retry = 0; wait_for_bus_ && st == hal::IoStatus::would_block && retry < kMaxBusRetries; ++retry) {
    rt::sleep_for_ns(kBusRetryNs);
    st = bus_->send(f);
  }
  return st == hal::IoStatus::ok;
}

void PosePublisher::handle_commands(std::int64_t t_ns) noexcept {
  if (commands_ == nullptr) return;
  while (const CanCommand* c = commands_->front()) {
    // Not before the first epoch sampled after the reception (the same epoch whatever the thread
    // timing, in a replay), unless the stamp is implausibly far ahead of the IMU's clock.
    if (c->t_ns >= t_ns && c->t_ns - t_ns <= max_hold_ns_) break;
    const CanCommand cmd = *c;
    commands_->pop();
    const vio_can_command_result result = execute(cmd);
    if (bus_ != nullptr && send_frame(make_command_ack(base_id_, cmd.command, cmd.token, result))) {
      acks_sent_.fetch_add(1, std::memory_order_relaxed);
    } else {
      acks_failed_.fetch_add(1, std::memory_order_relaxed);
    }
  }
}

vio_can_command_result PosePublisher::execute(const CanCommand& c) noexcept {
  if (c.malformed) {
    cmd_malformed_.fetch_add(1, std::memory_order_relaxed);
    return VIO_CAN_RESULT_MALFORMED;
  }
  switch (c.command) {
    case VIO_CAN_COMMAND_RESET:
      if (reset_target_ != nullptr && reset_target_->request_reset(c.t_ns)) {
        cmd_accepted_.fetch_add(1, std::memory_order_relaxed);
        return VIO_CAN_RESULT_ACCEPTED;
      }
      cmd_rejected_.fetch_add(1, std::memory_order_relaxed);
      return VIO_CAN_RESULT_REJECTED;
    case VIO_CAN_COMMAND_SET_ORIGIN: {
      if (!have_state_ || status_ == EstimatorStatus::initialising || status_ == EstimatorStatus::lost) {
        cmd_rejected_.fetch_add(1, std::memory_order_relaxed);
        return VIO_CAN_RESULT_REJECTED;
      }
      // The new origin is the current position and heading. Composed with the previous origin,
      // Rz(-(yaw - yaw_old)) Rz(-yaw_old) (p - p_old - R_old^T p') collapses to Rz(-yaw) (p - p):
      // the estimator-frame pose itself, whatever origins came before. Heading: the direction of the
      // vehicle's forward axis projected on the ground. Not the ZYX Euler yaw atan2(R10, R00), which
      // is that of body x: with the EuRoC-style mounting (body x up, z forward) body x is vertical
      // and its ground direction is noise. Should the forward axis itself be near vertical (a
      // misconfiguration, or a robot on a steep ramp), the most horizontal body axis stands in.
      const core::NavState& x = propagator_.state();
      Eigen::Vector3d f = x.R_w_i * forward_i_;
      if (f.head<2>().norm() < 0.3) {
        Eigen::Index k = 0;
        x.R_w_i.topRows<2>().colwise().norm().maxCoeff(&k);
        f = x.R_w_i.col(k);
      }
      const double yaw = std::atan2(f.y(), f.x());
      R_wp_w_ = Eigen::AngleAxisd(-yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      p0_w_ = x.p_w;
      ++origin_changes_;
      origins_.fetch_add(1, std::memory_order_relaxed);
      cmd_accepted_.fetch_add(1, std::memory_order_relaxed);
      return VIO_CAN_RESULT_ACCEPTED;
    }
    default:
      cmd_unknown_.fetch_add(1, std::memory_order_relaxed);
      return VIO_CAN_RESULT_UNKNOWN_COMMAND;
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
  s.commands_accepted = cmd_accepted_.load(std::memory_order_relaxed);
  s.commands_rejected = cmd_rejected_.load(std::memory_order_relaxed);
  s.commands_unknown = cmd_unknown_.load(std::memory_order_relaxed);
  s.commands_malformed = cmd_malformed_.load(std::memory_order_relaxed);
  s.acks_sent = acks_sent_.load(std::memory_order_relaxed);
  s.acks_failed = acks_failed_.load(std::memory_order_relaxed);
  s.origin_changes = origins_.load(std::memory_order_relaxed);
  return s;
}

}  // namespace vio::firmware
