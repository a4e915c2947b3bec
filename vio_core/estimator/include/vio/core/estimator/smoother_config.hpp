#pragma once
// Tuning of the fixed-lag visual-inertial smoother. Defaults are for a 20 Hz camera and a 200 Hz
// MEMS IMU (EuRoC-like); the window and iteration bounds are those VINS-Mono and Basalt ship with.
#include "vio/core/estimator/non_holonomic_config.hpp"
#include "vio/core/estimator/wheel_speed_config.hpp"

namespace vio::core {

struct SmootherConfig {
  int window_keyframes = 10;          // keyframes kept in the window (plus the newest frame)
  int max_iterations = 6;             // Gauss-Newton / LM iterations per update (hard cap)
  // An update starts no iteration that would end after this much time since it began (each is
  // predicted to take as long as the last one); the first iteration always runs.
  double time_budget_ms = 40.0;
  double keyframe_parallax_px = 10.0; // mean parallax to the last keyframe that makes a new keyframe
  int keyframe_min_tracks = 40;       // fewer tracked features than this also makes a keyframe
  // A frame this long after the last keyframe is a keyframe whatever its parallax, so a parked robot
  // keeps a window spanning seconds, not minutes (bias random walk stays linearisable).
  double keyframe_max_interval_s = 1.0;
  double reprojection_sigma_px = 1.0; // standard deviation of a feature observation
  double huber_threshold_px = 2.0;    // robust loss: quadratic below, linear above (in pixels)
  int min_observations = 3;           // frames a track must span before its landmark enters the window
  // Multiplies the IMU noise densities of the calibration. Datasheet/Allan values are the floor of a
  // real IMU's noise; vibration and unmodelled effects make the effective noise larger (EuRoC's MAV:
  // about x7, measured on V1_02 in tests/vio_core/imu_preintegrator_real_data_test).
  double imu_noise_scale = 1.0;
  // Longest spacing of consecutive IMU samples an interval may bridge. Across a longer hole the
  // preintegration holds one sample for the whole hole (its error grows with the hole's square for
  // position), so such a frame is refused (kImuGap) and the caller re-initialises after the hole.
  double max_imu_gap_s = 0.1;
  // Online camera-IMU time offset td (t_imu = t_cam + td): one more state shared by the window,
  // starting from the calibration's td with this standard deviation (sliding_window_smoother.hpp).
  bool estimate_time_offset = false;
  double time_offset_sigma_s = 0.02;
  // Hard bound: td stays within the calibration's td +- this. The prior bounds td only softly; on a
  // motion that barely excites it (a straight drive) or with bad tracks it could wander to tens of
  // ms, where the gyro prediction of the front end and every frame's pose carry the error. A step
  // that would leave the interval ends at its edge (counted: time_offset_clamps()).
  double time_offset_bound_s = 0.05;
  // Wheeled robots: the lateral and vertical velocity of the axle are about zero (non_holonomic_factor.hpp).
  NonHolonomicConfig non_holonomic;
  // Wheeled robots with wheel odometry: the axle's forward speed (wheel_speed_factor.hpp), fed by
  // SlidingWindowSmoother::add_wheel_speed; uses non_holonomic's forward_i and p_i_v_m, enabled or not.
  WheelSpeedConfig wheel_speed;
  // Online refinement of the camera-IMU extrinsic T_i_c0 (the stereo rig moves with it: T_c0_c1 stays
  // the calibration's): six more states shared by the window, starting from the calibration with
  // these standard deviations (sliding_window_smoother.hpp). Observable only with rotation about two
  // axes and acceleration; what the motion does not excite stays near where the prior holds it, and
  // drifts further the looser the prior (the simulated corridor, 12 s, about the optical axis from
  // the right calibration: 0.8 deg with 1 deg, 5.5 deg with 3 deg; vi_camera_input_faults_test).
  bool estimate_extrinsics = false;
  double extrinsic_rotation_sigma_rad = 0.0175;  // per axis (1 deg)
  double extrinsic_translation_sigma_m = 0.02;  // per axis
};

}  // namespace vio::core
