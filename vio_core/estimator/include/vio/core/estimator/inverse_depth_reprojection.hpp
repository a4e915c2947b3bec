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

// The same residual and Jacobians with the parts that depend only on the landmark (host) or only on
// the target camera computed once, for a linearisation that evaluates every observation of every
// landmark. With y = f - rho p_w_it (rho * the point relative to the target body, in the world):
//   q = R_ct_w y - rho R_ct_i t_i_ct,               R_ct_w = R_i_ct^T R_w_it^T
//   d q / d dphi_t = R_ct_i [g]x = R_ct_w [y]x R_w_it   (R [v]x R^T = [R v]x, g = R_w_it^T y)
//   d q / d dphi_h = -R_ct_w R_w_ih [a]x,   d q / d p_t = -rho R_ct_w,   d q / d p_h = rho R_ct_w
//   d q / d rho = R_ct_w (R_w_ih t_i_ch + p_w_ih - p_w_it) - R_ct_i t_i_ct.
struct ReprojectionHost {
  double rho = 0.0;
  Eigen::Vector3d f;         // rho * the point in the world
  Eigen::Vector3d df_drho;   // R_w_ih t_i_ch + p_w_ih
  Eigen::Matrix3d R_w_ih_a;  // R_w_ih [a]x
};
struct ReprojectionTarget {
  Eigen::Matrix3d R_c_w;  // target camera <- world rotation
  Eigen::Matrix3d R_w_i;  // target body -> world
  Eigen::Vector3d p_w;    // target body position
  Eigen::Vector3d c;      // R_ct_i t_i_ct
};

// The online extrinsic (sliding_window_smoother.hpp): cam0's T_i_c0 = (Exp(theta) R_cal, t_cal + dt)
// with xi = [theta; dt] a coordinate, and every camera of the rig moving with it. Returns M with
// d [dphi; dp] = M d xi: the change of body pose x that moves its cameras as that change of xi does,
// so that d r / d xi = d r / d host M_host + d r / d target M_target:
//   M = [Jl(theta), 0; R_w_i [t_i_c0]x Jl(theta), R_w_i]   (Jl the left Jacobian of SO(3)).
Eigen::Matrix<double, 6, 6> extrinsic_pose_jacobian(const BodyPose& x, const Eigen::Vector3d& theta,
                                                    const Eigen::Vector3d& t_i_c0);

ReprojectionHost make_reprojection_host(const BodyPose& host, const Eigen::Isometry3d& T_i_ch,
                                        const Eigen::Vector3d& bearing_h, double rho);
ReprojectionTarget make_reprojection_target(const BodyPose& target, const Eigen::Isometry3d& T_i_ct);

// As above (same validity rule, same Jacobian layout).
inline bool inverse_depth_reprojection(const ReprojectionHost& h, const ReprojectionTarget& t,
                                       const Eigen::Vector2d& xy_t, Eigen::Vector2d& residual,
                                       ReprojectionJacobians* jacobians = nullptr) {
  const Eigen::Vector3d y = h.f - h.rho * t.p_w;
  const Eigen::Vector3d q = t.R_c_w * y - h.rho * t.c;
  if (!(q.z() > 1e-6 * q.norm())) return false;
  const double inv_z = 1.0 / q.z();
  const double u = q.x() * inv_z, v = q.y() * inv_z;
  residual = Eigen::Vector2d(u - xy_t.x(), v - xy_t.y());
  if (jacobians == nullptr) return true;
  // d r / d f = d r / d q R_ct_w, row by row: (R_c_w row 0 - u row 2) / z, (row 1 - v row 2) / z.
  Eigen::Matrix<double, 2, 3> dr_df;
  dr_df.row(0) = inv_z * (t.R_c_w.row(0) - u * t.R_c_w.row(2));
  dr_df.row(1) = inv_z * (t.R_c_w.row(1) - v * t.R_c_w.row(2));
  // Row k of dr_df [y]x is (dr_df_k x y)^T.
  Eigen::Matrix<double, 2, 3> dr_df_y;
  dr_df_y.row(0) = dr_df.row(0).transpose().cross(y).transpose();
  dr_df_y.row(1) = dr_df.row(1).transpose().cross(y).transpose();
  jacobians->d_target.leftCols<3>().noalias() = dr_df_y * t.R_w_i;
  jacobians->d_target.rightCols<3>() = -h.rho * dr_df;
  jacobians->d_host.leftCols<3>().noalias() = -dr_df * h.R_w_ih_a;
  jacobians->d_host.rightCols<3>() = h.rho * dr_df;
  const Eigen::Vector3d dq_drho = t.R_c_w * (h.df_drho - t.p_w) - t.c;
  jacobians->d_rho = Eigen::Vector2d(inv_z * (dq_drho.x() - u * dq_drho.z()), inv_z * (dq_drho.y() - v * dq_drho.z()));
  return true;
}

}  // namespace vio::core
