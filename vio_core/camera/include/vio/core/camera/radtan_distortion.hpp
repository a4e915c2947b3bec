#pragma once
// Radial-tangential (Brown-Conrady) lens distortion on normalised image coordinates, with the
// coefficient order and formula of OpenCV's calib3d / Kalibr `radtan` (4 coefficients, no k3):
//   r^2 = x^2 + y^2,  radial = 1 + k1 r^2 + k2 r^4
//   x_d = x radial + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y radial + p1 (r^2 + 2 y^2) + 2 p2 x y
#include <array>
#include <cmath>
#include <limits>

#include <Eigen/Core>

namespace vio::core {

class RadtanDistortion {
 public:
  static constexpr int kMaxIterations = 20;
  // Convergence threshold on |distort(x) - x_d| in normalised units (1e-12 ~ 5e-10 px at f = 460 px).
  static constexpr double kTolerance = 1e-12;

  RadtanDistortion() = default;
  // coeffs = k1 k2 p1 p2.
  explicit RadtanDistortion(const std::array<double, 4>& coeffs);

  // Distorts normalised point x; optionally returns d x_d / d x.
  Eigen::Vector2d distort(const Eigen::Vector2d& x, Eigen::Matrix2d* J = nullptr) const {
    const double k1 = c_[0], k2 = c_[1], p1 = c_[2], p2 = c_[3];
    const double xx = x.x() * x.x(), yy = x.y() * x.y(), xy = x.x() * x.y();
    const double r2 = xx + yy;
    const double radial = 1.0 + r2 * (k1 + k2 * r2);
    if (J != nullptr) {
      const double d_radial_d_r2 = k1 + 2.0 * k2 * r2;  // d radial / d r^2
      const double off = 2.0 * xy * d_radial_d_r2 + 2.0 * p1 * x.x() + 2.0 * p2 * x.y();
      (*J)(0, 0) = radial + 2.0 * xx * d_radial_d_r2 + 2.0 * p1 * x.y() + 6.0 * p2 * x.x();
      (*J)(0, 1) = off;
      (*J)(1, 0) = off;
      (*J)(1, 1) = radial + 2.0 * yy * d_radial_d_r2 + 6.0 * p1 * x.y() + 2.0 * p2 * x.x();
    }
    return {x.x() * radial + 2.0 * p1 * xy + p2 * (r2 + 2.0 * xx),
            x.y() * radial + p1 * (r2 + 2.0 * yy) + 2.0 * p2 * xy};
  }

  // Inside the region where the radial map r -> r (1 + k1 r^2 + k2 r^4) still increases; beyond it
  // the model folds back onto the image and cannot be inverted uniquely.
  bool is_valid(const Eigen::Vector2d& x) const { return x.squaredNorm() < max_r2_; }
  double max_valid_radius() const;

  // Gauss-Newton on distort(x) = x_d from x = x_d, at most kMaxIterations steps. Returns true when
  // the residual fell below kTolerance inside the valid region; x holds the last iterate either way.
  bool undistort(const Eigen::Vector2d& x_d, Eigen::Vector2d& x) const {
    x = x_d;
    for (int it = 0; it < kMaxIterations; ++it) {
      Eigen::Matrix2d J;
      const Eigen::Vector2d residual = distort(x, &J) - x_d;
      if (residual.norm() < kTolerance) return is_valid(x);
      const double det = J.determinant();
      if (!(std::abs(det) > 1e-15)) return false;
      // 2x2 square system: the Gauss-Newton step (J^T J)^-1 J^T r equals J^-1 r.
      const Eigen::Vector2d step{(J(1, 1) * residual.x() - J(0, 1) * residual.y()) / det,
                                 (J(0, 0) * residual.y() - J(1, 0) * residual.x()) / det};
      x -= step;
      if (!x.allFinite()) return false;
    }
    return (distort(x) - x_d).norm() < kTolerance && is_valid(x);
  }

  const std::array<double, 4>& coeffs() const { return c_; }

 private:
  std::array<double, 4> c_{0.0, 0.0, 0.0, 0.0};
  double max_r2_ = std::numeric_limits<double>::infinity();
};

}  // namespace vio::core
