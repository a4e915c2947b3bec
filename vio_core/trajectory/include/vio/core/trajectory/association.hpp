#pragma once
// Temporal association of an estimate with ground truth.
// Timestamped: "closest unique" matching as TUM's associate.py and rpg_trajectory_evaluation do:
// every (gt, est) pair with |t_gt - (t_est + offset)| < tolerance is a candidate; candidates are taken
// in order of increasing time difference, each pose used at most once. Result sorted by time.
// Without timestamps (KITTI) poses are matched by index.

#include <cstddef>
#include <vector>

#include "vio/core/trajectory/trajectory.hpp"

namespace vio::core {

struct AssociationOptions {
  double tolerance_s = 0.02;  // rpg_trajectory_evaluation's default max_diff; at most kMaxToleranceS
  double offset_s = 0.0;      // added to the estimate's timestamps before matching; |offset| <= kMaxOffsetS
};

// Bounds that keep t_ns + offset ± tolerance inside int64 for every timestamp the readers accept.
inline constexpr double kMaxToleranceS = 1000.0;
inline constexpr double kMaxOffsetS = 4.5e9;  // enough to bridge a boot-time clock and Unix time

struct PoseMatch {
  std::size_t gt_index;
  std::size_t est_index;
};

// Throws std::invalid_argument if exactly one of the two trajectories has timestamps, or if the
// tolerance or offset is out of range.
std::vector<PoseMatch> associate(const Trajectory& gt, const Trajectory& est,
                                 const AssociationOptions& options = {});

// The matched poses side by side: gt.poses[k] and est.poses[k] belong together.
struct MatchedTrajectories {
  Trajectory gt;
  Trajectory est;
  std::size_t size() const { return gt.poses.size(); }
};

MatchedTrajectories select_matches(const Trajectory& gt, const Trajectory& est,
                                   const std::vector<PoseMatch>& matches);

}  // namespace vio::core
