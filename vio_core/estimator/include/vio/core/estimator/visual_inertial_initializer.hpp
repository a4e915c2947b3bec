#pragma once
// Dynamic visual-inertial initialisation (the moving start): collect the first frames with their
// IMU intervals, solve up-to-scale structure from motion with the gyro's rotations
// (RotationAidedSfm), estimate the gyro bias against the images (below), then metric scale, gravity
// and velocities by linear alignment (align_visual_inertial); the result is the smoother's first
// state at the newest frame, with position 0 and yaw 0 (the gauge, as the static start), tilt and
// velocity from the alignment, and the gyro bias.
//
// The window slides: when it is full, or when an attempt fails with the window at its longest, the
// oldest frame is dropped. Storage is sized in the constructor; add_frame() allocates nothing.
//
// Gyro bias (VINS-Mono, Qin et al. T-RO 2018, section V-B1, measured as the images see it): the
// SfM's rotations are the gyro's, preintegrated about a zero bias, and they change with the bias to
// first order through the preintegration's Jacobian (Forster et al. eq. 44); RotationAidedSfm's
// refine_gyro_bias() solves for the bias change that best fits the images. A large bias (EuRoC's
// are up to 0.08 rad/s, 8 deg over the window) spoils the SfM that starts from the gyro's
// rotations, so the SfM is solved again from the rotations integrated with the estimate and the
// change estimated about it (bias_passes times at most). The intervals' velocity and position
// deltas are corrected with the final bias before the alignment, which uses the corrected rotations.
#include <cstdint>
#include <vector>

#include "vio/core/camera/camera_calibration.hpp"
#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/estimator/imu_sample_buffer.hpp"
#include "vio/core/estimator/rotation_aided_sfm.hpp"
#include "vio/core/estimator/visual_inertial_alignment.hpp"
#include "vio/core/estimator/window_state.hpp"
#include "vio/core/frontend/tracked_frame.hpp"
#include "vio/core/imu/imu_preintegrator.hpp"

namespace vio::core {

struct VisualInertialInitializerConfig {
  RotationAidedSfmConfig sfm;
  VisualInertialAlignmentConfig alignment;
  int min_frames = 8;           // before the first attempt
  double min_window_s = 1.5;    // sensor time spanned before the first attempt
  // Frames closer than this to the last one kept are skipped. The metric scale is observed through
  // the curvature of the path over the window (1/2 a T^2) against the SfM's millimetres of noise and
  // the neglected accelerometer bias: on a smooth robot start a 1 s window put the scale 35 % off,
  // 1.5 s with frames 0.2 s apart a few percent (tests/vio_core/visual_inertial_init_test.cpp).
  double min_frame_spacing_s = 0.2;
  // Prior sigmas of the state handed to the smoother.
  double tilt_sigma_rad = 0.03;
  double velocity_sigma_mps = 0.2;
  double gyro_bias_sigma_rps = 0.02;
  double accel_bias_sigma_mps2 = 0.2;
  // Estimate the gyro bias against the images; false: start from a zero bias with the gyro's
  // rotations. An estimate above max_gyro_bias_rps
  // (no MEMS gyro is that far off) fails the attempt as a wrong solution.
  bool estimate_gyro_bias = true;
  double max_gyro_bias_rps = 0.2;
  int bias_passes = 3;
  // The estimate is kept only when it is significant: its Mahalanobis length under the bundle
  // adjustment's covariance above this; otherwise the start keeps a zero bias and the smoother
  // estimates it. That covariance is overconfident about fivefold (it knows the pixel noise, not the
  // trade of rotation against translation): on the synthetic moving start (tests/vio_core/
  // visual_inertial_init_test.cpp, 8 seeds) the estimate was 0.0013-0.005 rad/s off whatever the true
  // bias, where the covariance said 0.0006. Measured there, worst position error over the next 7.4 s
  // (mean of 8 seeds), zero start vs estimate: true bias 0.004 rad/s 0.084 vs 0.156 m (significance
  // 5-8), 0.011 rad/s 0.138 vs 0.156 m (17-23), 0.075 rad/s 0.95 vs 0.156 m (110-148). Hence 15:
  // about 3 (chi-square, 3 dof, 99 %) of the honest sigma.
  double min_gyro_bias_significance = 15.0;
};

enum class ViInitStatus {
  kCollecting,   // not enough frames yet, or the last attempt failed (see last_sfm / last_alignment)
  kSkipped,      // too close to the last frame kept (min_frame_spacing_s)
  kInitialized,  // result() holds the start
  kRejected,     // the frame could not be used (IMU not covering its interval): window restarted
};

struct VisualInertialInitialization {
  WindowState state;  // at the newest frame (IMU clock): p = 0, yaw = 0
  Matrix15d covariance = Matrix15d::Zero();
  double scale = 0.0;        // metres per SfM unit
  int frames = 0;
  double window_s = 0.0;
  int attempts = 0;          // solves tried since the last reset()
};

class VisualInertialInitializer {
 public:
  // Throws std::invalid_argument on an unusable configuration (min_frames outside [3, sfm.max_frames],
  // sfm.max_frames above kAlignmentMaxFrames).
  VisualInertialInitializer(const VisualInertialInitializerConfig& config, const ImuNoise& noise,
                            const CameraCalibration& cam0, const Eigen::Vector3d& g_w = standard_gravity_w());

  void reset();
  // One front-end frame at t_imu_ns (IMU clock: the camera stamp plus td); imu must hold the samples
  // from the previous frame on.
  ViInitStatus add_frame(const TrackedFrame& frame, int64_t t_imu_ns, const ImuSampleBuffer& imu);

  const VisualInertialInitialization& result() const { return result_; }
  const SfmSolution& last_sfm() const { return last_sfm_; }
  const VisualInertialAlignmentResult& last_alignment() const { return last_alignment_; }
  // The Mahalanobis length of the last attempt's gyro bias estimate (0 when not estimated): the test
  // against min_gyro_bias_significance; the estimate is used (result().state.bias) only above it.
  double last_gyro_bias_significance() const { return last_gyro_bias_significance_; }
  int frames() const { return sfm_.frames(); }

 private:
  // The gyro's part of interval k -> k+1, preintegrated about a zero bias.
  struct GyroInterval {
    Eigen::Matrix3d dR = Eigen::Matrix3d::Identity();
    Eigen::Matrix3d dR_dbg = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d dv_dbg = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d dp_dbg = Eigen::Matrix3d::Zero();
  };
  bool attempt();
  void drop_oldest();
  // The SfM's given rotations (and their bias Jacobians) integrated again from the zero-bias
  // intervals corrected to bg.
  void set_gyro_rotations(int K, const Eigen::Vector3d& bg);

  VisualInertialInitializerConfig config_;
  Eigen::Matrix3d R_i_c_;
  Eigen::Vector3d p_i_c_;
  double g_norm_;
  RotationAidedSfm sfm_;
  ImuPreintegrator preintegrator_;
  std::vector<SfmObservation> scratch_;
  int64_t t_ns_[kAlignmentMaxFrames] = {};
  AlignmentInterval intervals_[kAlignmentMaxFrames];  // k -> k+1
  GyroInterval gyro_intervals_[kAlignmentMaxFrames];  // k -> k+1
  AlignmentInterval corrected_[kAlignmentMaxFrames];  // intervals_ with the estimated gyro bias
  double last_gyro_bias_significance_ = 0.0;
  AlignmentFrame aligned_[kAlignmentMaxFrames];
  SfmSolution last_sfm_;
  VisualInertialAlignmentResult last_alignment_;
  VisualInertialInitialization result_;
  int attempts_ = 0;
};

}  // namespace vio::core
