#include "vio/core/trajectory/alignment.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/SVD>

namespace vio::core {

namespace {

Eigen::Matrix3d rotation_about_z(double yaw_rad) {
  return Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

// Yaw of a rotation (rotation of the x axis projected onto the x-y plane).
double yaw_of(const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); }

// Single-pose alignment (rpg align_utils: alignSE3Single / alignPositionYawSingle): make the first
// estimated pose coincide with the first gt pose (fully for se3, in yaw and position for posyaw).
Similarity3 align_first_pose(const StampedPose& gt, const StampedPose& est, AlignmentType type) {
  Similarity3 T;
  const Eigen::Matrix3d R_gt = gt.orientation.toRotationMatrix();
  const Eigen::Matrix3d R_est = est.orientation.toRotationMatrix();
  if (type == AlignmentType::kSe3) {
    T.R = R_gt * R_est.transpose();
  } else {
    T.R = rotation_about_z(yaw_of(R_gt) - yaw_of(R_est));
  }
  T.t = gt.position_m - T.R * est.position_m;
  return T;
}

}  // namespace

std::string_view to_string(AlignmentType type) {
  switch (type) {
    case AlignmentType::kNone:
      return "none";
    case AlignmentType::kSe3:
      return "se3";
    case AlignmentType::kSim3:
      return "sim3";
    case AlignmentType::kPosYaw:
      return "posyaw";
  }
  return "unknown";
}

std::optional<AlignmentType> alignment_type_from_string(std::string_view name) {
  if (name == "none") return AlignmentType::kNone;
  if (name == "se3") return AlignmentType::kSe3;
  if (name == "sim3") return AlignmentType::kSim3;
  if (name == "posyaw") return AlignmentType::kPosYaw;
  return std::nullopt;
}

Similarity3 align_trajectories(const MatchedTrajectories& matched, const AlignmentOptions& options) {
  if (options.type == AlignmentType::kNone) {
    return {};
  }
  const std::size_t available = matched.size();
  const std::size_t n = options.first_n == 0 ? available : std::min(options.first_n, available);
  if (n == 0) {
    throw std::invalid_argument("cannot align: no matched poses");
  }
  if (n == 1 && options.type != AlignmentType::kSim3) {
    return align_first_pose(matched.gt.poses.front(), matched.est.poses.front(), options.type);
  }
  const std::size_t needed = options.type == AlignmentType::kPosYaw ? 2 : 3;
  if (n < needed) {
    throw std::invalid_argument("cannot align with " + std::string(to_string(options.type)) + ": " +
                                std::to_string(n) + " matched poses, need at least " + std::to_string(needed));
  }

  // Umeyama 1991: means, centred covariance Σ = 1/n Σ (m_i - μ_m)(d_i - μ_d)ᵀ (eq. 38), variance of d (eq. 36).
  // m: ground truth (model), d: estimate (data).
  Eigen::Vector3d mu_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d mu_d = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) {
    mu_m += matched.gt.poses[k].position_m;
    mu_d += matched.est.poses[k].position_m;
  }
  const double inv_n = 1.0 / static_cast<double>(n);
  mu_m *= inv_n;
  mu_d *= inv_n;
  Eigen::Matrix3d sigma = Eigen::Matrix3d::Zero();
  double var_d = 0.0;
  double var_m = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Vector3d dm = matched.gt.poses[k].position_m - mu_m;
    const Eigen::Vector3d dd = matched.est.poses[k].position_m - mu_d;
    sigma += dm * dd.transpose();
    var_d += dd.squaredNorm();
    var_m += dm.squaredNorm();
  }
  sigma *= inv_n;
  var_d *= inv_n;
  var_m *= inv_n;

  Similarity3 T;
  if (options.type == AlignmentType::kPosYaw) {
    // Rotation restricted to R_z(θ), scale 1: maximise Σ m'ᵀ R_z d' = trace(R_z H), H = Σ d' m'ᵀ = n Σᵀ.
    // trace(R_z H) = cosθ (H00 + H11) + sinθ (H01 - H10) + H22, maximal at θ = atan2(H01 - H10, H00 + H11)
    // (the closed form of rpg align_trajectory.get_best_yaw).
    const Eigen::Matrix3d H = sigma.transpose();
    const double a = H(0, 1) - H(1, 0);
    const double b = H(0, 0) + H(1, 1);
    const double horizontal_spread = std::hypot(a, b);
    if (!(horizontal_spread > 1e-12 * std::max(var_m, 1e-300))) {
      throw std::invalid_argument("cannot align with posyaw: the positions have no horizontal spread (yaw unobservable)");
    }
    T.R = rotation_about_z(std::atan2(a, b));
    T.scale = 1.0;
  } else {
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sigma, Eigen::ComputeFullU | Eigen::ComputeFullV);
    const Eigen::Vector3d D = svd.singularValues();
    // Rank >= 2 is needed for a unique rotation (Umeyama, eq. 43): points must not be collinear.
    if (!(D(1) > 1e-12 * std::max(D(0), 1e-300))) {
      throw std::invalid_argument("cannot align with " + std::string(to_string(options.type)) +
                                  ": the matched positions are collinear or coincide (rotation unobservable)");
    }
    Eigen::Matrix3d S = Eigen::Matrix3d::Identity();
    if (svd.matrixU().determinant() * svd.matrixV().determinant() < 0.0) {
      S(2, 2) = -1.0;  // eq. 43: a reflection is never the answer
    }
    T.R = svd.matrixU() * S * svd.matrixV().transpose();
    if (options.type == AlignmentType::kSim3) {
      if (!(var_d > 0.0)) {
        throw std::invalid_argument("cannot align with sim3: the estimate has zero spread (scale unobservable)");
      }
      T.scale = (D.asDiagonal() * S).trace() / var_d;  // eq. 42
    }
  }
  T.t = mu_m - T.scale * (T.R * mu_d);  // eq. 41
  return T;
}

Trajectory apply_alignment(const Trajectory& est, const Similarity3& T_gt_est) {
  Trajectory out = est;
  const Eigen::Quaterniond q(T_gt_est.R);
  for (StampedPose& p : out.poses) {
    p.position_m = T_gt_est.apply(p.position_m);
    p.orientation = (q * p.orientation).normalized();
  }
  return out;
}

}  // namespace vio::core
