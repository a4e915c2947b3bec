#pragma once
// SO(3) exponential and logarithm maps on Hamilton quaternions (Sola, "Quaternion kinematics for the
// error-state Kalman filter", 2017, eqs. 101 and 105), with the small-angle series where the closed
// form loses precision. Used by the spline and by the tests' IMU re-integration.
//
// Why not vio_core/imu/so3.hpp: its maps work on rotation matrices (Rodrigues, and Log through
// Eigen's matrix-to-quaternion conversion). Routing the spline's quaternions through them changes
// the simulated signals in the last bits (measured: 588 of 601 IMU rows of a 3 s V1_02 run differ,
// by up to 1.1e-14), so the same seed would no longer give the same bytes as before. These two
// functions can move into vio_core (as quaternion overloads) unchanged; until then they stay here.
#include <cmath>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vio::tools {

// Exp(phi) = [cos(|phi|/2), sin(|phi|/2) phi/|phi|]  (w, xyz).
inline Eigen::Quaterniond so3_exp(const Eigen::Vector3d& phi) {
  const double theta2 = phi.squaredNorm();
  if (theta2 < 1e-16) {
    // Taylor: w = 1 - theta^2/8, xyz = phi/2 (1 - theta^2/24); normalised below.
    Eigen::Quaterniond q(1.0 - theta2 / 8.0, 0.5 * phi.x(), 0.5 * phi.y(), 0.5 * phi.z());
    q.normalize();
    return q;
  }
  const double theta = std::sqrt(theta2);
  const Eigen::Vector3d xyz = (std::sin(0.5 * theta) / theta) * phi;
  return {std::cos(0.5 * theta), xyz.x(), xyz.y(), xyz.z()};
}

// Log(q) in (-pi, pi]: the shortest rotation vector (q and -q give the same result).
inline Eigen::Vector3d so3_log(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in;
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v / q.w();  // atan2(s, w)/s -> 1/w
  return (2.0 * std::atan2(s, q.w()) / s) * v;
}

}  // namespace vio::tools
