#pragma once
// Reprojection residual of a landmark parametrised by inverse depth in its host (anchor) camera, the
// parametrisation VINS-Mono and Basalt use (Civera, Davison, Montiel, IEEE T-RO 2008, for why inverse
// depth: far and barely-triangulated points stay Gaussian in rho, and rho = 0 is a point at infinity).
//
// The host observation fixes the bearing b = (x_h, y_h, 1) in the host camera ch; the point is
// p_ch = b / rho. Everything is multiplied through by rho, so the projection never divides by rho and
// rho -> 0 stays finite:
//   a = R_i_ch b + rho t_i_ch                (rho * point in the host body frame)
//   f = R_w_ih a + rho p_w_ih                (rho * point in the world)
//   g = R_w_it^T (f - rho p_w_it)            (rho * point in the target body frame)
//   q = R_i_ct^T (g - rho t_i_ct)            (rho * point in the target camera)
//   r = (q_x / q_z, q_y / q_z) - (x_t, y_t)  (normalised image plane, z = 1)
// Jacobians are w.r.t. the [dphi, dp] part of each body state (right rotation perturbation, additive
// world position, as window_state.hpp) and rho. Host and target may be the same body state with two
// cameras (a stereo observation at the anchor); the caller then adds both Jacobians to that state.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace vio::core {

struct ReprojectionJacobians {
  Eigen::Matrix<double, 2, 6> d_host;    // columns: dphi_h (3), dp_h (3)
  Eigen::Matrix<double, 2, 6> d_target;  // columns: dphi_t (3), dp_t (3)
  Eigen::Vector2d d_rho;
};

struct BodyPose {
  Eigen::Matrix3d R_w_i;
  Eigen::Vector3d p_w;
};

// Returns false (residual unspecified) when the point lies behind the target camera or too close to
// its image plane (q_z <= 1e-6 |q|, more than 89.9999 deg off the optical axis).
bool inverse_depth_reprojection(const BodyPose& host, const BodyPose& target, const Eigen::Isometry3d& T_i_ch,
                                const Eigen::Isometry3d& T_i_ct, const Eigen::Vector3d& bearing_h, double rho,
                                const Eigen::Vector2d& xy_t, Eigen::Vector2d& residual,
                                ReprojectionJacobians* jacobians = nullptr);

}  // namespace vio::core
