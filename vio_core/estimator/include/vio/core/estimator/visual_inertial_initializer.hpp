#pragma once
// Dynamic visual-inertial initialisation (the moving start): collect the first frames with their
// IMU intervals, solve up-to-scale structure from motion with the gyro's rotations
// (RotationAidedSfm), then metric scale, gravity and velocities by linear alignment
// (align_visual_inertial); the result is the smoother's first state at the newest frame, with
// position 0 and yaw 0 (the gauge, as the static start), tilt and velocity from the alignment.
//
// The window slides: when it is full, or when an attempt fails with the window at its longest, the
// oldest frame is dropped. Storage is sized in the constructor; add_frame() allocates nothing.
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
  int frames() const { return sfm_.frames(); }

 private:
  bool attempt();
  void drop_oldest();

  VisualInertialInitializerConfig config_;
  Eigen::Matrix3d R_i_c_;
  Eigen::Vector3d p_i_c_;
  double g_norm_;
  RotationAidedSfm sfm_;
  ImuPreintegrator preintegrator_;
  std::vector<SfmObservation> scratch_;
  int64_t t_ns_[kAlignmentMaxFrames] = {};
  Eigen::Matrix3d R_b0_b_[kAlignmentMaxFrames];   // body rotation of frame k w.r.t. the first frame's
  AlignmentInterval intervals_[kAlignmentMaxFrames];  // k -> k+1
  AlignmentFrame aligned_[kAlignmentMaxFrames];
  SfmSolution last_sfm_;
  VisualInertialAlignmentResult last_alignment_;
  VisualInertialInitialization result_;
  int attempts_ = 0;
};

}  // namespace vio::core
