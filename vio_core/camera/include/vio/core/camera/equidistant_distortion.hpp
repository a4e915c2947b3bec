#pragma once
// Equidistant (Kannala-Brandt) fisheye distortion on normalised image coordinates, as Kalibr's
// `equidistant` model and OpenCV's cv::fisheye (Kannala & Brandt, PAMI 2006, eq. 6 truncated to 4 terms):
//   r = |x|, theta = atan(r), theta_d = theta (1 + k1 theta^2 + k2 theta^4 + k3 theta^6 + k4 theta^8)
//   x_d = (theta_d / r) x
#include <array>
#include <cmath>
#include <numbers>

#include <Eigen/Core>

namespace vio::core {

class EquidistantDistortion {
 public:
  static constexpr int kMaxIterations = 20;
  static constexpr double kTolerance = 1e-12;  // on |theta_d(theta) - theta_d| (rad ~ normalised units)

  EquidistantDistortion() = default;
  // coeffs = k1 k2 k3 k4.
  explicit EquidistantDistortion(const std::array<double, 4>& coeffs);

  Eigen::Vector2d distort(const Eigen::Vector2d& x, Eigen::Matrix2d* J = nullptr) const {
    const double r2 = x.squaredNorm();
    if (r2 < kSmallR2) {
      // theta_d / r = 1 + (k1 - 1/3) r^2 + O(r^4): at r^2 < 1e-16 the correction is below double eps.
      if (J != nullptr) J->setIdentity();
      return x;
    }
    const double r = std::sqrt(r2);
    const double theta = std::atan(r);
    double d_theta_d_d_theta = 0.0;
    const double theta_d = theta_distorted(theta, &d_theta_d_d_theta);
    const double s = theta_d / r;
    if (J != nullptr) {
      // d s / d r = (theta_d'(theta) / (1 + r^2) - s) / r; J = s I + (ds/dr / r) x x^T.
      const double ds_dr_over_r = (d_theta_d_d_theta / (1.0 + r2) - s) / r2;
      *J = s * Eigen::Matrix2d::Identity() + ds_dr_over_r * (x * x.transpose());
    }
    return s * x;
  }

  // Inside the region where theta -> theta_d is increasing (and theta < pi/2, pinhole projection).
  bool is_valid(const Eigen::Vector2d& x) const { return std::atan(x.norm()) < max_theta_; }
  double max_valid_theta() const { return max_theta_; }

  // Newton (1-D Gauss-Newton) on theta_d(theta) = |x_d| from theta = |x_d|, then
  // x = x_d tan(theta) / |x_d|. Returns true on convergence inside the valid region.
  bool undistort(const Eigen::Vector2d& x_d, Eigen::Vector2d& x) const {
    const double td = x_d.norm();
    if (td * td < kSmallR2) {
      x = x_d;
      return true;
    }
    double theta = td;
    bool converged = false;
    for (int it = 0; it < kMaxIterations; ++it) {
      double slope = 0.0;
      const double residual = theta_distorted(theta, &slope) - td;
      if (std::abs(residual) < kTolerance) {
        converged = true;
        break;
      }
      if (!(slope > 1e-12)) break;
      theta -= residual / slope;
      if (!std::isfinite(theta)) break;
    }
    if (!converged) converged = std::abs(theta_distorted(theta, nullptr) - td) < kTolerance;
    x = x_d * (std::tan(theta) / td);
    return converged && theta >= 0.0 && theta < max_theta_;
  }

  const std::array<double, 4>& coeffs() const { return c_; }

 private:
  static constexpr double kSmallR2 = 1e-16;

  double theta_distorted(double theta, double* d_dtheta) const {
    const double t2 = theta * theta;
    const double poly = 1.0 + t2 * (c_[0] + t2 * (c_[1] + t2 * (c_[2] + t2 * c_[3])));
    if (d_dtheta != nullptr) {
      *d_dtheta = 1.0 + t2 * (3.0 * c_[0] + t2 * (5.0 * c_[1] + t2 * (7.0 * c_[2] + t2 * 9.0 * c_[3])));
    }
    return theta * poly;
  }

  std::array<double, 4> c_{0.0, 0.0, 0.0, 0.0};
  double max_theta_ = std::numbers::pi / 2.0;
};

}  // namespace vio::core
