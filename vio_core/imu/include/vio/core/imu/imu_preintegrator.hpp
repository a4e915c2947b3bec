#pragma once
// On-manifold IMU preintegration between two keyframe times t_i and t_j (Forster, Carlone, Dellaert,
// Scaramuzza, IEEE T-RO 2017, sections V-VI and appendix A), about a fixed linearisation bias b_lin:
//
//   dR_ij = prod_k Exp((w_k - bg) dt)                              (eq. 35)
//   dv_ij = sum_k dR_ik (a_k - ba) dt                              (eq. 35)
//   dp_ij = sum_k dv_ik dt + 1/2 dR_ik (a_k - ba) dt^2             (eq. 35)
// implemented with midpoint steps (see src/midpoint_imu_step.hpp), together with
//   * the 9x9 covariance of the preintegration error [dphi, dv, dp] (eqs. 62-63), driven by the
//     discrete noise Cov(n_g) = sigma_g^2 / dt, Cov(n_a) = sigma_a^2 / dt (sigma = noise densities of
//     ImuNoise; eq. 29 and Kalibr's IMU noise model),
//   * the 9x6 bias Jacobian d[dphi, dv, dp] / d[bg, ba] (appendix B, eq. 69-70) for the first-order
//     bias correction of eq. 44:
//       dR(b) = dR Exp(dR_dbg (bg - bg_lin)),  dv(b) = dv + dv_dbg dbg + dv_dba dba,  dp likewise,
//   * predict(x_i) and the residual of eq. 45 with analytic Jacobians w.r.t. x_i, x_j and the bias.
//
// Interval ends: [t_i, t_j] need not fall on samples. A sample exactly at a boundary is used as is;
// otherwise the measurement at the boundary is linearly interpolated between the two samples that
// straddle it. Samples are fed in strictly increasing time; those before t_i are remembered only to
// interpolate the start, those after t_j only to continue with the next interval after reset().
//
// Real-time: all state is fixed-size; reset() and add() never allocate, lock or block.
#include <cstdint>

#include <Eigen/Core>

#include "vio/core/camera/imu_noise.hpp"
#include "vio/core/imu/imu_bias.hpp"
#include "vio/core/imu/imu_measurement.hpp"
#include "vio/core/imu/nav_state.hpp"

namespace vio::core {

enum class ImuFeedStatus {
  kBeforeStart,        // remembered for interpolating t_start; nothing integrated
  kIntegrated,         // integrated up to this sample; t_end not reached yet
  kCompleted,          // this sample reached or passed t_end; the interval is complete
  kAfterEnd,           // the interval was already complete; remembered for the next reset()
  kStartNotCovered,    // no sample at or before t_start was seen: the interval cannot be covered
  kRejectedTime,       // t_ns not strictly greater than the previous sample's; ignored
  kRejectedNonFinite,  // NaN / inf in the sample; ignored
};

// Analytic Jacobians of ImuPreintegrator::residual (9 x 9 w.r.t. the tangent of each NavState in the
// [dphi, dv, dp] layout of nav_state.hpp, 9 x 6 w.r.t. [bg, ba]).
struct ImuResidualJacobians {
  Matrix9d d_state_i = Matrix9d::Zero();
  Matrix9d d_state_j = Matrix9d::Zero();
  Matrix96d d_bias = Matrix96d::Zero();
};

class ImuPreintegrator {
 public:
  explicit ImuPreintegrator(const ImuNoise& noise, const Eigen::Vector3d& g_w = standard_gravity_w());

  // Starts a new interval [t_start_ns, t_end_ns] (t_end_ns > t_start_ns) about bias_lin. The last two
  // samples fed are kept if they straddle or precede t_start_ns: integration resumes from them, so
  // one continuous stream can be fed across consecutive intervals. Otherwise they are forgotten and
  // the caller feeds from the sample at or before t_start_ns (it may go back in time). Returns false (and leaves the
  // preintegrator empty, every add() then reporting kStartNotCovered) if t_end_ns <= t_start_ns.
  bool reset(int64_t t_start_ns, int64_t t_end_ns, const ImuBias& bias_lin);

  ImuFeedStatus add(const ImuMeasurement& m);

  bool complete() const { return complete_; }
  int64_t t_start_ns() const { return t_start_ns_; }
  int64_t t_end_ns() const { return t_end_ns_; }
  // End of the covered part [t_start, t_covered]; equals t_end once complete().
  int64_t t_covered_ns() const { return t_covered_ns_; }
  double dt_s() const { return static_cast<double>(t_covered_ns_ - t_start_ns_) * 1e-9; }
  int steps() const { return steps_; }
  // Longest spacing of consecutive samples used in this interval (a dropout shows here).
  int64_t longest_sample_gap_ns() const { return longest_gap_ns_; }

  const ImuBias& linearization_bias() const { return bias_lin_; }
  const Eigen::Vector3d& g_w() const { return g_w_; }

  // Preintegrated measurements at the linearisation bias.
  const Eigen::Matrix3d& delta_R() const { return dR_; }
  const Eigen::Vector3d& delta_v() const { return dv_; }
  const Eigen::Vector3d& delta_p() const { return dp_; }
  // Covariance of [dphi, dv, dp] and the bias Jacobian d[dphi, dv, dp] / d[bg, ba].
  const Matrix9d& covariance() const { return cov_; }
  const Matrix96d& bias_jacobian() const { return J_bias_; }
  Eigen::Matrix3d dR_dbg() const { return J_bias_.block<3, 3>(kRot, 0); }
  Eigen::Matrix3d dv_dbg() const { return J_bias_.block<3, 3>(kVel, 0); }
  Eigen::Matrix3d dv_dba() const { return J_bias_.block<3, 3>(kVel, 3); }
  Eigen::Matrix3d dp_dbg() const { return J_bias_.block<3, 3>(kPos, 0); }
  Eigen::Matrix3d dp_dba() const { return J_bias_.block<3, 3>(kPos, 3); }

  // First-order bias-corrected measurements (eq. 44).
  Eigen::Matrix3d delta_R(const ImuBias& bias) const;
  Eigen::Vector3d delta_v(const ImuBias& bias) const;
  Eigen::Vector3d delta_p(const ImuBias& bias) const;

  // x_j from x_i over the covered interval (eq. 38 with the bias correction of eq. 44):
  //   R_j = R_i dR,  v_j = v_i + g dt + R_i dv,  p_j = p_i + v_i dt + 1/2 g dt^2 + R_i dp.
  NavState predict(const NavState& state_i) const { return predict(state_i, bias_lin_); }
  NavState predict(const NavState& state_i, const ImuBias& bias) const;

  // Residual of eq. 45, ordered [r_R, r_v, r_p] like the covariance:
  //   r_R = Log(dR(b)^T R_i^T R_j)
  //   r_v = R_i^T (v_j - v_i - g dt) - dv(b)
  //   r_p = R_i^T (p_j - p_i - v_i dt - 1/2 g dt^2) - dp(b)
  // and, if jacobians is not null, its derivatives (Forster appendix C, with world-frame additive
  // dv, dp as nav_state.hpp defines them).
  Vector9d residual(const NavState& state_i, const NavState& state_j, const ImuBias& bias,
                    ImuResidualJacobians* jacobians = nullptr) const;

 private:
  void integrate_segment(const ImuMeasurement& m0, const ImuMeasurement& m1);
  void step(const Eigen::Vector3d& w_a, const Eigen::Vector3d& w_b, const Eigen::Vector3d& a_a,
            const Eigen::Vector3d& a_b, double dt);
  void clear_deltas();

  double gyro_noise_var_;   // sigma_g^2, (rad/s)^2 / Hz
  double accel_noise_var_;  // sigma_a^2, (m/s^2)^2 / Hz
  Eigen::Vector3d g_w_;

  int64_t t_start_ns_ = 0;
  int64_t t_end_ns_ = 0;
  int64_t t_covered_ns_ = 0;
  ImuBias bias_lin_;
  bool valid_ = false;
  bool started_ = false;   // a sample at or before t_start is known (integration can proceed)
  bool complete_ = false;
  int steps_ = 0;
  int64_t longest_gap_ns_ = 0;

  // The last two samples fed (last_ newest).
  ImuMeasurement last_;
  ImuMeasurement before_last_;
  int history_ = 0;  // how many of last_, before_last_ are valid

  Eigen::Matrix3d dR_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d dv_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp_ = Eigen::Vector3d::Zero();
  Matrix9d cov_ = Matrix9d::Zero();
  Matrix96d J_bias_ = Matrix96d::Zero();
};

}  // namespace vio::core
