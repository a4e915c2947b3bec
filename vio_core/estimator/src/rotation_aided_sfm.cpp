#include "vio/core/estimator/rotation_aided_sfm.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>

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
      config.min_landmarks_per_frame < 3 || !(config.max_rms_rad > 0.0)) {
    throw std::invalid_argument("RotationAidedSfmConfig: sizes, counts and thresholds must be positive (max_frames >= 3)");
  }
  const auto F = static_cast<std::size_t>(config.max_frames), N = static_cast<std::size_t>(config.max_features);
  frames_store_.resize(F);
  obs_.resize(F * N);
  landmarks_.resize(N);
  normals_.resize(N);
  first_rays_.resize(N);
  scratch_.resize(N);
}

bool RotationAidedSfm::add_frame(const Eigen::Matrix3d& R_c0_ck, std::span<const SfmObservation> observations) {
  if (frames_ >= config_.max_frames) return false;
  Frame& f = frame(frames_);
  f.R_c0_c = R_c0_ck;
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
  const Eigen::Matrix3d R_c1_c0 = frame(1 < frames_ ? 1 : 0).R_c0_c.transpose();
  for (int k = 1; k < frames_; ++k) {
    frame(k - 1) = frame(k);
    frame(k - 1).R_c0_c = R_c1_c0 * frame(k).R_c0_c;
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
  return s;
}

}  // namespace vio::core
