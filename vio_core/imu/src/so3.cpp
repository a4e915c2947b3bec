#include "vio/core/imu/so3.hpp"

#include <cmath>

#include <Eigen/Geometry>

namespace vio::core {

Eigen::Matrix3d hat(const Eigen::Vector3d& w) {
  Eigen::Matrix3d W;
  W << 0.0, -w.z(), w.y(),
       w.z(), 0.0, -w.x(),
       -w.y(), w.x(), 0.0;
  return W;
}

Eigen::Vector3d vee(const Eigen::Matrix3d& M) {
  return 0.5 * Eigen::Vector3d(M(2, 1) - M(1, 2), M(0, 2) - M(2, 0), M(1, 0) - M(0, 1));
}

Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi) {
  const double t2 = phi.squaredNorm();
  const double t = std::sqrt(t2);
  double a = 0.0;  // sin t / t
  double b = 0.0;  // (1 - cos t) / t^2
  if (t < kSo3SmallAngleRad) {
    a = 1.0 - t2 / 6.0 + t2 * t2 / 120.0;
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
  } else {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const Eigen::Matrix3d W = hat(phi);
  return Eigen::Matrix3d::Identity() + a * W + b * W * W;
}

Eigen::Vector3d so3_log(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  // q and -q are the same rotation; w >= 0 picks the angle in [0, pi].
  if (q.w() < 0.0) {
    q.coeffs() = -q.coeffs();
  }
  const Eigen::Vector3d xyz = q.vec();
  const double n = xyz.norm();  // sin(t/2)
  const double w = q.w();       // cos(t/2)
  if (n < 1e-8) {
    // t = 2 atan(n / w) ~= 2 n / w (1 - n^2 / (3 w^2)); w ~ 1 here.
    return (2.0 / w) * (1.0 - n * n / (3.0 * w * w)) * xyz;
  }
  const double t = 2.0 * std::atan2(n, w);
  return (t / n) * xyz;
}

Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& phi) {
  const double t2 = phi.squaredNorm();
  const double t = std::sqrt(t2);
  double b = 0.0;  // (1 - cos t) / t^2
  double c = 0.0;  // (t - sin t) / t^3
  if (t < kSo3SmallAngleRad) {
    b = 0.5 - t2 / 24.0 + t2 * t2 / 720.0;
    c = 1.0 / 6.0 - t2 / 120.0 + t2 * t2 / 5040.0;
  } else {
    b = (1.0 - std::cos(t)) / t2;
    c = (t - std::sin(t)) / (t2 * t);
  }
  const Eigen::Matrix3d W = hat(phi);
  return Eigen::Matrix3d::Identity() - b * W + c * W * W;
}

Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& phi) {
  const double t2 = phi.squaredNorm();
  const double t = std::sqrt(t2);
  double d = 0.0;  // 1/t^2 - (1 + cos t) / (2 t sin t) = 1/t^2 - cot(t/2) / (2 t)
  if (t < kSo3SmallAngleRad) {
    d = 1.0 / 12.0 + t2 / 720.0 + t2 * t2 / 30240.0;
  } else {
    d = 1.0 / t2 - std::cos(0.5 * t) / (2.0 * t * std::sin(0.5 * t));
  }
  const Eigen::Matrix3d W = hat(phi);
  return Eigen::Matrix3d::Identity() + 0.5 * W + d * W * W;
}

Eigen::Matrix3d so3_normalized(const Eigen::Matrix3d& R) {
  Eigen::Quaterniond q(R);
  q.normalize();
  return q.toRotationMatrix();
}

}  // namespace vio::core
