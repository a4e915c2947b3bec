#pragma once
// SO(3) exponential / logarithm maps, hat / vee and the right Jacobian with its inverse, as used by
// on-manifold preintegration: Forster et al., "On-Manifold Preintegration for Real-Time
// Visual-Inertial Odometry", IEEE T-RO 2017, eqs. (1)-(9). Right perturbation convention:
//   Exp(phi + dphi) ~= Exp(phi) Exp(Jr(phi) dphi)           (eq. 7)
//   Log(Exp(phi) Exp(dphi)) ~= phi + Jr^-1(phi) dphi        (eq. 9)
// Every function is exact in closed form and switches to a Taylor series below kSo3SmallAngleRad,
// where the closed forms lose digits to cancellation (e.g. theta - sin(theta)); the series keep
// three terms so their truncation error (~theta^6) stays below 1e-16 at the switch point.
#include <Eigen/Core>

namespace vio::core {

inline constexpr double kSo3SmallAngleRad = 1e-2;

// [w]x: the skew-symmetric matrix with hat(w) * v == w.cross(v).
Eigen::Matrix3d hat(const Eigen::Vector3d& w);
// Inverse of hat on the skew-symmetric part: vee(M) = ((M - M^T) / 2) read back as a vector.
Eigen::Vector3d vee(const Eigen::Matrix3d& M);

// Rodrigues' formula, eq. (3).
Eigen::Matrix3d so3_exp(const Eigen::Vector3d& phi);
// Rotation vector of R with |phi| in [0, pi]. Goes through the unit quaternion (Eigen's Shepperd
// conversion), which stays accurate near 0 and near pi where acos((tr R - 1) / 2) does not.
Eigen::Vector3d so3_log(const Eigen::Matrix3d& R);

// Jr(phi) = I - (1 - cos t)/t^2 [phi]x + (t - sin t)/t^3 [phi]x^2, t = |phi|  (eq. 8).
Eigen::Matrix3d so3_right_jacobian(const Eigen::Vector3d& phi);
// Jr^-1(phi) = I + 1/2 [phi]x + (1/t^2 - (1 + cos t)/(2 t sin t)) [phi]x^2  (eq. 8); written with
// cot(t/2) so it stays finite up to t -> 2 pi (Log never returns more than pi).
Eigen::Matrix3d so3_right_jacobian_inverse(const Eigen::Vector3d& phi);

// Projects a nearly orthonormal matrix back onto SO(3) (through a normalised quaternion); used after
// long products of rotations.
Eigen::Matrix3d so3_normalized(const Eigen::Matrix3d& R);

}  // namespace vio::core
