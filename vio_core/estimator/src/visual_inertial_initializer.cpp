#include "vio/core/estimator/visual_inertial_initializer.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "vio/core/estimator/start_covariance.hpp"
#include "vio/core/imu/so3.hpp"
#include "vio/core/imu/tilt.hpp"

namespace vio::core {

VisualInertialInitializer::VisualInertialInitializer(const VisualInertialInitializerConfig& config, const ImuNoise& noise,
                                                     const CameraCalibration& cam0, const Eigen::Vector3d& g_w)
    : config_(config),
      R_i_c_(cam0.T_i_c.linear()),
      p_i_c_(cam0.T_i_c.translation()),
      g_norm_(g_w.norm()),
      sfm_(config.sfm),
      preintegrator_(noise, g_w),
      scratch_(static_cast<std::size_t>(config.sfm.max_features)) {
  if (config.sfm.max_frames > kAlignmentMaxFrames) {
    throw std::invalid_argument("visual-inertial initialisation: sfm.max_frames " + std::to_string(config.sfm.max_frames) +
                                " exceeds " + std::to_string(kAlignmentMaxFrames));
  }
  if (config.min_frames < 3 || config.min_frames > config.sfm.max_frames) {
    throw std::invalid_argument("visual-inertial initialisation: min_frames " + std::to_string(config.min_frames) +
                                "; expected 3 .. sfm.max_frames (" + std::to_string(config.sfm.max_frames) + ")");
  }
  if (!(config.min_window_s >= 0.0) || !(config.min_frame_spacing_s >= 0.0) || !(config.tilt_sigma_rad > 0.0) || !(config.velocity_sigma_mps > 0.0) ||
      !(config.gyro_bias_sigma_rps > 0.0) || !(config.accel_bias_sigma_mps2 > 0.0)) {
    throw std::invalid_argument("visual-inertial initialisation: min_window_s and min_frame_spacing_s must be >= 0 and the sigmas > 0");
  }
  config_.alignment.gravity_mps2 = g_norm_;
}

void VisualInertialInitializer::reset() {
  sfm_.clear();
  attempts_ = 0;
  result_ = VisualInertialInitialization{};
}

void VisualInertialInitializer::drop_oldest() {
  const int n = sfm_.frames();
  if (n == 0) return;
  sfm_.drop_oldest();
  for (int k = 1; k < n; ++k) {
    t_ns_[k - 1] = t_ns_[k];
    if (k + 1 < n) {
      intervals_[k - 1] = intervals_[k];
      gyro_intervals_[k - 1] = gyro_intervals_[k];
    }
  }
}

ViInitStatus VisualInertialInitializer::add_frame(const TrackedFrame& frame, int64_t t_imu_ns, const ImuSampleBuffer& imu) {
  const int n = sfm_.frames();
  AlignmentInterval interval;
  GyroInterval gyro;
  if (n > 0) {
    if (t_imu_ns <= t_ns_[n - 1]) return ViInitStatus::kRejected;
    if (static_cast<double>(t_imu_ns - t_ns_[n - 1]) * 1e-9 < config_.min_frame_spacing_s) return ViInitStatus::kSkipped;
    // About a zero bias; an attempt corrects to its estimate to first order (set_gyro_rotations).
    if (!imu.preintegrate(t_ns_[n - 1], t_imu_ns, ImuBias{}, preintegrator_)) return ViInitStatus::kRejected;
    interval.dt_s = preintegrator_.dt_s();
    interval.alpha = preintegrator_.delta_p();
    interval.beta = preintegrator_.delta_v();
    gyro.dR = preintegrator_.delta_R();
    gyro.dR_dbg = preintegrator_.dR_dbg();
    gyro.dv_dbg = preintegrator_.dv_dbg();
    gyro.dp_dbg = preintegrator_.dp_dbg();
  }
  if (n == sfm_.max_frames()) drop_oldest();
  const int k = sfm_.frames();
  std::size_t m = 0;
  for (const TrackedFeature& f : frame.features) {
    if (m == scratch_.size()) break;
    scratch_[m++] = SfmObservation{f.id, f.xy};
  }
  // The rotation is given at each attempt, integrated from the intervals (set_gyro_rotations).
  sfm_.add_frame(Eigen::Matrix3d::Identity(), std::span<const SfmObservation>(scratch_.data(), m));
  t_ns_[k] = t_imu_ns;
  if (k > 0) {
    intervals_[k - 1] = interval;
    gyro_intervals_[k - 1] = gyro;
  }
  const double window_s = static_cast<double>(t_imu_ns - t_ns_[0]) * 1e-9;
  if (sfm_.frames() < config_.min_frames || window_s < config_.min_window_s) return ViInitStatus::kCollecting;
  return attempt() ? ViInitStatus::kInitialized : ViInitStatus::kCollecting;
}

// R_b0_bk+1 = R_b0_bk dR_k Exp(J_k bg), and its first-order change with a further db (right
// perturbation): J_0,k+1 = dR'_k^T J_0k + J_k with dR'_k = dR_k Exp(J_k bg); in the camera frame
// R_c0_ck Exp(R_c_i J_0k db).
void VisualInertialInitializer::set_gyro_rotations(int K, const Eigen::Vector3d& bg) {
  Eigen::Matrix3d R_b0_bk = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d J_0k = Eigen::Matrix3d::Zero();
  const Eigen::Matrix3d R_c_i = R_i_c_.transpose();
  sfm_.set_given_rotation(0, Eigen::Matrix3d::Identity(), Eigen::Matrix3d::Zero());
  for (int k = 1; k < K; ++k) {
    const GyroInterval& g = gyro_intervals_[k - 1];
    const Eigen::Matrix3d dR = g.dR * so3_exp(g.dR_dbg * bg);
    R_b0_bk = so3_normalized(R_b0_bk * dR);
    J_0k = dR.transpose() * J_0k + g.dR_dbg;
    sfm_.set_given_rotation(k, R_c_i * R_b0_bk * R_i_c_, R_c_i * J_0k);
  }
}

bool VisualInertialInitializer::attempt() {
  ++attempts_;
  const int K = sfm_.frames();
  const bool with_bias = config_.estimate_gyro_bias;
  last_alignment_ = VisualInertialAlignmentResult{};
  last_gyro_bias_significance_ = 0.0;
  Eigen::Vector3d bg = Eigen::Vector3d::Zero();
  Eigen::Matrix3d bg_covariance = Eigen::Matrix3d::Zero();
  // Every attempt starts from the gyro's own rotations; each pass measures the bias change against
  // the images about the last estimate (the first-order model is better near the truth).
  for (int pass = 0; pass < (with_bias ? config_.bias_passes : 0); ++pass) {
    set_gyro_rotations(K, bg);
    if (!sfm_.solve().ok) break;  // the bias so far stays
    const SfmBiasRefinement r = sfm_.refine_gyro_bias();
    if (!r.ok) break;
    bg += r.bias_change;
    bg_covariance = r.bias_covariance;
    if (!(bg.norm() <= config_.max_gyro_bias_rps)) return false;
    if (r.bias_change.norm() < 1e-3) break;  // 0.06 deg/s: below what one window resolves
  }
  const Eigen::LDLT<Eigen::Matrix3d> cov(bg_covariance);
  if (!bg.isZero() && cov.info() == Eigen::Success && cov.vectorD().minCoeff() > 0.0) {
    last_gyro_bias_significance_ = std::sqrt(bg.dot(cov.solve(bg)));
  }
  if (!(last_gyro_bias_significance_ > config_.min_gyro_bias_significance)) bg.setZero();
  // The solution the alignment uses: the linear SfM on the gyro's rotations corrected to bg.
  set_gyro_rotations(K, bg);
  last_sfm_ = sfm_.solve();
  if (!last_sfm_.ok) return false;
  const Eigen::Matrix3d R_c_i = R_i_c_.transpose();
  for (int k = 0; k + 1 < K; ++k) {
    corrected_[k] = intervals_[k];
    corrected_[k].alpha += gyro_intervals_[k].dp_dbg * bg;
    corrected_[k].beta += gyro_intervals_[k].dv_dbg * bg;
  }
  for (int k = 0; k < K; ++k) {
    aligned_[k].R_c0_b = sfm_.rotation(k) * R_c_i;  // the gyro's, corrected to bg
    aligned_[k].p_c0_c = sfm_.position(k);
  }
  last_alignment_ = align_visual_inertial(std::span<const AlignmentFrame>(aligned_, static_cast<std::size_t>(K)),
                                          std::span<const AlignmentInterval>(corrected_, static_cast<std::size_t>(K - 1)),
                                          p_i_c_, config_.alignment);
  if (!last_alignment_.ok) return false;
  const int N = K - 1;
  const Eigen::Matrix3d& R_c0_bN = aligned_[N].R_c0_b;
  // Yaw 0 at the start (the gauge): the body's up direction is -g in b_N.
  const Eigen::Matrix3d R_w_bN = rotation_from_up_direction(-(R_c0_bN.transpose() * last_alignment_.g_c0));
  const Eigen::Matrix3d R_w_c0 = R_w_bN * R_c0_bN.transpose();
  VisualInertialInitialization& r = result_;
  r.state = WindowState{};
  r.state.nav.t_ns = t_ns_[N];
  r.state.nav.R_w_i = R_w_bN;
  r.state.nav.v_w = R_w_c0 * last_alignment_.v_c0[N];
  r.state.nav.p_w.setZero();
  r.state.bias.gyro_rps = bg;
  r.scale = last_alignment_.scale;
  r.frames = K;
  r.window_s = static_cast<double>(t_ns_[N] - t_ns_[0]) * 1e-9;
  r.attempts = attempts_;
  StartSigmas sig;
  sig.tilt_rad = config_.tilt_sigma_rad;
  sig.velocity_mps = config_.velocity_sigma_mps;
  sig.gyro_bias_rps = config_.gyro_bias_sigma_rps;
  sig.accel_bias_mps2 = config_.accel_bias_sigma_mps2;
  r.covariance = start_covariance(R_w_bN, sig);
  return true;
}

}  // namespace vio::core
