#include "vio/core/estimator/rotation_aided_sfm.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>

#include "vio/core/estimator/huber_loss.hpp"
#include "vio/core/imu/so3.hpp"

namespace vio::core {
namespace {

Eigen::Vector3d unit_bearing(const Eigen::Vector2d& xy) { return Eigen::Vector3d(xy.x(), xy.y(), 1.0).normalized(); }

// Angle between the ray from p towards X and the bearing b (unit).
double ray_angle(const Eigen::Vector3d& X, const Eigen::Vector3d& p, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = X - p;
  const double n = d.norm();
  if (!(n > 0.0)) return M_PI;
  return std::atan2(d.cross(b).norm(), d.dot(b));
}

// Angle of the ray g (from the second camera) out of the epipolar plane spanned by the baseline t
// and the first ray f0: asin(|(t x f0) . g| / |t x f0|), with (t x f0) . g = t . (f0 x g).
double epipolar_angle(const Eigen::Vector3d& f0, const Eigen::Vector3d& g, const Eigen::Vector3d& t) {
  const double d = t.cross(f0).norm();
  if (!(d > 1e-12)) return M_PI / 2.0;
  return std::asin(std::min(1.0, std::abs(t.dot(f0.cross(g))) / d));
}

// Median of the first n values of v (partially reorders them).
double median(std::vector<double>& v, std::size_t n) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(v.begin(), mid, v.begin() + static_cast<std::ptrdiff_t>(n));
  return *mid;
}

}  // namespace

const char* to_string(SfmFailure f) {
  switch (f) {
    case SfmFailure::kNone: return "none";
    case SfmFailure::kTooFewFrames: return "too few frames";
    case SfmFailure::kTooFewCommonFeatures: return "too few features common to the first and a later frame";
    case SfmFailure::kInsufficientParallax: return "insufficient parallax";
    case SfmFailure::kTranslationDegenerate: return "translation direction not determined";
    case SfmFailure::kFrameNotPlaced: return "a frame sees too few landmarks to be placed";
    case SfmFailure::kReprojectionTooLarge: return "reprojection error too large";
  }
  return "unknown";
}

RotationAidedSfm::RotationAidedSfm(const RotationAidedSfmConfig& config) : config_(config) {
  if (config.max_frames < 3 || config.max_features < 8 || config.min_common_features < 5 ||
      !(config.min_parallax_rad > 0.0) || !(config.inlier_threshold_rad > 0.0) || config.ransac_iterations < 1 ||
      config.min_landmarks_per_frame < 3 || !(config.max_rms_rad > 0.0) || config.refinement_iterations < 1) {
    throw std::invalid_argument(
        "RotationAidedSfmConfig: sizes, counts and thresholds must be positive (max_frames >= 3)");
  }
  const auto F = static_cast<std::size_t>(config.max_frames), N = static_cast<std::size_t>(config.max_features);
  frames_store_.resize(F);
  obs_.resize(F * N);
  landmarks_.resize(N);
  normals_.resize(N);
  first_rays_.resize(N);
  scratch_.resize(N);
  const auto P = static_cast<Eigen::Index>(3 * config.max_frames);
  H_.resize(P, P);
  b_.resize(P);
  dx_.resize(P);
  dX_.resize(N);
  X_backup_.resize(N);
  p_backup_.resize(F);
  W_.resize(F + 1);
  W_index_.resize(F + 1);
}

bool RotationAidedSfm::add_frame(const Eigen::Matrix3d& R_c0_ck, std::span<const SfmObservation> observations) {
  if (frames_ >= config_.max_frames) return false;
  Frame& f = frame(frames_);
  f.R_c0_c = R_c0_ck;
  f.R_c0_c_given = R_c0_ck;
  f.J_bias.setZero();
  f.p_c0_c.setZero();
  const std::size_t n = std::min(observations.size(), static_cast<std::size_t>(config_.max_features));
  auto* dst = obs_.data() + static_cast<std::size_t>(frames_) * static_cast<std::size_t>(config_.max_features);
  std::copy_n(observations.begin(), n, dst);
  std::sort(dst, dst + n, [](const SfmObservation& a, const SfmObservation& b) { return a.id < b.id; });
  f.count = static_cast<int>(n);
  ++frames_;
  return true;
}

void RotationAidedSfm::drop_oldest() {
  if (frames_ == 0) return;
  const auto N = static_cast<std::ptrdiff_t>(config_.max_features);
  const Eigen::Matrix3d R_c1_c0 = frame(1 < frames_ ? 1 : 0).R_c0_c_given.transpose();
  for (int k = 1; k < frames_; ++k) {
    frame(k - 1) = frame(k);
    frame(k - 1).R_c0_c_given = R_c1_c0 * frame(k).R_c0_c_given;
    frame(k - 1).R_c0_c = frame(k - 1).R_c0_c_given;
    std::copy_n(obs_.begin() + k * N, frame(k).count, obs_.begin() + (k - 1) * N);
  }
  --frames_;
}

bool RotationAidedSfm::bearing_c0(int k, uint64_t id, Eigen::Vector3d& b) const {
  const SfmObservation* o = observations(k);
  const SfmObservation* end = o + frame(k).count;
  const SfmObservation* it =
      std::lower_bound(o, end, id, [](const SfmObservation& a, uint64_t v) { return a.id < v; });
  if (it == end || it->id != id) return false;
  b = frame(k).R_c0_c * unit_bearing(it->xy);
  return true;
}

// Correspondences of frames a = 0 and b, their coplanarity normals (into normals_) and the median
// rotation-compensated parallax.
int RotationAidedSfm::common_features(int a, int b, double* median_parallax_rad) {
  int n = 0;
  const SfmObservation* o = observations(a);
  for (int j = 0; j < frame(a).count; ++j) {
    Eigen::Vector3d gb;
    if (!bearing_c0(b, o[j].id, gb)) continue;
    const Eigen::Vector3d fa = frame(a).R_c0_c * unit_bearing(o[j].xy);
    const auto s = static_cast<std::size_t>(n);
    normals_[s] = fa.cross(gb);
    first_rays_[s] = fa;
    scratch_[s] = std::atan2(normals_[s].norm(), fa.dot(gb));
    ++n;
  }
  *median_parallax_rad = n > 0 ? median(scratch_, static_cast<std::size_t>(n)) : 0.0;
  return n;
}

// For each feature of frame 0 also seen in L and within the threshold of the epipolar plane of t:
// its rays f0 (from c0) and g (from L, c0 orientation) and the depths d of d0 f0 - dL g = t (the
// two rays' closest points, least squares).
template <class F>
void RotationAidedSfm::for_each_reference_ray(int L, const Eigen::Vector3d& t, F&& f) const {
  const SfmObservation* o = observations(0);
  for (int j = 0; j < frame(0).count; ++j) {
    Eigen::Vector3d g;
    if (!bearing_c0(L, o[j].id, g)) continue;
    const Eigen::Vector3d f0 = frame(0).R_c0_c * unit_bearing(o[j].xy);
    if (epipolar_angle(f0, g, t) >= config_.inlier_threshold_rad) continue;
    Eigen::Matrix<double, 3, 2> M;
    M.col(0) = f0;
    M.col(1) = -g;
    const Eigen::Vector2d d = (M.transpose() * M).ldlt().solve(M.transpose() * t);
    f(f0, g, d, o[j].id);
  }
}

// 2-point RANSAC on t . n = 0 over the reference pair's normals, then the inliers' least squares.
bool RotationAidedSfm::translation_direction(int L, Eigen::Vector3d& t) {
  double parallax = 0.0;
  const int n = common_features(0, L, &parallax);
  const double thr = config_.inlier_threshold_rad;
  const auto residual = [this](int k, const Eigen::Vector3d& c) {
    const auto s = static_cast<std::size_t>(k);
    const double d = c.cross(first_rays_[s]).norm();
    return d > 1e-12 ? std::abs(c.dot(normals_[s])) / d : M_PI / 2.0;
  };
  std::uint64_t lcg = 0x9E3779B97F4A7C15ULL;
  const auto next = [&lcg, n]() {
    lcg = lcg * 6364136223846793005ULL + 1442695040888963407ULL;
    return static_cast<int>((lcg >> 33) % static_cast<std::uint64_t>(n));
  };
  int best_inliers = 0;
  Eigen::Vector3d best = Eigen::Vector3d::Zero();
  for (int it = 0; it < config_.ransac_iterations; ++it) {
    const int i = next(), j = next();
    if (i == j) continue;
    Eigen::Vector3d c = normals_[static_cast<std::size_t>(i)].cross(normals_[static_cast<std::size_t>(j)]);
    if (!(c.norm() > 1e-12)) continue;
    c.normalize();
    int inliers = 0;
    for (int k = 0; k < n; ++k) inliers += residual(k, c) < thr ? 1 : 0;
    if (inliers > best_inliers) {
      best_inliers = inliers;
      best = c;
    }
  }
  if (best_inliers < config_.min_common_features / 2) return false;
  // Least squares over the inliers, each row scaled so that it measures its angle (twice, the
  // second time about the first solution).
  for (int round = 0; round < 2; ++round) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    for (int k = 0; k < n; ++k) {
      if (residual(k, best) >= thr) continue;
      const auto s = static_cast<std::size_t>(k);
      const Eigen::Vector3d row = normals_[s] / best.cross(first_rays_[s]).norm();
      A += row * row.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(A);
    // A well-determined direction: the smallest eigenvalue clearly below the middle one.
    if (!(es.eigenvalues()(1) > 0.0) || es.eigenvalues()(0) > 0.1 * es.eigenvalues()(1)) return false;
    const Eigen::Vector3d e = es.eigenvectors().col(0);
    best = e.dot(best) >= 0.0 ? e : Eigen::Vector3d(-e);
  }
  t = best;
  // Sign (cheirality): most rays must meet in front of both cameras. With the midpoint depths
  // d0 f0 - dL g = t, flipping t flips both depths.
  int ahead = 0;
  for_each_reference_ray(L, t, [&ahead](const Eigen::Vector3d&, const Eigen::Vector3d&, const Eigen::Vector2d& d, uint64_t) {
    ahead += (d(0) > 0.0 && d(1) > 0.0) ? 1 : ((d(0) < 0.0 && d(1) < 0.0) ? -1 : 0);
  });
  if (ahead < 0) t = -t;
  return ahead != 0;
}

bool RotationAidedSfm::place_frame(int k) {
  // Least squares of [b]x p = [b]x X over the landmarks k sees, twice: the second time without the
  // rays more than three thresholds off the first solution.
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  for (int round = 0; round < 2; ++round) {
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    int used = 0;
    for (int l = 0; l < landmark_count_; ++l) {
      const Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
      Eigen::Vector3d b;
      if (!lm.valid || !bearing_c0(k, lm.id, b)) continue;
      if (round == 1 && ray_angle(lm.X_c0, p, b) > 3.0 * config_.inlier_threshold_rad) continue;
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - b * b.transpose();  // = [b]x^T [b]x
      A += P;
      rhs += P * lm.X_c0;
      ++used;
    }
    if (used < config_.min_landmarks_per_frame) return false;
    p = A.ldlt().solve(rhs);
  }
  frame(k).p_c0_c = p;
  return p.allFinite();
}

// Each landmark from every frame that sees it: min sum |(I - b b^T)(X - p_k)|^2, a 3x3 solve; a
// landmark seen behind a camera or off by more than three thresholds in any frame is dropped.
void RotationAidedSfm::triangulate_all() {
  for (int l = 0; l < landmark_count_; ++l) {
    Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
    if (!lm.valid) continue;
    Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (int k = 0; k < frames_; ++k) {
      Eigen::Vector3d b;
      if (!bearing_c0(k, lm.id, b)) continue;
      const Eigen::Matrix3d P = Eigen::Matrix3d::Identity() - b * b.transpose();
      A += P;
      rhs += P * frame(k).p_c0_c;
    }
    lm.X_c0 = A.ldlt().solve(rhs);
    for (int k = 0; k < frames_ && lm.valid; ++k) {
      Eigen::Vector3d b;
      if (bearing_c0(k, lm.id, b) && ray_angle(lm.X_c0, frame(k).p_c0_c, b) > 3.0 * config_.inlier_threshold_rad) {
        lm.valid = false;
      }
    }
  }
}

// e = b x d / n with d = X - p, n = |d|, b = R f (c0 orientation). A bias change db turns R into
// R Exp(J db), on the left Exp(R J db) R, so b <- b + (R J db) x b; X <- X + dX, p <- p + dp:
//   de/dw = (b d^T - (d . b) I) / n,  de/db = de/dw R J,  de/dX = ([b]x - e d^T / n) / n = -de/dp.
template <class F>
void RotationAidedSfm::for_each_residual(int l, F&& f) const {
  const Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
  for (int k = 0; k < frames_; ++k) {
    Eigen::Vector3d b;
    if (!bearing_c0(k, lm.id, b)) continue;
    const Eigen::Vector3d d = lm.X_c0 - frame(k).p_c0_c;
    const double n = d.norm();
    if (!(n > 0.0)) continue;
    const Eigen::Vector3d e = b.cross(d) / n;
    const Eigen::Matrix3d J_w = (b * d.transpose() - d.dot(b) * Eigen::Matrix3d::Identity()) / n;
    const Eigen::Matrix3d J_b = J_w * frame(k).R_c0_c * frame(k).J_bias;
    const Eigen::Matrix3d J_X = (hat(b) - e * d.transpose() / n) / n;
    f(k, e, J_b, J_X);
  }
}

double RotationAidedSfm::ba_cost() const {
  const double k = config_.inlier_threshold_rad;
  double cost = 0.0;
  for (int l = 0; l < landmark_count_; ++l) {
    if (!landmarks_[static_cast<std::size_t>(l)].valid) continue;
    for_each_residual(l, [&](int, const Eigen::Vector3d& e, const Eigen::Matrix3d&, const Eigen::Matrix3d&) {
      cost += 0.5 * huber_cost(e.squaredNorm(), k);
    });
  }
  return cost;
}

// Unknowns: db at 0, the centre of frame k >= 1 at 3k (frame 0 is the gauge). Each landmark's 3x3
// block is eliminated at once: H -= W H_ll^-1 W^T, b -= W H_ll^-1 b_l, with W = J^T J_X over its
// frames (the db block summed over them).
void RotationAidedSfm::ba_build(double lambda) {
  const int P = 3 * frames_;
  auto H = H_.topLeftCorner(P, P);
  auto bv = b_.head(P);
  H.setZero();
  bv.setZero();
  const double kh = config_.inlier_threshold_rad;
  for (int l = 0; l < landmark_count_; ++l) {
    if (!landmarks_[static_cast<std::size_t>(l)].valid) continue;
    Eigen::Matrix3d H_ll = Eigen::Matrix3d::Zero();
    Eigen::Vector3d b_l = Eigen::Vector3d::Zero();
    W_[0].setZero();
    W_index_[0] = 0;
    int blocks = 1;
    for_each_residual(l, [&](int k, const Eigen::Vector3d& e, const Eigen::Matrix3d& J_b, const Eigen::Matrix3d& J_X) {
      const double w = huber_weight(e.squaredNorm(), kh);
      H_ll.noalias() += w * J_X.transpose() * J_X;
      b_l.noalias() += w * J_X.transpose() * e;
      H.block<3, 3>(0, 0).noalias() += w * J_b.transpose() * J_b;
      bv.segment<3>(0).noalias() += w * J_b.transpose() * e;
      W_[0].noalias() += w * J_b.transpose() * J_X;
      if (k == 0) return;  // the gauge: no centre unknown (and J_b = 0)
      const int i = 3 * k;
      H.block<3, 3>(i, i).noalias() += w * J_X.transpose() * J_X;  // J_p = -J_X
      H.block<3, 3>(i, 0).noalias() -= w * J_X.transpose() * J_b;
      H.block<3, 3>(0, i).noalias() -= w * J_b.transpose() * J_X;
      bv.segment<3>(i).noalias() -= w * J_X.transpose() * e;
      W_[static_cast<std::size_t>(blocks)].noalias() = -w * J_X.transpose() * J_X;
      W_index_[static_cast<std::size_t>(blocks)] = i;
      ++blocks;
    });
    const Eigen::Matrix3d H_ll_inv = (H_ll * (1.0 + lambda) + 1e-12 * Eigen::Matrix3d::Identity()).inverse();
    for (int a = 0; a < blocks; ++a) {
      const Eigen::Matrix3d WHi = W_[static_cast<std::size_t>(a)] * H_ll_inv;
      const int ia = W_index_[static_cast<std::size_t>(a)];
      bv.segment<3>(ia).noalias() -= WHi * b_l;
      for (int c = 0; c < blocks; ++c) {
        H.block<3, 3>(ia, W_index_[static_cast<std::size_t>(c)]).noalias() -= WHi * W_[static_cast<std::size_t>(c)].transpose();
      }
    }
  }
}

// dX_l = -(H_ll (1 + lambda))^-1 (b_l + W^T dx), at the same linearisation as ba_build.
void RotationAidedSfm::ba_landmark_steps(double lambda) {
  const double kh = config_.inlier_threshold_rad;
  for (int l = 0; l < landmark_count_; ++l) {
    if (!landmarks_[static_cast<std::size_t>(l)].valid) continue;
    Eigen::Matrix3d H_ll = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for_each_residual(l, [&](int k, const Eigen::Vector3d& e, const Eigen::Matrix3d& J_b, const Eigen::Matrix3d& J_X) {
      const double w = huber_weight(e.squaredNorm(), kh);
      H_ll.noalias() += w * J_X.transpose() * J_X;
      Eigen::Vector3d de = J_b * dx_.segment<3>(0);
      if (k > 0) de.noalias() -= J_X * dx_.segment<3>(3 * k);
      rhs.noalias() += w * J_X.transpose() * (e + de);
    });
    dX_[static_cast<std::size_t>(l)] = -(H_ll * (1.0 + lambda) + 1e-12 * Eigen::Matrix3d::Identity()).inverse() * rhs;
  }
}

void RotationAidedSfm::set_rotations_from_bias(const Eigen::Vector3d& db) {
  for (int k = 0; k < frames_; ++k) {
    frame(k).R_c0_c = so3_normalized(frame(k).R_c0_c_given * so3_exp(frame(k).J_bias * db));
  }
}

bool RotationAidedSfm::bundle_adjust(int iterations, SfmBiasRefinement& r) {
  const int P = 3 * frames_;
  double cost = ba_cost();
  double lambda = 1e-4;
  bool stepped = false;
  for (int it = 0; it < iterations; ++it) {
    ++r.iterations;
    ba_build(lambda);
    // Marquardt's scaling on the reduced system; the scale gauge is left free (damped) and restored
    // by the caller.
    auto H = H_.topLeftCorner(P, P);
    for (int i = 0; i < P; ++i) H(i, i) += lambda * H(i, i) + 1e-12;
    Eigen::Ref<Eigen::MatrixXd> A = H;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(A);
    if (llt.info() != Eigen::Success) {
      lambda *= 10.0;
      continue;
    }
    auto dx = dx_.head(P);
    dx = -b_.head(P);
    llt.solveInPlace(dx);
    if (!dx.allFinite()) break;
    ba_landmark_steps(lambda);
    const Eigen::Vector3d db_backup = r.bias_change;
    for (int k = 0; k < frames_; ++k) p_backup_[static_cast<std::size_t>(k)] = frame(k).p_c0_c;
    for (int l = 0; l < landmark_count_; ++l) {
      Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
      X_backup_[static_cast<std::size_t>(l)] = lm.X_c0;
      if (lm.valid) lm.X_c0 += dX_[static_cast<std::size_t>(l)];
    }
    for (int k = 1; k < frames_; ++k) frame(k).p_c0_c += dx.segment<3>(3 * k);
    r.bias_change += dx.segment<3>(0);
    set_rotations_from_bias(r.bias_change);
    const double new_cost = ba_cost();
    if (std::isfinite(new_cost) && new_cost < cost) {
      const bool converged = cost - new_cost < 1e-6 * cost;
      cost = new_cost;
      lambda = std::max(lambda / 3.0, 1e-8);
      stepped = true;
      if (converged) break;
    } else {
      for (int k = 0; k < frames_; ++k) frame(k).p_c0_c = p_backup_[static_cast<std::size_t>(k)];
      for (int l = 0; l < landmark_count_; ++l) landmarks_[static_cast<std::size_t>(l)].X_c0 = X_backup_[static_cast<std::size_t>(l)];
      r.bias_change = db_backup;
      set_rotations_from_bias(r.bias_change);
      lambda *= 10.0;
    }
  }
  return stepped;
}

double RotationAidedSfm::rms_rad() const {
  double sum = 0.0;
  int n = 0;
  for (int l = 0; l < landmark_count_; ++l) {
    const Landmark& lm = landmarks_[static_cast<std::size_t>(l)];
    if (!lm.valid) continue;
    for (int k = 0; k < frames_; ++k) {
      Eigen::Vector3d b;
      if (!bearing_c0(k, lm.id, b)) continue;
      const double e = ray_angle(lm.X_c0, frame(k).p_c0_c, b);
      sum += e * e;
      ++n;
    }
  }
  return n > 0 ? std::sqrt(sum / n) : 0.0;
}

SfmSolution RotationAidedSfm::solve() {
  SfmSolution s;
  if (frames_ < 3) return s;
  for (int k = 0; k < frames_; ++k) frame(k).R_c0_c = frame(k).R_c0_c_given;
  // Reference frame L: the latest with enough features in common with the first (the longest
  // baseline that still shares the scene).
  int L = -1;
  for (int k = frames_ - 1; k >= 1 && L < 0; --k) {
    double parallax = 0.0;
    if (common_features(0, k, &parallax) >= config_.min_common_features) {
      L = k;
      s.median_parallax_rad = parallax;
    }
  }
  s.reference_frame = L;
  reference_ = -1;
  if (L < 0) {
    s.failure = SfmFailure::kTooFewCommonFeatures;
    return s;
  }
  if (s.median_parallax_rad < config_.min_parallax_rad) {
    s.failure = SfmFailure::kInsufficientParallax;
    return s;
  }
  Eigen::Vector3d t;
  if (!translation_direction(L, t)) {
    s.failure = SfmFailure::kTranslationDegenerate;
    return s;
  }
  frame(0).p_c0_c.setZero();
  frame(L).p_c0_c = t;
  // Landmarks: midpoint of the rays from 0 and L, both depths positive, on the epipolar plane.
  landmark_count_ = 0;
  for_each_reference_ray(L, t, [this, &t](const Eigen::Vector3d& f0, const Eigen::Vector3d& g, const Eigen::Vector2d& d,
                                          uint64_t id) {
    if (!(d(0) > 0.0 && d(1) > 0.0)) return;
    Landmark& lm = landmarks_[static_cast<std::size_t>(landmark_count_++)];
    lm.id = id;
    lm.X_c0 = 0.5 * (d(0) * f0 + t + d(1) * g);
    lm.valid = true;
  });
  // The other frames from the landmarks, then all landmarks from all frames, then the frames again
  // (the reference pair stays as it defines the gauge: c0 at the origin, |p_L| = 1).
  for (int round = 0; round < 2; ++round) {
    for (int k = 1; k < frames_; ++k) {
      if (k == L) continue;
      if (!place_frame(k)) {
        s.failure = SfmFailure::kFrameNotPlaced;
        return s;
      }
    }
    triangulate_all();
  }
  s.landmarks = 0;
  for (int l = 0; l < landmark_count_; ++l) s.landmarks += landmarks_[static_cast<std::size_t>(l)].valid ? 1 : 0;
  s.rms_rad = rms_rad();
  if (s.landmarks < config_.min_common_features / 2 || !(s.rms_rad <= config_.max_rms_rad)) {
    s.failure = SfmFailure::kReprojectionTooLarge;
    return s;
  }
  s.ok = true;
  s.failure = SfmFailure::kNone;
  reference_ = L;
  return s;
}

SfmBiasRefinement RotationAidedSfm::refine_gyro_bias() {
  SfmBiasRefinement r;
  const int L = reference_;
  if (frames_ < 3 || L < 1 || L >= frames_) return r;
  r.rms_before_rad = rms_rad();
  if (!bundle_adjust(config_.refinement_iterations, r)) {
    r.bias_change.setZero();
    set_rotations_from_bias(r.bias_change);
    return r;
  }
  triangulate_all();
  const double scale = frame(L).p_c0_c.norm();
  if (!(scale > 0.0)) return r;
  for (int k = 0; k < frames_; ++k) frame(k).p_c0_c /= scale;
  for (int l = 0; l < landmark_count_; ++l) landmarks_[static_cast<std::size_t>(l)].X_c0 /= scale;
  r.rms_rad = rms_rad();
  // The covariance, at the final linearisation, undamped.
  ba_build(0.0);
  const int P = 3 * frames_;
  auto H = H_.topLeftCorner(P, P);
  for (int i = 0; i < P; ++i) H(i, i) += 1e-12;
  Eigen::Ref<Eigen::MatrixXd> A = H;
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(A);
  if (llt.info() != Eigen::Success) return r;
  for (int c = 0; c < 3; ++c) {
    auto col = dx_.head(P);
    col.setZero();
    col(c) = 1.0;
    llt.solveInPlace(col);
    r.bias_covariance.col(c) = col.head<3>();
  }
  r.bias_covariance *= 0.5 * r.rms_rad * r.rms_rad;
  r.ok = r.bias_covariance.allFinite();
  return r;
}

}  // namespace vio::core
