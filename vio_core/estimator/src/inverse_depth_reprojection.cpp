#include "vio/core/estimator/inverse_depth_reprojection.hpp"

#include "vio/core/imu/so3.hpp"

namespace vio::core {

bool inverse_depth_reprojection(const BodyPose& host, const BodyPose& target, const Eigen::Isometry3d& T_i_ch,
                                const Eigen::Isometry3d& T_i_ct, const Eigen::Vector3d& bearing_h, double rho,
                                const Eigen::Vector2d& xy_t, Eigen::Vector2d& residual,
                                ReprojectionJacobians* jacobians) {
  const Eigen::Matrix3d R_i_ch = T_i_ch.linear();
  const Eigen::Vector3d t_i_ch = T_i_ch.translation();
  const Eigen::Matrix3d R_ct_i = T_i_ct.linear().transpose();
  const Eigen::Vector3d t_i_ct = T_i_ct.translation();
  const Eigen::Matrix3d R_it_w = target.R_w_i.transpose();

  const Eigen::Vector3d a = R_i_ch * bearing_h + rho * t_i_ch;
  const Eigen::Vector3d f = host.R_w_i * a + rho * host.p_w;
  const Eigen::Vector3d g = R_it_w * (f - rho * target.p_w);
  const Eigen::Vector3d q = R_ct_i * (g - rho * t_i_ct);
  if (!(q.z() > 1e-6 * q.norm())) return false;

  const double inv_z = 1.0 / q.z();
  residual = Eigen::Vector2d(q.x() * inv_z - xy_t.x(), q.y() * inv_z - xy_t.y());
  if (jacobians == nullptr) return true;

  // d r / d q of the perspective division.
  Eigen::Matrix<double, 2, 3> dr_dq;
  dr_dq << inv_z, 0.0, -q.x() * inv_z * inv_z, 0.0, inv_z, -q.y() * inv_z * inv_z;
  const Eigen::Matrix<double, 2, 3> dr_dg = dr_dq * R_ct_i;
  const Eigen::Matrix<double, 2, 3> dr_df = dr_dg * R_it_w;

  // Target: R_it^T -> Exp(-dphi) R_it^T, so g -> g + [g]x dphi; d g / d p_t = -rho R_it^T.
  jacobians->d_target.leftCols<3>() = dr_dg * hat(g);
  jacobians->d_target.rightCols<3>() = -rho * dr_df;
  // Host: R_ih -> R_ih Exp(dphi), so f -> f - R_ih [a]x dphi; d f / d p_h = rho I.
  jacobians->d_host.leftCols<3>() = -dr_df * host.R_w_i * hat(a);
  jacobians->d_host.rightCols<3>() = rho * dr_df;
  // rho enters a, f, g and q linearly.
  const Eigen::Vector3d df_drho = host.R_w_i * t_i_ch + host.p_w;
  const Eigen::Vector3d dg_drho = R_it_w * (df_drho - target.p_w);
  jacobians->d_rho = dr_dq * (R_ct_i * (dg_drho - t_i_ct));
  return true;
}

Eigen::Matrix<double, 6, 6> extrinsic_pose_jacobian(const BodyPose& x, const Eigen::Vector3d& theta,
                                                    const Eigen::Vector3d& t_i_c0) {
  // Exp(theta + d) = Exp(Jl(theta) d) Exp(theta): a left perturbation of R_i_c0 in the body frame,
  // which is the body's right perturbation dphi (R_w_i Exp(dphi) R_i_c). The camera centre
  // R_w_i t_i_c + p_w then moves by R_w_i (ddt + dphi_left x t_i_c0) under the extrinsic and by
  // -R_w_i [t_i_c]x dphi + dp under the body pose; equal for dp = R_w_i (ddt + [t_i_c0]x dphi_left)
  // (for cam1, t_i_c1 = R_i_c0 t_c0_c1 + t_i_c0 gives the same).
  const Eigen::Matrix3d Jl = so3_right_jacobian(-theta);
  Eigen::Matrix<double, 6, 6> M;
  M.topLeftCorner<3, 3>() = Jl;
  M.topRightCorner<3, 3>().setZero();
  M.bottomLeftCorner<3, 3>().noalias() = x.R_w_i * hat(t_i_c0) * Jl;
  M.bottomRightCorner<3, 3>() = x.R_w_i;
  return M;
}

ReprojectionHost make_reprojection_host(const BodyPose& host, const Eigen::Isometry3d& T_i_ch,
                                        const Eigen::Vector3d& bearing_h, double rho) {
  ReprojectionHost h;
  h.rho = rho;
  const Eigen::Vector3d a = T_i_ch.linear() * bearing_h + rho * T_i_ch.translation();
  h.f = host.R_w_i * a + rho * host.p_w;
  h.df_drho = host.R_w_i * T_i_ch.translation() + host.p_w;
  h.R_w_ih_a = host.R_w_i * hat(a);
  return h;
}

ReprojectionTarget make_reprojection_target(const BodyPose& target, const Eigen::Isometry3d& T_i_ct) {
  ReprojectionTarget t;
  const Eigen::Matrix3d R_c_i = T_i_ct.linear().transpose();
  t.R_c_w.noalias() = R_c_i * target.R_w_i.transpose();
  t.R_w_i = target.R_w_i;
  t.p_w = target.p_w;
  t.c.noalias() = R_c_i * T_i_ct.translation();
  return t;
}

}  // namespace vio::core
