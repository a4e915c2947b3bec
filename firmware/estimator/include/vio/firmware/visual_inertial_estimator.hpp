#pragma once
// VisualInertialEstimator: the estimator stage of the pipeline with vision. On the estimator thread it
//   1. starts from stillness (StaticInitializer: gravity direction, gyro bias; robots start parked),
//      or while moving from the first frames (VisualInertialInitializer: up-to-scale structure from
//      motion with the gyro's rotations, then scale, gravity and velocity by linear alignment; a
//      dynamic start), or, when neither has come within moving_start_after_s, from the mean
//      specific force of the last window as the up direction, zero velocity and zero biases with
//      wide priors (the smoother then finds velocity, tilt and biases from vision + IMU; a loose
//      moving start),
//   2. feeds each frame's tracks from the front end (VisualFrontEndStage: gyro-predicted KLT,
//      detection, RANSAC; on the pipeline's front-end thread, or inline) to the fixed-lag smoother,
//      which it publishes (status tracking while enough landmarks are observed, inertial_only
//      otherwise),
//   3. when frames stop coming or repeat the previous image (FrozenFrameDetector), dead-reckons
//      the last smoothed state with the IMU and publishes that
//      as inertial_only (the publisher's pose never stops, and never claims vision it does not have),
//   4. when the smoother diverges (non-finite state, speed or biases beyond physical bounds),
//      restarts it from the last good state with widened uncertainty, keeping the output frame
//      continuous, and counts the reset,
//   5. when the IMU record breaks (a hole longer than SmootherConfig::max_imu_gap_s, or saturated
//      samples: readings at the full scale of imu_range are not measurements and are left out, which
//      makes a hole), dead-reckons across it and restarts the smoother at the first frame after it
//      from the dead-reckoned pose with the priors of a moving start (velocity and tilt are what the
//      hole corrupted), counted as a reset,
//   6. on request (request_reset(), e.g. a VIO_Command reset from CAN) drops the window and starts
//      again as at power-on: a static start when still; when the robot was moving at the reset
//      (dead-reckoned speed above 0.2 m/s: a still IMU window is then a constant velocity, and
//      at a steady speed neither the alignment of the dynamic start nor one camera observes the
//      speed) a moving start at the first still window, or else after moving_start_after_s counted
//      from the request, with the dead-reckoned velocity and biases as its prior means. Meanwhile
//      it dead-reckons the last state and publishes it as initialising; the new start is placed at
//      the dead-reckoned position and yaw, so the output frame stays continuous (as after the
//      automatic restarts). Counted in reset_count() / counters().resets like the automatic
//      restarts, and in counters().commanded_resets on its own.
// Front end and smoother allocate up front; OpenCV's calls inside the front end still allocate
// (measured in tests/vio_core/frontend_alloc_test), the smoother does not.
#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/estimator/sliding_window_smoother.hpp"
#include "vio/core/estimator/smoother_config.hpp"
#include "vio/core/estimator/visual_inertial_initializer.hpp"
#include "vio/core/frontend/front_end_config.hpp"
#include "vio/core/imu/imu_propagator.hpp"
#include "vio/core/imu/imu_range.hpp"
#include "vio/core/imu/static_initializer.hpp"
#include "vio/firmware/sample_sink.hpp"
#include "vio/firmware/state_snapshot.hpp"
#include "vio/firmware/smoother_solve_counts.hpp"
#include "vio/firmware/visual_front_end_stage.hpp"
#include "vio/firmware/wheel_speed_observer.hpp"
#include "vio/rt/latest_value.hpp"
#include "vio/rt/spsc_ring.hpp"

namespace vio::firmware {

struct VisualInertialEstimatorConfig {
  core::FrontEndConfig front_end;
  core::SmootherConfig smoother;
  core::StaticInitializerConfig static_init;
  // The dynamic start from the first frames while moving (false: static or loose moving start only).
  bool dynamic_init = true;
  core::VisualInertialInitializerConfig dynamic_init_config;
  // Observed landmarks below which a frame's state is published as inertial_only, not tracking.
  int min_tracking_landmarks = 15;
  // Without a still window this long after the first IMU sample, start moving (0: never).
  double moving_start_after_s = 3.0;
  // Prior sigmas of a moving start: tilt from a mean specific force that includes the body's mean
  // acceleration (0.1 rad: 1 m/s^2 of it), velocity unknown (a walking pace to a slow drive).
  double moving_start_tilt_sigma_rad = 0.1;
  double moving_start_velocity_sigma_mps = 2.0;
  // Without a frame for this long, the estimator dead-reckons and publishes inertial_only.
  double vision_timeout_s = 0.5;
  // Physical bounds beyond which the smoother's state is declared diverged.
  double max_speed_mps = 30.0;
  double max_gyro_bias_rps = 0.5;
  double max_accel_bias_mps2 = 2.0;
  // Full scale of the IMU as configured in the device; samples at it are saturated (left out).
  core::ImuRange imu_range;
};

struct VisualInertialEstimatorCounters {
  std::uint64_t frames_seen = 0;
  std::uint64_t frames_used = 0;          // went through the smoother
  std::uint64_t frames_rejected = 0;      // bad format/size, before initialisation, IMU gap, ...
  std::uint64_t keyframes = 0;
  std::uint64_t resets = 0;
  std::uint64_t moving_starts = 0;        // loose-prior initialisations without a still window
  std::uint64_t dynamic_starts = 0;       // initialisations by VisualInertialInitializer
  std::uint64_t dynamic_init_attempts = 0;
  std::uint64_t frames_frozen = 0;        // repeats of the previous image (not used; dead reckoning)
  std::uint64_t inertial_only_published = 0;
  std::uint64_t imu_saturated = 0;        // samples left out at full scale
  std::uint64_t imu_breaks = 0;           // restarts after a hole in the IMU record
  std::uint64_t commanded_resets = 0;     // request_reset() acted on (also counted in resets)
  std::uint8_t first_start = 0;           // the start after power-on: 0 none yet, 1 static, 2 moving, 3 dynamic
  // Wheel odometry (SmootherConfig::wheel_speed): speeds the smoother took, refused (out of order,
  // not finite: the sender's invalid value), and lost at the full hand-over ring.
  std::uint64_t wheel_speeds_used = 0;
  std::uint64_t wheel_speeds_refused = 0;
  std::uint64_t wheel_speeds_dropped = 0;
  // Reprojection error after each solve (SmootherUpdate::reprojection_rms_px): its mean over the used
  // frames and its recent level (an exponential average over about 5 s of frames).
  double reprojection_rms_px_mean = 0.0;
  double reprojection_rms_px_recent = 0.0;
  SmootherSolveCounts solves;
};

// Also the CAN receive thread's WheelSpeedObserver: each VIO_WheelSpeed reaches the estimator thread
// through an SPSC ring (one producer, the receive thread) and, with SmootherConfig::wheel_speed
// enabled, the smoother's wheel-speed factor; disabled, the speeds are drained and dropped.
class VisualInertialEstimator final : public SampleSink, public WheelSpeedObserver {
 public:
  // cam1 (optional) makes it stereo: frames with two views (hal::FrameInfo::views) are matched
  // cam0 -> cam1 and both observations enter the smoother; single-view frames still work (mono).
  // Throws std::invalid_argument on unusable calibration or configuration.
  VisualInertialEstimator(const VisualInertialEstimatorConfig& config, const core::ImuNoise& noise,
                          const core::CameraCalibration& cam0, rt::LatestValue<StateSnapshot>& out,
                          const core::CameraCalibration* cam1 = nullptr);
  ~VisualInertialEstimator() override;

  void on_imu(const hal::ImuSample& sample) noexcept override;
  // Inline: runs the front end on this (the estimator) thread, then uses its result.
  void on_frame(const hal::Frame& frame) noexcept override;
  // The front end on its own thread: give front_end_stage() to SensorPipelineConfig::frame_stage;
  // the pipeline then calls this with its results (and never on_frame).
  void on_frame_result(std::int64_t t_ns, std::size_t slot) noexcept override;
  // Before the pipeline starts: from now on the IMU reaches the front end through the pipeline's
  // front-end thread, not through on_imu.
  FrameStage& front_end_stage() noexcept {
    front_end_threaded_ = true;
    return front_end_;
  }

  // The CAN receive thread (one producer): queued for the estimator thread, which hands it to the
  // smoother at its next IMU sample. Never blocks; a full ring drops the sample (counted).
  void on_wheel_speed(const WheelSpeedSample& sample) noexcept override;

  // Any thread: asks for a reset (item 6 above), acted on by the estimator thread at its first IMU
  // sample later than after_t_ns (the command's reception time, on the IMU's clock), so that in a
  // replay the reset lands on the same sample every run as long as the estimator has not passed that
  // time yet (it usually runs behind the IMU); a sample already later acts at once, and so does one
  // more than 10 s earlier (a stamp not on the IMU's clock). Requests before it acts are one (the
  // earliest time counts). Always taken (true).
  bool request_reset(std::int64_t after_t_ns = INT64_MIN) noexcept {
    std::int64_t cur = reset_after_ns_.load(std::memory_order_relaxed);
    while (after_t_ns < cur &&
           !reset_after_ns_.compare_exchange_weak(cur, after_t_ns, std::memory_order_release, std::memory_order_relaxed)) {
    }
    return true;
  }

  // Any thread. init_time_s is that of the first start after power-on.
  double init_time_s() const noexcept;
  std::uint8_t reset_count() const noexcept { return reset_count_.load(std::memory_order_relaxed); }
  VisualInertialEstimatorCounters counters() const noexcept;
  // The camera-IMU time offset in use (t_imu = t_cam + td; the online estimate when
  // SmootherConfig::estimate_time_offset) and its standard deviation (0 when not estimated).
  double time_offset_s() const noexcept { return static_cast<double>(td_ns_.load(std::memory_order_relaxed)) * 1e-9; }
  double time_offset_sigma_s() const noexcept { return static_cast<double>(td_sigma_ns_.load(std::memory_order_relaxed)) * 1e-9; }
  // LM steps that ended at the hard bound on td (SmootherConfig::time_offset_bound_s).
  std::uint64_t time_offset_clamps() const noexcept { return td_clamps_.load(std::memory_order_relaxed); }
  // The online correction of cam0's extrinsic from the calibration, xi = [theta (rad); dt (m)]
  // (SlidingWindowSmoother::extrinsic_correction), and its standard deviations; zeros when
  // SmootherConfig::estimate_extrinsics is off.
  Eigen::Matrix<double, 6, 1> extrinsic_correction() const noexcept { return load_extrinsic(0); }
  Eigen::Matrix<double, 6, 1> extrinsic_sigma() const noexcept { return load_extrinsic(6); }
  // Estimator thread only (tests, diagnostics).
  const core::SlidingWindowSmoother& smoother() const { return smoother_; }
  const core::SmootherUpdate& last_update() const { return last_update_; }

 private:
  void start_smoother(const core::WindowState& x0, const core::Matrix15d& covariance);
  // Position and yaw stay tight (the gauge); the other sigmas are the new start's uncertainty.
  void restart_from(const core::WindowState& x, bool count_reset, double tilt_sigma_rad = 0.05,
                    double velocity_sigma_mps = 0.5);
  void restart_after_imu_break();
  bool diverged(const core::WindowState& x) const;
  void start_moving(const core::ImuMeasurement& m);
  void reset_on_request(const core::ImuMeasurement& m);
  // After a requested reset: the start x (and its covariance P) rotated about the vertical and moved
  // so that its position and yaw are those dead reckoning has reached.
  void place_at_dead_reckoning(core::WindowState& x, core::Matrix15d& P) const;
  void note_init_time(std::int64_t ns, std::uint8_t kind) noexcept;  // kind as counters().first_start
  void try_dynamic_start(const core::TrackedFrame& tracked);
  void enter_dead_reckoning();
  // td, the extrinsic and their sigmas into the atomics other threads read.
  void publish_online_calibration();
  Eigen::Matrix<double, 6, 1> load_extrinsic(int first) const noexcept;
  void publish_dead_reckoning();
  void count_solve(const core::SmootherUpdate& u) noexcept;
  void use(const FrontEndResult& r) noexcept;
  void use_tracked(const core::TrackedFrame& tracked) noexcept;
  void publish(const core::NavState& nav, const core::ImuBias& bias, const core::Matrix15d& cov, EstimatorStatus status,
               std::uint32_t tracked, std::uint32_t inliers);

  VisualInertialEstimatorConfig config_;
  core::ImuNoise noise_;
  rt::LatestValue<StateSnapshot>& out_;
  core::StaticInitializer initializer_;
  core::VisualInertialInitializer dynamic_initializer_;
  core::SlidingWindowSmoother smoother_;
  VisualFrontEndStage front_end_;
  bool front_end_threaded_ = false;
  core::ImuPropagator dead_reckoning_;
  core::SmootherUpdate last_update_;
  Eigen::Vector3d published_gyro_bias_rps_ = Eigen::Vector3d::Zero();  // of the newest published state
  core::WindowState last_good_;  // newest state that passed the divergence check

  bool started_ = false;           // the smoother has a window
  bool dead_reckoning_active_ = false;
  std::int64_t t_last_frame_state_ns_ = 0;  // IMU-clock time of the last smoothed frame
  std::int64_t t_last_imu_ns_ = 0;
  std::int64_t t_first_imu_ns_ = -1;
  std::int64_t t_init_start_ns_ = -1;  // first IMU sample since power-on or the last requested reset
  bool reanchor_ = false;              // re-initialising after a requested reset: place the start
  int dead_reckoning_publish_phase_ = 0;
  core::TrackedFrame pending_;  // a frame waiting for the IMU to reach its time
  std::int64_t pending_t_imu_ns_ = 0;
  bool has_pending_ = false;

  std::atomic<std::int64_t> init_time_ns_{-1};
  std::atomic<std::int64_t> td_ns_{0}, td_sigma_ns_{0};  // the smoother's, after each frame
  std::atomic<std::uint64_t> td_clamps_{0};
  std::array<std::atomic<std::int64_t>, 12> extrinsic_n_{};  // correction then sigmas, in nrad / nm
  std::atomic<std::uint8_t> reset_count_{0};
  std::atomic<std::int64_t> reset_after_ns_{INT64_MAX};  // INT64_MAX: no request
  std::atomic<std::uint64_t> commanded_resets_{0};
  // 128 speeds: 2.5 s of a 50 Hz drive controller, far more than the estimator thread lags.
  rt::SpscRing<WheelSpeedSample, 128> wheel_ring_;
  std::atomic<std::uint64_t> wheel_used_{0}, wheel_refused_{0}, wheel_dropped_{0};
  std::atomic<std::uint8_t> first_start_{0};
  std::atomic<std::uint64_t> frames_seen_{0}, frames_used_{0}, frames_rejected_{0}, keyframes_{0}, resets_{0},
      inertial_only_published_{0}, moving_starts_{0}, dynamic_starts_{0}, dynamic_init_attempts_{0}, frames_frozen_{0},
      imu_saturated_{0}, imu_breaks_{0};
  std::atomic<double> reprojection_rms_sum_px_{0.0}, reprojection_rms_recent_px_{0.0};
  std::atomic<std::uint64_t> solves_{0}, solve_iterations_{0}, solves_converged_{0}, solves_iteration_limit_{0},
      solves_time_budget_{0}, solves_no_descent_{0};
};

}  // namespace vio::firmware
