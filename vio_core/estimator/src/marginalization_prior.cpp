#include "vio/core/estimator/marginalization_prior.hpp"

#include <algorithm>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

namespace vio::core {

MarginalizationPrior::MarginalizationPrior(int max_frames, int global_dims)
    : max_frames_(max_frames),
      globals_(std::clamp(global_dims, 0, kMaxGlobalDims)),
      H_(Eigen::MatrixXd::Zero(kStateDim * max_frames + globals_, kStateDim * max_frames + globals_)),
      b_(Eigen::VectorXd::Zero(kStateDim * max_frames + globals_)),
      scratch_(Eigen::MatrixXd::Zero(kStateDim * max_frames + globals_, kStateDim * max_frames + globals_)),
      Hrm_(Eigen::MatrixXd::Zero(kStateDim * max_frames + globals_, kStateDim)),
      K_(Eigen::MatrixXd::Zero(kStateDim * max_frames + globals_, kStateDim)),
      dx_(Eigen::VectorXd::Zero(kStateDim * max_frames + globals_)),
      Hdx_(Eigen::VectorXd::Zero(kStateDim * max_frames + globals_)),
      br_(Eigen::VectorXd::Zero(kStateDim * max_frames + globals_)),
      x0_(static_cast<std::size_t>(max_frames)) {}

void MarginalizationPrior::set(int frames, const Eigen::Ref<const Eigen::MatrixXd>& H,
                               const Eigen::Ref<const Eigen::VectorXd>& b, const WindowState* x0, const double* g0) {
  frames_ = std::min(frames, max_frames_);
  const int n = size();
  H_.topLeftCorner(n, n) = 0.5 * (H.topLeftCorner(n, n) + H.topLeftCorner(n, n).transpose());
  b_.head(n) = b.head(n);
  for (int k = 0; k < frames_; ++k) x0_[static_cast<std::size_t>(k)] = x0[k];
  for (int j = 0; j < globals_; ++j) g0_[static_cast<std::size_t>(j)] = g0 != nullptr ? g0[j] : 0.0;
}

bool MarginalizationPrior::set_from_covariance(const WindowState& x0,
                                               const Eigen::Ref<const Eigen::MatrixXd>& covariance, const double* g0,
                                               const double* g_sigma) {
  Eigen::LLT<Matrix15d> llt(covariance.topLeftCorner<kStateDim, kStateDim>());
  if (llt.info() != Eigen::Success) return false;
  for (int j = 0; j < globals_; ++j) {
    if (g_sigma == nullptr || !(g_sigma[j] > 0.0)) return false;
  }
  frames_ = 1;
  const int n = size();
  H_.topLeftCorner(n, n).setZero();
  H_.topLeftCorner<kStateDim, kStateDim>() = llt.solve(Matrix15d::Identity());
  b_.head(n).setZero();
  x0_[0] = x0;
  for (int j = 0; j < globals_; ++j) {
    H_(kStateDim + j, kStateDim + j) = 1.0 / (g_sigma[j] * g_sigma[j]);
    g0_[static_cast<std::size_t>(j)] = g0 != nullptr ? g0[j] : 0.0;
  }
  return true;
}

double MarginalizationPrior::evaluate(const WindowState* x, const double* g, Eigen::Ref<Eigen::MatrixXd>* H_sys,
                                      Eigen::Ref<Eigen::VectorXd>* b_sys, int global_offset) const {
  if (frames_ == 0) return 0.0;
  const int n = kStateDim * frames_;
  const int N = size();
  for (int k = 0; k < frames_; ++k) dx_.segment<kStateDim>(kStateDim * k) = state_minus(x[k], x0_[static_cast<std::size_t>(k)]);
  for (int j = 0; j < globals_; ++j) dx_[n + j] = (g != nullptr ? g[j] : 0.0) - g0_[static_cast<std::size_t>(j)];
  const auto H = H_.topLeftCorner(N, N);
  const auto d = dx_.head(N);
  Hdx_.head(N).noalias() = H * d;
  const double energy = b_.head(N).dot(d) + 0.5 * d.dot(Hdx_.head(N));
  const int G = globals_;
  if (H_sys != nullptr) {
    H_sys->topLeftCorner(n, n) += H.topLeftCorner(n, n);
    if (G > 0) {
      H_sys->block(0, global_offset, n, G) += H.block(0, n, n, G);
      H_sys->block(global_offset, 0, G, n) += H.block(n, 0, G, n);
      H_sys->block(global_offset, global_offset, G, G) += H.block(n, n, G, G);
    }
  }
  if (b_sys != nullptr) {
    b_sys->head(n) += b_.head(n) + Hdx_.head(n);
    if (G > 0) b_sys->segment(global_offset, G) += b_.segment(n, G) + Hdx_.segment(n, G);
  }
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
  const int n = size();  // the globals trail the frames, so they are among the kept indices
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
