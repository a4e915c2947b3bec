#include "vio/core/estimator/marginalization_prior.hpp"

#include <algorithm>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace vio::core {

MarginalizationPrior::MarginalizationPrior(int max_frames)
    : max_frames_(max_frames),
      H_(Eigen::MatrixXd::Zero(kStateDim * max_frames, kStateDim * max_frames)),
      b_(Eigen::VectorXd::Zero(kStateDim * max_frames)),
      scratch_(Eigen::MatrixXd::Zero(kStateDim * max_frames, kStateDim * max_frames)),
      Hrm_(Eigen::MatrixXd::Zero(kStateDim * max_frames, kStateDim)),
      K_(Eigen::MatrixXd::Zero(kStateDim * max_frames, kStateDim)),
      dx_(Eigen::VectorXd::Zero(kStateDim * max_frames)),
      Hdx_(Eigen::VectorXd::Zero(kStateDim * max_frames)),
      br_(Eigen::VectorXd::Zero(kStateDim * max_frames)),
      x0_(static_cast<std::size_t>(max_frames)) {}

void MarginalizationPrior::set(int frames, const Eigen::Ref<const Eigen::MatrixXd>& H,
                               const Eigen::Ref<const Eigen::VectorXd>& b, const WindowState* x0) {
  frames_ = std::min(frames, max_frames_);
  const int n = kStateDim * frames_;
  H_.topLeftCorner(n, n) = 0.5 * (H.topLeftCorner(n, n) + H.topLeftCorner(n, n).transpose());
  b_.head(n) = b.head(n);
  for (int k = 0; k < frames_; ++k) x0_[static_cast<std::size_t>(k)] = x0[k];
}

bool MarginalizationPrior::set_from_covariance(const WindowState& x0,
                                               const Eigen::Ref<const Eigen::MatrixXd>& covariance) {
  Eigen::LLT<Matrix15d> llt(covariance.topLeftCorner<kStateDim, kStateDim>());
  if (llt.info() != Eigen::Success) return false;
  frames_ = 1;
  H_.topLeftCorner<kStateDim, kStateDim>() = llt.solve(Matrix15d::Identity());
  b_.head<kStateDim>().setZero();
  x0_[0] = x0;
  return true;
}

double MarginalizationPrior::evaluate(const WindowState* x, Eigen::Ref<Eigen::MatrixXd>* H_sys,
                                      Eigen::Ref<Eigen::VectorXd>* b_sys) const {
  if (frames_ == 0) return 0.0;
  const int n = kStateDim * frames_;
  for (int k = 0; k < frames_; ++k) dx_.segment<kStateDim>(kStateDim * k) = state_minus(x[k], x0_[static_cast<std::size_t>(k)]);
  const auto H = H_.topLeftCorner(n, n);
  const auto d = dx_.head(n);
  Hdx_.head(n).noalias() = H * d;
  const double energy = b_.head(n).dot(d) + 0.5 * d.dot(Hdx_.head(n));
  if (H_sys != nullptr) H_sys->topLeftCorner(n, n) += H;
  if (b_sys != nullptr) b_sys->head(n) += b_.head(n) + Hdx_.head(n);
  return energy;
}

void symmetric_pseudo_inverse(const Eigen::Ref<const Eigen::MatrixXd>& A, Eigen::Ref<Eigen::MatrixXd> A_inv,
                              double eps) {
  const Eigen::SelfAdjointEigenSolver<Matrix15d> es(A.topLeftCorner<kStateDim, kStateDim>());
  const Vector15d lambda = es.eigenvalues();
  const double floor = eps * std::max(lambda.maxCoeff(), 0.0);
  Vector15d inv = Vector15d::Zero();
  for (int k = 0; k < kStateDim; ++k) inv[k] = lambda[k] > floor ? 1.0 / lambda[k] : 0.0;
  A_inv.topLeftCorner<kStateDim, kStateDim>() = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

void MarginalizationPrior::marginalize_frame(int k) {
  if (k < 0 || k >= frames_) return;
  const int n = kStateDim * frames_;
  const int m0 = kStateDim * k;  // first index of the marginalised block
  const int r = n - kStateDim;
  // Permute the kept blocks to the front of scratch_: kept = [0, m0) u [m1, n).
  auto kept = [&](int i) { return i < m0 ? i : i + kStateDim; };
  Matrix15d Hmm = H_.block<kStateDim, kStateDim>(m0, m0);
  Matrix15d Hmm_inv;
  symmetric_pseudo_inverse(Hmm, Hmm_inv);
  for (int i = 0; i < r; ++i) {
    Hrm_.row(i) = H_.block<1, kStateDim>(kept(i), m0);
    br_[i] = b_[kept(i)];
    for (int j = 0; j < r; ++j) scratch_(i, j) = H_(kept(i), kept(j));
  }
  const Vector15d bm = b_.segment<kStateDim>(m0);
  // H' = H_rr - H_rm H_mm^-1 H_mr,  b' = b_r - H_rm H_mm^-1 b_m.
  K_.topRows(r).noalias() = Hrm_.topRows(r) * Hmm_inv;
  H_.topLeftCorner(r, r) = scratch_.topLeftCorner(r, r);
  H_.topLeftCorner(r, r).noalias() -= K_.topRows(r) * Hrm_.topRows(r).transpose();
  for (int i = 0; i < r; ++i) {
    for (int j = i + 1; j < r; ++j) H_(i, j) = H_(j, i) = 0.5 * (H_(i, j) + H_(j, i));
  }
  b_.head(r) = br_.head(r);
  b_.head(r).noalias() -= K_.topRows(r) * bm;
  for (int f = k; f + 1 < frames_; ++f) x0_[static_cast<std::size_t>(f)] = x0_[static_cast<std::size_t>(f + 1)];
  --frames_;
}

}  // namespace vio::core
