#pragma once
// Metric scale, gravity and velocities from an up-to-scale camera trajectory and the IMU
// preintegrated between its frames: the linear alignment of VINS-Mono's initialisation (Qin, Li,
// Shen, T-RO 2018, section V-B, eqs. 10-12, and its gravity refinement on the sphere of radius |g|),
// written in the first camera frame c0 with world-frame velocities.
//
// Frame k: body rotation R_k = R_c0_bk and camera centre P_k = p_c0_ck (up to the scale s); the body
// origin is s P_k - R_k p_i_c (p_i_c: the camera centre in the body frame, from T_i_c). Between k and
// k+1 the preintegrated alpha_k (position) and beta_k (velocity) in b_k over dt_k satisfy
// (ImuPreintegrator::predict):
//   s (P_{k+1} - P_k) - v_k dt_k - 1/2 g dt_k^2 = R_k alpha_k + (R_{k+1} - R_k) p_i_c
//   v_{k+1} - v_k - g dt_k                       = R_k beta_k
// linear in x = [v_0 .. v_{K-1}, g, s] (v, g in c0). The normal equations are assembled interval by
// interval on storage of a compile-time maximum size, so align() allocates nothing. Then |g| is
// fixed to the known gravity magnitude and g re-solved on its 2-dof tangent plane (4 rounds).
//
// The accelerometer bias is neglected, as VINS-Mono does; the gyro bias is the preintegration's
// linearisation bias. Known limit (measured in tests/vio_core/visual_inertial_init_test.cpp): on a
// smooth start (a 3 m circle at 1.2 m/s, 0.55-1 s window) a neglected 0.07 m/s^2 accelerometer
// bias moves the scale by a third; the scale is only weakly observable from such motion.
#include <span>

#include <Eigen/Core>

#include "vio/core/imu/nav_state.hpp"

namespace vio::core {

inline constexpr int kAlignmentMaxFrames = 16;

struct AlignmentFrame {
  Eigen::Matrix3d R_c0_b = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_c0_c = Eigen::Vector3d::Zero();  // up to scale
};

// The IMU between frame k and k+1, in b_k.
struct AlignmentInterval {
  double dt_s = 0.0;
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();  // preintegrated position delta
  Eigen::Vector3d beta = Eigen::Vector3d::Zero();   // preintegrated velocity delta
};

struct VisualInertialAlignmentConfig {
  double gravity_mps2 = kStandardGravityMps2;
  // The unconstrained solution's |g| must be within this of gravity_mps2 (VINS-Mono uses 1.0).
  double max_gravity_error_mps2 = 1.0;
  double min_scale = 1e-3;
  // RMS of the equations at the refined solution, m and m/s scale (per component).
  double max_residual_rms = 0.1;
};

enum class AlignmentFailure { kNone, kTooFewFrames, kSingular, kNegativeScale, kGravityMagnitude, kResidual };
const char* to_string(AlignmentFailure f);

struct VisualInertialAlignmentResult {
  bool ok = false;
  AlignmentFailure failure = AlignmentFailure::kTooFewFrames;
  double scale = 0.0;
  Eigen::Vector3d g_c0 = Eigen::Vector3d::Zero();
  double unrefined_gravity_mps2 = 0.0;  // |g| of the linear solution before refinement
  double residual_rms = 0.0;
  int frames = 0;
  Eigen::Vector3d v_c0[kAlignmentMaxFrames];
};

// frames.size() = K in [3, kAlignmentMaxFrames], intervals.size() = K - 1.
VisualInertialAlignmentResult align_visual_inertial(std::span<const AlignmentFrame> frames,
                                                    std::span<const AlignmentInterval> intervals,
                                                    const Eigen::Vector3d& p_i_c,
                                                    const VisualInertialAlignmentConfig& config = {});

}  // namespace vio::core
