#pragma once
// The prior that marginalisation leaves on the states still in the window (Sibley, Matthies,
// Sukhatme, "Sliding window filter", JFR 2010; VINS-Mono section VI-D; Basalt section IV-B):
//   E(x) = 1/2 dx^T H dx + b^T dx,   dx = x [-] x0   (state_minus, window_state.hpp)
// over the first `frames()` states of the window and `global_dims()` parameters shared by the whole
// window (the camera-IMU time offset and extrinsic), which trail the frame states: dx = [frame 0 .. frame F-1,
// globals - g0]. Linearised once at x0 and never again (the first-estimate-Jacobian rule:
// relinearising a prior makes unobservable directions look observable, Huang, Mourikis, Roumeliotis,
// IJRR 2010). Storage for the largest window is allocated once.
#include <array>
#include <vector>

#include <Eigen/Core>

#include "vio/core/estimator/window_state.hpp"

namespace vio::core {

class MarginalizationPrior {
 public:
  static constexpr int kMaxGlobalDims = 7;
  explicit MarginalizationPrior(int max_frames, int global_dims = 0);

  int frames() const { return frames_; }
  int global_dims() const { return globals_; }
  bool empty() const { return frames_ == 0; }
  void clear() { frames_ = 0; }

  // Sets the prior over frames [0, frames) and the globals: H, b of size 15 frames + global_dims()
  // (globals last), x0 one state per frame, g0 the globals' values (may be null without globals).
  void set(int frames, const Eigen::Ref<const Eigen::MatrixXd>& H, const Eigen::Ref<const Eigen::VectorXd>& b,
           const WindowState* x0, const double* g0 = nullptr);

  // Prior on a single state from its covariance (the initialisation: gauge and what the IMU told),
  // and on the globals, independent of it, from their values g0 and standard deviations g_sigma.
  // Fails (false) when the covariance is not positive definite or a sigma is not > 0.
  bool set_from_covariance(const WindowState& x0, const Eigen::Ref<const Eigen::MatrixXd>& covariance,
                           const double* g0 = nullptr, const double* g_sigma = nullptr);

  // Energy at x (x[k] for k < frames()) and the globals g. Adds H and the gradient b + H dx into the
  // system when given: the frames' part into its top-left 15 frames() block, the globals' rows and
  // columns at system index global_offset (the system may hold more frames than the prior).
  double evaluate(const WindowState* x, const double* g = nullptr, Eigen::Ref<Eigen::MatrixXd>* H_sys = nullptr,
                  Eigen::Ref<Eigen::VectorXd>* b_sys = nullptr, int global_offset = 0) const;

  // Removes frame k from the prior by the Schur complement (the frame leaves the window between
  // others). Frames after k move down by one.
  void marginalize_frame(int k);

  const WindowState& linearization_point(int k) const { return x0_[static_cast<std::size_t>(k)]; }
  double global_linearization_point(int j) const { return g0_[static_cast<std::size_t>(j)]; }

 private:
  int size() const { return kStateDim * frames_ + globals_; }

  int max_frames_;
  int globals_;
  int frames_ = 0;
  Eigen::MatrixXd H_;
  Eigen::VectorXd b_;
  // Scratch (mutable: evaluate() is logically const), sized for the largest window so that nothing
  // allocates after construction.
  mutable Eigen::MatrixXd scratch_;
  mutable Eigen::MatrixXd Hrm_, K_;
  mutable Eigen::VectorXd dx_, Hdx_, br_;
  std::vector<WindowState> x0_;
  std::array<double, kMaxGlobalDims> g0_{};
};

// Inverse of a symmetric positive semi-definite matrix through its eigen decomposition, with
// eigenvalues below eps * max(eigenvalue) treated as zero (VINS-Mono's marginalisation does the
// same): an unobservable direction of the marginalised block must not become infinite information.
void symmetric_pseudo_inverse(const Eigen::Ref<const Eigen::MatrixXd>& A, Eigen::Ref<Eigen::MatrixXd> A_inv,
                              double eps = 1e-8);

}  // namespace vio::core
