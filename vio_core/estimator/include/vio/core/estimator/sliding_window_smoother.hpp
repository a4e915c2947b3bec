#pragma once
// SlidingWindowSmoother: the tightly coupled fixed-lag visual-inertial smoother (the back end in the
// sense of VINS-Mono, Qin, Li, Shen, IEEE T-RO 2018, section VI; Basalt, Usenko et al., RA-L 2020).
//
// State: the last N frames of the window (window_keyframes keyframes plus the newest frame), each a
// WindowState (pose, velocity, gyro and accel bias), and the landmarks seen in them, each an inverse
// depth in its host frame. Cost, minimised by Levenberg-Marquardt on the manifold:
//   E = sum_k 1/2 |r_imu(x_k-1, x_k)|^2_Omega                     (imu_factor.hpp)
//     + sum_l sum_obs 1/2 huber(|r_reproj(x_host, x_obs, rho_l)|^2 / sigma^2)   (inverse_depth_reprojection.hpp)
//     + E_prior(x)                                                 (marginalization_prior.hpp)
//     + sum_k 1/2 |r_nhc(x_k)|^2   (optional: a wheeled robot's axle, non_holonomic_factor.hpp)
//     + sum_k 1/2 r_wheel(x_k)^2   (optional: its wheel speed, wheel_speed_factor.hpp; for the states
//                                   whose time the buffered wheel speeds cover, wheel_speed_buffer.hpp)
// Each iteration eliminates the inverse depths by the Schur complement (one scalar per landmark, so
// the reduced camera system over the 15 N frame states is dense and small: 165 x 165 for N = 11),
// solves it by Cholesky and back-substitutes the depths.
// Cost of an update (see tests/vio_core/smoother_bench for the figures): the reprojection terms and
// each landmark's Schur complement are accumulated over the [rot, pos] 6-vector of each frame in
// fixed-size 6x6 blocks, upper triangle only, and scattered into the dense system once; the
// linearisation is kept apart from the LM damping, so a rejected step only re-eliminates the depths
// with the new damping and solves again. The iterations stop on a relative cost decrease below 1e-5
// or a step below 1e-5, at SmootherConfig::max_iterations (a hard cap), or when the next iteration
// would end past SmootherConfig::time_budget_ms (predicted from the duration of the last one; the
// first iteration always runs).
// The newest state's covariance comes from one more Cholesky factorisation at the final estimate:
// the bottom-right 15x15 block of the factor is all it needs.
// Online camera-IMU time offset (SmootherConfig::estimate_time_offset): td becomes one more state,
// the last row of the system after the 15 N frame states. A frame's state keeps the time it was
// given, t_cam + td_k with the td_k of that moment; with the offset at td the image was taken at
// t_cam + td, dt = td - td_k after that state, where the body was at R Exp(w dt), p + v dt (w the gyro
// rate there minus the bias, v the state's velocity; first order, as OpenVINS's MSCKF moves its clone
// to the image time, Li, Mourikis, IJRR 2014). Every reprojection uses those camera-time poses, so
// d r / d td = d r / d [dphi, dp] [w; v] for host and target. (Moving the observations along their
// measured image velocities instead, as VINS-Mono does, was tried first: with 0.5 px noise per frame
// that velocity is mostly noise, and the shift along it is a random perturbation that pins td
// wherever it started, -9 ms staying -9 ms for a true -20, with a claimed sigma of 0.06 ms.)
// The velocity's part through this term is left out of the Jacobian (second order: dt dv). Each
// landmark's Schur complement carries its coupling to td; the marginalisation prior keeps td as a
// trailing global parameter; new frames are stamped with the current estimate.
// Online camera-IMU extrinsic (SmootherConfig::estimate_extrinsics): six more global states after
// td, xi = [theta; dt] with T_i_c0 = (Exp(theta) R_i_c0_cal, t_i_c0_cal + dt), and the stereo rig
// moving with cam0 (T_i_c1 = T_i_c0 T_c0_c1, T_c0_c1 the calibration's). A change of the extrinsic
// moves every camera of frame k as a change M_k d xi of its body pose would (extrinsic_pose_jacobian,
// inverse_depth_reprojection.hpp, at the frame's camera-time pose), so d r / d xi =
// d r / d [dphi, dp]_host M_host + d r / d [dphi, dp]_target M_target; theta is a coordinate, updated
// additively. Observable under rotation about two axes and acceleration (Mirzaei, Roumeliotis,
// IEEE T-RO 2008; OpenVINS calibrates it the same way inside its MSCKF); in the weak directions the
// prior and what marginalisation kept hold it.
// Window management after each update (VINS-Mono's two marginalisation strategies): when the window
// is full and the second-newest frame is not a keyframe, it is dropped (its IMU interval merges into
// the next one, its observations are discarded); otherwise the oldest frame is marginalised into the
// prior together with the landmarks it hosts, whose remaining tracks are re-anchored.
//
// Real time: every store (frames, landmarks, the dense system, the prior) is sized for the largest
// window in the constructor; add_imu, add_wheel_speed and add_frame allocate nothing (tests/vio_core/
// smoother_alloc_test counts). Not thread-safe: one thread feeds it.
#include <array>
#include <chrono>
#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/estimator/imu_factor.hpp"
#include "vio/core/estimator/imu_sample_buffer.hpp"
#include "vio/core/estimator/inverse_depth_reprojection.hpp"
#include "vio/core/estimator/landmark.hpp"
#include "vio/core/estimator/marginalization_prior.hpp"
#include "vio/core/estimator/non_holonomic_factor.hpp"
#include "vio/core/estimator/smoother_config.hpp"
#include "vio/core/estimator/wheel_speed_buffer.hpp"
#include "vio/core/estimator/wheel_speed_factor.hpp"
#include "vio/core/estimator/wheel_speed_measurement.hpp"
#include "vio/core/estimator/window_state.hpp"
#include "vio/core/frontend/tracked_frame.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"

namespace vio::core {

inline constexpr int kMaxLandmarks = 512;
// Wheel speeds kept (when SmootherConfig::wheel_speed is enabled): 40 s at 100 Hz, several times the
// span of a full window (window_keyframes keyframes at most keyframe_max_interval_s apart).
inline constexpr std::size_t kWheelSpeedCapacity = 4096;

enum class FrameRejection {
  kNone,
  kNotInitialized,   // initialize() was not called yet
  kTimeNotIncreasing,
  kImuNotCovering,   // the IMU buffer does not reach from the last frame to this one
  kImuGap,           // it does, across a hole longer than SmootherConfig::max_imu_gap_s
};

// Why an update's Levenberg-Marquardt loop ended: converged (the cost or the step below the
// tolerances), or cut short by SmootherConfig::max_iterations or time_budget_ms, or without descent
// (the damping grew past its bound with no step lowering the cost, or a step was not finite).
// kNone: no solve (the frame was rejected).
enum class SolveStop : std::uint8_t { kNone, kConverged, kIterationLimit, kTimeBudget, kNoDescent };

struct SmootherUpdate {
  int64_t t_ns = 0;                  // frame time on the IMU clock (camera time + td)
  FrameRejection rejection = FrameRejection::kNone;
  bool keyframe = false;
  int iterations = 0;
  SolveStop stop = SolveStop::kNone;
  double cost_before = 0.0;
  double cost_after = 0.0;
  int active_landmarks = 0;          // landmarks in the optimisation
  int observed_landmarks = 0;        // active landmarks observed in this frame: the visual support
  int new_landmarks = 0;             // tracks started in this frame
  int activated_landmarks = 0;       // triangulated and added to the optimisation in this update
  int outlier_observations = 0;      // observations removed after the solve
  int wheel_speed_states = 0;        // window states with a wheel-speed factor (at the solve)
  // RMS reprojection error (pixels) of the observations kept after the solve, and how many: the
  // calibration's health check (a wrong T_i_c or intrinsics leaves it well above the noise).
  double reprojection_rms_px = 0.0;
  int reprojection_observations = 0;
  bool marginalized_oldest = false;
  bool dropped_frame = false;
  bool rebuilt_preintegration = false;  // an interval was preintegrated again (bias moved)
  double solve_ms = 0.0;
};

class SlidingWindowSmoother {
 public:
  // cam1 may be null (monocular). Throws std::invalid_argument on an unusable configuration.
  SlidingWindowSmoother(const SmootherConfig& config, const ImuNoise& noise, const CameraCalibration& cam0,
                        const CameraCalibration* cam1 = nullptr, const Eigen::Vector3d& g_w = standard_gravity_w());

  // IMU samples in strictly increasing time (others are refused: false). Needed before and during
  // operation: the frames are preintegrated from this buffer.
  bool add_imu(const ImuMeasurement& m);

  // Starts the window at x0 (at x0.nav.t_ns) with its covariance as the prior (it fixes the gauge:
  // position and yaw). Discards any earlier window.
  bool initialize(const WindowState& x0, const Matrix15d& covariance);
  bool initialized() const { return frames_ > 0; }
  // Forgets the window, the landmarks and the buffered wheel speeds (the IMU buffer stays; so that a
  // restarted feed, whose times start over, is accepted again). initialize() keeps the wheel speeds:
  // a dynamic start begins at a frame in the past.
  void reset();

  // Wheel speeds (SmootherConfig::wheel_speed) in strictly increasing time on the IMU clock; false
  // (refused) when the factor is disabled, the speed is not finite or the time is not newer than the
  // last one. Each window state gets the speed at its time from these at every solve: a state newer
  // than the last wheel speed gets its factor once the buffer covers it. Same thread as add_frame.
  bool add_wheel_speed(const WheelSpeedMeasurement& m);
  const WheelSpeedBuffer& wheel_speed_buffer() const { return wheel_; }

  // Rotation R_i(t0)_i(t1) integrated from the buffered gyro about the newest gyro bias (for the front
  // end's rotation prior); identity when the buffer does not cover [t0, t1].
  Eigen::Matrix3d gyro_rotation(int64_t t0_ns, int64_t t1_ns) const;

  // One tracked camera frame (t_ns in camera time). Adds the frame, optimises, manages the window.
  SmootherUpdate add_frame(const TrackedFrame& frame);

  const WindowState& newest() const { return states_[static_cast<std::size_t>(frames_ - 1)]; }
  // Marginal covariance of the newest state, from the last update's information matrix.
  const Matrix15d& newest_covariance() const { return newest_covariance_; }
  int frames() const { return frames_; }
  int landmarks() const { return landmark_count_; }
  const Landmark& landmark(int k) const { return landmarks_[static_cast<std::size_t>(k)]; }
  const WindowState& state(int k) const { return states_[static_cast<std::size_t>(k)]; }
  bool is_keyframe(int k) const { return keyframe_[static_cast<std::size_t>(k)]; }
  const SmootherConfig& config() const { return config_; }
  const ImuSampleBuffer& imu_buffer() const { return imu_; }
  // The IMU noise the factors use (the calibration's, times imu_noise_scale).
  const ImuNoise& effective_noise() const { return noise_; }
  // The camera-IMU time offset new frames are stamped with (t_imu = t_cam + td): the calibration's,
  // or the online estimate with its marginal standard deviation (0 when not estimated).
  double time_offset_s() const { return td_s_; }
  double time_offset_sigma_s() const { return td_sigma_s_; }
  // LM steps whose td ended at the edge of the calibration's td +- time_offset_bound_s.
  std::uint64_t time_offset_clamps() const { return td_clamps_; }
  // The camera-IMU extrinsic of cam0 the window uses: the calibration's, or the online estimate.
  const Eigen::Isometry3d& camera_extrinsic() const { return T_i_c0_; }
  // The estimate's change from the calibration, xi = [theta (rad); dt (m)] (camera_extrinsic() is
  // (Exp(theta) R_cal, t_cal + dt)), and its marginal standard deviations (0 when not estimated).
  Eigen::Matrix<double, 6, 1> extrinsic_correction() const;
  const Eigen::Matrix<double, 6, 1>& extrinsic_sigma() const { return ext_sigma_; }

 private:
  using Matrix6d = Eigen::Matrix<double, 6, 6>;
  using Vector6d = Eigen::Matrix<double, 6, 1>;
  // The parameters the whole window shares, after the frame states: [td] and [theta, dt] of the
  // extrinsic, each when estimated (global_dims_ of them, in that order; fixed-size storage).
  static constexpr int kMaxGlobals = MarginalizationPrior::kMaxGlobalDims;
  using GlobalVector = Eigen::Matrix<double, kMaxGlobals, 1>;
  using Matrix6G = Eigen::Matrix<double, 6, kMaxGlobals>;
  using MatrixGG = Eigen::Matrix<double, kMaxGlobals, kMaxGlobals>;
  struct LandmarkSchur {
    double H_ll = 0.0;         // undamped
    double H_ll_damped = 0.0;  // as eliminated by the last assemble()
    double b_l = 0.0;
    uint32_t frame_mask = 0;
    std::array<Vector6d, kMaxWindowFrames> g;  // H_{pose_f, rho}
    GlobalVector g_gl = GlobalVector::Zero();   // H_{globals, rho}
  };
  enum class Scope { kAll, kOldestFrame };

  FrameRejection append_frame(int64_t t_ns);
  void refresh_preintegrations(SmootherUpdate& u);
  void associate(const TrackedFrame& frame, SmootherUpdate& u);
  bool decide_keyframe(const TrackedFrame& frame) const;
  void triangulate_inactive(SmootherUpdate& u);
  bool triangulate(const Landmark& l, double& rho) const;
  void optimize(SmootherUpdate& u);
  // Linearises every factor at the current estimate (H_fixed_, the direct pose system, schur_) and
  // returns the cost; assemble() then forms the reduced system H_, b_ for a damping lambda (LM
  // damping only changes the depth elimination, so a rejected step does not linearise again).
  double linearize(Scope scope);
  void assemble(double lambda);
  double evaluate_cost();
  double landmark_terms(int l, bool jacobians);
  void remove_outliers(SmootherUpdate& u);
  void manage_window(SmootherUpdate& u);
  bool drop_frame(int k);
  void marginalize_oldest();
  void remove_frame_from_landmarks(int k);
  void shift_frames_down(int k);
  void compact_landmarks();
  void update_newest_covariance();
  Matrix6d& pose_block(int a, int c) { return H_pose_[static_cast<std::size_t>(a * kMaxWindowFrames + c)]; }
  void scatter_pose_system();
  // The target-camera part of the reprojection (inverse_depth_reprojection.hpp) of every frame and
  // camera at the current estimate.
  void prepare_targets();
  const ReprojectionTarget& target(int frame, int camera) const {
    return targets_[static_cast<std::size_t>(2 * frame + camera)];
  }
  int find_landmark(uint64_t id) const;
  BodyPose pose(int k) const;
  const Eigen::Isometry3d& T_i_c(int camera) const { return camera == 0 ? T_i_c0_ : T_i_c1_; }
  // The body pose of frame k at its image time (the state's pose when td is not estimated), and
  // d pose / d td there as [w; v] (the rotation part in the body frame).
  BodyPose camera_time_pose(int k) const;
  Vector6d camera_time_rate(int k) const;
  int system_size() const { return kStateDim * frames_ + global_dims_; }
  // The globals' current values and step (system order, see GlobalVector).
  GlobalVector globals() const;
  void apply_global_step(const GlobalVector& d);
  // T_i_c0_, T_i_c1_ from the calibration and the extrinsic's correction.
  void update_extrinsic();
  // The non-holonomic factor of frame k: its cost, and its terms in H_fixed_/b_fixed_ when asked.
  double non_holonomic_terms(int k, bool jacobians);
  // The wheel-speed factor of frame k (0 when no speed covers its time), the same way.
  double wheel_speed_terms(int k, bool jacobians);
  void clear_window();
  void store_frame_gyro(int k);

  SmootherConfig config_;
  ImuNoise noise_;           // scaled by imu_noise_scale
  Eigen::Vector3d g_w_;
  Eigen::Isometry3d T_i_c0_, T_i_c1_;
  bool stereo_ = false;
  bool estimate_td_ = false;
  bool estimate_extrinsic_ = false;
  int global_dims_ = 0;
  int td_g_ = -1, ext_g_ = -1;  // td's and the extrinsic's offsets in the globals (-1: not estimated)
  Eigen::Isometry3d T_i_c0_cal_, T_c0_c1_;
  Eigen::Vector3d ext_theta_ = Eigen::Vector3d::Zero(), ext_dt_m_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d ext_theta_backup_ = Eigen::Vector3d::Zero(), ext_dt_backup_m_ = Eigen::Vector3d::Zero();
  Vector6d ext_sigma_ = Vector6d::Zero();
  std::array<Matrix6d, kMaxWindowFrames> ext_rate_{};  // M_k: d [dphi; dp]_k / d xi at the estimate
  double td_s_ = 0.0;        // camera -> IMU clock (t_imu = t_cam + td)
  double td_sigma_s_ = 0.0;
  std::array<double, kMaxWindowFrames> frame_td_s_{};  // the td each frame's time was stamped with
  std::array<Eigen::Vector3d, kMaxWindowFrames> frame_gyro_rps_{};  // raw gyro at each frame's time
  double fx_ = 1.0, fy_ = 1.0;  // cam0 focal lengths: whitening of normalised residuals into pixels
  double huber_k_ = 1.0;     // threshold in units of sigma

  ImuSampleBuffer imu_;
  WheelSpeedBuffer wheel_;
  int frames_ = 0;
  std::vector<WindowState> states_, states_backup_;
  std::vector<ImuPreintegrator> preintegrations_;  // [k]: interval (k-1, k]; [0] unused
  std::vector<uint8_t> keyframe_;
  MarginalizationPrior prior_;

  std::vector<Landmark> landmarks_;  // sorted by id, [0, landmark_count_) in use
  int landmark_count_ = 0;
  std::vector<LandmarkSchur> schur_;
  std::vector<double> rho_backup_;

  Eigen::MatrixXd H_, A_;
  Eigen::VectorXd b_, dx_;
  // The reprojection part of the system over the [rot, pos] 6-vector of each frame, depths already
  // eliminated, in fixed-size blocks: [a * kMaxWindowFrames + c] for a <= c only (upper triangle).
  // Scattered into H_ once per linearisation instead of per landmark.
  std::vector<Matrix6d> H_pose_, H_pose_direct_;  // with / without the depths' Schur complements
  std::vector<Vector6d> b_pose_, b_pose_direct_;
  // The globals' rows of the same system: H_{pose_f, globals} per frame, H_{globals, globals}, b.
  std::array<Matrix6G, kMaxWindowFrames> H_pose_gl_{}, H_pose_gl_direct_{};
  MatrixGG H_gl_gl_ = MatrixGG::Zero(), H_gl_gl_direct_ = MatrixGG::Zero();
  GlobalVector b_gl_ = GlobalVector::Zero(), b_gl_direct_ = GlobalVector::Zero();
  double td_backup_s_ = 0.0;
  double td_min_s_ = 0.0;  // the hard bound on td (SmootherConfig::time_offset_bound_s)
  double td_max_s_ = 0.0;
  std::uint64_t td_clamps_ = 0;
  Eigen::MatrixXd H_fixed_;  // prior and IMU factors
  Eigen::VectorXd b_fixed_;
  std::array<ReprojectionTarget, 2 * kMaxWindowFrames> targets_;
  std::vector<int> linearized_;  // landmarks in the last linearisation (with at least one term)
  int linearized_count_ = 0;
  bool linearization_current_ = false;  // the stored linearisation is at the current estimate
  ImuFactorLinearization imu_lin_;
  NonHolonomicLinearization nhc_lin_;
  WheelSpeedLinearization wheel_lin_;
  Matrix15d newest_covariance_ = Matrix15d::Identity();
  std::chrono::steady_clock::time_point deadline_;
};

}  // namespace vio::core
