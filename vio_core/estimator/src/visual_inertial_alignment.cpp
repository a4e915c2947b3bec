#include "vio/core/estimator/visual_inertial_alignment.hpp"

#include <cmath>

#include <Eigen/Dense>

namespace vio::core {
namespace {

constexpr int kMaxUnknowns = 3 * kAlignmentMaxFrames + 4;
using MatrixX = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxUnknowns, kMaxUnknowns>;
using VectorX = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxUnknowns, 1>;

// Two unit vectors orthogonal to g (its tangent plane), VINS-Mono's TangentBasis.
Eigen::Matrix<double, 3, 2> tangent_basis(const Eigen::Vector3d& g) {
  const Eigen::Vector3d a = g.normalized();
  const Eigen::Vector3d tmp = std::abs(a.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d b1 = (tmp - a * a.dot(tmp)).normalized();
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = b1;
  B.col(1) = a.cross(b1);
  return B;
}

// The 6 equations of interval k as J x = r over the unknowns [v_k (3), v_{k+1} (3), g-part (G), s],
// where the gravity part is g itself (G = 3) or g0 + B w with w on the tangent plane (G = 2).
struct IntervalRows {
  Eigen::Matrix<double, 6, 10> J = Eigen::Matrix<double, 6, 10>::Zero();
  Eigen::Matrix<double, 6, 1> r = Eigen::Matrix<double, 6, 1>::Zero();
};

IntervalRows interval_rows(const AlignmentFrame& a, const AlignmentFrame& b, const AlignmentInterval& m,
                           const Eigen::Vector3d& p_i_c, const Eigen::Matrix<double, 3, 2>* B, const Eigen::Vector3d& g0) {
  IntervalRows e;
  const double dt = m.dt_s;
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  // Position: -v_k dt - 1/2 g dt^2 + s (P_{k+1} - P_k) = R_k alpha + (R_{k+1} - R_k) p_i_c
  e.J.block<3, 3>(0, 0) = -dt * I;
  e.r.head<3>() = a.R_c0_b * m.alpha + (b.R_c0_b - a.R_c0_b) * p_i_c;
  // Velocity: -v_k + v_{k+1} - g dt = R_k beta
  e.J.block<3, 3>(3, 0) = -I;
  e.J.block<3, 3>(3, 3) = I;
  e.r.tail<3>() = a.R_c0_b * m.beta;
  const int G = B != nullptr ? 2 : 3;
  if (B != nullptr) {
    e.J.block<3, 2>(0, 6) = -0.5 * dt * dt * (*B);
    e.J.block<3, 2>(3, 6) = -dt * (*B);
    e.r.head<3>() += 0.5 * dt * dt * g0;
    e.r.tail<3>() += dt * g0;
  } else {
    e.J.block<3, 3>(0, 6) = -0.5 * dt * dt * I;
    e.J.block<3, 3>(3, 6) = -dt * I;
  }
  e.J.block<3, 1>(0, 6 + G) = b.p_c0_c - a.p_c0_c;
  return e;
}

// Solves the least squares over all intervals; x = [v_0..v_{K-1}, g-part, s]. Returns the RMS.
bool solve_normal_equations(std::span<const AlignmentFrame> frames, std::span<const AlignmentInterval> intervals,
                            const Eigen::Vector3d& p_i_c, const Eigen::Matrix<double, 3, 2>* B, const Eigen::Vector3d& g0,
                            VectorX& x, double& rms) {
  const int K = static_cast<int>(frames.size());
  const int G = B != nullptr ? 2 : 3;
  const int n = 3 * K + G + 1;
  MatrixX H = MatrixX::Zero(n, n);
  VectorX b = VectorX::Zero(n);
  // Column map of an interval's 10 (or 9) columns into x.
  for (int k = 0; k + 1 < K; ++k) {
    const IntervalRows e = interval_rows(frames[static_cast<std::size_t>(k)], frames[static_cast<std::size_t>(k + 1)],
                                         intervals[static_cast<std::size_t>(k)], p_i_c, B, g0);
    // Where the interval's columns go in x.
    int col[10];
    for (int c = 0; c < 6; ++c) col[c] = 3 * k + c;
    for (int c = 0; c < G; ++c) col[6 + c] = 3 * K + c;
    col[6 + G] = 3 * K + G;
    const int m = 7 + G;
    for (int i = 0; i < m; ++i) {
      b(col[i]) += e.J.col(i).dot(e.r);
      for (int j = 0; j < m; ++j) H(col[i], col[j]) += e.J.col(i).dot(e.J.col(j));
    }
  }
  const Eigen::LDLT<MatrixX> ldlt(H);
  if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-12)) return false;
  x = ldlt.solve(b);
  if (!x.allFinite()) return false;
  double sum = 0.0;
  for (int k = 0; k + 1 < K; ++k) {
    const IntervalRows e = interval_rows(frames[static_cast<std::size_t>(k)], frames[static_cast<std::size_t>(k + 1)],
                                         intervals[static_cast<std::size_t>(k)], p_i_c, B, g0);
    Eigen::Matrix<double, 10, 1> xi = Eigen::Matrix<double, 10, 1>::Zero();
    xi.head<6>() = x.segment<6>(3 * k);
    xi.segment(6, G) = x.segment(3 * K, G);
    xi(6 + G) = x(3 * K + G);
    sum += (e.J * xi - e.r).squaredNorm();
  }
  rms = std::sqrt(sum / (6.0 * (K - 1)));
  return true;
}

}  // namespace

const char* to_string(AlignmentFailure f) {
  switch (f) {
    case AlignmentFailure::kNone: return "none";
    case AlignmentFailure::kTooFewFrames: return "too few frames";
    case AlignmentFailure::kSingular: return "scale and gravity not observable (too little acceleration)";
    case AlignmentFailure::kNegativeScale: return "non-positive scale";
    case AlignmentFailure::kGravityMagnitude: return "gravity magnitude off";
    case AlignmentFailure::kResidual: return "residual too large";
  }
  return "unknown";
}

VisualInertialAlignmentResult align_visual_inertial(std::span<const AlignmentFrame> frames,
                                                    std::span<const AlignmentInterval> intervals,
                                                    const Eigen::Vector3d& p_i_c,
                                                    const VisualInertialAlignmentConfig& config) {
  VisualInertialAlignmentResult res;
  const int K = static_cast<int>(frames.size());
  res.frames = K;
  if (K < 3 || K > kAlignmentMaxFrames || intervals.size() + 1 != frames.size()) return res;
  VectorX x;
  double rms = 0.0;
  if (!solve_normal_equations(frames, intervals, p_i_c, nullptr, Eigen::Vector3d::Zero(), x, rms)) {
    res.failure = AlignmentFailure::kSingular;
    return res;
  }
  Eigen::Vector3d g = x.segment<3>(3 * K);
  res.unrefined_gravity_mps2 = g.norm();
  if (std::abs(g.norm() - config.gravity_mps2) > config.max_gravity_error_mps2) {
    res.failure = AlignmentFailure::kGravityMagnitude;
    return res;
  }
  // Refinement: g = |g| g_hat + B w, re-linearised about the new direction each round.
  for (int round = 0; round < 4; ++round) {
    const Eigen::Vector3d g0 = config.gravity_mps2 * g.normalized();
    const Eigen::Matrix<double, 3, 2> B = tangent_basis(g0);
    if (!solve_normal_equations(frames, intervals, p_i_c, &B, g0, x, rms)) {
      res.failure = AlignmentFailure::kSingular;
      return res;
    }
    g = config.gravity_mps2 * (g0 + B * x.segment<2>(3 * K)).normalized();
  }
  res.scale = x(3 * K + 2);
  res.g_c0 = g;
  res.residual_rms = rms;
  for (int k = 0; k < K; ++k) res.v_c0[k] = x.segment<3>(3 * k);
  if (!(res.scale > config.min_scale)) {
    res.failure = AlignmentFailure::kNegativeScale;
    return res;
  }
  if (!(rms <= config.max_residual_rms)) {
    res.failure = AlignmentFailure::kResidual;
    return res;
  }
  res.ok = true;
  res.failure = AlignmentFailure::kNone;
  return res;
}

}  // namespace vio::core
