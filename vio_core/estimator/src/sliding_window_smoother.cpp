#include "vio/core/estimator/sliding_window_smoother.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

#include "vio/core/estimator/huber_loss.hpp"
#include "vio/core/estimator/inverse_depth_reprojection.hpp"
#include "vio/core/imu/so3.hpp"

namespace vio::core {
namespace {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix26d = Eigen::Matrix<double, 2, 6>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

// Keeps Gauss-Newton steps on rho finite for a landmark whose depth the current baseline does not
// constrain (information in whitened pixels^2 per (1/m)^2; one observation with 5 cm of baseline
// contributes ~500). Acts as damping: it has no cost term.
constexpr double kRhoDamping = 1e-3;
// Depths a landmark may take; outside, it is dropped (too close to be a stable feature, or beyond
// what the baseline of a window resolves, where it only adds cost).
constexpr double kMinDepthM = 0.1;
constexpr double kMaxDepthM = 200.0;
// A triangulation needs this much angle between the host ray and some other ray.
constexpr double kMinTriangulationAngleRad = 0.5 * M_PI / 180.0;
// Observations whose reprojection error exceeds this multiple of the Huber threshold are removed.
constexpr double kOutlierFactor = 3.0;
// Bias changes beyond which an interval is preintegrated again instead of corrected to first order
// (Forster eq. 44 is linear in the bias change; VINS-Mono repropagates at similar thresholds).
constexpr double kRepreintegrateGyroRps = 2e-3;
constexpr double kRepreintegrateAccelMps2 = 5e-2;
// Levenberg-Marquardt stops when an accepted step lowers the cost by less than this fraction, or
// when no state moves by more than kMinStep (m, rad, m/s, ...). Looser is not free: 1e-4 cut the
// iterations from 4.8 to 3.0 per update (smoother_bench, mono) but raised the synthetic scenario's
// position RMS over 20 s by half in mono (6 seeds: 0.039 -> 0.059 m) and 15 % in stereo; with
// kInitialLambda's damping the convergence in the weak directions is linear, so the iterations
// cut are not the negligible ones.
constexpr double kMinRelativeDecrease = 1e-5;
constexpr double kMinStep = 1e-5;
// Levenberg-Marquardt damping (Marquardt's scaling, lambda diag(H)), at kInitialLambda at the start
// of every update. A warm start from the previous update's final damping (down to kMinLambda, near
// Gauss-Newton) took fewer iterations on the synthetic smoother_bench scenario (2.7 instead of 4.8)
// at the same error there, but tripled the ATE of the firmware's corridor replays
// (vi_estimator_replay_test: mono 0.018 -> 0.058 m, stereo 0.008 -> 0.065 m): on a straight drive
// the damping also holds back the weakly observable directions (velocity along the track, scale)
// that one window's Gauss-Newton step would move on noise.
constexpr double kInitialLambda = 1e-4;
constexpr double kMinLambda = 1e-8;
constexpr double kMaxLambda = 1e6;

Vector6d pose_part(const Eigen::VectorXd& x, int a) {
  Vector6d v;
  v << x.segment<3>(kStateDim * a + kRot), x.segment<3>(kStateDim * a + kPos);
  return v;
}

Eigen::Isometry3d body_to_world(const BodyPose& x) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = x.R_w_i;
  T.translation() = x.p_w;
  return T;
}

}  // namespace

SlidingWindowSmoother::SlidingWindowSmoother(const SmootherConfig& config, const ImuNoise& noise,
                                             const CameraCalibration& cam0, const CameraCalibration* cam1,
                                             const Eigen::Vector3d& g_w)
    : config_(config),
      noise_(noise),
      g_w_(g_w),
      T_i_c0_(cam0.T_i_c),
      T_i_c1_(cam1 != nullptr ? cam1->T_i_c : cam0.T_i_c),
      stereo_(cam1 != nullptr),
      estimate_td_(config.estimate_time_offset),
      estimate_extrinsic_(config.estimate_extrinsics),
      global_dims_((config.estimate_time_offset ? 1 : 0) + (config.estimate_extrinsics ? 6 : 0)),
      td_g_(config.estimate_time_offset ? 0 : -1),
      ext_g_(config.estimate_extrinsics ? (config.estimate_time_offset ? 1 : 0) : -1),
      T_i_c0_cal_(cam0.T_i_c),
      T_c0_c1_(cam0.T_i_c.inverse() * T_i_c1_),
      imu_(static_cast<std::size_t>(noise.rate_hz > 0.0 ? 60.0 * noise.rate_hz : 12000.0)),
      // Validated below (a non-finite gap is refused before the buffer is used).
      wheel_(config.wheel_speed.enabled ? kWheelSpeedCapacity : 1,
             std::isfinite(config.wheel_speed.max_gap_s) ? std::llround(config.wheel_speed.max_gap_s * 1e9) : 0),
      prior_(kMaxWindowFrames, global_dims_) {
  auto bad = [](const std::string& what) { throw std::invalid_argument("SlidingWindowSmoother: " + what); };
  if (config.window_keyframes < 2 || config.window_keyframes + 1 > kMaxWindowFrames) {
    bad("window_keyframes must be in [2, " + std::to_string(kMaxWindowFrames - 1) + "], got " +
        std::to_string(config.window_keyframes));
  }
  if (config.max_iterations < 1) bad("max_iterations must be >= 1");
  if (!(config.reprojection_sigma_px > 0.0)) bad("reprojection_sigma_px must be > 0");
  if (!(config.huber_threshold_px > 0.0)) bad("huber_threshold_px must be > 0");
  if (!(config.imu_noise_scale > 0.0)) bad("imu_noise_scale must be > 0");
  if (!(config.max_imu_gap_s > 0.0)) bad("max_imu_gap_s must be > 0");
  if (config.min_observations < 2) bad("min_observations must be >= 2");
  if (config.estimate_time_offset && !(config.time_offset_sigma_s > 0.0)) bad("time_offset_sigma_s must be > 0");
  if (config.estimate_time_offset && !(config.time_offset_bound_s > 0.0)) bad("time_offset_bound_s must be > 0");
  if (const std::string e = non_holonomic_config_error(config.non_holonomic); !e.empty()) bad("non_holonomic: " + e);
  if (const std::string e = wheel_speed_config_error(config.wheel_speed, config.non_holonomic); !e.empty()) {
    bad("wheel_speed: " + e);
  }
  if (config.estimate_extrinsics &&
      !(config.extrinsic_rotation_sigma_rad > 0.0 && config.extrinsic_translation_sigma_m > 0.0)) {
    bad("extrinsic_rotation_sigma_rad and extrinsic_translation_sigma_m must be > 0");
  }
  if (!(noise.gyro_noise_density > 0.0 && noise.accel_noise_density > 0.0 && noise.gyro_random_walk > 0.0 &&
        noise.accel_random_walk > 0.0)) {
    bad("IMU noise densities and random walks must be > 0");
  }
  if (!(cam0.fx_px > 0.0 && cam0.fy_px > 0.0)) bad("cam0 focal lengths must be > 0");
  noise_.gyro_noise_density *= config.imu_noise_scale;
  noise_.accel_noise_density *= config.imu_noise_scale;
  noise_.gyro_random_walk *= config.imu_noise_scale;
  noise_.accel_random_walk *= config.imu_noise_scale;
  td_s_ = static_cast<double>(std::llround(cam0.td_s * 1e9)) * 1e-9;
  td_sigma_s_ = estimate_td_ ? config.time_offset_sigma_s : 0.0;
  td_min_s_ = td_s_ - config.time_offset_bound_s;
  td_max_s_ = td_s_ + config.time_offset_bound_s;
  fx_ = cam0.fx_px / config.reprojection_sigma_px;
  fy_ = cam0.fy_px / config.reprojection_sigma_px;
  huber_k_ = config.huber_threshold_px / config.reprojection_sigma_px;

  const auto n = static_cast<std::size_t>(kMaxWindowFrames);
  states_.resize(n);
  states_backup_.resize(n);
  preintegrations_.assign(n, ImuPreintegrator(noise_, g_w_));
  keyframe_.assign(n, 0);
  landmarks_.resize(kMaxLandmarks);
  schur_.resize(kMaxLandmarks);
  rho_backup_.resize(kMaxLandmarks);
  const int D = kStateDim * kMaxWindowFrames + kMaxGlobals;
  H_ = Eigen::MatrixXd::Zero(D, D);
  A_ = Eigen::MatrixXd::Zero(D, D);
  b_ = Eigen::VectorXd::Zero(D);
  dx_ = Eigen::VectorXd::Zero(D);
  H_pose_.assign(static_cast<std::size_t>(kMaxWindowFrames * kMaxWindowFrames), Matrix6d::Zero());
  H_pose_direct_ = H_pose_;
  b_pose_.assign(n, Vector6d::Zero());
  b_pose_direct_ = b_pose_;
  H_fixed_ = Eigen::MatrixXd::Zero(D, D);
  b_fixed_ = Eigen::VectorXd::Zero(D);
  linearized_.assign(kMaxLandmarks, 0);
}

bool SlidingWindowSmoother::add_imu(const ImuMeasurement& m) {
  if (!m.gyro_rps.allFinite() || !m.accel_mps2.allFinite()) return false;
  return imu_.push(m);
}

bool SlidingWindowSmoother::add_wheel_speed(const WheelSpeedMeasurement& m) {
  if (!config_.wheel_speed.enabled) return false;
  return wheel_.push(m);
}

bool SlidingWindowSmoother::initialize(const WindowState& x0, const Matrix15d& covariance) {
  clear_window();
  // The time offset starts from the current estimate with the configured uncertainty (after a
  // restart too: what the old window knew about it is not carried over).
  // So does the extrinsic.
  td_sigma_s_ = estimate_td_ ? config_.time_offset_sigma_s : 0.0;
  GlobalVector sigma = GlobalVector::Zero();
  if (td_g_ >= 0) sigma[td_g_] = td_sigma_s_;
  if (ext_g_ >= 0) {
    sigma.segment<3>(ext_g_).setConstant(config_.extrinsic_rotation_sigma_rad);
    sigma.segment<3>(ext_g_ + 3).setConstant(config_.extrinsic_translation_sigma_m);
    ext_sigma_ = sigma.segment<6>(ext_g_);
  }
  const GlobalVector g0 = globals();
  if (!prior_.set_from_covariance(x0, covariance, g0.data(), sigma.data())) return false;
  states_[0] = x0;
  frame_td_s_[0] = td_s_;
  store_frame_gyro(0);
  keyframe_[0] = 1;
  frames_ = 1;
  newest_covariance_ = covariance;
  return true;
}

void SlidingWindowSmoother::reset() {
  clear_window();
  wheel_.clear();
}

void SlidingWindowSmoother::clear_window() {
  frames_ = 0;
  landmark_count_ = 0;
  prior_.clear();
}

Eigen::Matrix3d SlidingWindowSmoother::gyro_rotation(int64_t t0_ns, int64_t t1_ns) const {
  if (frames_ == 0 || t1_ns <= t0_ns) return Eigen::Matrix3d::Identity();
  ImuPreintegrator& p = const_cast<ImuPreintegrator&>(preintegrations_[0]);  // [0] is never a factor: scratch
  if (!imu_.preintegrate(t0_ns, t1_ns, newest().bias, p)) return Eigen::Matrix3d::Identity();
  return p.delta_R();
}

int SlidingWindowSmoother::find_landmark(uint64_t id) const {
  int lo = 0, hi = landmark_count_;
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (landmarks_[static_cast<std::size_t>(mid)].id < id) {
      lo = mid + 1;
    } else {
      hi = mid;
    }
  }
  return lo;  // insertion position; a match when landmarks_[lo].id == id
}

Vector6d SlidingWindowSmoother::camera_time_rate(int k) const {
  const WindowState& x = states_[static_cast<std::size_t>(k)];
  Vector6d r;
  r << frame_gyro_rps_[static_cast<std::size_t>(k)] - x.bias.gyro_rps, x.nav.v_w;
  return r;
}

SlidingWindowSmoother::GlobalVector SlidingWindowSmoother::globals() const {
  GlobalVector g = GlobalVector::Zero();
  if (td_g_ >= 0) g[td_g_] = td_s_;
  if (ext_g_ >= 0) g.segment<6>(ext_g_) << ext_theta_, ext_dt_m_;
  return g;
}

void SlidingWindowSmoother::apply_global_step(const GlobalVector& d) {
  if (td_g_ >= 0) td_s_ += d[td_g_];
  if (ext_g_ < 0) return;
  ext_theta_ += d.segment<3>(ext_g_);
  ext_dt_m_ += d.segment<3>(ext_g_ + 3);
  update_extrinsic();
}

void SlidingWindowSmoother::update_extrinsic() {
  T_i_c0_.linear() = so3_exp(ext_theta_) * T_i_c0_cal_.linear();
  T_i_c0_.translation() = T_i_c0_cal_.translation() + ext_dt_m_;
  T_i_c1_ = T_i_c0_ * T_c0_c1_;
}

Eigen::Matrix<double, 6, 1> SlidingWindowSmoother::extrinsic_correction() const {
  Vector6d xi;
  xi << ext_theta_, ext_dt_m_;
  return xi;
}

void SlidingWindowSmoother::store_frame_gyro(int k) {
  // The gyro sample at or before the frame's time: the rate the camera-time pose turns with, and the
  // rate of the non-holonomic and wheel-speed factors' lever arm.
  if (!estimate_td_ && !config_.non_holonomic.enabled && !config_.wheel_speed.enabled) return;
  Eigen::Vector3d& g = frame_gyro_rps_[static_cast<std::size_t>(k)];
  g.setZero();
  bool first = true;
  imu_.visit_from(states_[static_cast<std::size_t>(k)].nav.t_ns, [&g, &first](const ImuMeasurement& m) {
    if (first) g = m.gyro_rps;
    first = false;
  });
}

double SlidingWindowSmoother::non_holonomic_terms(int k, bool jacobians) {
  if (!config_.non_holonomic.enabled) return 0.0;
  const double sq = linearize_non_holonomic_factor(config_.non_holonomic, states_[static_cast<std::size_t>(k)],
                                                   frame_gyro_rps_[static_cast<std::size_t>(k)], nhc_lin_, jacobians);
  if (jacobians) {
    const int r = kStateDim * k;
    H_fixed_.block<kStateDim, kStateDim>(r, r).noalias() += nhc_lin_.d_state.transpose() * nhc_lin_.d_state;
    b_fixed_.segment<kStateDim>(r).noalias() += nhc_lin_.d_state.transpose() * nhc_lin_.residual;
  }
  return 0.5 * sq;
}

double SlidingWindowSmoother::wheel_speed_terms(int k, bool jacobians) {
  if (!config_.wheel_speed.enabled) return 0.0;
  const WindowState& x = states_[static_cast<std::size_t>(k)];
  double speed_mps = 0.0;
  if (!wheel_.speed_at(x.nav.t_ns, speed_mps)) return 0.0;
  const double sq = linearize_wheel_speed_factor(config_.wheel_speed, config_.non_holonomic, x,
                                                 frame_gyro_rps_[static_cast<std::size_t>(k)], speed_mps, wheel_lin_, jacobians);
  if (jacobians) {
    const int r = kStateDim * k;
    H_fixed_.block<kStateDim, kStateDim>(r, r).noalias() += wheel_lin_.d_state.transpose() * wheel_lin_.d_state;
    b_fixed_.segment<kStateDim>(r).noalias() += wheel_lin_.d_state.transpose() * wheel_lin_.residual;
  }
  return 0.5 * sq;
}

BodyPose SlidingWindowSmoother::camera_time_pose(int k) const {
  if (!estimate_td_) return pose(k);
  const WindowState& x = states_[static_cast<std::size_t>(k)];
  const double dt = td_s_ - frame_td_s_[static_cast<std::size_t>(k)];
  const Vector6d rate = camera_time_rate(k);
  return {x.nav.R_w_i * so3_exp(rate.head<3>() * dt), x.nav.p_w + rate.tail<3>() * dt};
}

BodyPose SlidingWindowSmoother::pose(int k) const {
  const WindowState& x = states_[static_cast<std::size_t>(k)];
  return {x.nav.R_w_i, x.nav.p_w};
}

SmootherUpdate SlidingWindowSmoother::add_frame(const TrackedFrame& frame) {
  SmootherUpdate u;
  const auto td_ns = static_cast<int64_t>(std::llround(td_s_ * 1e9));
  u.t_ns = frame.t_ns + td_ns;
  if (frames_ == 0) {
    u.rejection = FrameRejection::kNotInitialized;
    return u;
  }
  if (u.t_ns <= newest().nav.t_ns) {
    u.rejection = FrameRejection::kTimeNotIncreasing;
    return u;
  }
  const auto t0 = std::chrono::steady_clock::now();
  deadline_ = t0 + std::chrono::microseconds(static_cast<int64_t>(config_.time_budget_ms * 1e3));
  refresh_preintegrations(u);
  u.rejection = append_frame(u.t_ns);
  if (u.rejection != FrameRejection::kNone) return u;
  frame_td_s_[static_cast<std::size_t>(frames_ - 1)] = static_cast<double>(td_ns) * 1e-9;
  store_frame_gyro(frames_ - 1);
  associate(frame, u);
  u.keyframe = decide_keyframe(frame);
  keyframe_[static_cast<std::size_t>(frames_ - 1)] = u.keyframe ? 1 : 0;
  triangulate_inactive(u);
  if (config_.wheel_speed.enabled) {
    double speed_mps = 0.0;
    for (int k = 0; k < frames_; ++k) {
      if (wheel_.speed_at(states_[static_cast<std::size_t>(k)].nav.t_ns, speed_mps)) ++u.wheel_speed_states;
    }
  }
  optimize(u);
  linearization_current_ = true;
  remove_outliers(u);
  update_newest_covariance();
  for (int l = 0; l < landmark_count_; ++l) {
    const Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
    if (!lm.active) continue;
    ++u.active_landmarks;
    for (int o = 0; o < lm.observation_count; ++o) {
      if (lm.observations[static_cast<std::size_t>(o)].frame == frames_ - 1) {
        ++u.observed_landmarks;
        break;
      }
    }
  }
  manage_window(u);
  compact_landmarks();
  u.solve_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return u;
}

void SlidingWindowSmoother::refresh_preintegrations(SmootherUpdate& u) {
  for (int k = 1; k < frames_; ++k) {
    const ImuBias& b = states_[static_cast<std::size_t>(k - 1)].bias;
    ImuPreintegrator& p = preintegrations_[static_cast<std::size_t>(k)];
    const ImuBias& lin = p.linearization_bias();
    if ((b.gyro_rps - lin.gyro_rps).norm() < kRepreintegrateGyroRps &&
        (b.accel_mps2 - lin.accel_mps2).norm() < kRepreintegrateAccelMps2) {
      continue;
    }
    // If the samples have left the buffer the first-order correction has to do.
    if (imu_.preintegrate(p.t_start_ns(), p.t_end_ns(), b, p)) u.rebuilt_preintegration = true;
  }
}

FrameRejection SlidingWindowSmoother::append_frame(int64_t t_ns) {
  // manage_window keeps frames_ <= window + 1
  if (frames_ >= kMaxWindowFrames) return FrameRejection::kImuNotCovering;
  const auto k = static_cast<std::size_t>(frames_);
  const WindowState& last = states_[k - 1];
  ImuPreintegrator& p = preintegrations_[k];
  if (!imu_.preintegrate(last.nav.t_ns, t_ns, last.bias, p)) return FrameRejection::kImuNotCovering;
  if (static_cast<double>(p.longest_sample_gap_ns()) * 1e-9 > config_.max_imu_gap_s) return FrameRejection::kImuGap;
  states_[k].nav = p.predict(last.nav, last.bias);
  states_[k].nav.t_ns = t_ns;
  states_[k].bias = last.bias;
  keyframe_[k] = 0;
  ++frames_;
  return FrameRejection::kNone;
}

void SlidingWindowSmoother::associate(const TrackedFrame& frame, SmootherUpdate& u) {
  const int f = frames_ - 1;
  for (const TrackedFeature& feat : frame.features) {
    int pos = find_landmark(feat.id);
    if (pos < landmark_count_ && landmarks_[static_cast<std::size_t>(pos)].id == feat.id) {
      Landmark& l = landmarks_[static_cast<std::size_t>(pos)];
      l.add_observation(f, 0, feat.xy);
      if (stereo_ && feat.right.valid) l.add_observation(f, 1, feat.right.xy);
      continue;
    }
    if (landmark_count_ >= kMaxLandmarks) continue;
    // Ids are issued in increasing order, so this is an append except for a track that was dropped
    // as an outlier and seen again.
    for (int k = landmark_count_; k > pos; --k) {
      landmarks_[static_cast<std::size_t>(k)] = landmarks_[static_cast<std::size_t>(k - 1)];
    }
    ++landmark_count_;
    Landmark& l = landmarks_[static_cast<std::size_t>(pos)];
    l.id = feat.id;
    l.host = f;
    l.bearing_h = Eigen::Vector3d(feat.xy.x(), feat.xy.y(), 1.0);
    l.rho = 0.0;
    l.active = false;
    l.observation_count = 0;
    l.add_observation(f, 0, feat.xy);
    if (stereo_ && feat.right.valid) l.add_observation(f, 1, feat.right.xy);
    ++u.new_landmarks;
  }
}

bool SlidingWindowSmoother::decide_keyframe(const TrackedFrame& frame) const {
  const int f = frames_ - 1;
  int last_kf = f - 1;
  while (last_kf > 0 && keyframe_[static_cast<std::size_t>(last_kf)] == 0) --last_kf;
  if (f == 1) return true;  // the first camera frame after the initial state
  const double dt_s =
      static_cast<double>(states_[static_cast<std::size_t>(f)].nav.t_ns - states_[static_cast<std::size_t>(last_kf)].nav.t_ns) * 1e-9;
  if (dt_s >= config_.keyframe_max_interval_s) return true;
  // Parallax to the last keyframe over the tracks both frames saw (VINS-Mono's criterion), in pixels.
  double parallax_sum = 0.0;
  int common = 0;
  int tracked = 0;
  for (const TrackedFeature& feat : frame.features) {
    if (feat.track_length > 1) ++tracked;
    const int pos = find_landmark(feat.id);
    if (pos >= landmark_count_ || landmarks_[static_cast<std::size_t>(pos)].id != feat.id) continue;
    const Landmark& l = landmarks_[static_cast<std::size_t>(pos)];
    for (int o = 0; o < l.observation_count; ++o) {
      const LandmarkObservation& ob = l.observations[static_cast<std::size_t>(o)];
      if (ob.frame == last_kf && ob.camera == 0) {
        const Eigen::Vector2d d = feat.xy - ob.xy;
        parallax_sum += std::hypot(d.x() * fx_, d.y() * fy_) * config_.reprojection_sigma_px;
        ++common;
        break;
      }
    }
  }
  if (tracked < config_.keyframe_min_tracks) return true;
  return common > 0 && parallax_sum / common >= config_.keyframe_parallax_px;
}

bool SlidingWindowSmoother::triangulate(const Landmark& l, double& rho) const {
  // Depth d along the host bearing b from every other observation m (normalised, in camera c of
  // frame j): m x (R_cj_ch b d + t_cj_ch) = 0, two linear equations in d per observation, solved in
  // least squares: d = -sum (A.c) / sum (A.A), A = m x R b, c = m x t.
  const Eigen::Isometry3d T_w_ch = body_to_world(camera_time_pose(l.host)) * T_i_c0_;
  double num = 0.0, den = 0.0, max_angle = 0.0;
  const Eigen::Vector3d& b = l.bearing_h;
  const Eigen::Vector3d ray_h = (T_w_ch.linear() * b).normalized();
  for (int o = 0; o < l.observation_count; ++o) {
    const LandmarkObservation& ob = l.observations[static_cast<std::size_t>(o)];
    if (ob.frame == l.host && ob.camera == 0) continue;
    const Eigen::Isometry3d T_w_cj = body_to_world(camera_time_pose(ob.frame)) * T_i_c(ob.camera);
    const Eigen::Isometry3d T_cj_ch = T_w_cj.inverse() * T_w_ch;
    const Eigen::Vector3d m(ob.xy.x(), ob.xy.y(), 1.0);
    const Eigen::Vector3d A = m.cross(T_cj_ch.linear() * b);
    const Eigen::Vector3d c = m.cross(T_cj_ch.translation());
    num += A.dot(c);
    den += A.dot(A);
    const Eigen::Vector3d ray_j = (T_w_cj.linear() * m).normalized();
    max_angle = std::max(max_angle, std::acos(std::clamp(ray_h.dot(ray_j), -1.0, 1.0)));
  }
  if (den <= 0.0 || max_angle < kMinTriangulationAngleRad) return false;
  const double d = -num / den;  // depth along b (b has z = 1: d is the host camera's z)
  if (!(d > kMinDepthM && d < kMaxDepthM)) return false;
  rho = 1.0 / d;
  return true;
}

void SlidingWindowSmoother::triangulate_inactive(SmootherUpdate& u) {
  for (int k = 0; k < landmark_count_; ++k) {
    Landmark& l = landmarks_[static_cast<std::size_t>(k)];
    if (l.active || l.observation_count < config_.min_observations) continue;
    double rho = 0.0;
    if (!triangulate(l, rho)) continue;
    l.rho = rho;
    l.active = true;
    ++u.activated_landmarks;
  }
}

// Adds landmark l's reprojection terms (whitened, robust) into the direct pose system
// H_pose_direct_/b_pose_direct_ and keeps what its Schur complement needs (g, H_ll, b_l) in schur_[l],
// or only evaluates its cost when !jacobians. Returns the cost 1/2 sum huber(|r|^2).
double SlidingWindowSmoother::landmark_terms(int li, bool jacobians) {
  const Landmark& l = landmarks_[static_cast<std::size_t>(li)];
  LandmarkSchur& s = schur_[static_cast<std::size_t>(li)];
  s.H_ll = 0.0;
  s.b_l = 0.0;
  s.frame_mask = 0;
  s.g_gl.setZero();
  const ReprojectionHost host = make_reprojection_host(camera_time_pose(l.host), T_i_c0_, l.bearing_h, l.rho);
  const Vector6d host_rate = estimate_td_ ? camera_time_rate(l.host) : Vector6d::Zero();
  double cost = 0.0;
  ReprojectionJacobians J;
  const int h = l.host;
  auto touch = [&s](int fr) {
    if ((s.frame_mask & (1u << fr)) == 0) s.g[static_cast<std::size_t>(fr)].setZero();
    s.frame_mask |= 1u << fr;
  };
  auto block = [this](int a, int c) -> Matrix6d& {
    return H_pose_direct_[static_cast<std::size_t>(a * kMaxWindowFrames + c)];
  };
  for (int o = 0; o < l.observation_count; ++o) {
    const LandmarkObservation& ob = l.observations[static_cast<std::size_t>(o)];
    if (ob.frame == h && ob.camera == 0) continue;
    Eigen::Vector2d r;
    if (!inverse_depth_reprojection(host, target(ob.frame, ob.camera), ob.xy, r, jacobians ? &J : nullptr)) {
      continue;  // behind the camera at this estimate: no information from it now
    }
    r.x() *= fx_;
    r.y() *= fy_;
    const double sq = r.squaredNorm();
    cost += 0.5 * huber_cost(sq, huber_k_);
    if (!jacobians) continue;
    const double w = huber_weight(sq, huber_k_);
    J.d_host.row(0) *= fx_;
    J.d_host.row(1) *= fy_;
    J.d_target.row(0) *= fx_;
    J.d_target.row(1) *= fy_;
    J.d_rho.x() *= fx_;
    J.d_rho.y() *= fy_;
    const Eigen::Vector2d wr = w * r;
    const Eigen::Vector2d wJr = w * J.d_rho;
    const int t = ob.frame;
    if (global_dims_ > 0) {
      Eigen::Matrix<double, 2, kMaxGlobals> J_gl = Eigen::Matrix<double, 2, kMaxGlobals>::Zero();
      // Both camera-time poses move with td at their [w; v] (already whitened Jacobians). The state
      // Jacobians above are taken at the camera-time pose: for the rotation that is the state's
      // right perturbation turned by Exp(w dt) (dt <= a few tens of ms), left out.
      if (td_g_ >= 0) J_gl.col(td_g_) = J.d_host * host_rate + J.d_target * camera_time_rate(t);
      // The extrinsic moves host and target cameras as their bodies' poses would (extrinsic_pose_jacobian).
      if (ext_g_ >= 0) {
        J_gl.middleCols<6>(ext_g_).noalias() =
            J.d_host * ext_rate_[static_cast<std::size_t>(h)] + J.d_target * ext_rate_[static_cast<std::size_t>(t)];
      }
      const Eigen::Matrix<double, 2, kMaxGlobals> wJgl = w * J_gl;
      H_gl_gl_direct_.noalias() += wJgl.transpose() * J_gl;
      b_gl_direct_.noalias() += J_gl.transpose() * wr;
      s.g_gl.noalias() += wJgl.transpose() * J.d_rho;
      if (h == t) {
        H_pose_gl_direct_[static_cast<std::size_t>(h)].noalias() += (J.d_host + J.d_target).transpose() * wJgl;
      } else {
        H_pose_gl_direct_[static_cast<std::size_t>(h)].noalias() += J.d_host.transpose() * wJgl;
        H_pose_gl_direct_[static_cast<std::size_t>(t)].noalias() += J.d_target.transpose() * wJgl;
      }
    }
    if (h == t) {
      // Stereo observation at the anchor: one body state, both Jacobians act on it.
      const Matrix26d Jp = J.d_host + J.d_target;
      const Matrix26d wJp = w * Jp;
      block(h, h).noalias() += wJp.transpose() * Jp;
      b_pose_direct_[static_cast<std::size_t>(h)].noalias() += Jp.transpose() * wr;
      touch(h);
      s.g[static_cast<std::size_t>(h)].noalias() += Jp.transpose() * wJr;
    } else {
      const Matrix26d wJh = w * J.d_host;
      const Matrix26d wJt = w * J.d_target;
      block(h, h).noalias() += wJh.transpose() * J.d_host;
      block(t, t).noalias() += wJt.transpose() * J.d_target;
      // Upper triangle only: the block in the earlier frame's row.
      if (h < t) {
        block(h, t).noalias() += wJh.transpose() * J.d_target;
      } else {
        block(t, h).noalias() += wJt.transpose() * J.d_host;
      }
      b_pose_direct_[static_cast<std::size_t>(h)].noalias() += J.d_host.transpose() * wr;
      b_pose_direct_[static_cast<std::size_t>(t)].noalias() += J.d_target.transpose() * wr;
      touch(h);
      touch(t);
      s.g[static_cast<std::size_t>(h)].noalias() += J.d_host.transpose() * wJr;
      s.g[static_cast<std::size_t>(t)].noalias() += J.d_target.transpose() * wJr;
    }
    s.H_ll += w * J.d_rho.squaredNorm();
    s.b_l += wr.dot(J.d_rho);
  }
  return cost;
}

double SlidingWindowSmoother::linearize(Scope scope) {
  const int D = kStateDim * frames_;
  const int N = system_size();
  prepare_targets();
  H_fixed_.topLeftCorner(N, N).setZero();
  b_fixed_.head(N).setZero();
  for (int a = 0; a < frames_; ++a) {
    b_pose_direct_[static_cast<std::size_t>(a)].setZero();
    H_pose_gl_direct_[static_cast<std::size_t>(a)].setZero();
    for (int c = a; c < frames_; ++c) H_pose_direct_[static_cast<std::size_t>(a * kMaxWindowFrames + c)].setZero();
  }
  H_gl_gl_direct_.setZero();
  b_gl_direct_.setZero();
  Eigen::Ref<Eigen::MatrixXd> H = H_fixed_;
  Eigen::Ref<Eigen::VectorXd> b = b_fixed_;
  const GlobalVector g = globals();
  double cost = prior_.evaluate(states_.data(), g.data(), &H, &b, D);
  const int last_imu = scope == Scope::kOldestFrame ? std::min(frames_ - 1, 1) : frames_ - 1;
  for (int k = 1; k <= last_imu; ++k) {
    const double chi2 = linearize_imu_factor(preintegrations_[static_cast<std::size_t>(k)], noise_,
                                             states_[static_cast<std::size_t>(k - 1)], states_[static_cast<std::size_t>(k)], imu_lin_);
    cost += 0.5 * chi2;
    const Matrix15d Jti_O = imu_lin_.d_state_i.transpose() * imu_lin_.information;
    const Matrix15d Jtj_O = imu_lin_.d_state_j.transpose() * imu_lin_.information;
    const int i0 = kStateDim * (k - 1), j0 = kStateDim * k;
    H_fixed_.block<kStateDim, kStateDim>(i0, i0).noalias() += Jti_O * imu_lin_.d_state_i;
    H_fixed_.block<kStateDim, kStateDim>(j0, j0).noalias() += Jtj_O * imu_lin_.d_state_j;
    const Matrix15d Hij = Jti_O * imu_lin_.d_state_j;
    H_fixed_.block<kStateDim, kStateDim>(i0, j0) += Hij;
    H_fixed_.block<kStateDim, kStateDim>(j0, i0) += Hij.transpose();
    b_fixed_.segment<kStateDim>(i0).noalias() += Jti_O * imu_lin_.residual;
    b_fixed_.segment<kStateDim>(j0).noalias() += Jtj_O * imu_lin_.residual;
  }
  // Single-state factors; marginalisation takes frame 0's into the prior.
  const int last_single = scope == Scope::kOldestFrame ? 0 : frames_ - 1;
  for (int k = 0; k <= last_single; ++k) cost += non_holonomic_terms(k, true) + wheel_speed_terms(k, true);
  linearized_count_ = 0;
  for (int l = 0; l < landmark_count_; ++l) {
    const Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
    if (!lm.active || (scope == Scope::kOldestFrame && lm.host != 0)) continue;
    cost += landmark_terms(l, true);
    if (schur_[static_cast<std::size_t>(l)].frame_mask != 0) linearized_[static_cast<std::size_t>(linearized_count_++)] = l;
  }
  return cost;
}

// Adds the pose system (upper blocks, mirrored) into the [rot, pos] rows and columns of H_, b_.
void SlidingWindowSmoother::scatter_pose_system() {
  for (int a = 0; a < frames_; ++a) {
    const int ra = kStateDim * a;
    const Vector6d& v = b_pose_[static_cast<std::size_t>(a)];
    b_.segment<3>(ra + kRot) += v.head<3>();
    b_.segment<3>(ra + kPos) += v.tail<3>();
    for (int c = a; c < frames_; ++c) {
      const int rc = kStateDim * c;
      const Matrix6d& M = pose_block(a, c);
      H_.block<3, 3>(ra + kRot, rc + kRot) += M.block<3, 3>(0, 0);
      H_.block<3, 3>(ra + kRot, rc + kPos) += M.block<3, 3>(0, 3);
      H_.block<3, 3>(ra + kPos, rc + kRot) += M.block<3, 3>(3, 0);
      H_.block<3, 3>(ra + kPos, rc + kPos) += M.block<3, 3>(3, 3);
      if (c == a) continue;
      H_.block<3, 3>(rc + kRot, ra + kRot) += M.block<3, 3>(0, 0).transpose();
      H_.block<3, 3>(rc + kPos, ra + kRot) += M.block<3, 3>(0, 3).transpose();
      H_.block<3, 3>(rc + kRot, ra + kPos) += M.block<3, 3>(3, 0).transpose();
      H_.block<3, 3>(rc + kPos, ra + kPos) += M.block<3, 3>(3, 3).transpose();
    }
  }
  const int G = global_dims_;
  if (G == 0) return;
  const int d = kStateDim * frames_;  // the globals' rows and columns
  for (int a = 0; a < frames_; ++a) {
    const int ra = kStateDim * a;
    const Matrix6G& M = H_pose_gl_[static_cast<std::size_t>(a)];
    H_.block(ra + kRot, d, 3, G) += M.topLeftCorner(3, G);
    H_.block(ra + kPos, d, 3, G) += M.bottomLeftCorner(3, G);
    H_.block(d, ra + kRot, G, 3) += M.topLeftCorner(3, G).transpose();
    H_.block(d, ra + kPos, G, 3) += M.bottomLeftCorner(3, G).transpose();
  }
  H_.block(d, d, G, G) += H_gl_gl_.topLeftCorner(G, G);
  b_.segment(d, G) += b_gl_.head(G);
}

void SlidingWindowSmoother::assemble(double lambda) {
  const int N = system_size();
  for (int a = 0; a < frames_; ++a) {
    b_pose_[static_cast<std::size_t>(a)] = b_pose_direct_[static_cast<std::size_t>(a)];
    H_pose_gl_[static_cast<std::size_t>(a)] = H_pose_gl_direct_[static_cast<std::size_t>(a)];
    for (int c = a; c < frames_; ++c) pose_block(a, c) = H_pose_direct_[static_cast<std::size_t>(a * kMaxWindowFrames + c)];
  }
  H_gl_gl_ = H_gl_gl_direct_;
  b_gl_ = b_gl_direct_;
  // Schur complement of each inverse depth: H -= g g^T / H_ll, b -= g b_l / H_ll, over the upper
  // triangle of the frames the landmark touches. H_ll carries the LM damping of the depth.
  std::array<int, kMaxWindowFrames> touched{};
  for (int k = 0; k < linearized_count_; ++k) {
    LandmarkSchur& s = schur_[static_cast<std::size_t>(linearized_[static_cast<std::size_t>(k)])];
    s.H_ll_damped = s.H_ll * (1.0 + lambda) + kRhoDamping;
    const double inv = 1.0 / s.H_ll_damped;
    int n = 0;
    for (int a = 0; a < frames_; ++a) {
      if ((s.frame_mask & (1u << a)) != 0) touched[static_cast<std::size_t>(n++)] = a;
    }
    for (int i = 0; i < n; ++i) {
      const int a = touched[static_cast<std::size_t>(i)];
      const Vector6d ga = inv * s.g[static_cast<std::size_t>(a)];
      b_pose_[static_cast<std::size_t>(a)] -= s.b_l * ga;
      if (global_dims_ > 0) H_pose_gl_[static_cast<std::size_t>(a)].noalias() -= ga * s.g_gl.transpose();
      for (int j = i; j < n; ++j) {
        const int c = touched[static_cast<std::size_t>(j)];
        pose_block(a, c).noalias() -= ga * s.g[static_cast<std::size_t>(c)].transpose();
      }
    }
    if (global_dims_ > 0) {
      H_gl_gl_.noalias() -= (inv * s.g_gl) * s.g_gl.transpose();
      b_gl_ -= (inv * s.b_l) * s.g_gl;
    }
  }
  H_.topLeftCorner(N, N) = H_fixed_.topLeftCorner(N, N);
  b_.head(N) = b_fixed_.head(N);
  scatter_pose_system();
}

void SlidingWindowSmoother::prepare_targets() {
  for (int k = 0; k < frames_; ++k) {
    const BodyPose p = camera_time_pose(k);
    if (estimate_extrinsic_) {
      ext_rate_[static_cast<std::size_t>(k)] = extrinsic_pose_jacobian(p, ext_theta_, T_i_c0_.translation());
    }
    targets_[static_cast<std::size_t>(2 * k)] = make_reprojection_target(p, T_i_c0_);
    if (stereo_) targets_[static_cast<std::size_t>(2 * k + 1)] = make_reprojection_target(p, T_i_c1_);
  }
}

double SlidingWindowSmoother::evaluate_cost() {
  prepare_targets();
  const GlobalVector g = globals();
  double cost = prior_.evaluate(states_.data(), g.data());
  for (int k = 1; k < frames_; ++k) {
    cost += 0.5 * linearize_imu_factor(preintegrations_[static_cast<std::size_t>(k)], noise_,
                                       states_[static_cast<std::size_t>(k - 1)], states_[static_cast<std::size_t>(k)], imu_lin_,
                                       false);
  }
  for (int k = 0; k < frames_; ++k) cost += non_holonomic_terms(k, false) + wheel_speed_terms(k, false);
  for (int l = 0; l < landmark_count_; ++l) {
    if (landmarks_[static_cast<std::size_t>(l)].active) cost += landmark_terms(l, false);
  }
  return cost;
}

void SlidingWindowSmoother::optimize(SmootherUpdate& u) {
  const int D = system_size();
  const int gl_index = kStateDim * frames_;
  double lambda = kInitialLambda;
  double cost = linearize(Scope::kAll);
  assemble(lambda);
  u.cost_before = cost;
  auto iteration_start = std::chrono::steady_clock::now();
  std::chrono::steady_clock::duration last_iteration{0};
  u.stop = SolveStop::kIterationLimit;  // unless the loop ends otherwise
  for (int it = 0; it < config_.max_iterations; ++it) {
    const auto now = std::chrono::steady_clock::now();
    if (it > 0) {
      last_iteration = now - iteration_start;
      // Do not start an iteration that would end after the budget (it takes about as long as the
      // last one did).
      if (now + last_iteration > deadline_) {
        u.stop = SolveStop::kTimeBudget;
        break;
      }
    }
    iteration_start = now;
    ++u.iterations;
    // (H + lambda diag(H)) dx = -b, in place on A_ (no allocation: LLT over a Ref).
    A_.topLeftCorner(D, D) = H_.topLeftCorner(D, D);
    for (int i = 0; i < D; ++i) A_(i, i) += lambda * H_(i, i) + 1e-9;
    Eigen::Ref<Eigen::MatrixXd> A = A_.topLeftCorner(D, D);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(A);
    if (llt.info() != Eigen::Success) {
      lambda *= 10.0;
      assemble(lambda);  // same linearisation, more damping
      continue;
    }
    auto dx = dx_.head(D);
    dx = -b_.head(D);
    llt.solveInPlace(dx);
    if (!dx.allFinite()) {
      u.stop = SolveStop::kNoDescent;
      break;
    }
    // Back up, step (frames, then depths by back-substitution), evaluate.
    for (int k = 0; k < frames_; ++k) states_backup_[static_cast<std::size_t>(k)] = states_[static_cast<std::size_t>(k)];
    td_backup_s_ = td_s_;
    ext_theta_backup_ = ext_theta_;
    ext_dt_backup_m_ = ext_dt_m_;
    GlobalVector dgl = GlobalVector::Zero();
    dgl.head(global_dims_) = dx_.segment(gl_index, global_dims_);
    for (int k = 0; k < linearized_count_; ++k) {
      const int l = linearized_[static_cast<std::size_t>(k)];
      Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
      rho_backup_[static_cast<std::size_t>(k)] = lm.rho;
      const LandmarkSchur& s = schur_[static_cast<std::size_t>(l)];
      double g_dx = s.g_gl.dot(dgl);
      for (int a = 0; a < frames_; ++a) {
        if ((s.frame_mask & (1u << a)) != 0) g_dx += s.g[static_cast<std::size_t>(a)].dot(pose_part(dx_, a));
      }
      lm.rho += -(s.b_l + g_dx) / s.H_ll_damped;
    }
    for (int k = 0; k < frames_; ++k) state_plus(states_[static_cast<std::size_t>(k)], dx_.segment<kStateDim>(kStateDim * k));
    apply_global_step(dgl);
    // The hard bound: the step is evaluated with td at the edge (the landmarks' back-substitution
    // used the unclamped dtd; the cost test below decides whether the whole step stays).
    if (estimate_td_ && (td_s_ < td_min_s_ || td_s_ > td_max_s_)) {
      td_s_ = std::clamp(td_s_, td_min_s_, td_max_s_);
      ++td_clamps_;
    }
    const double new_cost = evaluate_cost();
    if (std::isfinite(new_cost) && new_cost < cost) {
      const double decrease = cost - new_cost;
      lambda = std::max(lambda / 3.0, kMinLambda);
      cost = linearize(Scope::kAll);
      // Converged: the cost barely moves, or the step is below 0.01 mm / 0.01 mrad (the noise floor
      // of a window is far above either).
      if (decrease < kMinRelativeDecrease * new_cost || dx.lpNorm<Eigen::Infinity>() < kMinStep) {
        u.stop = SolveStop::kConverged;
        break;
      }
      if (it + 1 < config_.max_iterations) assemble(lambda);
    } else {
      // Rejected: back to the linearisation point, whose linearisation is still stored; only the
      // damping changes.
      for (int k = 0; k < frames_; ++k) states_[static_cast<std::size_t>(k)] = states_backup_[static_cast<std::size_t>(k)];
      td_s_ = td_backup_s_;
      ext_theta_ = ext_theta_backup_;
      ext_dt_m_ = ext_dt_backup_m_;
      update_extrinsic();
      for (int k = 0; k < linearized_count_; ++k) {
        landmarks_[static_cast<std::size_t>(linearized_[static_cast<std::size_t>(k)])].rho = rho_backup_[static_cast<std::size_t>(k)];
      }
      lambda *= 10.0;
      if (lambda > kMaxLambda) {
        u.stop = SolveStop::kNoDescent;
        break;
      }
      if (it + 1 < config_.max_iterations) assemble(lambda);
    }
  }
  u.cost_after = cost;
}

void SlidingWindowSmoother::remove_outliers(SmootherUpdate& u) {
  prepare_targets();
  const double max_sq = (kOutlierFactor * huber_k_) * (kOutlierFactor * huber_k_);
  double sum_sq = 0.0;
  int count = 0;
  for (int li = 0; li < landmark_count_; ++li) {
    Landmark& l = landmarks_[static_cast<std::size_t>(li)];
    if (!l.active) continue;
    if (!(l.rho > 1.0 / kMaxDepthM && l.rho < 1.0 / kMinDepthM)) {
      l.active = false;  // diverged depth: triangulate again from scratch
      l.rho = 0.0;
      linearization_current_ = false;
      continue;
    }
    const ReprojectionHost host = make_reprojection_host(camera_time_pose(l.host), T_i_c0_, l.bearing_h, l.rho);
    int kept = 0;
    for (int o = 0; o < l.observation_count; ++o) {
      const LandmarkObservation ob = l.observations[static_cast<std::size_t>(o)];
      bool keep = true;
      if (!(ob.frame == l.host && ob.camera == 0)) {
        Eigen::Vector2d r;
        keep = inverse_depth_reprojection(host, target(ob.frame, ob.camera), ob.xy, r);
        const double sq = (r.x() * fx_) * (r.x() * fx_) + (r.y() * fy_) * (r.y() * fy_);
        keep = keep && sq <= max_sq;
        if (keep) {
          sum_sq += sq;
          ++count;
        }
      }
      if (keep) {
        l.observations[static_cast<std::size_t>(kept++)] = ob;
      } else {
        ++u.outlier_observations;
        linearization_current_ = false;
      }
    }
    l.observation_count = kept;
    if (kept < 2) {
      l.active = false;
      linearization_current_ = false;
    }
  }
  u.reprojection_observations = count;
  u.reprojection_rms_px = count > 0 ? std::sqrt(sum_sq / count) * config_.reprojection_sigma_px : 0.0;
}

void SlidingWindowSmoother::update_newest_covariance() {
  // The marginal covariance of the last state is the inverse of the Schur complement of all other
  // states onto it. With H = L L^T (L lower triangular, the newest state last) that Schur complement
  // is L_nn L_nn^T, L_nn the bottom-right 15x15 block of L (block Cholesky: H_nn = L_nr L_nr^T +
  // L_nn L_nn^T and L_nr L_nr^T = H_nr H_rr^-1 H_rn). So Cov = L_nn^-T L_nn^-1: one factorisation
  // and a 15x15 triangular inverse, no solve over the whole window.
  // With the time offset estimated it is the last row, after the newest state: the same block of
  // the factor then gives the joint covariance of [newest state, td].
  const int D = system_size();
  // optimize() leaves the linearisation at the final estimate stored; only an outlier removal since
  // makes it stale.
  if (!linearization_current_) linearize(Scope::kAll);
  assemble(0.0);
  A_.topLeftCorner(D, D) = H_.topLeftCorner(D, D);
  for (int i = 0; i < D; ++i) A_(i, i) += 1e-9;
  Eigen::Ref<Eigen::MatrixXd> A = A_.topLeftCorner(D, D);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(A);
  if (llt.info() != Eigen::Success) return;  // keep the previous one
  const int n = D - kStateDim * (frames_ - 1);  // 15 and the globals
  using TailMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kStateDim + kMaxGlobals, kStateDim + kMaxGlobals>;
  TailMatrix L_nn_inv = TailMatrix::Identity(n, n);
  A_.block(D - n, D - n, n, n).triangularView<Eigen::Lower>().solveInPlace(L_nn_inv);
  const TailMatrix cov = L_nn_inv.transpose() * L_nn_inv;
  newest_covariance_ = 0.5 * (cov.topLeftCorner<kStateDim, kStateDim>() + cov.topLeftCorner<kStateDim, kStateDim>().transpose());
  if (td_g_ >= 0) td_sigma_s_ = std::sqrt(std::max(cov(kStateDim + td_g_, kStateDim + td_g_), 0.0));
  for (int i = 0; ext_g_ >= 0 && i < 6; ++i) {
    ext_sigma_[i] = std::sqrt(std::max(cov(kStateDim + ext_g_ + i, kStateDim + ext_g_ + i), 0.0));
  }
}

void SlidingWindowSmoother::manage_window(SmootherUpdate& u) {
  if (frames_ <= config_.window_keyframes) return;
  const int second_newest = frames_ - 2;
  if (second_newest > 0 && keyframe_[static_cast<std::size_t>(second_newest)] == 0 && drop_frame(second_newest)) {
    u.dropped_frame = true;
    return;
  }
  marginalize_oldest();
  u.marginalized_oldest = true;
}

bool SlidingWindowSmoother::drop_frame(int k) {
  // Merge the IMU intervals (k-1, k] and (k, k+1] into one by preintegrating the samples again.
  ImuPreintegrator& next = preintegrations_[static_cast<std::size_t>(k + 1)];
  const WindowState& before = states_[static_cast<std::size_t>(k - 1)];
  const int64_t t1 = next.t_end_ns();
  if (!imu_.preintegrate(before.nav.t_ns, t1, before.bias, preintegrations_[0])) return false;
  next = preintegrations_[0];
  if (k < prior_.frames()) prior_.marginalize_frame(k);
  remove_frame_from_landmarks(k);
  shift_frames_down(k);
  return true;
}

void SlidingWindowSmoother::marginalize_oldest() {
  // The part of the cost that touches frame 0: the prior, the IMU factor 0-1 and the landmarks
  // hosted in frame 0 (with their depths eliminated), linearised at the current estimate; then
  // frame 0 itself is eliminated by the Schur complement inside the prior.
  linearize(Scope::kOldestFrame);
  assemble(0.0);
  const GlobalVector g = globals();
  prior_.set(frames_, H_, b_, states_.data(), g.data());
  prior_.marginalize_frame(0);
  remove_frame_from_landmarks(0);
  shift_frames_down(0);
}

void SlidingWindowSmoother::remove_frame_from_landmarks(int k) {
  for (int li = 0; li < landmark_count_; ++li) {
    Landmark& l = landmarks_[static_cast<std::size_t>(li)];
    // Point in the world before the host may change (active landmarks keep their depth).
    Eigen::Vector3d p_w = Eigen::Vector3d::Zero();
    const bool had_depth = l.active && l.rho > 0.0;
    if (had_depth) p_w = body_to_world(camera_time_pose(l.host)) * T_i_c0_ * (l.bearing_h / l.rho);
    int kept = 0;
    for (int o = 0; o < l.observation_count; ++o) {
      LandmarkObservation ob = l.observations[static_cast<std::size_t>(o)];
      if (ob.frame == k) continue;
      l.observations[static_cast<std::size_t>(kept++)] = ob;
    }
    l.observation_count = kept;
    if (l.host != k) continue;
    // Re-anchor in the earliest remaining frame with a camera-0 observation; observations before it
    // (camera 1 only) are discarded so the host stays the earliest observation.
    int new_host = -1;
    Eigen::Vector2d xy = Eigen::Vector2d::Zero();
    for (int o = 0; o < l.observation_count; ++o) {
      const LandmarkObservation& ob = l.observations[static_cast<std::size_t>(o)];
      if (ob.camera == 0 && (new_host < 0 || ob.frame < new_host)) {
        new_host = ob.frame;
        xy = ob.xy;
      }
    }
    if (new_host < 0) {
      l.observation_count = 0;  // removed by compact_landmarks
      continue;
    }
    kept = 0;
    for (int o = 0; o < l.observation_count; ++o) {
      const LandmarkObservation ob = l.observations[static_cast<std::size_t>(o)];
      if (ob.frame >= new_host) l.observations[static_cast<std::size_t>(kept++)] = ob;
    }
    l.observation_count = kept;
    l.host = new_host;
    l.bearing_h = Eigen::Vector3d(xy.x(), xy.y(), 1.0);
    if (had_depth) {
      const Eigen::Vector3d p_c = (body_to_world(camera_time_pose(new_host)) * T_i_c0_).inverse() * p_w;
      l.active = p_c.z() > kMinDepthM && p_c.z() < kMaxDepthM;
      l.rho = l.active ? 1.0 / p_c.z() : 0.0;
    }
  }
}

void SlidingWindowSmoother::shift_frames_down(int k) {
  for (int f = k; f + 1 < frames_; ++f) {
    const auto d = static_cast<std::size_t>(f), s = static_cast<std::size_t>(f + 1);
    states_[d] = states_[s];
    preintegrations_[d] = preintegrations_[s];
    keyframe_[d] = keyframe_[s];
    frame_td_s_[d] = frame_td_s_[s];
    frame_gyro_rps_[d] = frame_gyro_rps_[s];
  }
  --frames_;
  for (int li = 0; li < landmark_count_; ++li) {
    Landmark& l = landmarks_[static_cast<std::size_t>(li)];
    if (l.host > k) --l.host;
    for (int o = 0; o < l.observation_count; ++o) {
      LandmarkObservation& ob = l.observations[static_cast<std::size_t>(o)];
      if (ob.frame > k) --ob.frame;
    }
  }
}

void SlidingWindowSmoother::compact_landmarks() {
  int kept = 0;
  for (int li = 0; li < landmark_count_; ++li) {
    const Landmark& l = landmarks_[static_cast<std::size_t>(li)];
    if (l.observation_count == 0) continue;
    if (kept != li) landmarks_[static_cast<std::size_t>(kept)] = l;
    ++kept;
  }
  landmark_count_ = kept;
}

}  // namespace vio::core
