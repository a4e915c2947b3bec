#include "vio/core/frontend/two_point_ransac.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Eigenvalues>

namespace vio::core {

namespace {

double line_distance(const Eigen::Vector3d& t, const Eigen::Vector3d& rx0, const Eigen::Vector3d& x1h) {
  const Eigen::Vector3d l = t.cross(rx0);
  const double n2 = l.x() * l.x() + l.y() * l.y();
  if (!(n2 > 1e-24)) return 0.0;
  return std::abs(x1h.dot(l)) / std::sqrt(n2);
}

}  // namespace

double epipolar_distance(const Eigen::Matrix3d& R_c1_c0, const Eigen::Vector3d& t_c1_c0, const Eigen::Vector2d& x0,
                         const Eigen::Vector2d& x1) {
  return line_distance(t_c1_c0, R_c1_c0 * x0.homogeneous(), x1.homogeneous());
}

TwoPointRansac::TwoPointRansac(const RansacConfig& config, double focal_px, std::size_t capacity)
    : config_(config), rng_(config.seed) {
  if (!(config_.threshold_px > 0.0) || !(config_.confidence > 0.0 && config_.confidence < 1.0) ||
      config_.max_iterations < 1 || !(focal_px > 0.0)) {
    throw std::invalid_argument(
        "front end ransac: threshold_px must be > 0, confidence in (0, 1), max_iterations >= 1, focal > 0");
  }
  threshold_ = config_.threshold_px / focal_px;
  a_.reserve(capacity);
  rx0_.reserve(capacity);
  x1h_.reserve(capacity);
}

std::size_t TwoPointRansac::count_inliers(const Eigen::Vector3d& t, std::vector<uint8_t>* mark) const {
  std::size_t n = 0;
  for (std::size_t k = 0; k < a_.size(); ++k) {
    const bool in = line_distance(t, rx0_[k], x1h_[k]) < threshold_;
    if (mark != nullptr) (*mark)[k] = in ? 1 : 0;
    n += in ? 1U : 0U;
  }
  return n;
}

std::size_t TwoPointRansac::run(const Eigen::Matrix3d& R_c1_c0, const std::vector<Eigen::Vector2d>& x0,
                                const std::vector<Eigen::Vector2d>& x1, std::vector<uint8_t>& inlier) {
  const std::size_t n = x0.size();
  inlier.assign(n, 1);
  iterations_ = 0;
  t_best_.setZero();
  if (n < 3) return n;
  a_.resize(n);
  rx0_.resize(n);
  x1h_.resize(n);
  for (std::size_t k = 0; k < n; ++k) {
    rx0_[k] = R_c1_c0 * x0[k].homogeneous();
    x1h_[k] = x1[k].homogeneous();
    a_[k] = rx0_[k].cross(x1h_[k]);
  }
  std::uniform_int_distribution<std::size_t> pick(0, n - 1);
  std::size_t best = 0;
  int needed = config_.max_iterations;
  for (int it = 0; it < needed && it < config_.max_iterations; ++it) {
    ++iterations_;
    const std::size_t i = pick(rng_);
    std::size_t j = pick(rng_);
    if (j == i) j = (i + 1) % n;
    Eigen::Vector3d t = a_[i].cross(a_[j]);
    const double tn = t.norm();
    if (!(tn > 1e-12)) continue;  // both nearly rotation-only, or parallel constraints
    t /= tn;
    const std::size_t c = count_inliers(t, nullptr);
    if (c > best) {
      best = c;
      t_best_ = t;
      // Adaptive stop: iterations for `confidence` of drawing one all-inlier pair at ratio w.
      const double w = static_cast<double>(c) / static_cast<double>(n);
      const double p_fail = 1.0 - w * w;
      if (p_fail <= 1e-12) break;
      needed = static_cast<int>(std::ceil(std::log(1.0 - config_.confidence) / std::log(p_fail)));
    }
  }
  // Rotation-only hypothesis t = 0 (residual |x1 - pi(R x0)|): without parallax the sampled t is fit
  // to noise, and mistracks displaced towards its spurious epipole would pass the line test. When
  // t = 0 explains at least as many tracks, it is the model (a low-parallax model selection).
  std::size_t rot_only = 0;
  for (std::size_t k = 0; k < n; ++k) rot_only += (x1[k] - rx0_[k].hnormalized()).norm() < threshold_ ? 1U : 0U;
  if (rot_only >= best) {
    t_best_.setZero();
    for (std::size_t k = 0; k < n; ++k) inlier[k] = (x1[k] - rx0_[k].hnormalized()).norm() < threshold_ ? 1 : 0;
    return rot_only;
  }
  if (best == 0) return n;  // no usable model (all constraints degenerate): reject nothing
  // Refine t on the inliers: minimise sum (a_k^T t)^2, |t| = 1 -> smallest eigenvector of sum a a^T.
  count_inliers(t_best_, &inlier);
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    if (inlier[k] != 0) A.noalias() += a_[k] * a_[k].transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(A);
  const Eigen::Vector3d t_ref = eig.eigenvectors().col(0);
  std::vector<uint8_t>& mark = inlier;
  const std::size_t refined = count_inliers(t_ref, nullptr);
  if (refined >= best) {
    t_best_ = t_ref;
    best = count_inliers(t_ref, &mark);
  } else {
    best = count_inliers(t_best_, &mark);
  }
  return best;
}

}  // namespace vio::core
