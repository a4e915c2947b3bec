#include "vio/firmware/visual_inertial_estimator.hpp"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "vio/core/estimator/start_covariance.hpp"
#include "vio/core/estimator/wheel_speed_measurement.hpp"
#include "vio/core/imu/tilt.hpp"
#include "vio/firmware/inertial_only_estimator.hpp"  // make_snapshot

namespace vio::firmware {
namespace {

// The static start fixes yaw = 0 and the origin by convention; as the smoother's prior that
// convention is the gauge, so it is tight (the published covariance then says "yaw relative to the
// start", which is what it is).
core::StaticInitializerConfig with_gauge(core::StaticInitializerConfig c) {
  c.yaw_sigma_rad = 1e-3;
  return c;
}

core::ImuMeasurement to_measurement(const hal::ImuSample& s) {
  core::ImuMeasurement m;
  m.t_ns = s.t_ns;
  m.gyro_rps = Eigen::Vector3d(s.gyro_rps[0], s.gyro_rps[1], s.gyro_rps[2]);
  m.accel_mps2 = Eigen::Vector3d(s.accel_mps2[0], s.accel_mps2[1], s.accel_mps2[2]);
  return m;
}

// The recent reprojection level: an exponential average over about 100 frames (5 s at 20 Hz).
constexpr double kReprojectionAverageAlpha = 0.01;
// Publish every this many IMU samples while dead-reckoning (the publisher propagates in between).
constexpr int kDeadReckoningPublishEvery = 4;
// A reset request stamped further ahead of the IMU than this is not on the IMU's clock: acted on now.
constexpr std::int64_t kResetStampAheadMaxNs = 10'000'000'000;
// After a requested reset, a still IMU window is a static start only below this dead-reckoned speed.
constexpr double kStillAfterResetMaxSpeedMps = 0.2;

}  // namespace

VisualInertialEstimator::VisualInertialEstimator(const VisualInertialEstimatorConfig& config, const core::ImuNoise& noise,
                                                 const core::CameraCalibration& cam0, rt::LatestValue<StateSnapshot>& out,
                                                 const core::CameraCalibration* cam1)
    : config_(config),
      noise_(noise),
      out_(out),
      initializer_(with_gauge(config.static_init), noise),
      dynamic_initializer_(config.dynamic_init_config, noise, cam0),
      smoother_(config.smoother, noise, cam0, cam1),
      front_end_(config.front_end, noise, cam0, cam1),
      dead_reckoning_(smoother_.effective_noise()) {
  pending_.features.reserve(2 * config.front_end.detector.max_features + 16);
  publish_online_calibration();
}

Eigen::Matrix<double, 6, 1> VisualInertialEstimator::load_extrinsic(int first) const noexcept {
  Eigen::Matrix<double, 6, 1> v;
  for (int i = 0; i < 6; ++i) {
    v[i] = static_cast<double>(extrinsic_n_[static_cast<std::size_t>(first + i)].load(std::memory_order_relaxed)) * 1e-9;
  }
  return v;
}

void VisualInertialEstimator::publish_online_calibration() {
  const Eigen::Matrix<double, 6, 1> xi = smoother_.extrinsic_correction(), sigma = smoother_.extrinsic_sigma();
  for (int i = 0; i < 6; ++i) {
    extrinsic_n_[static_cast<std::size_t>(i)].store(std::llround(xi[i] * 1e9), std::memory_order_relaxed);
    extrinsic_n_[static_cast<std::size_t>(6 + i)].store(std::llround(sigma[i] * 1e9), std::memory_order_relaxed);
  }
  const auto td_ns = static_cast<std::int64_t>(std::llround(smoother_.time_offset_s() * 1e9));
  td_ns_.store(td_ns, std::memory_order_relaxed);
  td_sigma_ns_.store(static_cast<std::int64_t>(std::llround(smoother_.time_offset_sigma_s() * 1e9)),
                     std::memory_order_relaxed);
  td_clamps_.store(smoother_.time_offset_clamps(), std::memory_order_relaxed);
}

VisualInertialEstimator::~VisualInertialEstimator() = default;

void VisualInertialEstimator::publish(const core::NavState& nav, const core::ImuBias& bias, const core::Matrix15d& cov,
                                      EstimatorStatus status, std::uint32_t tracked, std::uint32_t inliers) {
  StateSnapshot s = make_snapshot(nav, bias, cov, status);
  s.reset_counter = reset_count_.load(std::memory_order_relaxed);
  s.tracked_features = tracked;
  s.inliers = inliers;
  out_.publish(s);
  published_gyro_bias_rps_ = bias.gyro_rps;
}

void VisualInertialEstimator::start_smoother(const core::WindowState& x0, const core::Matrix15d& covariance) {
  started_ = smoother_.initialize(x0, covariance);
  dead_reckoning_active_ = false;
  t_last_frame_state_ns_ = x0.nav.t_ns;
  last_good_ = x0;
}

void VisualInertialEstimator::restart_from(const core::WindowState& x, bool count_reset, double tilt_sigma_rad,
                                           double velocity_sigma_mps) {
  // Position and yaw tight around the current values (the gauge, and a continuous output frame);
  // everything else as uncertain as after a start from rest (or as given).
  core::StartSigmas s;
  s.tilt_rad = tilt_sigma_rad;
  s.velocity_mps = velocity_sigma_mps;
  start_smoother(x, core::start_covariance(x.nav.R_w_i, s));
  if (count_reset) {
    reset_count_.fetch_add(1, std::memory_order_relaxed);
    resets_.fetch_add(1, std::memory_order_relaxed);
  }
}

void VisualInertialEstimator::start_moving(const core::ImuMeasurement& m) {
  const core::ImuWindowStats& w = initializer_.last_window();
  // The mean specific force is R^T (a_mean - g): up to the body's mean acceleration, the up direction.
  if (w.samples < 2 || !(w.accel_mean_mps2.norm() > 0.5 * core::kStandardGravityMps2)) return;
  core::WindowState x0;
  x0.nav.t_ns = m.t_ns;
  x0.nav.R_w_i = core::rotation_from_up_direction(w.accel_mean_mps2);
  // The origin and yaw = 0 by convention (the gauge).
  core::StartSigmas s;
  s.tilt_rad = config_.moving_start_tilt_sigma_rad;
  s.velocity_mps = config_.moving_start_velocity_sigma_mps;
  s.gyro_bias_rps = 0.02;
  core::Matrix15d P = core::start_covariance(x0.nav.R_w_i, s);
  if (reanchor_) {
    place_at_dead_reckoning(x0, P);
    // After a requested reset the dead-reckoned velocity and biases are better means than zero
    // (with the same wide sigmas): at a constant velocity neither the IMU nor a monocular camera
    // observes the speed, and a zero-velocity prior would stop the pose.
    x0.nav.v_w = dead_reckoning_.state().v_w;
    x0.bias = dead_reckoning_.bias();
  }
  start_smoother(x0, P);
  if (!started_) return;
  reanchor_ = false;
  moving_starts_.fetch_add(1, std::memory_order_relaxed);
  note_init_time(m.t_ns - t_first_imu_ns_, 2);
  publish(x0.nav, x0.bias, P, EstimatorStatus::inertial_only, 0, 0);
}

void VisualInertialEstimator::try_dynamic_start(const core::TrackedFrame& tracked) {
  const core::ViInitStatus st = dynamic_initializer_.add_frame(tracked, tracked.t_ns + td_ns_.load(std::memory_order_relaxed),
                                                              smoother_.imu_buffer());
  const core::VisualInertialInitialization& r = dynamic_initializer_.result();
  dynamic_init_attempts_.store(static_cast<std::uint64_t>(r.attempts), std::memory_order_relaxed);
  if (st != core::ViInitStatus::kInitialized) return;
  core::WindowState x0 = r.state;
  core::Matrix15d P = r.covariance;
  if (reanchor_) place_at_dead_reckoning(x0, P);
  start_smoother(x0, P);
  if (!started_) return;
  reanchor_ = false;
  dynamic_starts_.fetch_add(1, std::memory_order_relaxed);
  note_init_time(r.state.nav.t_ns - t_first_imu_ns_, 3);
  publish(x0.nav, x0.bias, P, EstimatorStatus::inertial_only, 0, 0);
}

bool VisualInertialEstimator::diverged(const core::WindowState& x) const {
  if (!x.nav.p_w.allFinite() || !x.nav.v_w.allFinite() || !x.nav.R_w_i.allFinite() || !x.bias.gyro_rps.allFinite() ||
      !x.bias.accel_mps2.allFinite()) {
    return true;
  }
  return x.nav.v_w.norm() > config_.max_speed_mps || x.bias.gyro_rps.norm() > config_.max_gyro_bias_rps ||
         x.bias.accel_mps2.norm() > config_.max_accel_bias_mps2;
}

void VisualInertialEstimator::on_imu(const hal::ImuSample& sample) noexcept {
  if (!front_end_threaded_) front_end_.on_imu(sample);
  const core::ImuMeasurement m = to_measurement(sample);
  if (config_.imu_range.saturated(m)) {
    // Not a measurement: left out, so the smoother sees a hole it will not bridge. The output says
    // at once that it is dead reckoning (and the publisher holds its propagation over such samples).
    imu_saturated_.fetch_add(1, std::memory_order_relaxed);
    if (started_ && !dead_reckoning_active_) {
      enter_dead_reckoning();
      publish_dead_reckoning();
    }
    return;
  }
  if (!smoother_.add_imu(m)) return;  // not after the previous sample, or not finite
  for (WheelSpeedSample w; wheel_ring_.try_pop(w);) {
    if (!config_.smoother.wheel_speed.enabled) continue;
    if (smoother_.add_wheel_speed(core::WheelSpeedMeasurement{w.t_ns, w.speed_mps})) {
      wheel_used_.fetch_add(1, std::memory_order_relaxed);
    } else {
      wheel_refused_.fetch_add(1, std::memory_order_relaxed);
    }
  }
  t_last_imu_ns_ = m.t_ns;
  if (t_first_imu_ns_ < 0) t_first_imu_ns_ = m.t_ns;
  if (t_init_start_ns_ < 0) t_init_start_ns_ = m.t_ns;
  if (const std::int64_t after = reset_after_ns_.load(std::memory_order_acquire);
      after != INT64_MAX && (m.t_ns > after || after - m.t_ns > kResetStampAheadMaxNs)) {
    reset_after_ns_.store(INT64_MAX, std::memory_order_relaxed);  // (a request in between is merged)
    reset_on_request(m);
    return;
  }
  if (has_pending_ && m.t_ns >= pending_t_imu_ns_) {
    has_pending_ = false;
    use_tracked(pending_);
  }
  if (!started_) {
    if (reanchor_) {
      // Re-initialising after a requested reset: the last state dead-reckoned, said as initialising.
      dead_reckoning_.add(m);
      if (dead_reckoning_publish_phase_++ % kDeadReckoningPublishEvery == 0) {
        publish(dead_reckoning_.state(), dead_reckoning_.bias(), dead_reckoning_.covariance(),
                EstimatorStatus::initialising, 0, 0);
      }
    }
    const core::StaticInitStatus st = initializer_.add(m);
    // A still IMU window is also what a constant velocity looks like: after a requested reset the
    // dead-reckoned speed tells them apart. Cruising is no static start (its v = 0 prior would fight
    // vision) but a moving start at once: the window's mean specific force is the up direction.
    if (st == core::StaticInitStatus::kInitialized && reanchor_ &&
        dead_reckoning_.state().v_w.norm() > kStillAfterResetMaxSpeedMps) {
      start_moving(m);  // (from the window's statistics, so before the reset below)
      if (!started_) initializer_.reset();
      return;
    }
    if (st == core::StaticInitStatus::kMoving && config_.moving_start_after_s > 0.0 &&
        static_cast<double>(m.t_ns - t_init_start_ns_) * 1e-9 >= config_.moving_start_after_s) {
      start_moving(m);
      return;
    }
    if (st != core::StaticInitStatus::kInitialized) return;
    const core::StaticInitialization& r = initializer_.result();
    core::WindowState x0{r.state, r.bias};
    core::Matrix15d P = r.covariance;
    if (reanchor_) place_at_dead_reckoning(x0, P);
    start_smoother(x0, P);
    if (started_) reanchor_ = false;
    note_init_time(r.time_to_initialize_ns, 1);
    publish(x0.nav, x0.bias, P, EstimatorStatus::inertial_only, 0, 0);
    return;
  }
  if (!dead_reckoning_active_) {
    if (static_cast<double>(m.t_ns - t_last_frame_state_ns_) * 1e-9 <= config_.vision_timeout_s) return;
    enter_dead_reckoning();  // vision has gone quiet
  } else {
    dead_reckoning_.add(m);
  }
  if (dead_reckoning_publish_phase_++ % kDeadReckoningPublishEvery == 0) publish_dead_reckoning();
}

void VisualInertialEstimator::reset_on_request(const core::ImuMeasurement& m) {
  if (started_) {
    // Carry the last smoothed state forward to this sample (the buffer holds m already), for the
    // output meanwhile and to place the new start.
    if (!dead_reckoning_active_) {
      enter_dead_reckoning();
    } else {
      dead_reckoning_.add(m);
    }
    reanchor_ = true;
  } else if (reanchor_) {
    dead_reckoning_.add(m);  // a second request while re-initialising: go on from where it was
  }
  // (Before the first start there is nothing to carry: the initialisers just begin again.)
  started_ = false;
  has_pending_ = false;
  smoother_.reset();
  initializer_.reset();
  dynamic_initializer_.reset();
  t_init_start_ns_ = m.t_ns;
  reset_count_.fetch_add(1, std::memory_order_relaxed);
  resets_.fetch_add(1, std::memory_order_relaxed);
  commanded_resets_.fetch_add(1, std::memory_order_relaxed);
  if (reanchor_) {
    publish(dead_reckoning_.state(), dead_reckoning_.bias(), dead_reckoning_.covariance(), EstimatorStatus::initialising,
            0, 0);
    dead_reckoning_publish_phase_ = 1;
  }
}

void VisualInertialEstimator::place_at_dead_reckoning(core::WindowState& x, core::Matrix15d& P) const {
  // The rotation Rz about the world's vertical that best turns the new start's attitude onto the
  // dead-reckoned one: the z twist of M = R_a R_x^T, the angle maximising tr(Rz(psi)^T M), psi =
  // atan2(M10 - M01, M00 + M11). Not a difference of ZYX Euler yaws atan2(R10, R00): that is the
  // heading of body x, which the EuRoC-style mounting (body x up) points at the sky, where it is
  // noise. Rz keeps gravity along -z and the tilt; the body-frame attitude error is unchanged, the
  // world-frame velocity and position errors rotate: P' = J P J^T, J = diag(I, Rz, Rz, I, I) on
  // [dphi dv dp bg ba].
  const core::NavState& a = dead_reckoning_.state();
  const Eigen::Matrix3d M = a.R_w_i * x.nav.R_w_i.transpose();
  const double dyaw = std::atan2(M(1, 0) - M(0, 1), M(0, 0) + M(1, 1));
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(dyaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  x.nav.R_w_i = Rz * x.nav.R_w_i;
  x.nav.v_w = Rz * x.nav.v_w;
  x.nav.p_w = a.p_w;  // the starts put their own origin at their position (p = 0)
  core::Matrix15d J = core::Matrix15d::Identity();
  J.block<3, 3>(3, 3) = Rz;
  J.block<3, 3>(6, 6) = Rz;
  P = J * P * J.transpose();
}

void VisualInertialEstimator::note_init_time(std::int64_t ns, std::uint8_t kind) noexcept {
  if (init_time_ns_.load(std::memory_order_relaxed) >= 0) return;  // a restart, not the first start
  first_start_.store(kind, std::memory_order_relaxed);
  init_time_ns_.store(ns, std::memory_order_relaxed);
}

void VisualInertialEstimator::restart_after_imu_break() {
  if (!dead_reckoning_active_) enter_dead_reckoning();  // carries last_good_ across the hole
  restart_from(core::WindowState{dead_reckoning_.state(), dead_reckoning_.bias()}, true,
               config_.moving_start_tilt_sigma_rad, config_.moving_start_velocity_sigma_mps);
  imu_breaks_.fetch_add(1, std::memory_order_relaxed);
}

void VisualInertialEstimator::enter_dead_reckoning() {
  // Carry the last smoothed state forward with the IMU from its own time.
  dead_reckoning_.reset(last_good_.nav, last_good_.bias, smoother_.newest_covariance());
  smoother_.imu_buffer().visit_from(last_good_.nav.t_ns, [this](const core::ImuMeasurement& s) { dead_reckoning_.add(s); });
  dead_reckoning_active_ = true;
  dead_reckoning_publish_phase_ = 0;
}

void VisualInertialEstimator::publish_dead_reckoning() {
  publish(dead_reckoning_.state(), dead_reckoning_.bias(), dead_reckoning_.covariance(), EstimatorStatus::inertial_only, 0,
          0);
  inertial_only_published_.fetch_add(1, std::memory_order_relaxed);
}

void VisualInertialEstimator::on_frame(const hal::Frame& frame) noexcept {
  front_end_.process(frame, 0);
  use(front_end_.result(0));
  front_end_.after_result(published_gyro_bias_rps_, td_ns_.load(std::memory_order_relaxed));
}

void VisualInertialEstimator::on_frame_result(std::int64_t /*t_ns*/, std::size_t slot) noexcept {
  use(front_end_.result(slot));
  // Before the pipeline gives the slot back (VisualFrontEndStage: why this orders the two threads).
  front_end_.after_result(published_gyro_bias_rps_, td_ns_.load(std::memory_order_relaxed));
}

void VisualInertialEstimator::use(const FrontEndResult& r) noexcept {
  frames_seen_.fetch_add(1, std::memory_order_relaxed);
  // (Not after a requested reset while moving: at a steady speed the alignment observes neither the
  // velocity nor the scale, and the moving start from the dead-reckoned velocity does better.)
  const bool moving_at_reset = reanchor_ && dead_reckoning_.state().v_w.norm() > kStillAfterResetMaxSpeedMps;
  if (!started_ && config_.dynamic_init && !moving_at_reset && r.verdict == FrontEndVerdict::tracked && t_first_imu_ns_ >= 0) {
    // The frame that completes a dynamic start is where the window begins: not added again.
    try_dynamic_start(r.tracked);
    frames_rejected_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (!started_ || r.verdict == FrontEndVerdict::rejected) {
    frames_rejected_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  if (r.verdict == FrontEndVerdict::frozen) {
    // The same image again: no visual information, and tracking it would claim the robot stands
    // still. Dead-reckon from the last smoothed state at once, flagged inertial_only.
    frames_frozen_.fetch_add(1, std::memory_order_relaxed);
    if (!dead_reckoning_active_) {
      enter_dead_reckoning();
      publish_dead_reckoning();
    }
    return;
  }
  if (has_pending_) {
    // A newer frame while one still waits for the IMU (an offset beyond a frame period): the older
    // one is given up.
    has_pending_ = false;
    frames_rejected_.fetch_add(1, std::memory_order_relaxed);
  }
  use_tracked(r.tracked);
}

void VisualInertialEstimator::use_tracked(const core::TrackedFrame& tracked) noexcept {
  core::SmootherUpdate u = smoother_.add_frame(tracked);
  if (u.rejection == core::FrameRejection::kImuNotCovering && t_last_imu_ns_ >= tracked.t_ns &&
      t_last_imu_ns_ < u.t_ns && &tracked != &pending_) {
    // The IMU has reached the camera stamp but not the frame's IMU time (stamp + td): the pipeline
    // hands frames over by their camera stamp, and a positive offset (as calibrated, or as
    // estimated online) puts them later. Kept (a copy into reserved storage) until the IMU reaches
    // it. (Short of the stamp itself the IMU has a hole, saturated samples left out: not held.)
    pending_ = tracked;
    pending_t_imu_ns_ = u.t_ns;
    has_pending_ = true;
    return;
  }
  if ((u.rejection == core::FrameRejection::kImuGap || u.rejection == core::FrameRejection::kImuNotCovering) &&
      t_last_imu_ns_ >= u.t_ns) {
    // The IMU has reached past this frame, across a hole longer than the smoother bridges (or than
    // its buffer): restart it where dead reckoning has got to. That state is at the newest IMU
    // sample, at or after this frame, so the restarted window begins with the next frame. While the
    // IMU has not reached the frame yet (inside the hole) the frame is just not used.
    restart_after_imu_break();
    u = smoother_.add_frame(tracked);
  }
  last_update_ = u;
  if (u.rejection != core::FrameRejection::kNone) {
    frames_rejected_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  const std::uint64_t used = frames_used_.fetch_add(1, std::memory_order_relaxed) + 1;
  if (u.keyframe) keyframes_.fetch_add(1, std::memory_order_relaxed);
  count_solve(u);
  // Only this thread writes them: load + store, no read-modify-write needed.
  reprojection_rms_sum_px_.store(reprojection_rms_sum_px_.load(std::memory_order_relaxed) + u.reprojection_rms_px,
                                 std::memory_order_relaxed);
  const double recent = reprojection_rms_recent_px_.load(std::memory_order_relaxed);
  const double alpha = std::max(1.0 / static_cast<double>(used), kReprojectionAverageAlpha);
  reprojection_rms_recent_px_.store(recent + alpha * (u.reprojection_rms_px - recent), std::memory_order_relaxed);
  if (config_.smoother.estimate_time_offset || config_.smoother.estimate_extrinsics) publish_online_calibration();
  const core::WindowState& x = smoother_.newest();
  if (diverged(x)) {
    restart_from(last_good_, true);
    publish(last_good_.nav, last_good_.bias, smoother_.newest_covariance(), EstimatorStatus::lost,
            static_cast<std::uint32_t>(tracked.features.size()), 0);
    return;
  }
  last_good_ = x;
  dead_reckoning_active_ = false;
  t_last_frame_state_ns_ = x.nav.t_ns;
  const EstimatorStatus status =
      u.observed_landmarks >= config_.min_tracking_landmarks ? EstimatorStatus::tracking : EstimatorStatus::inertial_only;
  publish(x.nav, x.bias, smoother_.newest_covariance(), status, static_cast<std::uint32_t>(tracked.features.size()),
          static_cast<std::uint32_t>(u.observed_landmarks));
}

void VisualInertialEstimator::count_solve(const core::SmootherUpdate& u) noexcept {
  if (u.stop == core::SolveStop::kNone) return;
  solves_.fetch_add(1, std::memory_order_relaxed);
  solve_iterations_.fetch_add(static_cast<std::uint64_t>(u.iterations), std::memory_order_relaxed);
  switch (u.stop) {
    case core::SolveStop::kConverged: solves_converged_.fetch_add(1, std::memory_order_relaxed); break;
    case core::SolveStop::kIterationLimit: solves_iteration_limit_.fetch_add(1, std::memory_order_relaxed); break;
    case core::SolveStop::kTimeBudget: solves_time_budget_.fetch_add(1, std::memory_order_relaxed); break;
    case core::SolveStop::kNoDescent: solves_no_descent_.fetch_add(1, std::memory_order_relaxed); break;
    case core::SolveStop::kNone: break;
  }
}

double VisualInertialEstimator::init_time_s() const noexcept {
  const std::int64_t t = init_time_ns_.load(std::memory_order_relaxed);
  return t < 0 ? -1.0 : static_cast<double>(t) * 1e-9;
}

void VisualInertialEstimator::on_wheel_speed(const WheelSpeedSample& sample) noexcept {
  if (!wheel_ring_.try_push(sample)) wheel_dropped_.fetch_add(1, std::memory_order_relaxed);
}

VisualInertialEstimatorCounters VisualInertialEstimator::counters() const noexcept {
  VisualInertialEstimatorCounters c;
  c.frames_seen = frames_seen_.load(std::memory_order_relaxed);
  c.frames_used = frames_used_.load(std::memory_order_relaxed);
  c.frames_rejected = frames_rejected_.load(std::memory_order_relaxed);
  c.keyframes = keyframes_.load(std::memory_order_relaxed);
  c.resets = resets_.load(std::memory_order_relaxed);
  c.moving_starts = moving_starts_.load(std::memory_order_relaxed);
  c.dynamic_starts = dynamic_starts_.load(std::memory_order_relaxed);
  c.dynamic_init_attempts = dynamic_init_attempts_.load(std::memory_order_relaxed);
  c.frames_frozen = frames_frozen_.load(std::memory_order_relaxed);
  c.inertial_only_published = inertial_only_published_.load(std::memory_order_relaxed);
  c.imu_saturated = imu_saturated_.load(std::memory_order_relaxed);
  c.imu_breaks = imu_breaks_.load(std::memory_order_relaxed);
  c.commanded_resets = commanded_resets_.load(std::memory_order_relaxed);
  c.first_start = first_start_.load(std::memory_order_relaxed);
  c.wheel_speeds_used = wheel_used_.load(std::memory_order_relaxed);
  c.wheel_speeds_refused = wheel_refused_.load(std::memory_order_relaxed);
  c.wheel_speeds_dropped = wheel_dropped_.load(std::memory_order_relaxed);
  c.reprojection_rms_px_mean =
      c.frames_used > 0 ? reprojection_rms_sum_px_.load(std::memory_order_relaxed) / static_cast<double>(c.frames_used) : 0.0;
  c.reprojection_rms_px_recent = reprojection_rms_recent_px_.load(std::memory_order_relaxed);
  c.solves.solves = solves_.load(std::memory_order_relaxed);
  c.solves.iterations = solve_iterations_.load(std::memory_order_relaxed);
  c.solves.converged = solves_converged_.load(std::memory_order_relaxed);
  c.solves.iteration_limit = solves_iteration_limit_.load(std::memory_order_relaxed);
  c.solves.time_budget = solves_time_budget_.load(std::memory_order_relaxed);
  c.solves.no_descent = solves_no_descent_.load(std::memory_order_relaxed);
  return c;
}

}  // namespace vio::firmware
