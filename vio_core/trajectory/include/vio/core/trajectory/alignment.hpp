#pragma once
// Spatial alignment of an estimate to ground truth: T_gt_est (a similarity), so that
// p_gt ≈ scale * R * p_est + t. Closed forms of Umeyama 1991, "Least-squares estimation of
// transformation parameters between two point patterns", IEEE PAMI 13(4) (eqs. 40-42), as used by
// rpg_trajectory_evaluation (Zhang & Scaramuzza, IROS 2018, Sec. III) and evo.

#include <cstddef>
#include <optional>
#include <string_view>

#include <Eigen/Core>

#include "vio/core/trajectory/association.hpp"

namespace vio::core {

enum class AlignmentType {
  kNone,    // identity
  kSe3,     // rotation + translation (stereo / RGB-D)
  kSim3,    // rotation + translation + scale (monocular)
  kPosYaw,  // translation + rotation about gravity z: the 4 DoF unobservable in VIO
};

std::string_view to_string(AlignmentType type);
std::optional<AlignmentType> alignment_type_from_string(std::string_view name);

struct Similarity3 {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  double scale = 1.0;

  Eigen::Vector3d apply(const Eigen::Vector3d& p) const { return scale * (R * p) + t; }
};

struct AlignmentOptions {
  AlignmentType type = AlignmentType::kPosYaw;
  // Use only the first n matched poses (0: all). With n == 1, se3 and posyaw align the first pose
  // (orientation included) as rpg does; sim3 needs at least 3.
  std::size_t first_n = 0;
};

// Throws std::invalid_argument on too few poses or a degenerate point set (all points collinear for
// se3/sim3, all points on one vertical line for posyaw, zero spread for the scale of sim3).
Similarity3 align_trajectories(const MatchedTrajectories& matched, const AlignmentOptions& options);

// Returns a copy of `est` with T_gt_est applied: positions mapped, orientations left-multiplied by R.
Trajectory apply_alignment(const Trajectory& est, const Similarity3& T_gt_est);

}  // namespace vio::core
